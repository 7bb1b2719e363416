"""Dispersions of the craft and of its pass: drawing ``[dispersions]`` and judging ``[requirements]``.

``[dispersions.parameters]`` maps configuration paths to distributions, ``[dispersions.initial_state]``
state names to distributions (deg, deg/s; offsets from the frozen trim at the window start)::

    [dispersions.parameters]
    "body.cd0" = { distribution = "normal", std = 0.05, relative = true }       # nominal (1 + 0.05 ξ)
    "booms[0].stiffness" = { distribution = "uniform", half_width = 0.4 }       # nominal + 0.4 U(−1, 1)
    "atmosphere.ref_density" = { distribution = "lognormal", std = 0.2 }        # nominal exp(0.2 ξ)

    [dispersions.initial_state]
    theta_b = { distribution = "normal", std = 0.5 }

A drawn value outside the schema's valid range (and the entry's optional ``min``/``max``) is
clipped to it, with a warning that says how often (an open bound such as ``> 0`` clips to
``1e-6`` of the nominal). Draw ``i`` of a Monte Carlo with seed ``S`` takes every random
number (its parameters, initial state, density realization and sensor noise) from its own
stream ``numpy.random.SeedSequence(S, spawn_key=(i,))``: the numbers do not depend on how
the draws are split into chunks or on the executor.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.load_config("paper_2boom_pass").with_values({})
>>> d = draw(cfg, 0, 3, seed=1)
>>> d.values, d.initial_state.shape
({}, (3, 6))
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

__all__ = ["Draws", "draw", "failed", "nominal_config", "warn_clipped"]

# A clip at an open lower bound (``> 0``) lands this fraction of the nominal above it.
_OPEN_BOUND_FRACTION = 1e-6
# Tables whose values the bulk pass can disperse (the orbit and the hardware are one per run).
DISPERSIBLE_TABLES = ("body", "booms", "gas_surface", "atmosphere", "thermal")


@dataclass(frozen=True)
class Draws:
    """Draws ``start..stop−1`` of a Monte Carlo.

    Attributes
    ----------
    index : ndarray of int, shape (D,)
    values : dict of str to ndarray, shape (D,)
        Drawn parameter values by configuration path (configuration units), clipped.
    clipped : dict of str to int
        How many values of each path were clipped.
    initial_state : ndarray, shape (D, 2N+2)
        Offsets of the initial state from the trim, rad and rad/s.
    perturbation_seeds, noise_seeds : ndarray of int, shape (D,)
        Seeds of each draw's density realization and sensor noise.
    """

    index: np.ndarray
    values: dict
    clipped: dict
    initial_state: np.ndarray
    perturbation_seeds: np.ndarray
    noise_seeds: np.ndarray


def _standard(kind, rng):
    return rng.uniform(-1.0, 1.0) if kind == "uniform" else rng.standard_normal()


def _value(spec, nominal, xi):
    if spec["distribution"] == "lognormal":
        return nominal * math.exp(spec["std"] * xi)
    spread = spec["half_width"] if spec["distribution"] == "uniform" else spec["std"]
    return nominal * (1 + spread * xi) if spec["relative"] else nominal + spread * xi


def draw(cfg, start, stop, seed) -> Draws:
    """Draws ``start..stop−1`` of the dispersions of ``cfg`` (none: nominal values, zero offsets).

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        With or without ``[dispersions]``.
    start, stop : int
        The draw indices.
    seed : int
        Root seed.

    Returns
    -------
    Draws

    Raises
    ------
    ConfigError
        For a dispersed path of a table the Monte Carlo cannot disperse (``orbit``, hardware).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config({**fx.load_config("paper_2boom_pass").to_dict(), "dispersions": {
    ...     "parameters": {"body.mass": {"distribution": "uniform", "half_width": 0.1, "relative": True}}}})
    >>> d = draw(cfg, 0, 4, seed=0)
    >>> bool(((d.values["body.mass"] > 450.0) & (d.values["body.mass"] < 550.0)).all())
    True
    >>> bool((draw(cfg, 2, 4, seed=0).values["body.mass"] == d.values["body.mass"][2:]).all())
    True
    """
    table = cfg.dispersions or {"parameters": {}, "initial_state": {}}
    paths = list(table["parameters"])
    for path in paths:
        if path.split(".")[0].split("[")[0] not in DISPERSIBLE_TABLES:
            key = f"dispersions.parameters.{path}"
            raise ConfigError(f"{key}: a Monte Carlo of one pass disperses "
                              f"{', '.join(DISPERSIBLE_TABLES)} values only (the orbit and the hardware are "
                              "one per run; fly a campaign for other orbits)", key)
    states = cfg.state_names
    indices = np.arange(start, stop)
    raw = {path: np.empty(indices.size) for path in paths}
    offsets = np.zeros((indices.size, len(states)))
    seeds = np.empty((indices.size, 2), dtype=np.int64)
    for row, i in enumerate(indices):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(int(i),)))
        for path in paths:
            spec = table["parameters"][path]
            raw[path][row] = _value(spec, float(cfg.value(path)), _standard(spec["distribution"], rng))
        for name, spec in table["initial_state"].items():
            column = states.index(name)
            offsets[row, column] = math.radians(_value(spec, 0.0, _standard(spec["distribution"], rng)))
        seeds[row] = rng.integers(0, 2**62, size=2)
    values, clipped = {}, {}
    for path in paths:
        values[path], clipped[path] = _clip(cfg, path, table["parameters"][path], raw[path])
    return Draws(index=indices, values=values, clipped=clipped, initial_state=offsets,
                 perturbation_seeds=seeds[:, 0], noise_seeds=seeds[:, 1])


def _clip(cfg, path, spec, values):
    low, high, low_open = cfg.value_range(path)
    nominal = float(cfg.value(path))
    if low_open:
        low = low + _OPEN_BOUND_FRACTION * abs(nominal)
    low, high = max(low, spec.get("min", -math.inf)), min(high, spec.get("max", math.inf))
    out = np.clip(values, low, high)
    return out, int(np.count_nonzero(out != values))


def warn_clipped(clipped) -> None:
    """One warning naming every path whose draws were clipped, and how many.

    Parameters
    ----------
    clipped : dict of str to int
        :attr:`Draws.clipped` summed over the chunks.
    """
    counts = {path: n for path, n in clipped.items() if n}
    if counts:
        text = ", ".join(f"{path}: {n}" for path, n in counts.items())
        warnings.warn(f"dispersed values clipped to the valid range ({text} draws)", RuntimeWarning, stacklevel=3)


def nominal_config(cfg):
    """``cfg`` without its density perturbation and dispersions: the pass the flight computer believes.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> nominal_config(fx.load_config("paper_2boom_pass")).perturbation is None
    True
    """
    return dataclasses.replace(cfg, perturbation=None, dispersions=None)


def failed(requirements, peak_pointing_error_deg, peak_deflection_deg, heat_load) -> dict:
    """Which draws break which ``[requirements]`` (a non-finite result breaks every one).

    Parameters
    ----------
    requirements : Mapping
        ``Config.requirements``.
    peak_pointing_error_deg, peak_deflection_deg : ndarray, shape (D,)
    heat_load : ndarray, shape (D, S)
        J/m² per surface (the largest counts).

    Returns
    -------
    dict of str to ndarray of bool
        ``pointing``, ``deflection``, ``heat_load`` and ``any``.

    Examples
    --------
    >>> import numpy as np
    >>> req = {"max_pointing_error_deg": 1.0, "max_deflection_deg": 10.0, "max_heat_load": np.inf}
    >>> out = failed(req, np.array([0.5, 2.0]), np.array([11.0, 1.0]), np.ones((2, 3)))
    >>> out["any"].tolist(), out["pointing"].tolist()
    ([True, True], [False, True])
    """
    def beyond(value, limit):
        return ~(np.asarray(value) <= limit)  # NaN (a diverged draw) counts as beyond

    out = {"pointing": beyond(peak_pointing_error_deg, requirements["max_pointing_error_deg"]),
           "deflection": beyond(peak_deflection_deg, requirements["max_deflection_deg"]),
           "heat_load": beyond(np.max(heat_load, axis=-1), requirements["max_heat_load"])}
    out["any"] = out["pointing"] | out["deflection"] | out["heat_load"]
    return out
