"""Nonlinear simulation of the spatial model (docs/theory/spatial.md) on its quaternion form.

The 3-2-1 angles of the linear model are singular at pitch ±90° and a tumbling craft passes
there, so the generated ``rhs_quaternion`` kernel integrates the attitude as a unit quaternion
``𝐪`` (w, x, y, z; hub → reference) with the hub's body rates ``ω_b`` (hub axes):

``x = [𝐪, θ_1..θ_N, ψ_1..ψ_N, ω_b, θ̇_1..θ̇_N, ψ̇_1..ψ̇_N]`` (2n + 1 entries, n = 3 + 2N),

``𝐪̇ = ½ 𝐪 ⊗ (0, ω_b)``. The user-facing state stays the linear model's
``[roll, pitch, yaw, θ.., ψ.., rates]`` (3-2-1 chart, ``R = Rz(yaw) Ry(−pitch) Rx(roll)``):
``x0`` is given in it and converted here (:func:`chart_to_quaternion_state`), and the output
carries the quaternion, the 3-2-1 angles computed from it for display
(:func:`euler_321`), the boom angles and rates, the body rates, the energy ``T + V`` and the
angular momentum vector about the system centre of mass in reference axes (the generated
``energy`` and ``angular_momentum`` kernels).

**Two routes to the quaternion form.** Where the model's manifest lists the generated
``rhs_quaternion``, ``energy`` and ``angular_momentum`` kernels they are used. Otherwise (and
as the tests' independent check of those kernels) :func:`chart_route` evaluates the chart
kernels in a chart that is never singular: the loads and the mass matrix depend on the
attitude only through the body rates and the free stream in hub axes (SPATIAL_DERIVATION.md),
and turning the reference frame about the free stream (reference x) changes neither, so the
attitude is re-expressed in the reference turned by ``α`` about x that brings the chart's
pitch to 0 (``R' = Rx(α) R``); there ``q̇_hub = W⁻¹ ω_b`` exists,
``ω̇_b = W q̈_hub + Ẇ q̇_hub`` follows from the chart's ``M⁻¹ f``, the kinetic energy is
``½ q̇ᵀ M q̇`` and, since ``∂T/∂q̇_hub = Wᵀ H_b``, the angular momentum is
``H = R W⁻ᵀ (M q̇)_hub``.

The quaternion is integrated as it is (no projection inside the integrator, which would
change the ODE); every output sample is renormalized and the largest ``| |𝐪| − 1 |`` met
is reported as ``info["quaternion_norm_drift"]``. The reaction wheels are torque sources:
their spin is not a state, so the angular momentum reported is that of hub and booms only;
without aerodynamics it changes exactly by the time integral of the wheel torque (in vacuum
with no torque it is conserved).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .inputs import check_times, check_x0, evaluate_torque, torque_function
from .results import TimeHistoryResult
from ..model.models import QUATERNION_KERNELS
from ..errors import InvalidInputError, SimulationError
from ..validation import positive_number

__all__ = ["SpatialSimulationResult", "chart_route", "chart_to_quaternion_state", "euler_321",
           "quaternion_to_chart_state", "rotation_321", "simulate_spatial"]


def rotation_321(roll, pitch, yaw) -> np.ndarray:
    """The hub-to-reference rotation ``R = Rz(yaw) Ry(−pitch) Rx(roll)`` of docs/theory/spatial.md §1.

    Pitch carries docs/theory/model.md's sign (a right-handed rotation about −y), so the planar θ_b is the pitch.

    Parameters
    ----------
    roll, pitch, yaw : float
        rad.

    Examples
    --------
    >>> import numpy as np
    >>> R = rotation_321(0.0, np.pi / 2, 0.0)     # pitch up: the nose (+x) turns to +z
    >>> (R @ [1.0, 0.0, 0.0]).round(12).tolist()
    [0.0, 0.0, 1.0]
    """
    return _chart_rotation(roll, pitch, yaw).as_matrix()


def _chart_rotation(roll, pitch, yaw) -> Rotation:
    from scipy.spatial.transform import Rotation
    # Intrinsic z, y', x'' (SciPy's upper-case axes): R = Rz(yaw) Ry(−pitch) Rx(roll).
    return Rotation.from_euler("ZYX", [yaw, -pitch, roll])


def _quaternion(rotation: Rotation) -> np.ndarray:
    """(w, x, y, z) with w >= 0 of a rotation."""
    return rotation.as_quat(canonical=True, scalar_first=True)


def _from_quaternion(quaternion) -> Rotation:
    """Rotations of (..., 4) quaternions (w, x, y, z), normalized by SciPy."""
    from scipy.spatial.transform import Rotation
    return Rotation.from_quat(np.asarray(quaternion, dtype=float).reshape(-1, 4), scalar_first=True)


def euler_321(quaternion) -> np.ndarray:
    """The 3-2-1 angles ``(roll, pitch, yaw)`` of hub-to-reference quaternions (w, x, y, z), rad.

    Inverse of :func:`rotation_321` (pitch in [−90°, 90°], roll and yaw in (−180°, 180°]); for
    display: near pitch ±90° roll and yaw are ill-defined, the quaternion is not.

    Parameters
    ----------
    quaternion : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3)

    Examples
    --------
    >>> import numpy as np
    >>> q = chart_to_quaternion_state(np.r_[0.1, -0.2, 0.3, np.zeros(3)], 0)[:4]
    >>> euler_321(q).round(12).tolist()
    [0.1, -0.2, 0.3]
    """
    quaternion = np.asarray(quaternion, dtype=float)
    yaw, minus_pitch, roll = _from_quaternion(quaternion).as_euler("ZYX").T
    return np.stack([roll, -minus_pitch, yaw], axis=-1).reshape(quaternion.shape[:-1] + (3,))


def body_rates(angles, rates) -> np.ndarray:
    """``ω_b`` (hub axes) of the 3-2-1 chart rates: ``Rᵀ Ṙ = [ω_b]×`` for ``R = Rz Ry(−θ) Rx``."""
    roll, pitch, _ = angles
    roll_dot, pitch_dot, yaw_dot = rates
    c, s, cp = np.cos(roll), np.sin(roll), np.cos(pitch)
    return np.array([roll_dot + np.sin(pitch) * yaw_dot, -c * pitch_dot + s * cp * yaw_dot,
                     s * pitch_dot + c * cp * yaw_dot])


def _quaternion_product_rate(q, omega):
    """``½ q ⊗ (0, ω)`` for (w, x, y, z) quaternions (..., 4) and body rates (..., 3)."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    p, r, s = np.moveaxis(omega, -1, 0)
    return 0.5 * np.stack([-x * p - y * r - z * s, w * p + y * s - z * r, w * r + z * p - x * s,
                           w * s + x * r - y * p], axis=-1)


