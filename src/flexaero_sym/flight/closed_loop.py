"""Closed-loop pass simulation: the nonlinear plant through the window with a design in the loop.

docs/theory/control.md §3's last analysis.  A sampled-data loop with sample time ``T_s``:

* **Plant**: the nonlinear equations of docs/theory/pass.md §3 (every stage of every step at its own
  time's flight condition, as :func:`flexaero_sym.simulate` evaluates it), integrated by
  classical fixed-step Runge–Kutta 4 over the fused right-hand side, ``substeps`` steps per
  sample, the wheel torque held over each sample (zero-order hold).
* **Measurements** at every sample: the hub attitude and rate ``[θ_b, θ̇_b]`` (LQG, PD,
  saturating) or the full state (LQR: boom angles from strain gauges; the boom rates get the
  rate noise), each plus white noise of the ``[sensors]`` standard deviations
  (``attitude_noise`` deg, ``rate_noise`` deg/s, ``deflection_noise`` deg) drawn from
  ``numpy.random.default_rng(seed)``: the same seed gives the same run.
* **Estimator** (LQG): the design's continuous steady-state Kalman filter
  ``x̂̇ = A x̂ + B u + F0 + L (y − C_m x̂)`` on deviations from the operating point, with
  ``A, B, F0`` the frozen linear model of the pass at the sample's time (at the design's
  operating point) and ``L`` the design's (interpolated in log q̄ for a schedule).  Its ODE
  is discretized exactly for inputs held over the sample (``u`` the torque actually
  applied, ``y`` the sample; ZOH), so the filter sees the saturation and does not wind up.
  The torque is ``u = −K x̂`` with the estimate before the current sample (one-sample
  computation delay).
* **Static laws**: ``pd``/``lqr`` ``u = D_c (y − C_m x_op)`` (``θ_ref`` subtracted from
  ``θ_b``), ``saturating`` its own nested law (:meth:`Controller.torque`) with the
  integrator advanced by Euler steps of ``T_s``.
* **Wheel**: ``[actuator]`` of the flown configuration, ``ḣ_w = −u``; the applied torque is
  :func:`flexaero_sym.saturate` with ``dt = T_s``, so ``|u| ≤ u_max`` and — the torque being
  held — ``|h_w| ≤ h_max`` at every instant, a torque that would push ``|h_w|`` past the
  limit being cut.

Examples
--------
>>> import numpy as np
>>> import flexaero_sym as fx
>>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-60.0, 60.0]})
>>> ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqg")
>>> run = fx.simulate_pass(cfg, ctrl, seed=1)
>>> run.t.shape, run.theta.shape, bool(np.abs(run.u).max() >= 0)
((1201,), (1201, 3), True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ControllerError
from ..environment.condition import dynamic_pressure
from ..control.controllers import load_controller
from ..control.design import require_planar
from ..control.actuator import saturate
from ..errors import EdgeOnError, InvalidInputError, TrimError
from ..model.models import model_for
from ..simulation.inputs import check_x0
from ..simulation.pass_parameters import PassParameters
from ..validation import integer, positive_number

__all__ = ["DEFAULT_SAMPLE_TIME", "ClosedLoopPassResult", "SampledLoop", "measurement_noise_scales", "sampled_loop",
           "simulate_pass"]

#: Sample time when neither the argument nor the design (LQG ``sample_time``) gives one, s.
DEFAULT_SAMPLE_TIME = 0.1
# Taylor terms of the estimator's discretization: ‖M T_s‖ ≤ 0.5 there, so the remainder
# 0.5^14 / 14! is below 1e-15 relative (larger norms go to scipy's expm).
_TAYLOR_TERMS = 14
_TAYLOR_NORM = 0.5


@dataclass(frozen=True)
class ClosedLoopPassResult:
    """A closed-loop pass: samples of the state, the torque and the wheel.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Sample times from perigee, s.
    theta, theta_dot : ndarray, shape (T, N+1)
        ``[θ_b, θ_1..θ_N]`` (hub pitch relative to the local horizontal, boom deflections),
        rad and rad/s, at the samples.
    u : ndarray, shape (T,)
        Wheel torque applied over ``[t_k, t_k+1)``, N m (at the last sample: the one it would apply).
    u_command : ndarray, shape (T,)
        The law's torque before the limits, N m.
    wheel_momentum : ndarray, shape (T,)
        Stored wheel momentum ``h_w`` at the samples, N m s.
    saturated : ndarray of bool, shape (T,)
        Where the limits changed the command.
    estimate : ndarray, shape (T, 2N+2) or None
        The LQG estimate of the state (operating point added back), at the samples.
    theta_ref : float
        The hub reference angle, rad (pointing error ``θ_b − θ_ref``).
    state_names : tuple of str
    method : str
    sample_time : float
        s.
    seed : int or None
    info : dict
        ``substeps``, ``scheduled``, ``operating_point``, ``max_torque``, ``max_momentum``.
    measurements : ndarray, shape (T, n_y)
        What the law read at each sample: the true value plus the sensor noise, rad and
        rad/s (state values, not deviations from the operating point).
    measurement_names : tuple of str
        The channels of ``measurements`` (state names, e.g. ``("theta_b", "theta_dot_b")``).
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    u: np.ndarray
    u_command: np.ndarray
    wheel_momentum: np.ndarray
    saturated: np.ndarray
    estimate: np.ndarray | None
    theta_ref: float
    state_names: tuple
    method: str
    sample_time: float
    seed: int | None
    info: dict = field(default_factory=dict)
    measurements: np.ndarray | None = None
    measurement_names: tuple = ()

    def to_json(self) -> dict:
        """The ``simulation`` object of ``flexaero pass --simulate --json`` (exactly these keys).

        ``theta_deg`` is one list per sample: ``[θ_b, θ_1..θ_N]`` in degrees.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-10.0, 10.0]})
        >>> run = fx.simulate_pass(cfg, fx.design_controller(cfg.at_time(0.0, frozen=True), "pd"))
        >>> sorted(run.to_json())
        ['saturated', 't', 'theta_deg', 'u', 'wheel_momentum']
        """
        return {"t": self.t.tolist(), "theta_deg": np.degrees(self.theta).tolist(), "u": self.u.tolist(),
                "wheel_momentum": self.wheel_momentum.tolist(), "saturated": self.saturated.tolist()}

    def summary(self) -> dict:
        """Pointing error, boom deflection extremes, torque, momentum and time in saturation.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-10.0, 10.0]})
        >>> run = fx.simulate_pass(cfg, fx.design_controller(cfg.at_time(0.0, frozen=True), "pd"))
        >>> sorted(run.summary())[:3]
        ['boom_deflection_max_deg', 'max_abs_momentum', 'max_abs_torque']
        """
        error = np.degrees(self.theta[:, 0] - self.theta_ref)
        return {"pointing_error_max_deg": float(np.abs(error).max()),
                "pointing_error_rms_deg": float(np.sqrt(np.mean(error**2))),
                "boom_deflection_max_deg": np.degrees(np.abs(self.theta[:, 1:]).max(axis=0)).tolist(),
                "max_abs_torque": float(np.abs(self.u).max()),
                "max_abs_momentum": float(np.abs(self.wheel_momentum).max()),
                "saturated_time_s": float(self.saturated[:-1].sum() * self.sample_time),
                "sample_time": self.sample_time, "method": self.method}

    def plot(self, path) -> None:
        """Save the figure: pointing error, boom deflections, torque and wheel momentum vs time.

        Parameters
        ----------
        path : str or pathlib.Path
            Output file; the format follows the suffix.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> import flexaero_sym as fx
        >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-10.0, 10.0]})
        >>> run = fx.simulate_pass(cfg, fx.design_controller(cfg.at_time(0.0, frozen=True), "pd"))
        >>> run.plot(pathlib.Path(tempfile.mkdtemp()) / "run.png")
        """
        from ..plots import closed_loop_pass_figure

        closed_loop_pass_figure([(f"{self.method}", self)], path)


