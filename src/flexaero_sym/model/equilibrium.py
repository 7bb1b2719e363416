"""Static equilibrium of a generated model over parameter arrays: ``f(θ*, θ̇ = 0, u = 0) = 0``.

The engine behind :func:`flexaero_sym.trim` and ``Model.linearize(cfg, point="trim")``, and,
with the hub held at an angle (``hub_angle``), behind the saturating controller's trim
feed-forward: then the unknowns are the wheel torque and the boom angles,
``f(θ_ref, θ_1..θ_N, θ̇ = 0, u*) = 0``, and ``∂f/∂u`` takes the hub's column of the Jacobian.

Newton's method on the generalized forces at rest, with the analytic Jacobian of the
generated model (``jacobian_q`` with ``q̈ = 0`` is ``∂f/∂θ`` at rest), started from the
static deflection of the neutral linear model (``x_ss = −A⁻¹ F0``, paper Fig 6) and
globalized by a backtracking line search on the merit ``‖M⁻¹ f‖₂`` (the accelerations at
rest, rad/s²). A batch of configurations is solved in one vectorized iteration; every
point converges (and stops) on its own.

The free hub in free space
--------------------------
Without an atmosphere (``ρ = 0``) nothing depends on the hub angle: ``f`` at rest is the
same for every ``θ_b`` (rotation invariance), the hub row and column of ``∂f/∂θ`` vanish
and the equilibria form a one-parameter family. Trim then *pins* ``θ_b`` at its starting
value, 0, and solves for the boom angles alone (their trim is ``θ_n = 0``, the unloaded
springs). :attr:`TrimResult.pinned_hub` says where this was done. Any other singular
Jacobian raises :class:`TrimError`.

The spatial model (docs/theory/spatial.md) has three hub angles: in free space all three are pinned, and
with an atmosphere roll still is (``held_angles``): the free stream lies along the reference
x axis, so turning the craft about it changes no load and the roll column of ``∂f/∂θ`` is
zero; its equilibria are a family in roll, and trim returns the one at roll 0. A flight
condition (docs/theory/pass.md §3: the flight-path angle tilts the stream, the orbital frame turns,
gravity gradient) gives roll a stiffness, and then it is solved for like the other angles.

Examples
--------
>>> import numpy as np
>>> import flexaero_sym as fx
>>> from flexaero_sym.model.equilibrium import solve_equilibrium
>>> model = fx.load_model(2)
>>> result = solve_equilibrium(model, model.parameter_array(fx.default_config()))
>>> bool(result.converged), np.degrees(result.theta[1:]).round(3).tolist()
(True, [4.235, -4.235])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError, TrimError
from .linear import assemble, edge_on_booms, held_angles
from ..validation import integer

__all__ = ["TrimResult", "solve_equilibrium", "validate_newton_options"]

# A Jacobian with reciprocal condition number below this is singular (and not the free hub).
_SINGULAR_RCOND = 1e-14
# Backtracking: Armijo constant and the smallest step fraction tried.
_ARMIJO = 1e-4
_MIN_STEP = 2.0 ** -30
# A failure with a boom this close to edge-on (|sin α|) is explained by the kink there.
_EDGE_ON_NEAR = 1e-6


@dataclass(frozen=True)
class TrimResult:
    """The static equilibrium of one configuration or a batch.

    Attributes
    ----------
    theta : ndarray, shape (..., n)
        Equilibrium angles ``[θ_b, θ_1..θ_N]`` (spatial: ``[roll, pitch, yaw, θ_1.., ψ_1..]``), rad.
    iterations : int or ndarray of int
        Newton steps taken (0 if the starting point already met ``tol``).
    residual : float or ndarray
        ``‖M⁻¹ f(θ*, 0, 0)‖∞``, rad/s², at the returned point.
    converged : bool or ndarray of bool
        Always true in a returned result (failures raise :class:`TrimError`).
    pinned_hub : bool or ndarray of bool
        Where the hub angle was held at 0 because the atmosphere is absent (free rotation).
    torque : float or ndarray
        The wheel torque of the equilibrium, N m: 0 for a trim, the torque that holds the hub
        at ``hub_angle`` when one is given (:func:`solve_equilibrium`).
    """

    theta: np.ndarray
    iterations: object
    residual: object
    converged: object
    pinned_hub: object
    torque: object = 0.0


def _unbatch(value, batch):
    """Python scalars for an unbatched problem, arrays otherwise."""
    return value.reshape(batch)[()].item() if batch == () else value.reshape(batch)


def _edge_on_note(model, theta, p) -> str:
    """Explain a failure next to an edge-on boom, where the flat-plate loads have a kink."""
    near = np.flatnonzero(edge_on_booms(model, theta, np.zeros_like(theta), p, tolerance=_EDGE_ON_NEAR))
    if near.size == 0:
        return ""
    boom = int(near[0])
    alpha = model.boom_flow_angle(theta, np.zeros_like(theta), p)
    return (f". booms[{boom}] (boom {boom + 1}) is edge-on to the flow there (flow angle "
            f"{np.degrees(alpha[boom]):.3g} deg): the flat-plate loads have a kink (|sin alpha|) "
            "or a jump (the lift's sgn(sin alpha)) at zero flow angle, so the equilibrium may sit "
            "on it, where Newton's method (and a linearization) does not apply")


def validate_newton_options(tol, max_iter) -> None:
    """``ValueError`` naming ``tol`` or ``max_iter`` when they cannot drive Newton's method.

    Parameters
    ----------
    tol : float
        Must be finite and > 0.
    max_iter : int
        Must be an integer >= 1.
    """
    if not (np.isfinite(tol) and tol > 0):
        raise InvalidInputError(f"tol must be a positive number, got {tol!r}")
    integer(max_iter, "max_iter")


def solve_equilibrium(model, p_full: np.ndarray, tol: float = 1e-12, max_iter: int = 50,
                      hub_angle: float | None = None) -> TrimResult:
    """Static equilibrium ``θ*`` of ``model`` for parameter array(s) ``p_full`` (..., n_params).

    See :func:`flexaero_sym.trim` for the parameters, the result and the errors; this is the
    same computation on an already packed parameter array.

    Parameters
    ----------
    model : Model
        A loaded model (:func:`flexaero_sym.load_model`).
    p_full : ndarray, shape (..., n_params)
        Packed parameter array(s).
    tol : float
        Newton tolerance on ``‖M⁻¹ f‖∞`` (the line search decreases ``‖M⁻¹ f‖₂``).
    max_iter : int
        Newton iterations before :class:`TrimError`.
    hub_angle : float, optional
        Hold the hub at this angle (rad, planar model) and solve for the wheel torque that
        holds it there, with the boom angles: the unknowns are ``u, θ_1..θ_N`` and the result's
        ``torque`` is ``u*``. Nothing is pinned then (the hub is held by the wheel).

    Returns
    -------
    TrimResult

    Notes
    -----
    The start is the static deflection of the neutral linear model (exact to first order
    in the aerodynamic load, so Newton typically needs 2–4 steps); where that does not
    exist (singular ``A``) or is not finite the start is ``θ = 0``. Each Newton step
    ``δ = −(∂f/∂θ)⁻¹ f`` is shortened by halving until ``‖M⁻¹ f‖₂`` decreases by the
    Armijo factor. No check for a boom edge-on to the flow is made at the result;
    ``Model.linearize`` makes it before linearizing there.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> held = solve_equilibrium(model, model.parameter_array(fx.default_config()), hub_angle=0.1)
    >>> float(held.theta[0]), round(held.torque, 6)
    (0.1, 0.142095)
    """
    validate_newton_options(tol, max_iter)
    held_hub = hub_angle is not None
    if held_hub and model.kind != "planar":
        raise InvalidInputError("hub_angle: a held hub with the wheel torque as unknown needs the planar model "
                                f"(one wheel), got a {model.kind} model")
    p_full = np.asarray(p_full, dtype=np.float64)
    batch = p_full.shape[:-1]
    n = model.n_q
    p = p_full.reshape(-1, p_full.shape[-1])
    points = p.shape[0]
    density = p[:, model.parameter_names.index("rho")]
    pinned = (density == 0.0) & (not held_hub)
    # The angles held fixed: the hub's (θ_b; roll, pitch, yaw) in free space, and the spatial
    # model's roll everywhere.
    n_hub = 3 if model.kind == "spatial" else 1
    hold = np.zeros((points, n), dtype=bool)
    hold[:, :n_hub] = pinned[:, None]
    # Roll is neutral only about a free stream along reference x in an inertial frame: a flight
    # condition (γ tilts the stream, ω_o turns the frame, μ/r³ pulls) gives it a stiffness.
    flight = [model.parameter_names.index(s) for s in ("gamma", "omega_o", "omega_o_dot", "mu_r3")
              if s in model.parameter_names]
    inertial = np.all(p[:, flight] == 0.0, axis=-1) if flight else np.ones(points, dtype=bool)
    for j in held_angles(model):
        hold[:, j] |= inertial

    # Start: the neutral linear model's static deflection, or 0 where it does not exist.
    with np.errstate(all="ignore"):
        start = assemble(model, np.zeros((points, n)), p).static_deflection()
    z = np.where(np.isfinite(start).all(axis=-1, keepdims=True), start, 0.0)
    z[hold] = 0.0
    zeros_q = np.zeros((points, n))
    zeros_u = np.zeros(points) if model.kind == "planar" else np.zeros((points, len(model.input_names)))
    # The unknowns z: the angles, or with the hub held the wheel torque in the hub's place.
    if held_hub:
        z[:, 0] = 0.0  # z_0 = u, starting at 0

    def angles_and_torque(z):
        if not held_hub:
            return z, zeros_u[: z.shape[0]]
        angles = z.copy()
        angles[:, 0] = hub_angle
        return angles, z[:, 0]

    def accel(z, pp):
        angles, u = angles_and_torque(z)
        m = model.mass_matrix(angles, pp)
        f = model.forcing(angles, np.zeros_like(angles), u, pp)
        return f, np.linalg.solve(m, f[..., None])[..., 0]

    def jacobian(z, pp):
        angles, u = angles_and_torque(z)
        jac = model.jacobian_q(angles, zeros_q[: z.shape[0]], zeros_q[: z.shape[0]], u, pp)
        if held_hub:
            jac[:, :, 0] = model.jacobian_u(angles, pp)
        return jac

    f, r = accel(z, p)
    merit = np.linalg.norm(r, axis=-1)
    residual = np.abs(r).max(axis=-1)
    iterations = np.zeros(points, dtype=int)
    converged = residual <= tol
    failure = np.full(points, "", dtype=object)

    for _ in range(max_iter):
        active = np.flatnonzero(~converged & (failure == ""))
        if active.size == 0:
            break
        zk, pp, fa = z[active], p[active], f[active].copy()
        jac = jacobian(zk, pp)
        # Free hub in free space (and the spatial roll): hold those angles (their rows and
        # columns of ∂f/∂θ vanish).
        for j in range(n_hub):
            pin = hold[active, j]
            jac[pin, j, :] = 0.0
            jac[pin, :, j] = 0.0
            jac[pin, j, j] = 1.0
            fa[pin, j] = 0.0
        s = np.linalg.svd(jac, compute_uv=False)
        singular = ~(s[:, -1] > _SINGULAR_RCOND * s[:, 0])
        for k in active[singular]:
            failure[k] = "singular"
        ok = ~singular
        active, zk, pp, jac, fa = active[ok], zk[ok], pp[ok], jac[ok], fa[ok]
        if active.size == 0:
            continue
        step = -np.linalg.solve(jac, fa[..., None])[..., 0]
        iterations[active] += 1
        # Backtracking line search on ‖M⁻¹ f‖₂, all active points at once.
        alpha = np.ones(active.size)
        pending = np.ones(active.size, dtype=bool)
        while pending.any():
            idx = np.flatnonzero(pending)
            trial = zk[idx] + alpha[idx, None] * step[idx]
            f_t, r_t = accel(trial, pp[idx])
            merit_t = np.linalg.norm(r_t, axis=-1)
            accept = merit_t <= (1.0 - _ARMIJO * alpha[idx]) * merit[active[idx]]
            # At the round-off floor the merit cannot decrease any more: take the full
            # step if it does not make things worse by more than round-off.
            floor = (alpha[idx] == 1.0) & (merit_t <= merit[active[idx]] + 1e-3 * tol)
            accept |= floor
            done = active[idx[accept]]
            z[done] = trial[accept]
            f[done] = f_t[accept]
            merit[done] = merit_t[accept]
            residual[done] = np.abs(r_t[accept]).max(axis=-1)
            pending[idx[accept]] = False
            rest = idx[~accept]
            alpha[rest] *= 0.5
            stalled = rest[alpha[rest] < _MIN_STEP]
            for k in active[stalled]:
                failure[k] = "stalled"
            pending[stalled] = False
        converged = residual <= tol

    angles, torque = angles_and_torque(z)
    if not held_hub:
        torque = np.zeros(points)  # a trim: no wheel torque (every wheel of the spatial model)
    if not converged.all():
        bad = int(np.flatnonzero(~converged)[0])
        index = tuple(int(i) for i in np.unravel_index(bad, batch)) if batch else None
        where = f" at batch index {index} ({int((~converged).sum())} of {points} points failed)" \
            if batch else ""
        reason = {
            "singular": "the Jacobian df/dtheta is singular (a neutrally stable static mode)",
            "stalled": "the line search stalled (no decrease of |M^-1 f| along the Newton step)",
            "": f"did not reach tol={tol:g} within max_iter={max_iter} Newton steps",
        }[failure[bad]]
        held = hold[bad]
        if held.any() and not pinned[bad] and \
                np.linalg.norm(f[bad, ~held]) < 1e-6 * np.linalg.norm(f[bad, held]):
            # Everything balances but the moment about the free stream: the craft spins up in roll.
            reason = ("there is no static equilibrium: the other generalized forces vanish but the roll "
                      f"moment does not (f_roll = {f[bad, held][0]:.3e} N m: the loads turn the craft about "
                      "the free stream, e.g. an elevated boom or a rolled plate without its mirror image); "
                      + reason)
        raise TrimError(
            f"trim{where}: {reason}; {iterations[bad]} iterations, residual "
            f"|M^-1 f| = {residual[bad]:.3e} rad/s^2{_edge_on_note(model, angles[bad], p[bad])}",
            iterations=_unbatch(iterations, batch), residual=_unbatch(residual, batch), index=index)

    return TrimResult(
        theta=angles.reshape(batch + (n,)),
        iterations=_unbatch(iterations, batch),
        residual=_unbatch(residual, batch),
        converged=_unbatch(converged, batch),
        pinned_hub=_unbatch(pinned, batch),
        torque=_unbatch(torque, batch),
    )