def chart_route(model, xq, u, p):
    """The quaternion form from the chart kernels: ``(ẋ, energy, H)`` of one state.

    See the module notes: the chart of the reference turned about the free stream so that
    pitch is 0, where ``W`` is regular. Only without a flight condition (all ``flight.*`` 0:
    the free stream along reference x, an inertial reference).

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
        A spatial model (its ``mass_matrix``, ``forcing`` kernels and parameter names).
    xq : array_like, shape (2n + 1,)
        ``[𝐪, θ.., ψ.., ω_b, θ̇.., ψ̇..]``.
    u : array_like, shape (3,)
        Wheel torques, N m.
    p : array_like, shape (n_params,)

    Returns
    -------
    xdot : ndarray, shape (2n + 1,)
    energy : float
        Kinetic energy relative to the system centre of mass plus spring energy, J.
    momentum : ndarray, shape (3,)
        Angular momentum about the system centre of mass, reference axes, kg m²/s.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("six_boom_example")
    >>> model = fx.model_for(cfg)
    >>> xq = chart_to_quaternion_state(np.r_[0.1, 1.2, -0.3, np.zeros(12), 0.01, 0.0, 0.02, np.zeros(12)], 6)
    >>> xdot, energy, H = chart_route(model, xq, np.zeros(3), model.parameter_array(cfg))
    >>> xdot.shape, H.shape
    ((31,), (3,))
    """
    from scipy.spatial.transform import Rotation
    xq, u, p = (np.asarray(a, dtype=float) for a in (xq, u, p))
    n, N = model.n_q, model.n_booms
    names = model.parameter_names
    flown = [s for s in ("gamma", "omega_o", "omega_o_dot", "mu_r3") if s in names and p[names.index(s)] != 0.0]
    if flown:
        # The turned reference keeps the loads only when the free stream is the reference x axis
        # and the frame does not turn (no orbit rate, no gravity gradient).
        raise InvalidInputError(f"chart_route: the flight condition ({', '.join(flown)} not 0) breaks the symmetry "
                                "about the free stream it relies on; use a model with the quaternion kernels")
    quaternion = xq[:4] / np.linalg.norm(xq[:4])
    attitude = _from_quaternion(quaternion)[0]
    R = attitude.as_matrix()
    alpha = np.arctan2(-R[2, 0], R[1, 0])  # turns the body x axis into the chart's x-y plane
    roll, _, yaw = euler_321(_quaternion(Rotation.from_euler("x", alpha) * attitude))
    omega = xq[n + 1:n + 4]
    c, s = np.cos(roll), np.sin(roll)
    W = np.array([[1.0, 0.0, 0.0], [0.0, -c, s], [0.0, s, c]])  # ω_b = W q̇_hub at pitch 0
    hub_rates = np.linalg.solve(W, omega)
    q = np.concatenate([[roll, 0.0, yaw], xq[4:n + 1]])
    qd = np.concatenate([hub_rates, xq[n + 4:]])
    M = model.mass_matrix(q, p)
    qdd = np.linalg.solve(M, model.forcing(q, qd, u, p))
    roll_dot, pitch_dot, yaw_dot = hub_rates
    # Ẇ q̇_hub at pitch 0: ∂(W q̇)/∂roll · roll_dot + ∂(W q̇)/∂pitch · pitch_dot
    w_dot = roll_dot * np.array([0.0, s * pitch_dot + c * yaw_dot, c * pitch_dot - s * yaw_dot]) \
        + pitch_dot * np.array([yaw_dot, 0.0, 0.0])
    xdot = np.concatenate([_quaternion_product_rate(xq[:4], omega), xq[n + 4:], W @ qdd[:3] + w_dot, qdd[3:]])
    k = p[[names.index(f"k_{i}") for i in range(1, N + 1)]]
    kp = p[[names.index(f"kp_{i}") for i in range(1, N + 1)]]
    generalized = M @ qd
    energy = 0.5 * qd @ generalized + 0.5 * (k @ q[3:3 + N] ** 2 + kp @ q[3 + N:] ** 2)
    momentum = R @ np.linalg.solve(W.T, generalized[:3])
    return xdot, float(energy), momentum