def expm_held(M: np.ndarray) -> np.ndarray:
    """``exp(M)`` of a stack of small matrices (Taylor where ‖M‖₁ ≤ 0.5, else scipy)."""
    norm = np.abs(M).sum(axis=-2).max(axis=-1)
    out = np.empty_like(M)
    small = norm <= _TAYLOR_NORM
    if small.any():
        Ms = M[small]
        term = np.broadcast_to(np.eye(M.shape[-1]), Ms.shape).copy()
        total = term.copy()
        for k in range(1, _TAYLOR_TERMS + 1):
            term = term @ Ms / k
            total += term
        out[small] = total
    if (~small).any():
        import scipy.linalg

        out[~small] = scipy.linalg.expm(M[~small])
    return out


def _estimator_steps(lin, L, Cm, dt):
    """``Φ_k, Γ_k`` with ``x̂_{k+1} = Φ_k x̂_k + Γ_k [u_k, y_k, 1]`` (ZOH of u, y and F0)."""
    A, B, F0 = lin.A, lin.B, lin.F0
    n, ny = A.shape[-1], Cm.shape[0]
    T = A.shape[0]
    M = np.zeros((T, n + 2 + ny, n + 2 + ny))
    M[:, :n, :n] = A - L @ Cm
    M[:, :n, n] = B[..., 0]
    M[:, :n, n + 1:n + 1 + ny] = L
    M[:, :n, n + 1 + ny] = F0
    E = expm_held(M * dt)
    return np.ascontiguousarray(E[:, :n, :n]), np.ascontiguousarray(E[:, :n, n:])


