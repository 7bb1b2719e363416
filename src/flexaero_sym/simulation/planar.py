"""Nonlinear simulation of the hub and its booms, with energy and angular momentum.

The state is ``x = [θ_b, θ_1..θ_N, θ̇_b, θ̇_1..θ̇_N]`` (rad, rad/s), the same order as the
linear models; the right-hand side is ``ẋ = [θ̇, M(θ)⁻¹ f(θ, θ̇, u)]`` from the generated
kernels (velocity-quadratic terms included), integrated with
:func:`scipy.integrate.solve_ivp`.

Diagnostics, each by its own route:

* **Energy** ``E = T + V``: the kinetic energy relative to the system centre of mass
  ``T = ½ θ̇ᵀ M(θ) θ̇`` (the attitude mass matrix is the translational Schur complement,
  i.e. König's relative kinetic energy) and the spring energy ``V = ½ Σ k_n θ_n²``. It is
  constant without aerodynamics (ρ = 0), dampers and wheel torque; the dampers remove
  ``Σ b_n θ̇_n²`` and the wheel adds ``u θ̇_b`` per unit time.
* **Angular momentum about the system centre of mass**, from the positions only (not from
  M): ``H = Σ_i m_i (ρ_i × ρ̇_i) + J_b θ̇_b + Σ_n J_n (θ̇_b + θ̇_n)``, where ``ρ_i`` are the
  hub and boom centres of mass relative to the system centre of mass (from
  ``body_positions``) and ``ρ̇_i = (∂ρ_i/∂θ) θ̇`` is the directional derivative of the
  positions along ``θ̇``, taken with an 8th-order central stencil (step 0.02 rad in the
  normalized direction: truncation and round-off both ≈ 1e-14 relative, as the positions
  are trigonometric in the angles). The 2-D cross product is ``a × b = a_x b_z − a_z b_x``;
  with angles measured from +x toward +z, a rigid rotation ``θ̇`` moves a point ρ with
  ``ρ̇ = θ̇ perp(ρ) = θ̇ (−ρ_z, ρ_x)``, so ``ρ × ρ̇ = θ̇ |ρ|²``: ``H = +I θ̇`` (positive
  along the positive angle direction, i.e. along −y of a right-handed x–y–z frame).
  Without aerodynamics ``dH/dt = u`` (the wheel torque acts on the hub, its reaction on
  the wheel, whose spin is not a state).

Flying a pass
-------------
With an ``[orbit]`` section the angles are relative to the orbital frame and the flight
condition of docs/theory/pass.md §3 changes along the pass: every right-hand side evaluates the orbit and
the atmosphere at its own time (no interpolation), and the time axis is the time from
perigee. For a circular orbit the **Jacobi integral**
``h = ½ θ̇ᵀ M θ̇ − ½ ω_o² e_bᵀ M e_b + U_gg + ½ Σ k_n θ_n²`` is reported too (conserved in
vacuum without dampers and wheel torque); ``U_gg`` is computed here from the body positions
(:func:`gravity_gradient_potential`), not taken from the generated forcing.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config().with_values({"atmosphere.density": 0.0})
>>> res = fx.simulate(cfg, 10.0, x0=[0.0, 0.1, -0.1, 0.0, 0.0, 0.0], t_eval=[0.0, 5.0, 10.0])
>>> res.theta.shape, bool(res.energy[-1] < res.energy[0])
((3, 3), True)
"""

from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass, field

import numpy as np

from .inputs import check_times, check_x0, evaluate_torque, torque_function
from .pass_parameters import PassParameters
from .results import TimeHistoryResult
from .batch import BatchSimulationResult, simulate_batch
from ..errors import EdgeOnError, InvalidInputError, SimulationError, TrimError
from ..model.models import model_for
from .spatial import simulate_spatial
from ..validation import integer, positive_number

__all__ = ["BatchSimulationResult", "LinearResponse", "SimulationError", "SimulationResult", "angular_momentum",
           "energies", "gravity_gradient_potential", "simulate"]

# First-derivative central stencil of order 8 (offsets -4..4) and its step.
_STENCIL_OFFSETS = np.arange(-4, 5)
_STENCIL_WEIGHTS = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
_STENCIL_STEP = 0.02
# Right-hand-side evaluations between two progress checks.
_PROGRESS_CHECK = 10_000