def chart_to_quaternion_state(x, n_booms: int) -> np.ndarray:
    """The quaternion-form state of a 3-2-1 chart state (the linear model's order).

    Parameters
    ----------
    x : array_like, shape (2n,)
        ``[roll, pitch, yaw, θ_1.., ψ_1.., their rates]``, rad and rad/s (n = 3 + 2N).
    n_booms : int

    Returns
    -------
    ndarray, shape (2n + 1,)
        ``[𝐪 (w, x, y, z), θ.., ψ.., ω_b, θ̇.., ψ̇..]``.

    Examples
    --------
    >>> import numpy as np
    >>> x = chart_to_quaternion_state(np.r_[np.zeros(5), 0.1, 0.2, 0.3, 0.0, 0.0], 1)
    >>> x[:4].tolist(), x[6:9].round(12).tolist()   # at zero attitude ω_b = (roll', -pitch', yaw')
    ([1.0, 0.0, 0.0, 0.0], [0.1, -0.2, 0.3])
    """
    x = np.asarray(x, dtype=float)
    n = 3 + 2 * n_booms
    quaternion = _quaternion(_chart_rotation(*x[:3]))
    return np.concatenate([quaternion, x[3:n], body_rates(x[:3], x[n:n + 3]), x[n + 3:]])


