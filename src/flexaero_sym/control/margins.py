"""Loop margins of a design with the loop broken at the wheel torque (docs/theory/control.md §3).

Our own frequency response of the loop transfer ``L(s) = −K_c(s) C_m (sI − A)⁻¹ B``
(complex solves on a log grid refined around every lightly damped pole), classical gain
and phase margins at the crossings (refined by :func:`scipy.optimize.brentq`) and the
balanced disk margin at the peak of ``|S − ½|``; the same definitions as python-control's
``stability_margins`` and ``disk_margins(skew=0)``.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config()
>>> fx.margins(cfg, fx.design_controller(cfg, "lqr")).closed_loop_stable
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .plant import linearized_for
from .controllers import Controller, load_controller
from ..errors import ControllerError
from ..environment.condition import dynamic_pressure

__all__ = ["MARGIN_FIELDS", "Margins", "batch_margins", "loop_transfer", "margins"]

#: The per-model fields of :func:`batch_margins` (and of ``flexaero pass --controller``).
MARGIN_FIELDS = ("gain_margin_db", "phase_margin_deg", "disk_margin", "closed_loop_max_real_eigenvalue")


def loop_transfer(A, B, controller: Controller, qbar=None) -> tuple:
    """State space ``(A_L, B_L, C_L, D_L)`` of the loop broken at the wheel torque.

    ``L(s) = −K_c(s) C_m (sI − A)⁻¹ B`` with ``K_c(s) = C_c (sI − A_c)⁻¹ B_c + D_c``
    (the compensator from measurements to torque), so the closed loop is ``1/(1 + L)``
    (negative feedback) and ``A_L − B_L C_L`` is :func:`closed_loop_matrix`.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        Plant state matrix.
    B : array_like, shape (..., n, 1)
        Plant input matrix (the wheel torque).
    controller : Controller
        A design (:func:`flexaero_sym.design_controller`).
    qbar : float or array_like or None
        Dynamic pressure q̄, Pa, at which a schedule is evaluated (None: an unscheduled design).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> lin = fx.model_for(cfg).linearize(cfg)
    >>> ctrl = fx.design_controller(cfg, "lqg")
    >>> AL, BL, CL, DL = fx.loop_transfer(lin.A, lin.B, ctrl)
    >>> bool(np.allclose(AL - BL @ CL, fx.closed_loop_matrix(lin.A, lin.B, ctrl)))
    True
    """
    Ac, Bc, Cc, Dc, Cm = controller.matrices(qbar)
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, nc = A.shape[-1], Ac.shape[-1]
    AL = np.zeros((n + nc, n + nc))
    AL[:n, :n] = A
    AL[n:, :n] = Bc @ Cm
    AL[n:, n:] = Ac
    BL = np.vstack([B, np.zeros((nc, 1))])
    CL = -np.hstack([Dc @ Cm, Cc])
    return AL, BL, CL, np.zeros((1, 1))


@dataclass(frozen=True)
class Margins:
    """Loop margins at the wheel torque (classical and disk).

    Attributes
    ----------
    gain_margin_db : float
        ``−20 log10 |L(jω_180)|`` at the phase crossover closest to 0 dB (``inf``: no
        crossing of the negative real axis at ω > 0; the ω → 0 asymptote of a free hub's
        double integrator is not a crossing).  Negative means a gain *reduction* margin.
    phase_margin_deg : float
        ``arg L(jω_c) + 180`` wrapped to [−180, 180) at the gain crossover (``|L| = 1``)
        with the smallest magnitude (``inf``: no crossover).
    disk_margin : float
        Balanced (skew 0) disk margin ``α = 1 / max_ω |S − ½|`` with ``S = 1/(1 + L)``;
        0 when the closed loop is unstable.
    disk_gain_margin_db, disk_phase_margin_deg : float
        The gain (``20 log10((1 + α/2)/(1 − α/2))``) and phase (``2 arctan(α/2)``) ranges
        the disk guarantees simultaneously.
    phase_crossover, gain_crossover, disk_frequency : float or None
        Frequencies (rad/s) where they occur.
    closed_loop_stable : bool

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> m = fx.margins(cfg, fx.design_controller(cfg, "lqg"))
    >>> round(m.gain_margin_db, 2), round(m.phase_margin_deg, 2), round(m.disk_margin, 3)
    (17.82, 41.61, 0.749)
    """

    gain_margin_db: float
    phase_margin_deg: float
    disk_margin: float
    disk_gain_margin_db: float
    disk_phase_margin_deg: float
    phase_crossover: float | None
    gain_crossover: float | None
    disk_frequency: float | None
    closed_loop_stable: bool

    def to_json(self) -> dict:
        """Plain floats, ``None`` for infinite margins / missing frequencies.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.default_config()
        >>> fx.margins(cfg, fx.design_controller(cfg, "lqr")).to_json()["gain_margin_db"] is None
        True
        """
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in self.__dict__.items()}


def frequency_grid(AL) -> np.ndarray:
    poles = np.linalg.eigvals(AL)
    mags = np.abs(poles[np.abs(poles) > 1e-12])
    lo, hi = (mags.min() * 1e-3, mags.max() * 1e3) if mags.size else (1e-4, 1e2)
    grid = [np.geomspace(lo, hi, 4000)]
    for pole in poles:
        if abs(pole.imag) > 1e-12:  # cluster points around each resonance
            width = max(abs(pole.real), 1e-9 * abs(pole))
            grid.append(abs(pole.imag) + width * np.sinh(np.linspace(-8, 8, 81)))
    w = np.concatenate(grid)
    return np.unique(w[(w > 0) & np.isfinite(w)])


def frequency_response(AL, BL, CL, w) -> np.ndarray:
    n = AL.shape[0]
    mats = 1j * np.asarray(w)[..., None, None] * np.eye(n) - AL
    return (CL @ np.linalg.solve(mats, np.broadcast_to(BL, mats.shape[:-1] + (1,)).astype(complex)))[..., 0, 0]


def margins(cfg, controller, *, backend=None, point="neutral", qbar=None) -> Margins:
    """Gain, phase and disk margins with the loop broken at the wheel torque.

    Our own frequency response (complex solves on a log grid refined around every
    lightly damped pole), crossings refined with :func:`scipy.optimize.brentq` and the
    disk-margin peak with :func:`scipy.optimize.minimize_scalar`.  Definitions in
    :class:`Margins` (the same choices as python-control's ``stability_margins`` and
    ``disk_margins(skew=0)``).

    Parameters
    ----------
    cfg : Config, str, pathlib.Path, Mapping or LinearModel
        One configuration (its ``q̄`` selects a scheduled design's gains).
    controller : Controller or path
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    point : {'neutral', 'trim'}
        Operating point of the linear model.
    qbar : float, optional
        Dynamic pressure, Pa, at which a scheduled design is evaluated when `cfg` is a
        ``LinearModel`` (default: the design's own matrices).

    Returns
    -------
    Margins

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> m = fx.margins(fx.default_config(), fx.design_controller(fx.default_config(), "lqr"))
    >>> m.closed_loop_stable, bool(m.phase_margin_deg >= 60.0), bool(m.disk_margin > 1.0)
    (True, True, True)
    """
    import scipy.optimize
    controller = load_controller(controller)
    if hasattr(cfg, "A") and hasattr(cfg, "B"):
        lin = cfg
        qbar = None if qbar is None or not controller.scheduled else float(qbar)
    else:
        cfg, lin = linearized_for(cfg, backend, point)
        cfg.require_single("margins")
        qbar = dynamic_pressure(cfg) if controller.scheduled else None
    if lin.A.ndim != 2:
        raise ControllerError("margins: one configuration at a time (no array values)", "cfg")
    controller.check_states(lin.state_names)
    AL, BL, CL, _ = loop_transfer(lin.A, lin.B, controller, qbar)
    stable = bool(np.linalg.eigvals(AL - BL @ CL).real.max() < 0)
    w = frequency_grid(AL)
    L = frequency_response(AL, BL, CL, w)

    def resp(x):
        return complex(frequency_response(AL, BL, CL, np.array([x]))[0])

    # gain margin: L real and negative
    gm, w180 = math.inf, None
    im = L.imag
    for i in np.flatnonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0):
        if L.real[i] >= 0 or L.real[i + 1] >= 0:
            continue
        root = scipy.optimize.brentq(lambda x: resp(x).imag, w[i], w[i + 1], xtol=1e-14 * w[i], rtol=1e-15)
        value = resp(root)
        if value.real < 0:
            g = -20 * math.log10(abs(value))
            if abs(g) < abs(gm):
                gm, w180 = g, root
    # phase margin: |L| = 1
    pm, wc = math.inf, None
    mag = np.log(np.abs(L))
    for i in np.flatnonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0):
        root = scipy.optimize.brentq(lambda x: math.log(abs(resp(x))), w[i], w[i + 1], xtol=1e-14 * w[i],
                                     rtol=1e-15)
        phase = float(np.remainder(np.degrees(np.angle(resp(root))), 360.0) - 180.0)
        if abs(phase) < abs(pm):
            pm, wc = phase, root
    # disk margin (skew 0): 1 / max |S − ½|
    dist = np.abs(1.0 / (1.0 + L) - 0.5)
    k = int(np.argmax(dist))
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
    best_w, best = w[k], dist[k]
    if hi > lo:
        res = scipy.optimize.minimize_scalar(lambda x: -abs(1.0 / (1.0 + resp(x)) - 0.5), bounds=(lo, hi),
                                             method="bounded", options={"xatol": 1e-12 * lo})
        if -res.fun > best:
            best_w, best = float(res.x), float(-res.fun)
    alpha = 1.0 / best if stable else 0.0
    if alpha >= 2.0:
        dgm, dpm = math.inf, 90.0
    else:
        dgm = 20 * math.log10((1 + alpha / 2) / (1 - alpha / 2))
        dpm = math.degrees(2 * math.atan(alpha / 2))
    return Margins(float(gm), float(pm), float(alpha), float(dgm), float(dpm),
                   None if w180 is None else float(w180), None if wc is None else float(wc), float(best_w), stable)


def batch_margins(lin, controller, qbar=None) -> dict:
    """Margins and closed-loop max Re λ of one design on every model of a batch.

    For a stack of frozen conditions (the times of a pass, :func:`flexaero_sym.flight_pass`
    with ``controller=``): :func:`margins` on each model, a scheduled design evaluated at
    that model's ``q̄``.  Models whose matrices are NaN (no frozen trim) give NaN.

    Parameters
    ----------
    lin : LinearModel
        A 1-D batch of linear models (``A`` of shape (P, n, n)).
    controller : Controller or path
        A design (:func:`flexaero_sym.design_controller`, :func:`flexaero_sym.design_schedule`).
    qbar : array_like, shape (P,), optional
        Dynamic pressure of each model, Pa (needed for a schedule).

    Returns
    -------
    dict of str to ndarray
        :data:`MARGIN_FIELDS`, each of shape (P,); infinite margins stay ``inf``.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass")
    >>> frozen = cfg.at_time([-300.0, 0.0], frozen=True)
    >>> lin = fx.model_for(frozen).linearize(frozen)
    >>> ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqr")
    >>> out = batch_margins(lin, ctrl, fx.dynamic_pressure(frozen))
    >>> out["disk_margin"].shape, bool((out["closed_loop_max_real_eigenvalue"] < 0).all())
    ((2,), True)
    """
    controller = load_controller(controller)
    A = np.asarray(lin.A, dtype=float)
    if A.ndim != 3:
        raise ControllerError(f"lin: batch_margins takes a 1-D batch of models, got A of shape {A.shape}", "lin")
    controller.check_states(lin.state_names)
    points = A.shape[0]
    q = np.full(points, np.nan) if qbar is None else np.broadcast_to(np.asarray(qbar, dtype=float), (points,))
    if controller.scheduled and qbar is None:
        raise ControllerError("qbar: a scheduled design needs the dynamic pressure of every model", "qbar")
    out = {name: np.full(points, np.nan) for name in MARGIN_FIELDS}
    for k in range(points):
        if not np.isfinite(A[k]).all():
            continue
        one = lin.select(k)
        m = margins(one, controller, qbar=q[k] if controller.scheduled else None)
        out["gain_margin_db"][k], out["phase_margin_deg"][k] = m.gain_margin_db, m.phase_margin_deg
        out["disk_margin"][k] = m.disk_margin
        AL, BL, CL, _ = loop_transfer(one.A, one.B, controller, q[k] if controller.scheduled else None)
        out["closed_loop_max_real_eigenvalue"][k] = np.linalg.eigvals(AL - BL @ CL).real.max()
    return out