@dataclass(frozen=True)
class LinearResponse:
    """Response of a linear model ``ẋ = A (x − x_op) + B u + F0`` from the same initial state.

    Attributes
    ----------
    t : ndarray, shape (T,)
    theta : ndarray, shape (T, N+1)
        Angles, rad.
    theta_dot : ndarray, shape (T, N+1)
        Rates, rad/s.
    model : flexaero_sym.model.linear.LinearModel
        The linear model that produced it.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    model: object


@dataclass(frozen=True)
class SimulationResult(TimeHistoryResult):
    """A nonlinear simulation and its diagnostics.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times, s.
    theta : ndarray, shape (T, N+1)
        ``[θ_b, θ_1..θ_N]``, rad.
    theta_dot : ndarray, shape (T, N+1)
        Rates, rad/s.
    energy : ndarray, shape (T,)
        Total mechanical energy ``kinetic_energy + spring_energy``, J.
    kinetic_energy : ndarray, shape (T,)
        ``½ θ̇ᵀ M θ̇``, relative to the system centre of mass, J.
    spring_energy : ndarray, shape (T,)
        ``½ Σ k_n θ_n²``, J.
    angular_momentum : ndarray, shape (T,)
        About the system centre of mass, positive along increasing angles, kg m²/s.
    linear : LinearResponse or None
        The linear model's response to the same ``x0`` and torque (``None`` when not
        requested or when the linearization does not exist: a boom edge-on, or no trim).
    state_names : tuple of str
    backend : str
        The backend used.
    nfev : int
        Right-hand-side evaluations.
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    energy: np.ndarray
    kinetic_energy: np.ndarray
    spring_energy: np.ndarray
    angular_momentum: np.ndarray
    linear: LinearResponse | None
    state_names: tuple = ()
    backend: str | None = None
    nfev: int = 0
    info: dict = field(default_factory=dict)
    jacobi_integral: np.ndarray | None = None

    @property
    def x(self) -> np.ndarray:
        """The state history ``[θ, θ̇]``, shape (T, 2N+2)."""
        return np.concatenate([self.theta, self.theta_dot], axis=-1)

    def json_fields(self) -> dict:
        """The ``flexaero simulate --json`` fields (:meth:`to_json`), angles in degrees.

        Returns
        -------
        dict
            Exactly ``t`` (s), ``theta_deg`` (T rows of N+1), ``theta_dot_deg_s`` (T rows
            of N+1), ``energy`` (J) and ``angular_momentum`` (kg m²/s); plus
            ``jacobi_integral`` (J) for a pass on a circular orbit.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> res = fx.simulate(fx.default_config(), 1.0, t_eval=[0.0, 1.0])
        >>> sorted(res.to_json()), len(res.to_json()["theta_deg"][0])
        (['angular_momentum', 'energy', 't', 'theta_deg', 'theta_dot_deg_s'], 3)
        """
        out = {
            "t": self.t,
            "theta_deg": np.degrees(self.theta),
            "theta_dot_deg_s": np.degrees(self.theta_dot),
            "energy": self.energy,
            "angular_momentum": self.angular_momentum,
        }
        if self.jacobi_integral is not None:
            out["jacobi_integral"] = self.jacobi_integral
        return out

    def csv_columns(self) -> tuple[list[str], np.ndarray]:
        """Header and (T, columns) table of :meth:`write_csv`.

        Columns: ``t_s``, the angles ``<state>_deg``, the rates ``<state>_deg_s``,
        ``energy_J``, ``kinetic_energy_J``, ``spring_energy_J``,
        ``angular_momentum_kg_m2_s`` and, when present, the linear model's angles
        ``<state>_linear_deg``.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> header, table = fx.simulate(fx.default_config(), 1.0, t_eval=[0.0, 1.0]).csv_columns()
        >>> header[:3], table.shape
        (['t_s', 'theta_b_deg', 'theta_1_deg'], (2, 14))
        """
        n_q = self.theta.shape[-1]
        names = list(self.state_names) or [f"x{i}" for i in range(2 * n_q)]
        header = (["t_s"] + [f"{n}_deg" for n in names[:n_q]] + [f"{n}_deg_s" for n in names[n_q:]]
                  + ["energy_J", "kinetic_energy_J", "spring_energy_J", "angular_momentum_kg_m2_s"])
        columns = [self.t[:, None], np.degrees(self.theta), np.degrees(self.theta_dot),
                   self.energy[:, None], self.kinetic_energy[:, None], self.spring_energy[:, None],
                   self.angular_momentum[:, None]]
        if self.linear is not None:
            header += [f"{n}_linear_deg" for n in names[:n_q]]
            columns.append(np.degrees(self.linear.theta))
        return header, np.concatenate(columns, axis=1)

    def draw(self, fig) -> None:
        """Angles (nonlinear solid, linear dashed) above energy and angular momentum.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The empty figure of :meth:`plot`.
        """
        n_q = self.theta.shape[-1]
        names = list(self.state_names[:n_q]) or [f"theta_{i}" for i in range(n_q)]
        top, bottom = fig.subplots(2, 1, sharex=True)
        for i, name in enumerate(names):
            (line,) = top.plot(self.t, np.degrees(self.theta[:, i]), label=f"{name} nonlinear")
            if self.linear is not None:
                top.plot(self.linear.t, np.degrees(self.linear.theta[:, i]), "--", color=line.get_color(),
                         label=f"{name} linear")
        top.set_ylabel("angle (deg)")
        top.set_title("nonlinear (solid) and linear (dashed) response")
        top.legend(fontsize="small", ncol=2)
        top.grid(True, alpha=0.3)
        bottom.plot(self.t, self.energy, color="C0", label="energy")
        bottom.set_ylabel("mechanical energy (J)", color="C0")
        bottom.set_xlabel("time (s)")
        bottom.grid(True, alpha=0.3)
        twin = bottom.twinx()
        twin.plot(self.t, self.angular_momentum, color="C3", label="angular momentum")
        twin.set_ylabel("angular momentum about the CM (kg m²/s)", color="C3")