def quaternion_to_chart_state(xq, n_booms: int) -> np.ndarray:
    """The 3-2-1 chart state of quaternion-form states (inverse of :func:`chart_to_quaternion_state`).

    Parameters
    ----------
    xq : array_like, shape (..., 2n + 1)
    n_booms : int

    Returns
    -------
    ndarray, shape (..., 2n)
        NaN rates at pitch ±90° exactly, where the chart's rates do not exist.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.r_[0.3, -0.4, 1.0, 0.05, -0.02, 0.01, 0.02, 0.03, 0.1, 0.2]
    >>> bool(np.allclose(quaternion_to_chart_state(chart_to_quaternion_state(x, 1), 1), x, atol=1e-12))
    True
    """
    xq = np.asarray(xq, dtype=float)
    n = 3 + 2 * n_booms
    angles = euler_321(xq[..., :4])
    roll, pitch = angles[..., 0], angles[..., 1]
    omega = xq[..., n + 1:n + 4]
    # ω_b = (φ̇ + sin θ ψ̇,  −cos φ θ̇ + sin φ cos θ ψ̇,  sin φ θ̇ + cos φ cos θ ψ̇) (from body_rates)
    c, s = np.cos(roll), np.sin(roll)
    with np.errstate(divide="ignore", invalid="ignore"):
        yaw_dot = (s * omega[..., 1] + c * omega[..., 2]) / np.cos(pitch)
    pitch_dot = -c * omega[..., 1] + s * omega[..., 2]
    roll_dot = omega[..., 0] - np.sin(pitch) * yaw_dot
    rates = np.stack([roll_dot, pitch_dot, yaw_dot], axis=-1)
    return np.concatenate([angles, xq[..., 4:n + 1], rates, xq[..., n + 4:]], axis=-1)


