"""Design laws for the wheel torque (PD, LQR, LQG, saturating) and their gain schedules over
q̄: the weights, the continuous Riccati equation, the trim feed-forward
(docs/theory/control.md §2-4).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import replace

import numpy as np

from ..config.configuration import Config, load_config
from ..plain_data import json_ready
from ..environment.condition import dynamic_pressure
from ..errors import ControllerError, TrimError
from ..model.equilibrium import solve_equilibrium
from ..model.models import model_for
from .controllers import BRYSON_DEFAULTS, Controller, METHODS

__all__ = ["design_controller", "design_schedule", "require_planar"]


_PD_DEFAULTS = {"bandwidth": 0.05, "damping_ratio": 0.7}
_LQG_DEFAULTS = {"process_noise": 1e-6, "sample_time": 0.1,
                 "attitude_noise_floor_deg": 0.01, "rate_noise_floor_deg_s": 0.001}
_HUB = ("theta_b", "theta_dot_b")
def _argument(name, value, *, kind="number", rule=None, length=None):
    """Validate one design argument (ControllerError naming it)."""
    if kind == "vector":
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ControllerError(f"{name}: must be a sequence of numbers, got {value!r}", name) from None
        if arr.ndim != 1 or (length is not None and arr.size != length):
            raise ControllerError(f"{name}: expected {length} numbers, got {arr.size if arr.ndim == 1 else arr.shape}"
                                  f" ({value!r})", name)
    elif kind == "matrix":
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ControllerError(f"{name}: must be a matrix of numbers, got {value!r}", name) from None
        if arr.shape != (length, length):
            raise ControllerError(f"{name}: expected a {length} x {length} matrix, got shape {arr.shape}", name)
    else:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ControllerError(f"{name}: must be a number, got {value!r}", name)
        arr = np.asarray(float(value))
    if not np.isfinite(arr).all():
        raise ControllerError(f"{name}: must be finite, got {value!r}", name)
    if rule == "positive" and not (arr > 0).all():
        raise ControllerError(f"{name}: must be > 0, got {value!r}", name)
    if rule == "nonnegative" and not (arr >= 0).all():
        raise ControllerError(f"{name}: must be >= 0 (no negative weights), got {value!r}", name)
    return arr if kind != "number" else float(arr)


def _take(weights: dict, allowed: dict, method: str) -> dict:
    unknown = sorted(set(weights) - set(allowed))
    if unknown:
        raise ControllerError(f"{unknown[0]}: not an input of method {method!r}; it takes "
                              f"{', '.join(sorted(allowed)) or 'nothing'}", unknown[0], not_input_of=method)
    out = dict(allowed)
    out.update({k: v for k, v in weights.items() if v is not None})
    return out


def _hub_rows(state_names) -> np.ndarray:
    names = list(state_names)
    n = len(names)
    C = np.zeros((2, n))
    C[0, names.index("theta_b")] = 1.0
    C[1, names.index("theta_dot_b")] = 1.0
    return C

# --------------------------------------------------------------------------- design


def _as_config(cfg) -> Config:
    return require_planar(load_config(cfg).require_single("a controller design"), "a controller design")


def require_planar(cfg: Config, what: str) -> Config:
    """``cfg`` unless it is a spatial configuration, for which the controllers (one wheel
    torque, docs/theory/control.md) are not designed yet: a ConfigError naming ``model.kind``.

    Parameters
    ----------
    cfg : Config
        A loaded configuration.
    what : str
        The analysis asking, for the message (``"a controller design"``).

    Returns
    -------
    Config
        ``cfg`` itself.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> require_planar(fx.load_config("six_boom_example"), "a controller design")
    Traceback (most recent call last):
    ...
    flexaero_sym.errors.ConfigError: model.kind: a controller design takes a planar configuration (one wheel, docs/theory/control.md); the spatial model's three wheels are analysed by linearize, sweep (per-wheel controllability with inputs=) and simulate, but no controller is designed for them yet
    """
    if cfg.kind == "spatial":
        from ..errors import ConfigError

        raise ConfigError(f"model.kind: {what} takes a planar configuration (one wheel, docs/theory/control.md); the spatial "
                          "model's three wheels are analysed by linearize, sweep (per-wheel controllability with "
                          "inputs=) and simulate, but no controller is designed for them yet", "model.kind")
    return cfg


def _design_point(cfg: Config, lin, point, backend, values=None) -> dict:
    return {"config_source": cfg.source or "", "operating_point": point, "values": dict(values or {}),
            "x_op": lin.x_op.tolist(), "density": float(cfg.value("atmosphere.density")),
            "speed": float(cfg.value("atmosphere.speed")),
            "dynamic_pressure": float(dynamic_pressure(cfg)), "backend": backend,
            "config": json_ready(cfg.to_dict())}


def _care_residual(A, B, Q, R, P) -> float:
    """Residual of ``AᵀP + PA − PBR⁻¹BᵀP + Q = 0`` relative to its largest term."""
    quad = P @ B @ np.linalg.solve(R, B.T @ P)
    terms = max(np.abs(A.T @ P).max(), np.abs(quad).max(), np.abs(Q).max())
    return float(np.abs(A.T @ P + P @ A - quad + Q).max() / terms) if terms > 0 else 0.0


def _care(A, B, Q, R, steps=6):
    """Stabilizing solution of the continuous algebraic Riccati equation.

    :func:`scipy.linalg.solve_continuous_are`, then Newton–Kleinman refinement (each step
    the Lyapunov equation ``(A − BK)ᵀP + P(A − BK) = −(Q + KᵀRK)``), kept while the
    relative residual falls.  The refinement matters for the Kalman filter on the hub
    measurements, whose data span ~10 decades (B ~ 1e-4, V ~ 1e-8..1e-10): there the
    Schur-method solution alone leaves relative residuals ~1e-5.
    """
    import scipy.linalg
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    P = (P + P.T) / 2
    best = _care_residual(A, B, Q, R, P)
    for _ in range(steps):
        if best < 1e-14:
            break
        K = np.linalg.solve(R, B.T @ P)
        Acl = A - B @ K
        candidate = scipy.linalg.solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))
        candidate = (candidate + candidate.T) / 2
        residual = _care_residual(A, B, Q, R, candidate)
        if not residual < best or np.linalg.eigvals(A - B @ np.linalg.solve(R, B.T @ candidate)).real.max() >= 0:
            break
        P, best = candidate, residual
    return P


def _lqr_gain(A, B, Q, R):
    P = _care(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P), P


def _bryson(state_names, opts, u_max):
    n_q = len(state_names) // 2
    hub, boom = np.radians(opts["hub_angle_deg"]), np.radians(opts["boom_angle_deg"])
    hub_rate, boom_rate = np.radians(opts["hub_rate_deg_s"]), np.radians(opts["boom_rate_deg_s"])
    excursion = np.array([hub] + [boom] * (n_q - 1) + [hub_rate] + [boom_rate] * (n_q - 1))
    torque = opts["torque"] if opts["torque"] is not None else (u_max if math.isfinite(u_max) else 1.0)
    return 1.0 / excursion**2, 1.0 / torque**2


def _state_feedback_weights(lin, cfg, opts) -> tuple[np.ndarray, np.ndarray, dict]:
    n = lin.n_states
    u_max = cfg.actuator["max_torque"]
    for key in BRYSON_DEFAULTS:
        if opts.get(key) is not None:
            _argument(key, opts[key], rule="positive")
    q_bryson, r_bryson = _bryson(lin.state_names, opts, u_max)
    if opts.get("Q") is not None and opts.get("q_diag") is not None:
        raise ControllerError("Q: give Q or q_diag, not both", "Q")
    if opts.get("Q") is not None:
        Q = _argument("Q", opts["Q"], kind="matrix", length=n)
        if not np.allclose(Q, Q.T) or np.linalg.eigvalsh((Q + Q.T) / 2).min() < -1e-12 * max(np.abs(Q).max(), 1):
            raise ControllerError("Q: must be symmetric positive semidefinite", "Q")
        source = "given Q"
    elif opts.get("q_diag") is not None:
        Q = np.diag(_argument("q_diag", opts["q_diag"], kind="vector", rule="nonnegative", length=n))
        source = "given q_diag"
    else:
        Q = np.diag(q_bryson)
        source = "Bryson"
    if opts.get("r") is not None:
        R = np.array([[_argument("r", opts["r"], rule="positive")]])
    else:
        R = np.array([[r_bryson]])
    weights = {"Q": Q.tolist(), "R": R.tolist(), "weights_source": source}
    if source == "Bryson" or opts.get("r") is None:
        weights["bryson"] = {**{k: opts[k] for k in BRYSON_DEFAULTS}, "torque": float(1 / math.sqrt(r_bryson))}
    return Q, R, weights


def _rigid_inertia(model, cfg, lin) -> float:
    p = model.parameter_array(cfg)
    return float(model.mass_matrix(lin.x_op[: model.n_q], p)[0, 0])


def trim_feedforward(model, cfg, theta_ref):
    """Wheel torque and angles of the static equilibrium with the hub held at ``theta_ref``.

    The one Newton of :func:`flexaero_sym.model.equilibrium.solve_equilibrium`, with the
    wheel torque as the unknown in the hub's place: ``f(θ, 0, u) = 0`` for ``θ_1..θ_N`` and
    ``u`` with ``θ_b = theta_ref``.

    Parameters
    ----------
    model : flexaero_sym.Model
        The planar model of ``cfg``.
    cfg : flexaero_sym.Config
        The design point.
    theta_ref : float
        The hub angle held, rad.

    Returns
    -------
    (float, ndarray)
        The torque ``u_ff`` (N m) and the angles ``[θ_ref, θ_1..θ_N]`` (rad).

    Raises
    ------
    ControllerError
        Naming ``theta_ref`` where no such equilibrium is found.
    """
    try:
        held = solve_equilibrium(model, model.parameter_array(cfg), hub_angle=theta_ref)
    except TrimError as exc:
        raise ControllerError(f"theta_ref: saturating: no trim feed-forward with the hub held there ({exc})",
                              "theta_ref") from exc
    return float(held.torque), np.asarray(held.theta, dtype=float)


def design_controller(cfg, method="lqr", *, backend=None, point="neutral", **weights) -> Controller:
    """Design a wheel-torque controller at a configuration (the design point).

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        One configuration; its ``[actuator]`` limits are used by ``saturating`` (and as
        the Bryson torque scale when ``torque`` is not given).
    method : {"pd", "lqr", "lqg", "saturating"}
    backend : {"c", "numpy"} or None, optional
        Kernel backend of the linearization (default: the package default).
    point : {"neutral", "trim"}, optional
        Operating point of the linear model (:meth:`Model.linearize`).
    **weights
        ``pd``: ``k_p`` (N m/rad), ``k_d`` (N m s/rad), or ``bandwidth`` (rad/s, default
        0.05) and ``damping_ratio`` (default 0.7); ``theta_ref`` (rad).
        ``lqr``: ``q_diag`` (n entries, SI) or ``Q`` (n x n), ``r`` (1/(N m)²), Bryson
        excursions ``hub_angle_deg``, ``boom_angle_deg``, ``hub_rate_deg_s``,
        ``boom_rate_deg_s``, ``torque`` (:data:`BRYSON_DEFAULTS`).
        ``lqg``: as ``lqr`` plus ``process_noise`` ((N m)² s, default 1e-6),
        ``measurement_noise`` (2 intensities: rad² s, rad² s⁻¹) or ``sample_time`` (s,
        default 0.1; the intensities are the ``[sensors]`` variances times it, with
        floors of 0.01 deg and 0.001 deg/s where the sensors say 0).
        ``saturating``: as ``pd`` plus ``k_i`` (N m/(rad s), default 0),
        ``proportional_limit`` (N m, default ``max_torque / 2``), ``antiwindup_time``
        (s, default ``k_p / k_i`` when ``k_i > 0``), ``feedforward`` (bool, default True).

    Returns
    -------
    Controller

    Raises
    ------
    ControllerError
        For an unknown method, an unknown input, a wrong length (``q_diag``), a negative
        weight or a non-positive ``r`` (``.argument`` names it).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> pd = fx.design_controller(cfg, "pd", bandwidth=0.05, damping_ratio=0.7)
    >>> round(pd.gains["k_p"], 3), round(pd.gains["inertia"], 1)
    (27.986, 11194.2)
    >>> fx.design_controller(cfg, "lqg").L.shape
    (6, 2)
    """
    if method not in METHODS:
        raise ControllerError(f"method: must be one of {', '.join(map(repr, METHODS))}, got {method!r}", "method")
    if point not in ("neutral", "trim"):
        raise ControllerError(f"point: must be 'neutral' or 'trim', got {point!r}", "point")
    cfg = _as_config(cfg)
    model = model_for(cfg, backend)
    backend = model.backend
    lin = model.linearize(cfg, point=point)
    A, B = lin.A, lin.B
    n = lin.n_states
    names = tuple(lin.state_names)
    dp = _design_point(cfg, lin, point, backend, weights.pop("_values", None))
    empty = {"A": np.zeros((0, 0)), "C": np.zeros((1, 0))}
    if method in ("pd", "saturating"):
        allowed = {"k_p": None, "k_d": None, "bandwidth": None, "damping_ratio": None, "theta_ref": 0.0}
        if method == "saturating":
            allowed.update(k_i=0.0, proportional_limit=None, antiwindup_time=None, feedforward=True)
        opts = _take(weights, allowed, method)
        inertia = _rigid_inertia(model, cfg, lin)
        if opts["k_p"] is not None or opts["k_d"] is not None:
            if opts["bandwidth"] is not None or opts["damping_ratio"] is not None:
                raise ControllerError("bandwidth: give k_p, k_d or bandwidth, damping_ratio, not both", "bandwidth")
            k_p = _argument("k_p", opts["k_p"] if opts["k_p"] is not None else 0.0, rule="nonnegative")
            k_d = _argument("k_d", opts["k_d"] if opts["k_d"] is not None else 0.0, rule="nonnegative")
            source = "given k_p, k_d"
        else:
            omega = _argument("bandwidth", opts["bandwidth"] or _PD_DEFAULTS["bandwidth"], rule="positive")
            zeta = _argument("damping_ratio", opts["damping_ratio"] or _PD_DEFAULTS["damping_ratio"],
                             rule="positive")
            k_p, k_d = inertia * omega**2, 2 * zeta * omega * inertia
            source = f"bandwidth {omega:g} rad/s, damping ratio {zeta:g}, J = M[0,0] = {inertia:.6g} kg m^2"
        theta_ref = _argument("theta_ref", opts["theta_ref"])
        Cm = _hub_rows(names)
        K = k_p * Cm[:1] + k_d * Cm[1:]
        gains = {"k_p": k_p, "k_d": k_d, "theta_ref": theta_ref, "inertia": inertia}
        units = {"k_p": "N m/rad", "k_d": "N m s/rad", "theta_ref": "rad", "inertia": "kg m^2", "K": "N m per SI state"}
        comp = {**empty, "B": np.zeros((0, 2)), "D": -np.array([[k_p, k_d]])}
        if method == "saturating":
            k_i = _argument("k_i", opts["k_i"], rule="nonnegative")
            u_max, h_max = cfg.actuator["max_torque"], cfg.actuator["max_momentum"]
            u_p = opts["proportional_limit"]
            u_p = (u_max / 2 if math.isfinite(u_max) else math.inf) if u_p is None else \
                _argument("proportional_limit", u_p, rule="positive")
            if math.isfinite(u_max) and u_p >= u_max:
                raise ControllerError(f"proportional_limit: must be < max_torque = {u_max:g} (the stability "
                                      f"argument needs room for the rate term), got {u_p:g}", "proportional_limit")
            t_aw = opts["antiwindup_time"]
            t_aw = (k_p / k_i if k_i > 0 and k_p > 0 else 1.0) if t_aw is None else \
                _argument("antiwindup_time", t_aw, rule="positive")
            if not isinstance(opts["feedforward"], bool):
                raise ControllerError(f"feedforward: must be true or false, got {opts['feedforward']!r}", "feedforward")
            u_ff = trim_feedforward(model, cfg, theta_ref)[0] if opts["feedforward"] else 0.0
            gains.update(k_i=k_i, proportional_limit=u_p, antiwindup_time=t_aw, u_ff=u_ff,
                         max_torque=u_max, max_momentum=h_max)
            units.update(k_i="N m/(rad s)", proportional_limit="N m", antiwindup_time="s", u_ff="N m",
                         max_torque="N m", max_momentum="N m s")
            if k_i > 0:  # ξ̇ = e (= θ_b − θ_ref in deviations), u = −k_i ξ − k_p e − k_d θ̇_b
                comp = {"A": np.zeros((1, 1)), "B": np.array([[1.0, 0.0]]), "C": np.array([[-k_i]]),
                        "D": -np.array([[k_p, k_d]])}
        return Controller(method, names, _HUB, K, None, comp, Cm, gains=gains,
                          weights={"source": source}, design_point=dp, units=units)

    allowed = {k: v for k, v in BRYSON_DEFAULTS.items()}
    allowed.update(q_diag=None, Q=None, r=None)
    if method == "lqg":
        allowed.update(process_noise=_LQG_DEFAULTS["process_noise"], measurement_noise=None,
                       sample_time=_LQG_DEFAULTS["sample_time"])
    opts = _take(weights, allowed, method)
    if opts["torque"] == BRYSON_DEFAULTS["torque"] and "torque" not in weights:
        opts["torque"] = None  # the actuator limit when finite, else BRYSON_DEFAULTS
    Q, R, used = _state_feedback_weights(lin, cfg, opts)
    try:
        K, _ = _lqr_gain(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ControllerError(f"q_diag: no stabilizing LQR solution for these weights ({exc})", "q_diag") from None
    units = {"K": "N m per SI state (rad, rad/s)", "Q": "1/SI state^2", "R": "1/(N m)^2"}
    if method == "lqr":
        comp = {**empty, "B": np.zeros((0, n)), "D": -K}
        return Controller("lqr", names, names, K, None, comp, np.eye(n), weights=used, design_point=dp,
                          units=units)
    # LQG: Kalman filter on θ_b, θ̇_b with process noise through B.
    w = _argument("process_noise", opts["process_noise"], rule="positive")
    dt = _argument("sample_time", opts["sample_time"], rule="positive")
    if opts["measurement_noise"] is not None:
        V = np.diag(_argument("measurement_noise", opts["measurement_noise"], kind="vector", rule="positive",
                              length=2))
        noise_source = "given"
    else:
        att = np.radians(cfg.sensors["attitude_noise"] or _LQG_DEFAULTS["attitude_noise_floor_deg"])
        rate = np.radians(cfg.sensors["rate_noise"] or _LQG_DEFAULTS["rate_noise_floor_deg_s"])
        V = np.diag([att**2 * dt, rate**2 * dt])
        noise_source = f"[sensors] standard deviations (floors 0.01 deg, 0.001 deg/s) x sample_time {dt:g} s"
    Cm = _hub_rows(names)
    W = w * (B @ B.T)
    try:
        Pe = _care(A.T, Cm.T, W, V)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ControllerError(f"process_noise: no steady-state Kalman filter for these intensities ({exc})",
                              "process_noise") from None
    L = Pe @ Cm.T @ np.linalg.inv(V)
    comp = {"A": A - B @ K - L @ Cm, "B": L, "C": -K, "D": np.zeros((1, 2))}
    used.update(process_noise=w, process_noise_input="wheel torque (G = B)", sample_time=dt,
                measurement_noise=np.diag(V).tolist(), measurement_noise_source=noise_source)
    units.update(L="1/s (per measurement unit)", process_noise="(N m)^2 s", sample_time="s",
                 measurement_noise="rad^2 s, rad^2/s")
    return Controller("lqg", names, _HUB, K, L, comp, Cm, weights=used, design_point=dp, units=units)


def design_schedule(cfg, path=None, values=None, method="lqr", *, times=None, **weights) -> Controller:
    """One design per flight condition, gains interpolated in log dynamic pressure.

    The flight conditions are either the values of one configuration path, or (``times``)
    the frozen conditions of a pass: at each time T the design is made on
    ``cfg.at_time(T, frozen=True)`` (docs/theory/pass.md §4: the condition held constant at T, ω̇_o = 0),
    exactly as :func:`design_controller` would make it there.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        The base configuration (with ``times``: one with an ``[orbit]`` section).
    path : str, optional
        A configuration path that sets the flight condition (``"atmosphere.density"``,
        ``"atmosphere.speed"``, ...); not with ``times``.
    values : sequence of float, optional
        Its values; each must give a distinct ``q̄ > 0``.
    method : str, optional
        As for :func:`design_controller` (the same inputs at every grid point).
    times : sequence of float, optional
        Times from perigee, s, of the pass's frozen conditions to design on.  Each must
        give a distinct ``q̄``: the pass is symmetric about perigee (ρ and V are even in
        t), so take the times of one side, e.g. ``np.linspace(-600, 0, 13)``; the schedule
        then serves both sides through ``q̄(t)``.
    **weights
        As for :func:`design_controller` (``backend``, ``point`` and the law's inputs).

    Returns
    -------
    Controller
        ``schedule`` holds the designs sorted by ``q̄``; the controller's own matrices are
        those interpolated at the base configuration's ``q̄`` (with ``times``: the design of
        the largest ``q̄``).  ``design_point["schedule_path"]`` is the path, or ``"time"``
        with ``design_point["schedule_times"]``.

    Raises
    ------
    ControllerError
        For no or non-numeric values/times, both or neither of ``path`` and ``times``, a
        grid point with ``q̄ = 0``, or two grid points with the same ``q̄``.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> sched = fx.design_schedule(fx.default_config(), "atmosphere.density", [1e-9, 3e-9, 1e-8])
    >>> sched.scheduled, len(sched.schedule)
    (True, 3)
    >>> over = fx.design_schedule(fx.load_config("paper_2boom_pass"), method="lqr",
    ...                           times=np.linspace(-600.0, 0.0, 5))
    >>> len(over.schedule), over.design_point["schedule_path"], over.design_point["schedule_times"][-1]
    (5, 'time', 0.0)
    """
    if (path is None) == (times is None):
        raise ControllerError("times: give either a configuration path and its values, or the times of a pass",
                              "times" if times is not None else "path")
    name = "values" if times is None else "times"
    grid = values if times is None else times
    try:
        grid = [float(v) for v in grid]
    except (TypeError, ValueError):
        raise ControllerError(f"{name}: must be numbers, got {grid!r}", name) from None
    if not grid or not all(math.isfinite(v) for v in grid):
        raise ControllerError(f"{name}: give at least one finite flight condition, got {grid!r}", name)
    if times is None:
        cfg = _as_config(cfg)
        points = [(cfg.with_values({path: value}), {path: value}) for value in grid]
    else:
        cfg = load_config(cfg).require_single("a schedule over a pass")
        points = [(cfg.at_time(value, frozen=True), {"time": value}) for value in grid]
    designs = []
    for (point_cfg, changed), value in zip(points, grid):
        if not dynamic_pressure(point_cfg) > 0:
            where = f"{path} = {value:g}" if times is None else f"t = {value:g} s"
            raise ControllerError(f"{name}: {where} gives q = 0; a schedule in log q needs q > 0", name)
        designs.append(design_controller(point_cfg, method, _values=changed, **weights))
    designs.sort(key=lambda d: d.design_point["dynamic_pressure"])
    q = np.array([d.design_point["dynamic_pressure"] for d in designs])
    same = np.flatnonzero(np.diff(q) <= 1e-12 * q[1:])
    if same.size:
        a, b = designs[same[0]].design_point["values"], designs[same[0] + 1].design_point["values"]
        hint = " (the pass is symmetric about perigee: take the times of one side)" if times is not None else ""
        raise ControllerError(f"{name}: two designs at the same dynamic pressure {q[same[0]]:.6g} Pa "
                              f"({a} and {b}){hint}", name)
    if times is not None:
        top = designs[-1]
        dp = {**top.design_point, "schedule_path": "time",
              "schedule_times": sorted(d.design_point["values"]["time"] for d in designs)}
        return replace(top, schedule=tuple(designs), design_point=dp)
    point = weights.get("point", "neutral")
    model = model_for(cfg, weights.get("backend"))
    backend = model.backend
    lin = model.linearize(cfg, point=point)
    base = replace(designs[0], schedule=tuple(designs),
                   design_point={**_design_point(cfg, lin, point, backend), "schedule_path": path})
    here = base.at(dynamic_pressure(cfg))
    return replace(base, K=here.K, L=here.L, compensator=here.compensator)