@dataclass(frozen=True)
class SampledLoop:
    """The design side of the sampled-data loop at every sample: what the flight computer knows.

    Attributes
    ----------
    linear : flexaero_sym.model.linear.LinearModel
        The frozen linear models at the samples, about the design's operating point
        (``x_op`` (T, n) the point the law and the estimator work about).
    point : str
        That operating point (``"neutral"`` or ``"trim"``).
    K, D : ndarray, shape (T, 1, n) and (T, 1, n_y)
        State-feedback gain and static law at every sample (a schedule at the sample's q̄).
    measurement_matrix : ndarray, shape (n_y, n)
    reference : ndarray, shape (n_y,)
        The measured reference (``θ_ref`` in the ``θ_b`` entry).
    theta_ref : float
        rad.
    Phi, Gamma : ndarray or None
        The LQG estimator's steps ``x̂_{k+1} = Φ_k x̂_k + Γ_k [u_k, y_k, 1]`` (``None`` otherwise).
    """

    linear: object
    point: str
    K: np.ndarray
    D: np.ndarray
    measurement_matrix: np.ndarray
    reference: np.ndarray
    theta_ref: float
    Phi: np.ndarray | None
    Gamma: np.ndarray | None


def sampled_loop(design_config, controller, model, t, dt) -> SampledLoop:
    """Gains, operating points and estimator steps of ``controller`` at the sample times ``t``.

    Parameters
    ----------
    design_config : flexaero_sym.config.configuration.Config
        The pass the flight computer believes it flies (its frozen conditions give the linear
        models, the operating points and the schedule's ``q̄``).
    controller : Controller
    model : flexaero_sym.model.models.Model
    t : ndarray, shape (T,)
        Sample times from perigee, s.
    dt : float
        Sample time, s.

    Returns
    -------
    SampledLoop

    Raises
    ------
    flexaero_sym.ControllerError
        When the design was made for other states, or about the trim of a pass that has no
        frozen trim at some sample.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass")
    >>> ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqg")
    >>> loop = sampled_loop(cfg, ctrl, fx.model_for(cfg.at_time(0.0)), np.array([0.0, 0.1]), 0.1)
    >>> loop.K.shape, loop.Phi.shape
    ((2, 1, 6), (2, 6, 6))
    """
    controller.check_states(model.state_names)
    point = controller.design_point.get("operating_point", "neutral")
    frozen = design_config.at_time(t, frozen=True)
    try:
        lin = model.linearize(frozen, point=point)
    except (TrimError, EdgeOnError) as exc:
        raise ControllerError(f"controller: designed about the {point} point, whose frozen model does not exist "
                              f"at every sample of the pass ({exc}); design about the neutral point "
                              "(point='neutral')", "controller") from None
    # Gains at every sample (a schedule at the sample's q̄), as stacks over the samples.
    mats = controller.gains_at(dynamic_pressure(frozen))
    K_all, L_all, Dc = mats["K"], mats.get("L"), mats["D"]
    Cm = controller.measurement_matrix
    g = controller.gains
    theta_ref = float(g.get("theta_ref", 0.0))
    ref = np.zeros(Cm.shape[0])
    if "theta_ref" in g:
        ref[list(controller.measurements).index("theta_b")] = theta_ref
    Phi = Gamma = None
    if controller.method == "lqg":
        Phi, Gamma = _estimator_steps(lin, L_all, Cm, dt)
    return SampledLoop(linear=lin, point=point, K=K_all, D=Dc, measurement_matrix=Cm, reference=ref,
                       theta_ref=theta_ref, Phi=Phi, Gamma=Gamma)