@dataclass(frozen=True)
class SpatialSimulationResult(TimeHistoryResult):
    """A nonlinear simulation of the spatial model and its diagnostics.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times, s.
    quaternion : ndarray, shape (T, 4)
        Hub-to-reference attitude (w, x, y, z), renormalized.
    euler_321 : ndarray, shape (T, 3)
        ``(roll, pitch, yaw)`` from the quaternion, rad (for display).
    theta, psi : ndarray, shape (T, N)
        In-plane and out-of-plane hinge angles, rad.
    omega : ndarray, shape (T, 3)
        Hub body rates ``ω_b`` in hub axes, rad/s.
    theta_dot, psi_dot : ndarray, shape (T, N)
        Hinge rates, rad/s.
    energy : ndarray, shape (T,)
        Kinetic energy relative to the system centre of mass plus spring energy, J.
    angular_momentum : ndarray, shape (T, 3)
        Of hub and booms about the system centre of mass, reference axes, kg m²/s (the
        wheels' spin is not modelled).
    linear : ndarray or None, shape (T, 2n)
        The linear model's response from the same initial state (chart coordinates), or ``None``.
    state_names : tuple of str
        The chart state of the linear model.
    backend : str
    nfev : int
    info : dict
        ``quaternion_norm_drift`` (largest ``| |𝐪| − 1 |`` of the integrated quaternion),
        the integrator settings and message.
    """

    t: np.ndarray
    quaternion: np.ndarray
    euler_321: np.ndarray
    theta: np.ndarray
    psi: np.ndarray
    omega: np.ndarray
    theta_dot: np.ndarray
    psi_dot: np.ndarray
    energy: np.ndarray
    angular_momentum: np.ndarray
    linear: np.ndarray | None
    state_names: tuple = ()
    backend: str | None = None
    nfev: int = 0
    info: dict = field(default_factory=dict)

    figure_size = (9, 8)

    @property
    def x_chart(self) -> np.ndarray:
        """The history in the linear model's chart state ``[roll, pitch, yaw, θ, ψ, rates]``, (T, 2n)."""
        xq = np.concatenate([self.quaternion, self.theta, self.psi, self.omega, self.theta_dot, self.psi_dot],
                            axis=-1)
        return quaternion_to_chart_state(xq, self.theta.shape[-1])

    def json_fields(self) -> dict:
        """The ``flexaero simulate --json`` fields (:meth:`to_json`), angles in degrees.

        Returns
        -------
        dict
            ``t``, ``quaternion``, ``euler_321_deg``, ``theta_deg``, ``psi_deg``, ``omega_deg_s``,
            ``energy``, ``angular_momentum`` (T rows of 3) and ``quaternion_norm_drift``.
        """
        return {
            "t": self.t,
            "quaternion": self.quaternion,
            "euler_321_deg": np.degrees(self.euler_321),
            "theta_deg": np.degrees(self.theta),
            "psi_deg": np.degrees(self.psi),
            "omega_deg_s": np.degrees(self.omega),
            "energy": self.energy,
            "angular_momentum": self.angular_momentum,
            "quaternion_norm_drift": float(self.info["quaternion_norm_drift"]),
        }

    def csv_columns(self) -> tuple[list[str], np.ndarray]:
        """Header and (T, columns) table of :meth:`write_csv`.

        Columns: ``t_s``, the quaternion ``q_w..q_z``, ``roll_deg``, ``pitch_deg``, ``yaw_deg``
        (from the quaternion), ``theta_<n>_deg``, ``psi_<n>_deg``, ``omega_x|y|z_deg_s``, the
        hinge rates ``theta_dot_<n>_deg_s``, ``psi_dot_<n>_deg_s``, ``energy_J`` and
        ``angular_momentum_x|y|z_kg_m2_s``.
        """
        N = self.theta.shape[-1]
        header = (["t_s", "q_w", "q_x", "q_y", "q_z", "roll_deg", "pitch_deg", "yaw_deg"]
                  + [f"theta_{i}_deg" for i in range(1, N + 1)] + [f"psi_{i}_deg" for i in range(1, N + 1)]
                  + [f"omega_{a}_deg_s" for a in "xyz"] + [f"theta_dot_{i}_deg_s" for i in range(1, N + 1)]
                  + [f"psi_dot_{i}_deg_s" for i in range(1, N + 1)] + ["energy_J"]
                  + [f"angular_momentum_{a}_kg_m2_s" for a in "xyz"])
        table = np.concatenate([self.t[:, None], self.quaternion, np.degrees(self.euler_321), np.degrees(self.theta),
                                np.degrees(self.psi), np.degrees(self.omega), np.degrees(self.theta_dot),
                                np.degrees(self.psi_dot), self.energy[:, None], self.angular_momentum], axis=1)
        return header, table

    def draw(self, fig) -> None:
        """Hub angles (3-2-1, from the quaternion), hinge angles, energy and ``|H|``.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The empty figure of :meth:`plot`.
        """
        hub, booms, diagnostics = fig.subplots(3, 1, sharex=True)
        for i, name in enumerate(("roll", "pitch", "yaw")):
            hub.plot(self.t, np.degrees(self.euler_321[:, i]), label=name)
        hub.set_ylabel("hub, 3-2-1 (deg)")
        hub.legend(fontsize="small", ncol=3)
        for i in range(self.theta.shape[-1]):
            (line,) = booms.plot(self.t, np.degrees(self.theta[:, i]), label=f"theta_{i + 1}")
            booms.plot(self.t, np.degrees(self.psi[:, i]), "--", color=line.get_color(), label=f"psi_{i + 1}")
        booms.set_ylabel("hinge angles (deg; psi dashed)")
        booms.legend(fontsize="x-small", ncol=4)
        diagnostics.plot(self.t, self.energy, color="C0")
        diagnostics.set_ylabel("energy (J)", color="C0")
        diagnostics.set_xlabel("time (s)")
        twin = diagnostics.twinx()
        twin.plot(self.t, np.linalg.norm(self.angular_momentum, axis=-1), color="C3")
        twin.set_ylabel("|H| about the CM (kg m²/s)", color="C3")
        for ax in (hub, booms, diagnostics):
            ax.grid(True, alpha=0.3)


