"""What the explorer shows, computed: the stability map, the design's eigenvalues and modes.

The map is :func:`flexaero_sym.sweep` over two configuration paths (the C backend where a
compiler exists); its eigenvalues and the design's are those of ``Model.linearize`` about the
neutral point θ = 0, as in the paper's figures. At a time of a pass the design is the frozen
condition ``cfg.at_time(t, frozen=True)`` and its eigenvalues are about the frozen trim, as in
:func:`flexaero_sym.flight_pass`.

Examples
--------
>>> import flexaero_sym as fx
>>> point = design_point(fx.load_config("paper_2boom"))
>>> point.least_stable["kind"]
'stable, oscillatory'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design.boundary import stability_boundary
from ..errors import ConfigError, EdgeOnError, InvalidInputError, TrimError
from ..model.linear import max_real_part
from ..model.models import model_for
from ..model.trim import trim
from ..sweeps.sweep import sweep
from .axes import MapAxis

__all__ = ["DesignPoint", "boundary_curves", "design_point", "least_stable", "mode_shape", "stability_map",
           "trim_angles"]

# |Im λ| below this share of |λ| is a real eigenvalue (the eigen-solver's round-off is ~1e-15).
_REAL_TOLERANCE = 1e-9


def stability_map(cfg, x: MapAxis, y: MapAxis, *, backend=None):
    """max Re λ over the grid of two axes, through :func:`flexaero_sym.sweep`.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration without ``[orbit]`` (freeze a pass first: ``cfg.at_time(t, frozen=True)``).
    x, y : MapAxis
        The axes; the dataset's dimensions are in this order.
    backend : {"c", "numpy"}, optional

    Returns
    -------
    xarray.Dataset
        The sweep's dataset (``max_real_eigenvalue``, ``eigenvalues``).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom")
    >>> from flexaero_sym.explore.axes import MapAxis
    >>> ds = stability_map(cfg, MapAxis("pair.neutral_angle", 30, 150, 3), MapAxis("body.area", 1, 10, 2))
    >>> ds["max_real_eigenvalue"].shape
    (3, 2)
    """
    if x.path == y.path:
        raise InvalidInputError(f"the map needs two different parameters, got {x.path!r} twice")
    return sweep(cfg, {x.path: x.values(), y.path: y.values()}, backend=backend, progress=False,
                 measures=("stability",))


def boundary_curves(cfg, x: MapAxis, y: MapAxis) -> list[tuple[np.ndarray, np.ndarray]]:
    """The exact stability boundary max Re λ = 0 in the map's box, by continuation.

    :func:`flexaero_sym.stability_boundary` over the map's box (seconds for the Fig 7 box,
    so the explorer draws it after the map).

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration without ``[orbit]``.
    x, y : MapAxis

    Returns
    -------
    list of (ndarray, ndarray)
        ``(x, y)`` of each curve; every point has ``|max Re λ| ≤ 1e-10 ρ(A)``.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom")
    >>> from flexaero_sym.explore.axes import MapAxis
    >>> curves = boundary_curves(cfg, MapAxis("pair.neutral_angle", 60, 100, 5), MapAxis("body.area", 1, 10, 5))
    >>> len(curves) >= 1
    True
    """
    result = stability_boundary(cfg, x=(x.path, x.start, x.stop), y=(y.path, y.start, y.stop),
                                scale=tuple("log" if a.log else "linear" for a in (x, y)))
    return [(np.asarray(curve["x"]), np.asarray(curve["y"])) for curve in result.curves]


def least_stable(eigenvalues, held: int = 0) -> dict:
    """The eigenvalue of largest real part (leaving out the model's neutral ones), named.

    Parameters
    ----------
    eigenvalues : array_like of complex
    held : int, optional
        Neutral eigenvalues 0 not counted (``len(LinearModel.held)``: the spatial model's roll).

    Returns
    -------
    dict
        ``eigenvalue`` (complex; of a pair the one with Im λ ≥ 0), ``kind`` (``"divergence"``
        or ``"flutter"`` when Re λ > 0, else ``"stable, oscillatory"`` or
        ``"stable, non-oscillatory"``), ``frequency_hz`` (``|Im λ|`` / 2π), ``damping_ratio``
        (−Re λ / ``|λ|``), ``time_constant_s`` (1 / ``|Re λ|``, the e-folding time), ``text``.

    Examples
    --------
    >>> row = least_stable([-1.0, 0.02 + 0.5j, 0.02 - 0.5j])
    >>> row["kind"], round(row["frequency_hz"], 6)
    ('flutter', 0.079577)
    """
    eig = np.asarray(eigenvalues, dtype=complex).reshape(-1)
    finite = eig[np.isfinite(eig)]
    if finite.size == 0:
        raise InvalidInputError("least_stable: no finite eigenvalue")
    top = float(max_real_part(finite, held))
    candidates = finite[finite.real == top]
    lam = complex(candidates[np.argmax(candidates.imag)])
    oscillatory = abs(lam.imag) > _REAL_TOLERANCE * abs(lam)
    if lam.real > 0:
        kind = "flutter" if oscillatory else "divergence"
    else:
        kind = "stable, oscillatory" if oscillatory else "stable, non-oscillatory"
    frequency = abs(lam.imag) / (2 * math.pi) if oscillatory else 0.0
    damping = -lam.real / abs(lam) if lam != 0 else math.nan
    time_constant = 1 / abs(lam.real) if lam.real != 0 else math.inf
    timing = f"{'e-folding' if lam.real > 0 else 'decay'} time {time_constant:.4g} s"
    if oscillatory:
        timing = f"frequency {1e3 * frequency:.4g} mHz, damping ratio {damping:.4g}, {timing}"
    sign = "+" if lam.imag >= 0 else "-"
    text = f"least stable: λ = {lam.real:.6g} {sign} {abs(lam.imag):.6g}j 1/s — {kind}; {timing}"
    return {"eigenvalue": lam, "kind": kind, "frequency_hz": frequency, "damping_ratio": damping,
            "time_constant_s": time_constant, "text": text}


def mode_shape(lin, eigenvalue) -> dict:
    """The angles an eigenvalue's mode moves: the angle part of its eigenvector.

    Parameters
    ----------
    lin : flexaero_sym.LinearModel
        One configuration.
    eigenvalue : complex
        An eigenvalue of ``lin.A`` (the nearest one is taken).

    Returns
    -------
    dict
        ``eigenvalue`` (the one taken), ``names`` (the angles), ``amplitude`` (``|v_j|``, the
        largest 1), ``phase_deg`` (relative to the largest), ``vector`` (complex angles,
        normalized so that the largest is 1 at phase 0).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> lin = fx.model_for(fx.default_config()).linearize(fx.default_config())
    >>> shape = mode_shape(lin, lin.eigenvalues()[-1])
    >>> shape["names"], round(float(max(shape["amplitude"])), 12)
    (['theta_b', 'theta_1', 'theta_2'], 1.0)
    """
    if lin.batch_shape:
        raise InvalidInputError(f"mode_shape takes one linear model; this one is batched {lin.batch_shape}")
    values, vectors = np.linalg.eig(lin.A)
    k = int(np.argmin(np.abs(values - complex(eigenvalue))))
    n_q = lin.n_states // 2
    angles = vectors[:n_q, k]
    big = int(np.argmax(np.abs(angles)))
    angles = angles / angles[big]
    return {"eigenvalue": complex(values[k]), "names": list(lin.state_names[:n_q]),
            "amplitude": np.abs(angles).tolist(), "phase_deg": np.degrees(np.angle(angles)).tolist(),
            "vector": angles}


def trim_angles(cfg, *, backend=None) -> np.ndarray:
    """The static equilibrium angles of one configuration (:func:`flexaero_sym.trim`), rad.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration (a pass: freeze it first with ``cfg.at_time(t, frozen=True)``).
    backend : {"c", "numpy"}, optional

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> trim_angles(fx.load_config("paper_2boom")).shape
    (3,)
    """
    return np.asarray(trim(cfg, backend=backend).theta, dtype=float)


@dataclass(frozen=True)
class DesignPoint:
    """One design (at one time of a pass) as the explorer shows it.

    Attributes
    ----------
    config : flexaero_sym.Config
        The configuration analysed (a pass: frozen at ``time``).
    time : float or None
        s from perigee, for a pass.
    linear : flexaero_sym.LinearModel or None
        ``None`` where no linear model exists (``note`` says why).
    eigenvalues : ndarray of complex
    least_stable : dict or None
        :func:`least_stable`.
    angles : ndarray
        The angles the craft is drawn at, rad: its trim (neutral where there is none).
    flight_path_angle : float
        γ, rad.
    note : str
        What could not be computed, and why.
    """

    config: object
    time: float | None
    linear: object
    eigenvalues: np.ndarray
    least_stable: dict | None
    angles: np.ndarray
    flight_path_angle: float
    note: str = ""


def design_point(cfg, time: float | None = None, *, backend=None) -> DesignPoint:
    """Linearize and trim one design (at ``time`` of its pass) for the explorer.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration.
    time : float, optional
        s from perigee (a configuration with ``[orbit]``; default: perigee).
    backend : {"c", "numpy"}, optional

    Returns
    -------
    DesignPoint

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> point = design_point(fx.load_config("paper_2boom_pass"), 0.0)
    >>> point.config.orbit is None, point.linear.info["point"]
    (True, 'trim')
    """
    cfg = cfg.require_single("the explorer")
    if cfg.orbit is not None:
        time = 0.0 if time is None else float(time)
        cfg = cfg.at_time(time, frozen=True)
    else:
        time = None
    model = model_for(cfg, backend)
    gamma = float(cfg.value("flight.flight_path_angle"))
    notes = []
    try:
        angles = trim_angles(cfg, backend=backend)
    except TrimError as exc:
        angles = np.zeros(model.n_q)
        notes.append(f"no trim (the craft is drawn at its neutral angles): {exc}")
    lin, eig, least = None, np.array([], dtype=complex), None
    try:
        lin = model.linearize(cfg, point="neutral" if time is None else "trim")
        eig = lin.eigenvalues()
        least = least_stable(eig, len(lin.held))
    except (EdgeOnError, TrimError, ConfigError) as exc:
        notes.append(f"no linear model: {exc}")
    return DesignPoint(config=cfg, time=time, linear=lin, eigenvalues=eig, least_stable=least, angles=angles,
                       flight_path_angle=gamma, note="; ".join(notes))
