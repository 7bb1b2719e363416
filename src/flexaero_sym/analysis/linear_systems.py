"""Shared pieces of the controllability measures: the ``(A, B)`` pair checked and stacked,
power-of-two scaling, Householder reflections and Krylov subdiagonals.
"""

from __future__ import annotations


import numpy as np

from ..errors import InvalidInputError

__all__: list[str] = []  # helpers of the controllability measures, not an API


def as_system(A, B):
    """Validate and broadcast a stacked system; return (A, B) with a common batch."""
    A = np.asarray(A)
    B = np.asarray(B)
    if A.ndim < 2 or A.shape[-1] != A.shape[-2]:
        raise InvalidInputError(f"A must have shape (..., n, n); got {A.shape}")
    if B.ndim < 2:
        raise InvalidInputError(
            f"B must have shape (..., n, m) (a single input is (..., n, 1)); got {B.shape}"
        )
    n = A.shape[-1]
    if B.shape[-2] != n:
        raise InvalidInputError(f"B must have shape (..., {n}, m) to match A {A.shape}; got {B.shape}")
    if n == 0:
        raise InvalidInputError("the state dimension n must be at least 1")
    try:
        batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2])
    except ValueError:
        raise InvalidInputError(
            f"batch shapes of A {A.shape[:-2]} and B {B.shape[:-2]} do not broadcast"
        ) from None
    dtype = np.result_type(A.dtype, B.dtype, np.float64)
    A = np.broadcast_to(A, batch + A.shape[-2:]).astype(dtype, copy=False)
    B = np.broadcast_to(B, batch + B.shape[-2:]).astype(dtype, copy=False)
    return A, B


def single_input(B, name):
    if B.shape[-1] != 1:
        raise InvalidInputError(
            f"{name} is defined for a single input (B of shape (..., n, 1)); got m = {B.shape[-1]}"
        )
    return B[..., 0]


def ct(X):
    """Conjugate transpose of the last two axes."""
    return np.conj(np.swapaxes(X, -1, -2))


def pow2_exponent(X, axes):
    """Exponent e (array over the batch) with max|X| = f 2**e, 0.5 <= f < 1 (0 for X = 0)."""
    _, e = np.frexp(np.max(np.abs(X), axis=axes))
    return e


def scale_pow2(X, e):
    """``X * 2**e`` computed exactly with ``ldexp`` (real and complex ``X``)."""
    if np.iscomplexobj(X):
        return np.ldexp(X.real, e) + 1j * np.ldexp(X.imag, e)
    return np.ldexp(X, e)


def norm(x):
    """2-norm over the last axis without overflow/underflow of the squares."""
    big = np.max(np.abs(x), axis=-1)
    safe = np.where(big > 0, big, 1.0)
    return big * np.linalg.norm(x / safe[..., None], axis=-1)


def _householder(x):
    """Stacked Householder vectors.

    For ``x`` of shape ``(..., r)`` return a unit vector ``v`` (zero where ``x = 0``)
    and ``alpha = ||x||`` such that ``(I - 2 v v^H) x = -phase(x_0) alpha e_1``.
    """
    alpha = norm(x)
    x0 = x[..., 0]
    ax0 = np.abs(x0)
    phase = np.where(ax0 > 0, x0 / np.where(ax0 > 0, ax0, 1.0), 1.0)
    v = x.copy()
    v[..., 0] = x0 + phase * alpha
    vnorm = norm(v)[..., None]
    v = np.divide(v, vnorm, out=np.zeros_like(v), where=vnorm > 0)
    return v, alpha


def krylov_subdiagonals(A, b):
    """``beta = ||b||`` and ``|h_{k+1,k}|``, k = 1..n-1, of the Arnoldi/Hessenberg form.

    Vectorized over the batch: one Householder reflector ``P0`` with
    ``P0 b = +-beta e_1`` followed by the Householder reduction of ``P0 A P0`` to upper
    Hessenberg form ``H`` (reflectors that leave ``e_1`` fixed), i.e. what
    ``scipy.linalg.hessenberg`` does, but on the whole stack at once.  The columns of
    ``Q = P0 P1 ... P_{n-2}`` are an orthonormal basis of the Krylov sequence of
    ``(A, b)`` and ``A Q = Q H``, ``b = +-beta Q e_1``.
    """
    n = A.shape[-1]
    H = np.array(A, copy=True)
    v, beta = _householder(b)
    vc = np.conj(v)
    H -= 2.0 * v[..., :, None] * (vc[..., None, :] @ H)
    H -= 2.0 * (H @ v[..., :, None]) * vc[..., None, :]
    sub = np.empty(A.shape[:-2] + (max(n - 1, 0),), dtype=beta.dtype)
    for k in range(n - 2):
        v, alpha = _householder(H[..., k + 1 :, k])
        sub[..., k] = alpha
        vc = np.conj(v)
        rows = H[..., k + 1 :, :]
        H[..., k + 1 :, :] = rows - 2.0 * v[..., :, None] * (vc[..., None, :] @ rows)
        cols = H[..., :, k + 1 :]
        H[..., :, k + 1 :] = cols - 2.0 * (cols @ v[..., :, None]) * vc[..., None, :]
    if n >= 2:
        sub[..., n - 2] = np.abs(H[..., n - 1, n - 2])
    return beta, sub


def log_krylov_norms(A, b):
    """``log ||A^k b||`` for k = 0..n-1, shape (..., n), with renormalization."""
    n = A.shape[-1]
    out = np.empty(A.shape[:-2] + (n,))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = norm(b)
        out[..., 0] = np.log(s)
        v = np.divide(b, s[..., None], out=np.zeros_like(b), where=s[..., None] > 0)
        for k in range(1, n):
            v = (A @ v[..., :, None])[..., 0]
            s = norm(v)
            out[..., k] = out[..., k - 1] + np.log(s)
            v = np.divide(v, s[..., None], out=np.zeros_like(v), where=s[..., None] > 0)
    return out  # once a Krylov vector vanishes, all later entries are -inf


