"""Robustness of a fixed design: closed-loop stability over random plants (docs/theory/control.md §3).

Draws the uncertain parameters in the client from one seeded generator, evaluates chunks of
draws as batched configurations through the sweep executors (in-process, a process pool or
dask), and reports the stable fraction, the worst max Re λ and the draws behind the worst
cases. The result depends on the seed only, not on the executor or the chunk size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..parallel import BlasThreads
from .closed_loop import closed_loop_matrix
from ..config.configuration import Config, load_config
from ..plain_data import json_ready
from .controllers import Controller, load_controller
from ..environment.condition import dynamic_pressure
from ..errors import ConfigError, InvalidInputError
from ..parallel import check_executor, map_tasks
from ..model.models import model_for
from ..validation import integer

__all__ = ["UNCERTAINTIES", "RobustnessResult", "robustness"]


#: Uncertain parameters of docs/theory/control.md §3 (per boom where the path has ``{i}``):
#: ``(path, kind, a, b)`` with kind ``"scale"`` (nominal × U(a, b)), ``"logscale"``
#: (nominal × exp U(ln a, ln b)) or ``"offset"`` (nominal + U(a, b), unit fractions
#: clipped to [0, 1]).
UNCERTAINTIES = (
    ("booms[{i}].stiffness", "scale", 0.7, 1.3),
    ("booms[{i}].damping", "logscale", 0.5, 2.0),
    ("booms[{i}].area", "scale", 0.8, 1.2),
    ("atmosphere.density", "logscale", 0.5, 2.0),
    ("booms[{i}].rebound", "offset", -0.25, 0.25),
    ("booms[{i}].specular_fraction", "offset", -0.2, 0.2),
    ("body.aero_center[0]", "offset", -0.25, 0.25),
)
_ACCOMMODATION = {"sentman": ("gas_surface.energy_accommodation",),
                  "schaaf_chambre": ("gas_surface.normal_accommodation", "gas_surface.tangential_accommodation")}
_UNIT_FRACTIONS = ("rebound", "specular_fraction", "accommodation")


def _uncertainties(cfg: Config) -> list[tuple[str, str, float, float]]:
    rows = []
    model = cfg.gas_surface["model"]
    for path, kind, a, b in UNCERTAINTIES:
        if model != "paper" and path.split(".")[-1] in ("rebound", "specular_fraction"):
            continue  # those belong to the paper's gas-surface model only
        if "{i}" in path:
            rows += [(path.format(i=i), kind, a, b) for i in range(cfg.n_booms)]
        else:
            rows.append((path, kind, a, b))
    rows += [(path, "offset", -0.05, 0.05) for path in _ACCOMMODATION.get(model, ())]
    return rows


# Along a pass the density follows the altitude: the draw is a factor on ρ(h) at every time.
DENSITY_FACTOR = "atmosphere.density_factor"


def _draw(cfg: Config, draws: int, seed) -> dict:
    rng = np.random.default_rng(seed)
    values = {}
    for path, kind, a, b in _uncertainties(cfg):
        if path == "atmosphere.density" and cfg.orbit is not None:
            values[DENSITY_FACTOR] = np.exp(rng.uniform(math.log(a), math.log(b), draws))
            continue
        nominal = float(cfg.value(path))
        if kind == "scale":
            values[path] = nominal * rng.uniform(a, b, draws)
        elif kind == "logscale":
            values[path] = nominal * np.exp(rng.uniform(math.log(a), math.log(b), draws))
        else:
            v = nominal + rng.uniform(a, b, draws)
            values[path] = np.clip(v, 0.0, 1.0) if path.split(".")[-1].endswith(_UNIT_FRACTIONS) else v
    return values


def _robustness_chunk(config: dict, controller: dict, values: dict, backend: str, point: str, times=None,
                      blas_threads=1) -> np.ndarray:
    """Closed-loop max Re λ of one chunk of draws (the unit of work of every executor).

    With ``times``: shape (draws, times), each draw at every frozen condition of the pass
    (one batched linearization of draws × times); a schedule reads the nominal ``q̄(t)``,
    which is what the craft would know in flight.
    """
    with BlasThreads(blas_threads):
        ctrl = Controller.from_dict(controller)
        if times is None:
            cfg = load_config(config).with_values(values)
            qbar = dynamic_pressure(cfg) if ctrl.scheduled else None
        else:
            frozen = load_config(config).at_time(np.asarray(times, dtype=float), frozen=True)
            draws = next(iter(values.values())).size
            shape = (draws, len(times))
            batch = {k: np.broadcast_to(np.asarray(v)[:, None], shape) for k, v in values.items()
                     if k != DENSITY_FACTOR}
            if DENSITY_FACTOR in values:
                batch["atmosphere.density"] = values[DENSITY_FACTOR][:, None] * frozen.value("atmosphere.density")
            cfg = frozen.with_values(batch)
            qbar = np.broadcast_to(dynamic_pressure(frozen), shape) if ctrl.scheduled else None
        lin = model_for(cfg, backend).linearize(cfg, point=point)
        ctrl.check_states(lin.state_names)
        return np.linalg.eigvals(closed_loop_matrix(lin.A, lin.B, ctrl, qbar)).real.max(axis=-1)


@dataclass(frozen=True)
class RobustnessResult:
    """Monte Carlo of the closed loop over the uncertain parameters.

    Attributes
    ----------
    draws, seed : int
    stable_fraction : float
        Fraction of draws with closed-loop max Re λ < 0 (with ``times``: at every time).
    worst_max_real_eigenvalue : float
    max_real_eigenvalue : ndarray, shape (draws,)
        Per draw (with ``times``: the largest over the times).
    parameters : dict of str to ndarray
        The drawn values (configuration units) by path.
    uncertainties : list
        ``(path, kind, a, b)`` rows used.
    worst : list of dict
        The ``n_worst`` draws with the largest max Re λ: ``index``, ``max_real_eigenvalue``
        and ``parameters``.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> res = fx.robustness(cfg, fx.design_controller(cfg, "lqr"), draws=50, seed=0)
    >>> res.max_real_eigenvalue.shape, res.worst[0]["index"] in range(50)
    ((50,), True)
    """

    draws: int
    seed: int | None
    stable_fraction: float
    worst_max_real_eigenvalue: float
    max_real_eigenvalue: np.ndarray
    parameters: dict
    uncertainties: list
    worst: list
    times: tuple = ()
    max_real_eigenvalue_by_time: np.ndarray | None = None

    def to_json(self) -> dict:
        """Summary: everything but the per-draw arrays.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.default_config()
        >>> sorted(fx.robustness(cfg, fx.design_controller(cfg, "pd"), draws=10).to_json())[:3]
        ['draws', 'seed', 'stable_fraction']
        """
        return {"draws": self.draws, "seed": self.seed, "stable_fraction": self.stable_fraction,
                "worst_max_real_eigenvalue": self.worst_max_real_eigenvalue,
                "uncertainties": [list(u) for u in self.uncertainties], "worst": self.worst,
                **({"times": list(self.times)} if self.times else {})}


def robustness(cfg, controller, draws=10000, seed=0, *, executor="local", workers=None, scheduler=None,
               chunk_size=2000, backend=None, point="neutral", n_worst=5, times=None) -> RobustnessResult:
    """Fraction of random plants a fixed design keeps stable (docs/theory/control.md §3 uncertainties).

    Draws :data:`UNCERTAINTIES` (boom stiffness ±30 %, damping ×0.5–2 log-uniform, boom
    area ±20 %, density ×0.5–2 log-uniform, rebound ±0.25 and specular fraction ±0.2 of
    the paper's gas-surface model — or ±0.05 on the accommodation coefficients of the
    Sentman/Schaaf–Chambre models — and hub aero-centre x ±0.25 m; every boom
    independently) from ``numpy.random.default_rng(seed)`` in the client, then evaluates
    chunks of draws as batched configurations (``cfg.with_values`` with arrays → one
    batched linearization and eigenvalue call per chunk).  Results are in draw order and
    do not depend on the executor or the chunk size.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        The nominal configuration.
    controller : Controller or path
    draws : int
    seed : int or None
    executor : {"local", "processes", "dask"}
    workers : int, optional
        Processes of ``"processes"`` / the default dask ``LocalCluster`` (default 2).
    scheduler : str or distributed.Client, optional
        Dask scheduler (``executor="dask"``).
    chunk_size : int
        Draws per task.
    backend, point
        As for the linearization.
    n_worst : int
        Worst draws reported with their parameters.
    times : sequence of float, optional
        Times from perigee, s (``cfg`` with an ``[orbit]`` section): every draw is evaluated
        at the frozen condition of each (``cfg.at_time(times, frozen=True)``; the density
        draw is a factor ``atmosphere.density_factor`` on ρ(h(t))), and a draw counts as
        stable only when it is stable at every time.

    Returns
    -------
    RobustnessResult

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> res = fx.robustness(cfg, fx.design_controller(cfg, "lqr"), draws=200, seed=1)
    >>> res.stable_fraction, len(res.worst)
    (1.0, 5)
    >>> flying = fx.load_config("paper_2boom_pass")
    >>> lqr = fx.design_controller(flying.at_time(0.0, frozen=True), "lqr")
    >>> fx.robustness(flying, lqr, draws=20, times=[-300.0, 0.0, 300.0]).max_real_eigenvalue_by_time.shape
    (20, 3)
    """
    cfg = load_config(cfg).require_single("robustness")
    controller = load_controller(controller)
    for name, value, low in (("draws", draws, 1), ("chunk_size", chunk_size, 1), ("n_worst", n_worst, 0)):
        integer(value, name, minimum=low)
    if seed is not None:
        integer(seed, "seed", minimum=0)
    check_executor(executor, scheduler, workers)
    backend = model_for(cfg, backend).backend  # resolved once: every worker uses the same kernels
    if times is not None:
        if cfg.orbit is None:
            raise ConfigError("orbit: robustness with times needs a configuration with an [orbit] section", "orbit")
        times = [float(t) for t in np.atleast_1d(np.asarray(times, dtype=float))]
        if not times or not np.isfinite(times).all():
            raise InvalidInputError(f"times must be finite times from perigee, got {times!r}")
    elif cfg.orbit is not None:
        raise ConfigError("orbit: this configuration flies a pass; give times= (frozen conditions to test)", "orbit")
    values = _draw(cfg, int(draws), seed)
    config = json_ready(cfg.to_dict())
    payload = controller.to_dict()
    tasks = [(config, payload, {k: v[s:s + chunk_size] for k, v in values.items()}, backend, point, times)
             for s in range(0, int(draws), int(chunk_size))]
    parts = map_tasks(_robustness_chunk, tasks, executor=executor, workers=workers, scheduler=scheduler)
    by_time = np.concatenate(parts) if times is not None else None
    max_real = by_time.max(axis=-1) if times is not None else np.concatenate(parts)
    order = np.argsort(-max_real, kind="stable")[: int(n_worst)]
    worst = [{"index": int(i), "max_real_eigenvalue": float(max_real[i]),
              "parameters": {k: float(v[i]) for k, v in values.items()}} for i in order]
    return RobustnessResult(draws=int(draws), seed=None if seed is None else int(seed),
                            stable_fraction=float(np.mean(max_real < 0)),
                            worst_max_real_eigenvalue=float(max_real.max()), max_real_eigenvalue=max_real,
                            parameters=values, uncertainties=_uncertainties(cfg), worst=worst,
                            times=tuple(times or ()), max_real_eigenvalue_by_time=by_time)
