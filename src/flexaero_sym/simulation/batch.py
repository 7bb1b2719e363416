"""Bulk integration of many configurations and initial states together.

:func:`simulate_batch` (reached through :func:`flexaero_sym.simulate` with a batched
configuration or an ``x0`` of shape (P, 2N+2)) integrates every member with a vectorized
Dormand–Prince 5(4) method (the tableau of :class:`scipy.integrate.RK45`): each member
has its own step size and its own error control (scipy's RMS norm of the embedded error
against ``atol + rtol |x|``), so a member that is stiffer or moves faster takes smaller
steps without slowing the others' accuracy, and the result does not depend on which
members share the batch. Every stage is one call of the generated fused right-hand side
``rhs`` (``ẋ = [θ̇, M⁻¹ f]``, Cholesky inside the C kernel) over all live members,
writing straight into the stage array. Output at the common times ``t_eval`` comes from
the method's 4th-order dense output.

Why adaptive rather than a fixed step from the fastest mode: the linear modes say nothing
about large-angle motion, a fixed step needs a safety margin for the worst member of the
batch, and per-member control keeps each member's accuracy what a single run would give.

Examples
--------
>>> import numpy as np
>>> import flexaero_sym as fx
>>> x0 = np.zeros((3, 6))
>>> x0[:, 1] = [0.05, 0.1, 0.2]               # three initial boom deflections, rad
>>> res = fx.simulate(fx.default_config(), 10.0, x0=x0, t_eval=np.linspace(0.0, 10.0, 11))
>>> res.theta.shape, res.n_steps.shape
((3, 11, 3), (3,))
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

from .inputs import check_times, check_x0, member_torques
from ..errors import InvalidInputError, SimulationError
from ..model.models import model_for
from ..validation import positive_number

__all__ = ["DEFAULT_SAMPLES", "BatchSimulationResult", "simulate_batch"]

# Output samples when no t_eval is given (members step differently, so they share a grid).
DEFAULT_SAMPLES = 1001
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0


@functools.cache
def _dormand_prince():
    """scipy's RK45 class, whose tableau (A, B, E, P), stage count and orders the steps use."""
    from scipy.integrate import RK45
    return RK45


@dataclass(frozen=True)
class BatchSimulationResult:
    """Nonlinear simulations of P members on a common output grid.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Output times, s.
    theta : ndarray, shape (P, T, N+1)
        Angles, rad.
    theta_dot : ndarray, shape (P, T, N+1)
        Rates, rad/s.
    n_steps, n_rejected, nfev : ndarray of int, shape (P,)
        Accepted steps, rejected steps and right-hand-side evaluations of each member.
    state_names : tuple of str
    backend : str
    """

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    n_steps: np.ndarray
    n_rejected: np.ndarray
    nfev: np.ndarray
    state_names: tuple = ()
    backend: str | None = None
    info: dict = field(default_factory=dict)

    @property
    def x(self) -> np.ndarray:
        """The state histories ``[θ, θ̇]``, shape (P, T, 2N+2)."""
        return np.concatenate([self.theta, self.theta_dot], axis=-1)


def _members(cfg, x0, n_states, state_names):
    """The member count P and x0 as (P, n_states), checking ``cfg`` and ``x0`` agree."""
    if len(cfg.batch_shape) > 1:
        raise InvalidInputError(f"cfg: a batched simulation takes a 1-D batch of configurations, "
                                f"got batch shape {cfg.batch_shape}")
    n_cfg = cfg.batch_shape[0] if cfg.batch_shape else None
    x = check_x0(x0, n_states, state_names, batch=True)
    if x.ndim == 2 and n_cfg is not None and x.shape[0] != n_cfg:
        raise InvalidInputError(f"x0 has {x.shape[0]} members (shape {x.shape}) but cfg has {n_cfg} "
                                f"(batch shape {cfg.batch_shape})")
    members = x.shape[0] if x.ndim == 2 else n_cfg
    if members == 0:
        raise InvalidInputError("x0: a batched simulation needs at least one member")
    return members, np.array(np.broadcast_to(x, (members, n_states)), order="C")