# ----------------------------------------------------------------------------- diagnostics


def _parameter_columns(model, prefix: str) -> list[int]:
    names = model.parameter_names
    return [names.index(f"{prefix}_{i + 1}") for i in range(model.n_booms)]


def energies(model, p, theta, theta_dot):
    """Kinetic energy relative to the system centre of mass and spring energy.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    p : array_like, shape (..., n_params)
        Parameter vector(s), ``model.parameter_array(cfg)``.
    theta, theta_dot : array_like, shape (..., N+1)
        Angles (rad) and rates (rad/s).

    Returns
    -------
    kinetic, spring : ndarray, shape (...)
        ``½ θ̇ᵀ M(θ) θ̇`` and ``½ Σ k_n θ_n²``, J.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> from flexaero_sym.simulation.planar import energies
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config())
    >>> kinetic, spring = energies(model, p, np.array([0.0, 0.5, 0.0]), np.zeros(3))
    >>> float(kinetic), float(spring)     # k = 4 N m/rad: ½ · 4 · 0.5²
    (0.0, 0.5)
    """
    p = np.asarray(p, dtype=float)
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.asarray(theta_dot, dtype=float)
    mass = model.mass_matrix(theta, p)
    kinetic = 0.5 * np.einsum("...i,...ij,...j->...", theta_dot, mass, theta_dot)
    k = p[..., _parameter_columns(model, "k")]
    spring = 0.5 * np.sum(k * theta[..., 1:] ** 2, axis=-1)
    return kinetic, spring