def simulate_spatial(model, cfg, t_end, x0=None, torque=None, rtol=1e-10, atol=1e-12, t_eval=None,
                     method="DOP853", linear_point="neutral", condition=None) -> SpatialSimulationResult:
    """Integrate the spatial model's nonlinear equations (quaternion form) of one configuration.

    Called by :func:`flexaero_sym.simulate` for a configuration with ``[model] kind =
    "spatial"``; see there for the common arguments.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
        The configuration's spatial model (``model_for(cfg)``).
    cfg : flexaero_sym.config.configuration.Config
        One spatial configuration (no pass, no batch).
    t_end : float
        Final time, s (for a pass: from perigee; the run starts at the window's start).
    x0 : array_like, shape (2n,), optional
        Initial chart state ``[roll, pitch, yaw, θ.., ψ.., rates]`` (rad, rad/s; pitch off
        ±90°); default zeros (for a pass: the frozen trim at the window's start, at rest in the
        orbital frame).
    torque : callable or array_like, optional
        ``(u_roll, u_pitch, u_yaw)`` in N m, constant or ``torque(t, x_chart)``.
    rtol, atol : float
    t_eval : array_like, optional
    method : str
    linear_point : {"neutral", "trim", None}
        The linear model whose response (from the same ``x0``, without torque) is returned
        in ``linear``; ``None`` skips it. Not used for a pass.
    condition : callable, optional
        ``p(t)`` along a pass (``[orbit]``), from :func:`flexaero_sym.simulate`; every right-hand
        side evaluates the flight condition at its own time. ``energy`` is then the generated
        kernel's (Jacobi's integral at each time's condition).

    Returns
    -------
    SpatialSimulationResult

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("six_boom_example").with_values({
    ...     "atmosphere.density": 0.0, "boom_defaults.damping": 0.0, "boom_defaults.out_of_plane_damping": 0.0})
    >>> x0 = np.zeros(30); x0[15:18] = [0.02, 0.01, -0.03]    # a slow tumble in vacuum, no dampers
    >>> res = fx.simulate(cfg, 20.0, x0=x0, t_eval=[0.0, 10.0, 20.0], linear_point=None)
    >>> res.angular_momentum.shape, bool(np.ptp(res.energy) < 1e-9 * res.energy[0])
    ((3, 3), True)
    """
    import scipy.integrate
    import scipy.linalg
    if cfg.batch_shape:
        raise InvalidInputError("the spatial model is simulated one configuration at a time (no array values)")
    flying = cfg.orbit is not None
    if flying and condition is None:
        raise InvalidInputError("a pass ([orbit]) needs its flight condition p(t): call flexaero_sym.simulate")
    t_start = cfg.orbit["window"][0] if flying else 0.0
    if flying:
        if isinstance(t_end, bool) or not np.isfinite(t_end) or not t_end > t_start:
            raise InvalidInputError(f"t_end must be a time from perigee after the window start {t_start:g} s, "
                                    f"got {t_end!r}")
        t_end, linear_point = float(t_end), None
    else:
        t_end = positive_number(t_end, "t_end")
    rtol = positive_number(rtol, "rtol")
    atol = positive_number(atol, "atol")
    if linear_point not in ("neutral", "trim", None):
        raise InvalidInputError(f"linear_point must be 'neutral', 'trim' or None, got {linear_point!r}")
    n, N = model.n_q, model.n_booms
    if x0 is None:
        x0 = model.linearize(cfg.at_time(t_start, frozen=True), point="trim").x_op if flying else np.zeros(2 * n)
    x0 = check_x0(x0, 2 * n, model.state_names)
    if abs(np.cos(x0[1])) < 1e-9:
        raise InvalidInputError("x0: pitch = ±90 deg is the 3-2-1 chart's singularity, where its rates do not "
                                "give the body rates; start off it (the integration itself passes it freely)")
    t_eval = check_times(t_eval, t_end, t_start)
    if not (isinstance(method, str) and method):
        raise InvalidInputError(f"method must be a solve_ivp method name, got {method!r}")
    torque = torque_function(torque, size=3)
    p = condition(t_start) if flying else model.parameter_array(cfg)
    xq0 = chart_to_quaternion_state(x0, N)
    generated = all(name in model.manifest_functions for name in QUATERNION_KERNELS)

    def rhs(t, xq):
        u = evaluate_torque(torque, t, quaternion_to_chart_state(xq, N), size=3)
        pt = condition(t) if flying else p
        return model.rhs_quaternion(xq, u, pt) if generated else chart_route(model, xq, u, pt)[0]

    sol = scipy.integrate.solve_ivp(rhs, (t_start, t_end), xq0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    if sol.status < 0:
        raise SimulationError(f"the integration failed at t = {sol.t[-1]:g} s: {sol.message}")
    xq = sol.y.T.copy()
    norm = np.linalg.norm(xq[:, :4], axis=-1)
    drift = float(np.max(np.abs(norm - 1.0)))
    xq[:, :4] /= norm[:, None]
    if flying:
        p = condition(sol.t)
    if generated:
        energy, momentum = model.energy(xq, p), model.angular_momentum(xq, p)
    else:
        diagnostics = [chart_route(model, state, np.zeros(3), p)[1:] for state in xq]
        energy = np.array([e for e, _ in diagnostics])
        momentum = np.array([h for _, h in diagnostics]).reshape(-1, 3)

    linear = None
    if linear_point is not None:  # exact: the exponential of the augmented [[A, c], [0, 0]]
        lin = model.linearize(cfg, point=linear_point)
        aug = np.zeros((2 * n + 1, 2 * n + 1))
        aug[:2 * n, :2 * n] = lin.A
        aug[:2 * n, 2 * n] = lin.F0 - lin.A @ lin.x_op
        z0 = np.append(x0, 1.0)
        linear = (scipy.linalg.expm(sol.t[:, None, None] * aug) @ z0)[:, :2 * n]

    return SpatialSimulationResult(
        t=sol.t, quaternion=xq[:, :4], euler_321=euler_321(xq[:, :4]), theta=xq[:, 4:4 + N],
        psi=xq[:, 4 + N:n + 1], omega=xq[:, n + 1:n + 4], theta_dot=xq[:, n + 4:n + 4 + N],
        psi_dot=xq[:, n + 4 + N:], energy=energy, angular_momentum=momentum, linear=linear,
        state_names=model.state_names, backend=model.backend, nfev=int(sol.nfev),
        info={"method": method, "rtol": rtol, "atol": atol, "message": sol.message,
              "linear_point": linear_point, "quaternion_norm_drift": drift, "wheel_momentum": "not modelled",
              "route": "generated quaternion kernels" if generated else "chart kernels (chart_route)"})