def measurement_noise_scales(cfg, measurements) -> np.ndarray:
    """Standard deviations (rad, rad/s) of the measured quantities, from ``[sensors]``.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
    measurements : sequence of str
        The design's measured state names (``theta_b``, ``theta_dot_*``, boom angles).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass")
    >>> measurement_noise_scales(cfg, ["theta_b", "theta_dot_b"]).tolist()
    [0.0, 0.0]
    """
    sensors = cfg.sensors
    scale = []
    for name in measurements:
        if name == "theta_b":
            scale.append(sensors["attitude_noise"])
        elif name.startswith("theta_dot"):
            scale.append(sensors["rate_noise"])
        else:
            scale.append(sensors["deflection_noise"])
    return np.radians(np.array(scale, dtype=float))


def simulate_pass(cfg, controller, seed=None, *, sample_time=None, substeps=2, x0=None, t_end=None,
                  backend=None, design_config=None) -> ClosedLoopPassResult:
    """Fly the pass of ``cfg`` with ``controller`` in the loop (sensor noise, estimator, wheel limits).

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        One configuration with an ``[orbit]`` section; its ``[actuator]`` limits and
        ``[sensors]`` noise apply.
    controller : Controller or path
        A design (:func:`flexaero_sym.design_controller`) or a schedule
        (:func:`flexaero_sym.design_schedule`, gains at each sample's ``q̄``).
    seed : int, optional
        Seed of the measurement noise (default ``sensors.seed``; ``None``: unseeded).
    sample_time : float, optional
        ``T_s``, s (default: the LQG design's ``sample_time``, else
        :data:`DEFAULT_SAMPLE_TIME`); the window is cut into equal samples of at most this.
    substeps : int, optional
        Runge–Kutta 4 steps per sample (default 2).
    x0 : array_like, shape (2N+2,), optional
        Initial state (default: the frozen trim at the window start, at rest in the
        orbital frame, as :func:`flexaero_sym.simulate`).
    t_end : float, optional
        Final time from perigee, s (default the window end).
    backend : {"c", "numpy"}, optional
        Kernel backend.
    design_config : Config, optional
        The pass the flight computer believes it flies (default ``cfg``): its frozen
        conditions give the estimator's models, the operating points and the schedule's
        ``q̄``, while the plant flies ``cfg`` (a dispersed craft and atmosphere the
        flight computer does not know: :func:`flexaero_sym.flight.monte_carlo.monte_carlo`).

    Returns
    -------
    ClosedLoopPassResult

    Raises
    ------
    flexaero_sym.errors.ConfigError
        Without an ``[orbit]`` section.
    InvalidInputError
        For a bad ``sample_time``, ``substeps``, ``seed``, ``x0`` or ``t_end``.
    flexaero_sym.ControllerError
        When the design was made for other states, or about the trim of a pass that has no
        frozen trim at some sample.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass").with_values(
    ...     {"orbit.window": [-30.0, 30.0], "actuator.max_torque": 0.01, "actuator.max_momentum": 0.05})
    >>> ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqr")
    >>> run = fx.simulate_pass(cfg, ctrl, x0=[0.05, 0, 0, 0, 0, 0])
    >>> bool(np.abs(run.u).max() <= 0.01 and np.abs(run.wheel_momentum).max() <= 0.05), bool(run.saturated.any())
    (True, True)
    """
    from ..config.configuration import load_config
    from ..errors import ConfigError

    cfg = require_planar(load_config(cfg).require_single("a closed-loop pass simulation"),
                         "a closed-loop pass simulation")
    if cfg.orbit is None:
        raise ConfigError("orbit: simulate_pass needs a configuration with an [orbit] section", "orbit")
    controller = load_controller(controller)
    if design_config is not None:
        design_config = load_config(design_config).require_single("design_config")
        if design_config.orbit is None:
            raise ConfigError("design_config: needs an [orbit] section (the pass the flight computer believes)",
                              "design_config")
    substeps = integer(substeps, "substeps", minimum=1)
    if seed is None:
        seed = cfg.sensors["seed"]
    if seed is not None:
        seed = integer(seed, "seed", minimum=0)
    if sample_time is None:
        sample_time = controller.weights.get("sample_time", DEFAULT_SAMPLE_TIME)
    sample_time = positive_number(sample_time, "sample_time")
    t0, t1 = cfg.orbit["window"]
    if t_end is not None:
        if isinstance(t_end, bool) or not isinstance(t_end, (int, float)) or not t0 < t_end < math.inf:
            raise InvalidInputError(f"t_end must be a time after the window start {t0:g} s, got {t_end!r}")
        t1 = float(t_end)
    samples = max(1, math.ceil((t1 - t0) / sample_time - 1e-9))
    dt = (t1 - t0) / samples
    t = t0 + dt * np.arange(samples + 1)
    t[-1] = t1

    model = model_for(cfg, backend)
    n_q, n = model.n_q, 2 * model.n_q
    loop = sampled_loop(cfg if design_config is None else design_config, controller, model, t, dt)
    lin, point = loop.linear, loop.point
    K_all, Dc, Cm, ref, theta_ref = loop.K, loop.D, loop.measurement_matrix, loop.reference, loop.theta_ref
    if x0 is None:
        x0 = model.linearize(cfg.at_time(t0, frozen=True), point="trim").x_op
    x = check_x0(x0, n, model.state_names)

    u_max, h_max = cfg.actuator["max_torque"], cfg.actuator["max_momentum"]
    h = float(cfg.actuator["initial_momentum"])
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal((t.size, Cm.shape[0])) * measurement_noise_scales(cfg, controller.measurements)
    lqg = controller.method == "lqg"
    if lqg:
        Phi, Gamma = loop.Phi, loop.Gamma
        x_hat = np.zeros(n)  # deviation from the operating point: the filter starts at x_op
        estimate = np.empty((t.size, n))
    xi = 0.0

    # p at every Runge–Kutta stage time (t_k + j h/2), one vectorized evaluation of the pass.
    h_step = dt / substeps
    stage_t = t0 + (h_step / 2) * np.arange(2 * substeps * samples + 1)
    stage_p = np.ascontiguousarray(PassParameters(model, cfg)(stage_t))
    u_buf = np.zeros(1)
    p_buf = np.ascontiguousarray(stage_p[:1].copy())
    rhs = model.bind_rhs(u_buf, p_buf)
    k1, k2, k3, k4 = (np.empty((1, n)) for _ in range(4))

    X = np.empty((t.size, n))
    U, U_cmd, H = np.empty(t.size), np.empty(t.size), np.empty(t.size)
    sat = np.zeros(t.size, dtype=bool)
    y_buf = np.empty(Cm.shape[0])
    Y = np.empty((t.size, Cm.shape[0]))
    xs = x.reshape(1, n).copy()
    for k in range(t.size):
        X[k], H[k] = xs[0], h
        x_op = lin.x_op[k]
        y_buf[:] = Cm @ (xs[0] - x_op) + noise[k]
        Y[k] = y_buf + Cm @ x_op
        if lqg:
            estimate[k] = x_hat + x_op
            u_cmd = -float(K_all[k, 0] @ x_hat)
        elif controller.method == "saturating":
            meas = xs[0].copy()  # the law reads θ_b, θ̇_b only: noise on those two
            meas[0] += noise[k, 0]
            meas[n_q] += noise[k, 1]
            u_cmd = controller.torque(meas, h_w=h, xi=xi)
            xi += dt * controller.integrator_rate(meas, xi=xi, h_w=h)
        else:
            u_cmd = float(Dc[k, 0] @ (y_buf - ref))
        u = saturate(u_cmd, h, u_max, h_max, dt=dt)
        U[k], U_cmd[k], sat[k] = u, u_cmd, u != u_cmd
        if k == t.size - 1:
            break
        if lqg:
            x_hat = Phi[k] @ x_hat + Gamma[k] @ np.concatenate(([u], y_buf, [1.0]))
        u_buf[0] = u
        base = 2 * substeps * k
        for s in range(substeps):
            j = base + 2 * s
            p_buf[0] = stage_p[j]
            rhs(xs, k1)
            p_buf[0] = stage_p[j + 1]
            rhs(xs + (h_step / 2) * k1, k2)
            rhs(xs + (h_step / 2) * k2, k3)
            p_buf[0] = stage_p[j + 2]
            rhs(xs + h_step * k3, k4)
            xs = xs + (h_step / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        h = h - u * dt
        if not np.isfinite(xs).all():
            from ..errors import SimulationError

            raise SimulationError(f"the closed-loop pass diverged at t = {t[k + 1]:g} s")
    return ClosedLoopPassResult(
        t=t, theta=X[:, :n_q], theta_dot=X[:, n_q:], u=U, u_command=U_cmd, wheel_momentum=H, saturated=sat,
        estimate=estimate if lqg else None, theta_ref=theta_ref, state_names=tuple(model.state_names),
        method=controller.method, sample_time=float(dt), seed=seed,
        info={"substeps": substeps, "scheduled": controller.scheduled, "operating_point": point,
              "max_torque": u_max, "max_momentum": h_max, "backend": model.backend},
        measurements=Y, measurement_names=tuple(controller.measurements))