def _rms(values, scale):
    return np.sqrt(np.mean((values / scale) ** 2, axis=-1))


class _Live:
    """The members still integrating, compacted so every stage runs on contiguous arrays."""

    def __init__(self, model, x0, u, p, t_end):
        self.model = model
        self.ids = np.arange(x0.shape[0])
        self.t = np.zeros(x0.shape[0])
        self.y, self.u, self.p = x0, u, p
        self.k = np.empty((_dormand_prince().n_stages + 1,) + x0.shape)
        self.rhs = model.bind_rhs(u, p)
        self.rhs(np.ascontiguousarray(self.y), self.k[0])
        self.nfev = np.ones(x0.shape[0], dtype=np.int64)
        self.t_end = t_end

    def keep(self, mask, *arrays):
        """Drop the finished members (``~mask``) from every per-member array."""
        self.ids, self.t, self.y, self.u, self.p = (a[mask] for a in (self.ids, self.t, self.y, self.u, self.p))
        self.k = np.ascontiguousarray(self.k[:, mask])
        self.rhs = self.model.bind_rhs(self.u, self.p)
        return [a[mask] for a in arrays]


def _initial_step(live, rtol, atol):
    """scipy's starting-step rule (Hairer, Nørsett & Wanner II.4), one step per member."""
    y, f = live.y, live.k[0]
    scale = atol + rtol * np.abs(y)
    d0, d1 = _rms(y, scale), _rms(f, scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
    f1 = np.empty_like(f)
    live.rhs(y + h0[:, None] * f, f1)
    d2 = _rms(f1 - f, scale) / h0
    big = np.maximum(d1, d2)
    h1 = np.where(big <= 1e-15, np.maximum(1e-6, h0 * 1e-3),
                  (0.01 / np.where(big > 0, big, 1.0)) ** (1.0 / (_dormand_prince().order + 1)))
    live.nfev += 1
    return np.minimum(np.minimum(100 * h0, h1), live.t_end)


def simulate_batch(cfg, t_end, x0=None, torque=None, rtol=1e-10, atol=1e-12, backend=None, t_eval=None,
                   max_nfev=20_000_000) -> BatchSimulationResult:
    """Integrate P members (configurations and/or initial states) together.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        One configuration (shared by every member) or a 1-D batch of P (array values,
        :meth:`Config.with_values`).
    t_end : float
        Final time, s (> 0).
    x0 : array_like, shape (2N+2,) or (P, 2N+2), optional
        Initial states (default zeros); one row per member, or one shared by all.
    torque : float or array_like of shape (P,), optional
        Constant wheel torque of each member, N m (default 0).
    rtol, atol : float, optional
        Per-member error tolerances of the Dormand–Prince 5(4) steps.
    backend : {"c", "numpy"}, optional
        Kernel backend of the fused right-hand side.
    t_eval : array_like, optional
        Common output times within ``[0, t_end]`` (default :data:`DEFAULT_SAMPLES` evenly
        spaced).
    max_nfev : int, optional
        Right-hand-side budget of each member.

    Returns
    -------
    BatchSimulationResult

    Raises
    ------
    InvalidInputError
        Bad shapes (the message names the argument), a multi-dimensional configuration
        batch, a callable torque.
    SimulationError
        When a member exceeds ``max_nfev`` (the message names it).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config().with_values({"body.area": np.array([1.0, 2.0])})
    >>> res = simulate_batch(cfg, 5.0, x0=[0.0, 0.1, -0.1, 0.0, 0.0, 0.0], t_eval=[0.0, 5.0])
    >>> res.theta.shape
    (2, 2, 3)
    """
    t_end = positive_number(t_end, "t_end")
    rtol, atol = positive_number(rtol, "rtol"), positive_number(atol, "atol")
    rk = _dormand_prince()
    order_exponent = -1.0 / (rk.error_estimator_order + 1)
    model = model_for(cfg, backend)
    n_states = 2 * model.n_q
    members, x = _members(cfg, x0, n_states, model.state_names)
    times = check_times(t_eval, t_end)
    times = np.linspace(0.0, t_end, DEFAULT_SAMPLES) if times is None else times
    p = np.array(np.broadcast_to(model.parameter_array(cfg), (members, len(model.parameters))), order="C")
    live = _Live(model, x, member_torques(torque, members), p, t_end)
    out = np.empty((members, times.size, n_states))
    next_out = np.searchsorted(times, 0.0, side="right")
    out[:, :next_out] = x[:, None, :]
    next_out = np.full(members, next_out)
    h = _initial_step(live, rtol, atol)
    steps = np.zeros(members, dtype=np.int64)
    rejected = np.zeros(members, dtype=np.int64)
    nfev = np.zeros(members, dtype=np.int64)
    while live.ids.size:
        remaining = live.t_end - live.t
        last_step = h >= remaining
        h = np.minimum(h, remaining)
        # The last step lands on t_end exactly (t + (t_end - t) may round below it).
        t_new = np.where(last_step, live.t_end, live.t + h)
        k, y = live.k, live.y
        hc = h[:, None]
        for s in range(1, rk.n_stages):
            live.rhs(y + hc * np.tensordot(rk.A[s, :s], k[:s], axes=1), k[s])
        y_new = y + hc * np.tensordot(rk.B, k[:rk.n_stages], axes=1)
        live.rhs(y_new, k[-1])
        live.nfev += rk.n_stages
        error = hc * np.tensordot(rk.E, k, axes=1)
        norm = _rms(error, atol + rtol * np.maximum(np.abs(y), np.abs(y_new)))
        accept = norm < 1.0
        with np.errstate(divide="ignore"):
            factor = _SAFETY * norm ** order_exponent
        factor = np.where(accept, np.minimum(_MAX_FACTOR, factor), np.clip(factor, _MIN_FACTOR, 1.0))
        ids = live.ids
        steps[ids] += accept
        rejected[ids] += ~accept
        if accept.any():
            _dense_output(times, out, next_out, live, accept, h, t_new)
            live.t = np.where(accept, t_new, live.t)
            live.y = np.where(accept[:, None], y_new, y)
            k[0] = np.where(accept[:, None], k[-1], k[0])
        h = h * factor
        over = live.nfev > max_nfev
        if over.any():
            member = int(live.ids[np.flatnonzero(over)[0]])
            raise SimulationError(
                f"member {member} of the batch would need more than max_nfev = {max_nfev} right-hand sides "
                f"(reached t = {live.t[np.flatnonzero(over)[0]]:.6g} s of {t_end:g} s): raise max_nfev or "
                "loosen rtol/atol (a boom edge-on to the flow makes the right-hand side discontinuous)")
        finished = live.t >= live.t_end
        if finished.any():
            nfev[live.ids[finished]] = live.nfev[finished]
            (h, live.nfev) = live.keep(~finished, h, live.nfev)
    n_q = model.n_q
    return BatchSimulationResult(
        t=times, theta=out[..., :n_q], theta_dot=out[..., n_q:], n_steps=steps, n_rejected=rejected,
        nfev=nfev, state_names=model.state_names, backend=model.backend,
        info={"method": "Dormand-Prince 5(4), per-member steps", "rtol": rtol, "atol": atol})


def _dense_output(times, out, next_out, live, accept, h, t1):
    """Write the output times inside each accepted step from the 4th-order interpolant."""
    t0 = live.t
    ids = live.ids
    last = np.where(accept, np.searchsorted(times, t1, side="right"), next_out[ids])
    last = np.where(t1 >= live.t_end, times.size, last)
    pending = next_out[ids] < last
    if not pending.any():
        return
    rows = np.flatnonzero(pending)
    P = _dormand_prince().P
    q = np.einsum("sri,sk->rik", live.k[:, rows], P)  # (rows, n, 4)
    while rows.size:
        member = ids[rows]
        j = next_out[member]
        x = (times[j] - t0[rows]) / h[rows]
        powers = np.cumprod(np.repeat(x[:, None], P.shape[1], axis=1), axis=1)
        out[member, j] = live.y[rows] + h[rows, None] * np.einsum("rik,rk->ri", q, powers)
        next_out[member] = j + 1
        more = next_out[member] < last[rows]
        rows, q = rows[more], q[more]