def angular_momentum(model, p, theta, theta_dot):
    """Angular momentum about the system centre of mass, from the body positions.

    ``H = Σ_i m_i (ρ_i × ρ̇_i) + J_b θ̇_b + Σ_n J_n (θ̇_b + θ̇_n)`` with ``a × b = a_x b_z −
    a_z b_x``; ``ρ̇`` is the derivative of ``body_positions`` along ``θ̇`` (8th-order central
    stencil). Independent of the mass matrix; positive for a counter-clockwise (increasing
    angle) rotation: a rigid rotation at rate ω gives ``H = I ω``.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    p : array_like, shape (n_params,) or (..., n_params)
    theta, theta_dot : array_like, shape (..., N+1)
        Angles (rad) and rates (rad/s).

    Returns
    -------
    ndarray, shape (...)
        kg m²/s.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> from flexaero_sym.simulation.planar import angular_momentum
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config())
    >>> rate = np.array([0.01, 0.0, 0.0])    # rigid rotation: H = I ω = M[0, 0] ω
    >>> H = angular_momentum(model, p, np.zeros(3), rate)
    >>> bool(np.isclose(H, model.mass_matrix(np.zeros(3), p)[0, 0] * 0.01, rtol=1e-12))
    True
    """
    p = np.asarray(p, dtype=float)
    theta = np.asarray(theta, dtype=float)
    theta_dot = np.asarray(theta_dot, dtype=float)
    batch = np.broadcast_shapes(theta.shape[:-1], theta_dot.shape[:-1], p.shape[:-1])
    theta = np.broadcast_to(theta, batch + theta.shape[-1:])
    theta_dot = np.broadcast_to(theta_dot, batch + theta_dot.shape[-1:])
    p = np.broadcast_to(p, batch + p.shape[-1:])
    names = model.parameter_names
    masses = np.concatenate([p[..., [names.index("m_b")]], p[..., _parameter_columns(model, "m")]], axis=-1)
    inertia_b = p[..., names.index("J_b")]
    inertia_n = p[..., _parameter_columns(model, "J")]

    # Directional derivative of the positions along θ̇, in the normalized direction.
    scale = np.abs(theta_dot).max(axis=-1)
    direction = theta_dot / np.where(scale > 0, scale, 1.0)[..., None]
    offsets = (_STENCIL_OFFSETS * _STENCIL_STEP).reshape((-1,) + (1,) * len(batch) + (1,))
    positions = model.body_positions(theta + offsets * direction, p)   # (9, ..., N+1, 2)
    r = positions[4]
    v = np.tensordot(_STENCIL_WEIGHTS, positions, axes=(0, 0)) / _STENCIL_STEP * scale[..., None, None]

    total = masses.sum(axis=-1)[..., None]
    r_cm = np.sum(masses[..., None] * r, axis=-2, keepdims=True) / total[..., None]
    v_cm = np.sum(masses[..., None] * v, axis=-2, keepdims=True) / total[..., None]
    rho, rho_dot = r - r_cm, v - v_cm
    cross = rho[..., 0] * rho_dot[..., 1] - rho[..., 1] * rho_dot[..., 0]
    orbital = np.sum(masses * cross, axis=-1)
    spin = inertia_b * theta_dot[..., 0] + np.sum(inertia_n * (theta_dot[..., :1] + theta_dot[..., 1:]), axis=-1)
    return orbital + spin


def gravity_gradient_potential(model, p, theta):
    """``U_gg = −(μ/2r³) Σ_i (3 ê_Rᵀ S_i ê_R − tr S_i)`` of docs/theory/pass.md §3 from the body positions.

    ``S_i`` are the second moments about the system centre of mass in the orbital frame
    (``ê_R = +z``): point masses at ``body_positions`` relative to their mass centre, plus
    ``J_n t̂ t̂ᵀ`` for each boom (``t̂`` at ``θ_b + θ_on + θ_n``) and the hub's
    ``rot diag(δ/2, −δ/2) rotᵀ`` with ``δ = I_zz − I_xx``; constant (isotropic, out-of-plane)
    parts are dropped. An independent route to the generated ``Q_gg = −∂U_gg/∂θ``.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    p : array_like, shape (..., n_params)
    theta : array_like, shape (..., N+1)

    Returns
    -------
    ndarray, shape (...), J
    """
    p = np.asarray(p, dtype=float)
    theta = np.asarray(theta, dtype=float)
    names = model.parameter_names
    positions = model.body_positions(theta, p)  # (..., N+1, 2), hub first
    masses = np.concatenate([p[..., [names.index("m_b")]], p[..., _parameter_columns(model, "m")]], axis=-1)
    masses = np.broadcast_to(masses, positions.shape[:-1])
    centre = np.sum(masses[..., None] * positions, axis=-2, keepdims=True) / masses.sum(axis=-1)[..., None, None]
    rel = positions - centre
    vertical = np.sum(masses * (2 * rel[..., 1] ** 2 - rel[..., 0] ** 2), axis=-1)
    phi = theta[..., :1] + p[..., [names.index(f"theta_o{i + 1}") for i in range(model.n_booms)]] + theta[..., 1:]
    vertical = vertical + np.sum(p[..., _parameter_columns(model, "J")] * (2 * np.sin(phi) ** 2 - np.cos(phi) ** 2),
                                 axis=-1)
    delta = p[..., names.index("I_zzb")] - p[..., names.index("I_xxb")]
    vertical = vertical - 1.5 * delta * np.cos(2 * theta[..., 0])
    return -0.5 * p[..., names.index("mu_r3")] * vertical


