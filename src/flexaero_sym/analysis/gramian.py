"""Finite-horizon controllability Gramian measures (docs/theory/model.md §6): the Gramian
``W(T)`` by one matrix exponential (Van Loan), its smallest eigenvalue, ``n / tr W⁻¹`` and
``det(W)^(1/n)``, and the default horizon from the slowest oscillation of ``A``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from .linear_systems import as_system, ct

__all__ = ["GramianMeasures", "default_horizon", "finite_horizon_gramian", "gramian_measures"]


def finite_horizon_gramian(A, B, horizon):
    """Finite-horizon controllability Gramian ``W(T) = int_0^T e^{At} B B^H e^{A^H t} dt``.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices; batch dimensions broadcast against `A`.
    horizon : float or array_like, shape broadcastable to the batch
        ``T >= 0`` (seconds, in the time units of `A`).  See
        :func:`default_horizon` for a sensible choice.

    Returns
    -------
    numpy.ndarray, shape (..., n, n)
        ``W(T)``, symmetrized (Hermitian for complex data).  The batch shape is the
        broadcast of those of `A`, `B` and `horizon`.

    Notes
    -----
    Van Loan's block exponential: with ``Q = B B^H``

    ``expm([[-A, Q], [0, A^H]] tau) = [[F11, F12], [0, F22]]``,  ``W(tau) = F22^H F12``.

    Evaluated directly at a long horizon this suffers from the growth of
    ``e^{-A tau}`` (catastrophic cancellation, even overflow, for a fast stable
    mode).  The block exponential is therefore evaluated at ``tau = T / 2^s`` with
    ``||A tau||_1 <= 1`` and the horizon is doubled ``s`` times exactly with
    ``W(2 tau) = W(tau) + e^{A tau} W(tau) e^{A^H tau}``, ``e^{2 A tau} =
    (e^{A tau})^2``; every term added is positive semidefinite, so there is no
    cancellation.  (For ``||A T||_1 <= 1`` this is plain Van Loan.)
    ``scipy.linalg.expm`` handles the stacked block matrices.

    The infinite-horizon Gramian (the Lyapunov solution ``A W + W A^H = -B B^H``)
    exists only for asymptotically stable ``A``; for a marginally stable
    (rigid-body or undamped modes) or unstable ``A`` -- the usual case for this
    spacecraft -- only the finite-horizon one is defined, and it grows without bound
    with ``T``.

    Examples
    --------
    Double integrator: ``W(T) = [[T^3/3, T^2/2], [T^2/2, T]]``.

    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [0.0, 0.0]])
    >>> B = np.array([[0.0], [1.0]])
    >>> W = finite_horizon_gramian(A, B, 2.0)
    >>> bool(np.allclose(W, [[8 / 3, 2.0], [2.0, 2.0]], rtol=1e-13))
    True
    >>> finite_horizon_gramian(A, B, [1.0, 2.0, 3.0]).shape
    (3, 2, 2)
    """
    import scipy.linalg
    A, B = as_system(A, B)
    n = A.shape[-1]
    T = np.asarray(horizon, dtype=float)
    if not np.all(np.isfinite(T)) or np.any(T < 0):
        raise InvalidInputError("horizon must be finite and >= 0")
    batch = np.broadcast_shapes(A.shape[:-2], T.shape)
    A = np.broadcast_to(A, batch + (n, n))
    B = np.broadcast_to(B, batch + B.shape[-2:])
    T = np.broadcast_to(T, batch)
    if 0 in batch:
        return np.zeros(batch + (n, n), dtype=A.dtype)

    Q = B @ ct(B)
    AH = ct(A)
    growth = np.linalg.norm(A, ord=1, axis=(-2, -1)) * T
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(growth > 1.0, np.ceil(np.log2(growth)), 0.0).astype(int)
    tau = np.ldexp(T, -s)[..., None, None]

    M = np.zeros(batch + (2 * n, 2 * n), dtype=A.dtype)
    M[..., :n, :n] = -A * tau
    M[..., :n, n:] = Q * tau
    M[..., n:, n:] = AH * tau
    F = scipy.linalg.expm(M)
    F12 = F[..., :n, n:]
    F22 = F[..., n:, n:]  # e^{A^H tau}
    W = ct(F22) @ F12
    Phi = ct(F22)  # e^{A tau}
    s = s[..., None, None]
    for j in range(int(np.max(s, initial=0))):
        todo = j < s  # each point doubles exactly s_i times
        W = np.where(todo, W + Phi @ W @ ct(Phi), W)
        Phi = np.where(todo, Phi @ Phi, Phi)
    return 0.5 * (W + ct(W))


@dataclass(frozen=True, eq=False)
class GramianMeasures:
    """Mueller-Weber measures on the finite-horizon Gramian; see :func:`gramian_measures`.

    Attributes
    ----------
    lambda_min : numpy.ndarray, shape (...)
        Smallest eigenvalue of ``W(T)`` (the input energy needed for the hardest
        unit state transfer is ``1 / lambda_min``).
    n_over_trace_inv : numpy.ndarray, shape (...)
        ``n / tr(W^-1)`` (harmonic mean of the eigenvalues; average energy); 0 where
        ``W`` is numerically singular.
    det_root : numpy.ndarray, shape (...)
        ``det(W)^(1/n)`` (geometric mean of the eigenvalues); 0 where ``W`` is
        numerically singular.
    horizon : numpy.ndarray, shape (...)
        The horizon ``T`` used.
    gramian : numpy.ndarray, shape (..., n, n)
        ``W(T)`` itself.
    """

    lambda_min: np.ndarray
    n_over_trace_inv: np.ndarray
    det_root: np.ndarray
    horizon: np.ndarray
    gramian: np.ndarray

    def as_dict(self):
        """The three measures as a ``dict`` keyed by field name."""
        return {
            "lambda_min": self.lambda_min,
            "n_over_trace_inv": self.n_over_trace_inv,
            "det_root": self.det_root,
        }


def gramian_measures(A, B, horizon):
    """Mueller-Weber controllability measures on the finite-horizon Gramian ``W(T)``.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices; batch dimensions broadcast against `A`.
    horizon : float or array_like
        ``T >= 0``, broadcastable to the batch.  Required: the measures depend
        strongly on it (they grow without bound with ``T`` for marginal/unstable
        ``A``).  :func:`default_horizon` gives a physically motivated value; for a
        parameter sweep pass **one** horizon for the whole grid (e.g. that of the
        nominal system) so the values are comparable across points.

    Returns
    -------
    GramianMeasures
        ``lambda_min`` (``numpy.linalg.eigvalsh``), ``n_over_trace_inv``
        (``n / sum_i 1/lambda_i`` -- the trace of ``W^-1`` from the same
        eigenvalues), ``det_root`` (``exp(logdet / n)`` from
        ``numpy.linalg.slogdet``), the horizon and ``W``.

    Notes
    -----
    ``W`` is positive semidefinite in exact arithmetic; rounding can make the
    smallest eigenvalue of a (numerically) singular ``W`` slightly negative.
    ``lambda_min`` is reported as computed, while ``n_over_trace_inv`` and
    ``det_root`` are set to 0 whenever ``lambda_min <= 0`` or ``slogdet`` reports a
    non-positive determinant.  All three scale like ``|B|^2``; none is invariant to
    changes of state units.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [0.0, 0.0]])
    >>> B = np.array([[0.0], [1.0]])
    >>> gm = gramian_measures(A, B, 1.0)     # W = [[1/3, 1/2], [1/2, 1]], det = 1/12
    >>> print(f"{float(gm.det_root):.6f} {float(gm.n_over_trace_inv):.6f}")
    0.288675 0.125000
    >>> sorted(gm.as_dict())
    ['det_root', 'lambda_min', 'n_over_trace_inv']
    """
    W = finite_horizon_gramian(A, B, horizon)
    n = W.shape[-1]
    batch = W.shape[:-2]
    T = np.broadcast_to(np.asarray(horizon, dtype=float), batch)
    lam = np.linalg.eigvalsh(W)
    lam_min = lam[..., 0]
    positive = lam_min > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        ntr = np.where(positive, n / np.sum(1.0 / np.where(positive[..., None], lam, 1.0), axis=-1), 0.0)
    sign, logdet = np.linalg.slogdet(W)
    sign = np.real(sign)
    ok = positive & (sign > 0)
    det_root = np.where(ok, np.exp(np.where(ok, logdet, 0.0) / n), 0.0)
    return GramianMeasures(
        lambda_min=lam_min, n_over_trace_inv=ntr, det_root=det_root, horizon=T, gramian=W
    )


def default_horizon(A, periods=3.0, rtol=1e-6, max_growth=1e3, fallback=1.0):
    """A horizon for :func:`gramian_measures`: a few periods of the slowest mode.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    periods : float, optional
        Number of periods of the slowest mode to cover (default 3).
    rtol : float, optional
        Eigenvalues with ``|lambda| <= rtol * ||A||_2`` are treated as zero
        (rigid-body) modes and ignored (default 1e-6).  A double zero eigenvalue
        (free hub pitch) is computed as a pair of size ``~ sqrt(eps) ||A|| ~ 1e-8
        ||A||``; the default sits well above that scatter.
    max_growth : float or None, optional
        If ``A`` is unstable, cap ``T`` so the fastest-growing mode grows by at most
        this factor, ``T <= ln(max_growth) / max Re(lambda)`` (default 1e3).
        ``None`` disables the cap.
    fallback : float, optional
        Horizon returned when ``A`` has no nonzero eigenvalue (default 1.0; for
        such a nilpotent ``A`` every horizon gives equivalent, rescaled results).

    Returns
    -------
    numpy.ndarray or float, shape (...)
        ``T = periods * 2 pi / omega_slow``, capped as described, where
        ``omega_slow = min |lambda|`` over the oscillatory eigenvalues
        (``|Im lambda| > rtol ||A||_2``) or, if there are none, over all nonzero
        eigenvalues.

    Notes
    -----
    Justification.  The Gramian measures ask how well the input can move the state
    in *every* direction within ``T``.  A lightly damped mode of natural frequency
    ``omega_n = |lambda|`` is only "seen" -- its two phase directions separated in
    ``W`` -- once the input has had a few of its periods to act; with a shorter
    horizon ``W`` is dominated by the first Krylov directions (``W(T) ~ B B^T T``)
    and every measure says "uncontrollable" regardless of the physics.  Using
    ``|lambda|`` rather than ``|Im lambda|`` keeps the horizon finite for heavily
    damped modes (for a real eigenvalue ``1/|lambda|`` is the time constant).
    Rigid-body (zero) modes have no time scale and are excluded; their
    contribution to ``W`` grows polynomially in ``T`` and is still well defined.
    For an unstable mode growing like ``e^{sigma t}``, ``W`` grows like
    ``e^{2 sigma T}`` along it and a long horizon would make ``W`` so ill
    conditioned that ``lambda_min`` is lost in rounding; hence the growth cap.

    For the nominal spacecraft in free space (booms of ``J ~ 33 kg m^2`` about the
    hinge on ``k = 4 N m/rad``, hub pitch a rigid-body mode) the slowest mode is the
    boom mode at ``~0.35 rad/s`` and this gives ``T ~ 54 s``.  In the aeroassist the
    boom drag adds a weak weathervane stiffness to the whole craft, whose pitch mode
    is far slower (about ``0.011 rad/s`` for the nominal two-boom case, period
    ~9 min); the default follows it, ``T ~ 1.7e3 s``, so the Gramian also sees the
    rigid-body-like pitch response that the wheel mainly excites.  For comparisons
    across a sweep use one horizon for all points.

    Examples
    --------
    >>> import numpy as np
    >>> import scipy.linalg
    >>> A = np.array([[0.0, 1.0], [-4.0, -0.2]])   # omega_n = 2 rad/s
    >>> print(f"{float(default_horizon(A)):.6f}")  # 3 periods of 2 pi / 2
    9.424778
    >>> rigid = np.array([[0.0, 1.0], [0.0, 0.0]])
    >>> A2 = scipy.linalg.block_diag(rigid, A)      # a rigid-body mode is ignored
    >>> print(f"{float(default_horizon(A2)):.6f}")
    9.424778
    """
    A = np.asarray(A)
    if A.ndim < 2 or A.shape[-1] != A.shape[-2] or A.shape[-1] == 0:
        raise InvalidInputError(f"A must have shape (..., n, n) with n >= 1; got {A.shape}")
    if periods <= 0 or rtol < 0 or fallback <= 0:
        raise InvalidInputError("periods and fallback must be > 0, rtol >= 0")
    lam = np.linalg.eigvals(A)
    scale = np.linalg.norm(A, ord=2, axis=(-2, -1))
    tol = (rtol * scale)[..., None]
    mag = np.abs(lam)
    nonzero = mag > tol
    oscill = nonzero & (np.abs(lam.imag) > tol)
    w_osc = np.min(np.where(oscill, mag, np.inf), axis=-1)
    w_any = np.min(np.where(nonzero, mag, np.inf), axis=-1)
    w = np.where(np.isfinite(w_osc), w_osc, w_any)
    with np.errstate(divide="ignore"):
        T = np.where(np.isfinite(w), periods * 2.0 * np.pi / w, float(fallback))
    if max_growth is not None:
        if max_growth <= 1:
            raise InvalidInputError("max_growth must be > 1 (or None)")
        sigma = np.max(lam.real, axis=-1)
        unstable = sigma > tol[..., 0]
        with np.errstate(divide="ignore"):
            cap = np.where(unstable, np.log(max_growth) / np.where(unstable, sigma, 1.0), np.inf)
        T = np.minimum(T, cap)
    return T