# ----------------------------------------------------------------------------- validation


# ----------------------------------------------------------------------------- linear overlay


def _linear_response(lin, x0, t, torque, rtol, atol, method):
    """Response of ``ẋ = A (x − x_op) + B u + F0`` at the times ``t``."""
    import scipy.integrate
    import scipy.linalg
    n = lin.n_states
    if torque is None:
        # Exact: exponential of the augmented matrix [[A, c], [0, 0]], c = F0 − A x_op.
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n] = lin.A
        aug[:n, n] = lin.F0 - lin.A @ lin.x_op
        z0 = np.append(x0, 1.0)
        steps = np.diff(t)
        if t.size > 2 and t[0] == 0.0 and np.allclose(steps, steps[0], rtol=1e-12, atol=0.0):
            # Evenly spaced: one exponential, then exact propagation z_{k+1} = Φ(Δt) z_k.
            step = scipy.linalg.expm(steps[0] * aug)
            z = np.empty((t.size, n + 1))
            z[0] = z0
            for k in range(1, t.size):
                z[k] = step @ z[k - 1]
            x = z[:, :n]
        else:
            phi = scipy.linalg.expm(t[:, None, None] * aug)
            x = phi[:, :n, :] @ z0
    else:
        def rhs(time, state):
            u = evaluate_torque(torque, time, state)
            return lin.A @ (state - lin.x_op) + lin.B[:, 0] * u + lin.F0

        sol = scipy.integrate.solve_ivp(rhs, (0.0, float(t[-1])), x0, method=method, t_eval=t,
                                        rtol=rtol, atol=atol)
        if sol.status < 0:
            raise SimulationError(f"integrating the linear model failed: {sol.message}")
        x = sol.y.T
    n_q = n // 2
    return LinearResponse(t=t, theta=x[:, :n_q], theta_dot=x[:, n_q:], model=lin)


# ----------------------------------------------------------------------------- simulate


def _check_progress(progress, t_end, max_nfev, model, p, t_start=0.0):
    """Stop an integration that would need more than ``max_nfev`` right-hand sides."""
    calls, t = progress["calls"], progress["t"]
    projected = calls * (t_end - t_start) / (t - t_start) if t > t_start else np.inf
    if calls < max_nfev and projected <= max_nfev:
        return
    n_q = model.n_q
    x = progress["x"]
    hint = ""
    if p[model.parameter_names.index("rho")] > 0:
        alpha = model.boom_flow_angle(x[:n_q], x[n_q:], p)
        near = np.flatnonzero(np.abs(np.sin(alpha)) < 1e-6)
        if near.size:
            boom = int(near[0])
            hint = (f": booms[{boom}] (boom {boom + 1}) is edge-on to the flow there (flow angle "
                    f"{np.degrees(alpha[boom]):.3g} deg), where the flat-plate lift jumps "
                    "(sgn(sin alpha)) and the boom chatters on the discontinuity: move its "
                    "neutral angle off 0/180 deg")
    cause = (f"the right-hand side is discontinuous there{hint}" if hint else
             "raise max_nfev, loosen rtol/atol or shorten t_end")
    raise SimulationError(
        f"the integration would need too many steps: {calls} right-hand sides reached t = {t:.6g} s "
        f"of t_end = {t_end:g} s (projected {projected:.3g} > max_nfev = {max_nfev}); {cause}")


def simulate(cfg, t_end=None, x0=None, torque=None, rtol=1e-10, atol=1e-12, backend=None, t_eval=None,
             method="DOP853", linear_point="neutral", max_nfev=20_000_000) -> SimulationResult:
    """Integrate the nonlinear equations of motion of one configuration, or of a batch.

    A batched ``cfg`` (1-D array values, :meth:`Config.with_values`) or an ``x0`` of shape
    (P, 2N+2) integrates all P members together (:func:`flexaero_sym.simulation.batch.simulate_batch`:
    vectorized Dormand–Prince 5(4) with per-member steps over the fused C right-hand side)
    and returns a :class:`~flexaero_sym.simulation.batch.BatchSimulationResult` (``theta`` (P, T,
    N+1) on the common ``t_eval``, per-member step counts); ``torque`` must then be a
    constant (one number or one per member), ``method`` and ``linear_point`` do not apply.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        One configuration, or a 1-D batch of them (not for a pass).
        With an ``[orbit]`` section: the pass (see the module notes).
    t_end : float
        Final time, s (> 0); the integration starts at t = 0. For a pass: the final time
        from perigee (default the end of ``orbit.window``); the integration starts at the
        start of the window.
    x0 : array_like, shape (2N+2,) or (P, 2N+2), optional
        Initial state ``[θ_b, θ_1..θ_N, θ̇_b, θ̇_1..θ̇_N]`` in rad and rad/s (default zeros:
        the neutral, unloaded configuration at rest; for a pass: the frozen trim at the
        start of the window, at rest relative to the orbital frame).
    torque : callable or float, optional
        Wheel torque ``u = torque(t, x)`` (N m) on the hub, or a constant; default 0.
    rtol, atol : float, optional
        Integrator tolerances (on rad and rad/s).
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists, else NumPy; see
        :func:`flexaero_sym.model.kernels.default_backend`).
    t_eval : array_like, optional
        Output times within ``[0, t_end]``; default: the integrator's own steps.
    method : str, optional
        A :func:`scipy.integrate.solve_ivp` method (default ``"DOP853"``, explicit 8th order).
    linear_point : {"neutral", "trim", None}, optional
        Operating point of the linear model whose response is returned in ``linear`` for
        comparison (``None``: skip it). Not used for a pass: one time-invariant model does
        not describe it (see :func:`flexaero_sym.flight_pass`).
    max_nfev : int, optional
        Budget of right-hand-side evaluations. Every 10 000 evaluations the total needed
        is projected from the progress so far; beyond the budget the run stops with
        :class:`SimulationError` (instead of crawling, e.g. on the lift discontinuity of a
        boom edge-on to the flow).

    Returns
    -------
    SimulationResult or BatchSimulationResult or SpatialSimulationResult
        The last for a spatial configuration (``[model] kind = "spatial"``): the quaternion
        form, see :func:`flexaero_sym.simulation.spatial.simulate_spatial` (``x0`` is then the
        linear model's chart state, ``torque`` three numbers or a callable giving them).

    Raises
    ------
    ValueError
        For ``t_end`` not finite and positive, ``x0`` of the wrong length or not finite, bad ``t_eval`` or
        ``torque``.
    SimulationError
        When the integrator fails or would exceed ``max_nfev``.

    Notes
    -----
    The aerodynamic loads depend on the angles and rates only (``docs/theory/model.md`` §2), so the
    translation of the system centre of mass is eliminated exactly and not integrated.
    The C backend costs ~0.1 ms per right-hand side; a few hundred oscillation periods
    take seconds. When the linearization for ``linear`` does not exist (a boom edge-on to
    the flow at the operating point) ``linear`` is ``None`` and a warning says why.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()                # paper_2boom, in the aeroassist
    >>> res = fx.simulate(cfg, 20.0, t_eval=np.linspace(0.0, 20.0, 5))
    >>> res.theta.shape, res.linear.theta.shape
    ((5, 3), (5, 3))
    >>> bool(np.allclose(res.theta, res.linear.theta, atol=1e-3))   # small motion: linear is close
    True
    """
    import scipy.integrate
    flying = cfg.orbit is not None
    if cfg.kind == "spatial":  # the quaternion form (simulation.spatial)
        if t_end is None and not flying:
            raise InvalidInputError("t_end: the final time (s) is required")
        model = model_for(cfg, backend)
        return simulate_spatial(model, cfg, cfg.orbit["window"][1] if t_end is None else t_end, x0=x0,
                                torque=torque, rtol=rtol, atol=atol, t_eval=t_eval, method=method,
                                linear_point=linear_point, condition=PassParameters(model, cfg) if flying else None)
    if cfg.batch_shape or np.ndim(x0) == 2:
        if flying:
            raise InvalidInputError("a batch of pass simulations ([orbit] with array values or x0 of shape "
                                    "(P, n)) is not supported: simulate the members of a pass one at a time")
        # A batch of members: integrated together (simulation.batch); no linear overlay.
        return simulate_batch(cfg, t_end, x0=x0, torque=torque, rtol=rtol, atol=atol, backend=backend,
                              t_eval=t_eval, max_nfev=max_nfev)
    t_start = cfg.orbit["window"][0] if flying else 0.0
    if flying and t_end is None:
        t_end = cfg.orbit["window"][1]
    if flying:
        if isinstance(t_end, bool) or not isinstance(t_end, numbers.Real) or not t_end > t_start:
            raise InvalidInputError(f"t_end must be a time from perigee after the window start {t_start:g} s, "
                             f"got {t_end!r}")
        t_end = float(t_end)
    else:
        t_end = positive_number(t_end, "t_end")
    rtol = positive_number(rtol, "rtol")
    atol = positive_number(atol, "atol")
    if linear_point not in ("neutral", "trim", None):
        raise InvalidInputError(f"linear_point must be 'neutral', 'trim' or None, got {linear_point!r}")
    torque = torque_function(torque)
    t_eval = check_times(t_eval, t_end, t_start)
    integer(max_nfev, "max_nfev")
    model = model_for(cfg, backend)
    n_q = model.n_q
    state_names = model.state_names
    if flying:
        condition = PassParameters(model, cfg)
        if x0 is None:
            x0 = model.linearize(cfg.at_time(t_start, frozen=True), point="trim").x_op
    else:
        p_fixed = model.parameter_array(cfg)

        def condition(t):
            return p_fixed
    x0 = check_x0(x0, 2 * n_q, state_names)

    progress = {"calls": 0, "t": t_start, "x": x0}
    # The fused kernel (Cholesky inside) is one call a step where M, f and a LAPACK solve were
    # three; models generated before it had the kernel take the three.
    fused = "rhs" in model.manifest_functions

    def rhs(t, x):
        q, qd = x[:n_q], x[n_q:]
        u = evaluate_torque(torque, t, x)
        p = condition(t)
        progress["calls"] += 1
        if t > progress["t"]:
            progress["t"], progress["x"] = t, x
        if progress["calls"] % _PROGRESS_CHECK == 0:
            _check_progress(progress, t_end, max_nfev, model, p, t_start)
        if fused:
            return model.rhs(x, u, p)
        return np.concatenate([qd, model.accelerations(q, qd, u, p)])

    sol = scipy.integrate.solve_ivp(rhs, (t_start, t_end), x0, method=method, t_eval=t_eval,
                                    rtol=rtol, atol=atol)
    if sol.status < 0:
        raise SimulationError(f"the integration failed at t = {sol.t[-1]:g} s: {sol.message}")
    t = sol.t
    theta, theta_dot = sol.y[:n_q].T, sol.y[n_q:].T
    p = condition(t) if flying else p_fixed
    kinetic, spring = energies(model, p, theta, theta_dot)
    momentum = angular_momentum(model, p, theta, theta_dot)

    jacobi = None
    if flying and cfg.orbit["perigee_altitude"] == cfg.orbit["apogee_altitude"]:
        # Circular orbit: ω_o constant, so the Jacobi integral exists (docs/theory/pass.md §5).
        omega = p[..., model.parameter_names.index("omega_o")]
        hub_inertia = model.mass_matrix(theta, p)[..., 0, 0]
        jacobi = kinetic - 0.5 * omega**2 * hub_inertia + gravity_gradient_potential(model, p, theta) + spring

    linear = None
    if linear_point is not None and not flying:
        try:
            lin = model.linearize(cfg, point=linear_point)
        except (EdgeOnError, TrimError) as exc:
            warnings.warn(f"no linear response: {exc}", RuntimeWarning, stacklevel=2)
        else:
            linear = _linear_response(lin, x0, t, torque, rtol, atol, method)

    return SimulationResult(
        t=t, theta=theta, theta_dot=theta_dot, energy=kinetic + spring, kinetic_energy=kinetic,
        spring_energy=spring, angular_momentum=momentum, linear=linear, state_names=state_names,
        backend=model.backend, nfev=int(sol.nfev),
        info={"method": method, "rtol": rtol, "atol": atol, "message": sol.message,
              "linear_point": None if flying else linear_point, "pass": flying},
        jacobi_integral=jacobi)
