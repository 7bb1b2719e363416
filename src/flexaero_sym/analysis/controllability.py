"""Controllability measures for linear systems ``x' = A x + B u`` (MODEL.md §4).

Every function accepts *stacked* systems: ``A`` of shape ``(..., n, n)`` and ``B``
of shape ``(..., n, m)``.  The leading batch dimensions of ``A`` and ``B`` are
broadcast against each other (so one ``A`` may be paired with many ``B`` and vice
versa) and every result carries the broadcast batch shape in front.  ``B`` must
always have its input axis, i.e. a single-input ``B`` has shape ``(..., n, 1)``.

Measures provided
-----------------
* :func:`kalman_matrix` -- the Krylov/Kalman matrix ``[B, AB, ..., A^{n-1}B]``.
* :func:`kalman_log_det`, :func:`degree_of_controllability`,
  :func:`log10_degree_of_controllability` -- the paper's measure
  ``|det [B, AB, ..., A^{n-1}B]|`` (single input), evaluated in the log domain
  through an orthonormal Krylov basis (never by forming the Krylov matrix), raw or
  normalized by Hadamard's bound; for several inputs (the three wheels of the spatial
  model) its generalization ``sqrt(det(C_hat C_hat^H / m))`` on the unit Krylov vectors.
* :func:`controllable_dimension` -- the Kalman rank, by the orthogonal staircase
  (block Arnoldi) reduction instead of the rank of the Krylov matrix.
* :func:`pbh` -- modal (Popov-Belevitch-Hautus) controllability: for each eigenvalue
  the smallest singular value of ``[A - lambda I, B]`` and ``|w^H B|``.
* :func:`finite_horizon_gramian`, :func:`gramian_measures`, :func:`default_horizon`
  -- the finite-horizon controllability Gramian ``W(T)`` (Van Loan) and the
  Mueller-Weber measures on it.

Only numpy and scipy are used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InvalidInputError

__all__ = [
    "GramianMeasures",
    "PBHResult",
    "controllable_dimension",
    "default_horizon",
    "degree_of_controllability",
    "finite_horizon_gramian",
    "gramian_measures",
    "kalman_log_det",
    "kalman_matrix",
    "log10_degree_of_controllability",
    "pbh",
]

_LN2 = np.log(2.0)


# --------------------------------------------------------------------------- helpers


def _as_system(A, B):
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


def _single_input(B, name):
    if B.shape[-1] != 1:
        raise InvalidInputError(
            f"{name} is defined for a single input (B of shape (..., n, 1)); got m = {B.shape[-1]}"
        )
    return B[..., 0]


def _ct(X):
    """Conjugate transpose of the last two axes."""
    return np.conj(np.swapaxes(X, -1, -2))


def _pow2_exponent(X, axes):
    """Exponent e (array over the batch) with max|X| = f 2**e, 0.5 <= f < 1 (0 for X = 0)."""
    _, e = np.frexp(np.max(np.abs(X), axis=axes))
    return e


def _scale_pow2(X, e):
    """``X * 2**e`` computed exactly with ``ldexp`` (real and complex ``X``)."""
    if np.iscomplexobj(X):
        return np.ldexp(X.real, e) + 1j * np.ldexp(X.imag, e)
    return np.ldexp(X, e)


def _norm(x):
    """2-norm over the last axis without overflow/underflow of the squares."""
    big = np.max(np.abs(x), axis=-1)
    safe = np.where(big > 0, big, 1.0)
    return big * np.linalg.norm(x / safe[..., None], axis=-1)


def _householder(x):
    """Stacked Householder vectors.

    For ``x`` of shape ``(..., r)`` return a unit vector ``v`` (zero where ``x = 0``)
    and ``alpha = ||x||`` such that ``(I - 2 v v^H) x = -phase(x_0) alpha e_1``.
    """
    alpha = _norm(x)
    x0 = x[..., 0]
    ax0 = np.abs(x0)
    phase = np.where(ax0 > 0, x0 / np.where(ax0 > 0, ax0, 1.0), 1.0)
    v = x.copy()
    v[..., 0] = x0 + phase * alpha
    vnorm = _norm(v)[..., None]
    v = np.divide(v, vnorm, out=np.zeros_like(v), where=vnorm > 0)
    return v, alpha


def _krylov_subdiagonals(A, b):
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


def _log_krylov_norms(A, b):
    """``log ||A^k b||`` for k = 0..n-1, shape (..., n), with renormalization."""
    n = A.shape[-1]
    out = np.empty(A.shape[:-2] + (n,))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = _norm(b)
        out[..., 0] = np.log(s)
        v = np.divide(b, s[..., None], out=np.zeros_like(b), where=s[..., None] > 0)
        for k in range(1, n):
            v = (A @ v[..., :, None])[..., 0]
            s = _norm(v)
            out[..., k] = out[..., k - 1] + np.log(s)
            v = np.divide(v, s[..., None], out=np.zeros_like(v), where=s[..., None] > 0)
    return out  # once a Krylov vector vanishes, all later entries are -inf


# ------------------------------------------------------------------- Kalman matrix


def kalman_matrix(A, B):
    """Kalman controllability (Krylov) matrix ``[B, AB, ..., A^{n-1} B]``.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices; batch dimensions broadcast against those of `A`.

    Returns
    -------
    numpy.ndarray, shape (..., n, n*m)
        Columns ``k*m .. (k+1)*m - 1`` hold ``A^k B`` (the same layout as
        ``control.ctrb``).

    Notes
    -----
    This matrix is provided for inspection and for small, well-scaled systems.  Its
    columns typically differ by many orders of magnitude and become nearly parallel,
    so do **not** take its determinant or rank to judge controllability; use
    :func:`kalman_log_det`, :func:`degree_of_controllability` or :func:`pbh`.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [-4.0, 0.0]])
    >>> B = np.array([[0.0], [1.0]])
    >>> kalman_matrix(A, B)
    array([[0., 1.],
           [1., 0.]])
    >>> kalman_matrix(np.stack([A, 2 * A]), B).shape
    (2, 2, 2)
    """
    A, B = _as_system(A, B)
    n = A.shape[-1]
    blocks = [B]
    for _ in range(n - 1):
        blocks.append(A @ blocks[-1])
    return np.concatenate(blocks, axis=-1)


def kalman_log_det(A, B):
    """Natural log of ``|det [b, Ab, ..., A^{n-1} b]|`` for a single input.

    Computed without forming the Krylov matrix.  With an orthonormal basis ``Q`` of
    the Krylov sequence (Householder reflector ``P0 b = +-beta e_1`` followed by the
    Householder reduction of ``P0 A P0`` to Hessenberg form ``H``, vectorized over the
    batch), ``A Q = Q H`` and ``b = +-beta Q e_1``, so ``Q^H C`` is upper triangular
    with diagonal ``beta, beta h21, beta h21 h32, ...`` and

    ``log|det C| = n log(beta) + sum_{k=1}^{n-1} (n - k) log|h_{k+1,k}|``.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, 1)
        Input vectors (single input); batch dimensions broadcast against `A`.

    Returns
    -------
    numpy.ndarray or float, shape (...)
        ``log|det C|``; ``-inf`` where ``b = 0`` or a subdiagonal ``h_{k+1,k}`` is
        exactly zero (exactly uncontrollable in floating point).  A numerically
        uncontrollable system usually gives a finite but very negative value,
        because the vanishing subdiagonal is of order ``eps ||A||`` rather than 0.

    Raises
    ------
    ValueError
        If ``B`` has more than one column (the Kalman matrix is then not square).

    Notes
    -----
    The orthogonal reduction is backward stable, so the result is the exact log-det
    of a system within ``O(eps)`` (normwise) of the given one.  Forming ``C`` and
    calling ``det`` is not: its columns ``A^k b`` differ by many orders of magnitude
    and become nearly parallel.  Two exact (powers-of-two, rounding-free)
    transformations precede the reduction and are undone in the log:

    * diagonal balancing ``A = D A_bal D^-1`` (``scipy.linalg.matrix_balance``), so
      ``C(A, b) = D C(A_bal, D^-1 b)``; this makes the normwise backward error small
      relative to every entry for badly scaled state units (e.g. angles next to
      large rates);
    * scaling to unit magnitude, ``det C(2^a A, 2^c b) = 2^(a n(n-1)/2 + c n) det C(A, b)``,
      so neither overflow nor underflow occurs for extreme magnitudes.

    The accuracy is normwise: the result is exact for ``A + dA`` with ``||dA|| ~ eps
    ||A_bal||``, so it is limited where ``det C`` is sensitive to such perturbations,
    e.g. eigenvalues separated by less than ``~ eps ||A||`` (graded spectra spanning
    more than ~1e13).

    Under a similarity ``A' = T A T^-1``, ``b' = T b`` one has ``C' = T C``, hence
    ``log|det C'| = log|det C| + log|det T|``: the raw value depends on the state
    coordinates and units.  See :func:`degree_of_controllability` for a normalized
    version.

    Examples
    --------
    Undamped oscillator driven by a force: ``C = [[0, 1], [1, 0]]``, ``|det C| = 1``.

    >>> import numpy as np
    >>> A = np.array([[0.0, 1.0], [-4.0, 0.0]])
    >>> B = np.array([[0.0], [1.0]])
    >>> bool(np.isclose(kalman_log_det(A, B), 0.0))
    True

    A diagonal system gives a Vandermonde determinant ``b1 b2 (lambda2 - lambda1)``:

    >>> print(f"{float(np.exp(kalman_log_det(np.diag([1.0, 3.0]), [[2.0], [5.0]]))):.10f}")
    20.0000000000
    """
    A, B = _as_system(A, B)
    b = _single_input(B, "kalman_log_det")
    n = A.shape[-1]
    batch = A.shape[:-2]
    if 0 in batch:
        return np.empty(batch)
    # 1. diagonal balancing A = D A_bal D^-1 (D = diag of powers of two, exact), so
    #    C(A, b) = D C(A_bal, D^-1 b) and log|det C| gains sum(log d_i)
    A_bal, D = scipy.linalg.matrix_balance(A, permute=False, separate=False)
    d = np.real(np.diagonal(np.asarray(D), axis1=-2, axis2=-1))
    b_bal = b / d
    log_d = np.sum(np.log(d), axis=-1)
    # 2. exact power-of-two scaling of A_bal and b_bal to unit magnitude
    ea = _pow2_exponent(A_bal, (-2, -1))
    eb = _pow2_exponent(b_bal, -1)
    As = _scale_pow2(np.asarray(A_bal, dtype=A.dtype), -ea[..., None, None])
    bs = _scale_pow2(b_bal, -eb[..., None])
    beta, sub = _krylov_subdiagonals(As, bs)
    weights = np.arange(n - 1, 0, -1, dtype=float)  # n - k for k = 1..n-1
    with np.errstate(divide="ignore", invalid="ignore"):
        logdet = n * np.log(beta) + np.sum(weights * np.log(sub), axis=-1)
    logdet = logdet + _LN2 * (ea * (n * (n - 1) / 2.0) + eb * n) + log_d
    return logdet


# --------------------------------------------------------- degree of controllability


_NORMALIZATIONS = ("hadamard", "none")


def _unit_krylov(A, B):
    """The Krylov matrix with every column ``A^k b_j`` scaled to unit length, (..., n, n m).

    Each block is renormalized column by column after every multiplication, so the huge
    spread of ``||A^k b||`` never appears (and nothing overflows); a vanishing column stays 0.
    Columns in ``control.ctrb``'s order.
    """
    n = A.shape[-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        blocks = []
        v = B
        for k in range(n):
            if k:
                v = A @ v
            s = _norm(np.swapaxes(v, -1, -2))[..., None, :]
            v = np.divide(v, s, out=np.zeros_like(v), where=s > 0)
            blocks.append(v)
    return np.concatenate(blocks, axis=-1)


def _log_doc_multi(A, B):
    """``log sqrt(det(C_hat C_hat^H / m))``, C_hat the unit Krylov matrix: the m-input measure."""
    m = B.shape[-1]
    sigma = np.linalg.svd(_unit_krylov(A, B), compute_uv=False)
    with np.errstate(divide="ignore"):
        out = np.sum(np.log(sigma), axis=-1) - 0.5 * A.shape[-1] * np.log(m)
    return np.minimum(out, 0.0)  # <= 0 by the AM-GM bound (trace = n m); clip rounding


def _log_doc(A, B, normalize):
    if normalize not in _NORMALIZATIONS:
        raise InvalidInputError(f"normalize must be one of {_NORMALIZATIONS}; got {normalize!r}")
    if np.shape(B)[-1] > 1:
        if normalize != "hadamard":
            raise InvalidInputError(
                "normalize='none' (|det C|) needs a single input: the Kalman matrix of m > 1 inputs is "
                f"not square; got m = {np.shape(B)[-1]} (pick one column of B, or use 'hadamard')")
        return _log_doc_multi(*_as_system(A, B))
    logdet = kalman_log_det(A, B)
    if normalize == "none":
        return logdet
    A, B = _as_system(A, B)
    b = B[..., 0]
    lognorms = _log_krylov_norms(A, b)
    total = np.sum(lognorms, axis=-1)
    with np.errstate(invalid="ignore"):
        out = logdet - total
    # a vanishing Krylov vector makes C singular: the measure is 0 (log -inf)
    out = np.where(np.isneginf(total), -np.inf, out)
    # Hadamard: the true value is <= 0; clip the rounding excess
    return np.minimum(out, 0.0)


def degree_of_controllability(A, B, normalize="hadamard"):
    """The paper's controllability measure ``|det [b, Ab, ..., A^{n-1} b]|``, normalized.

    This is the measure Schultz & Pines use (Mueller & Weber's third measure as the
    paper applies it); the paper normalizes it arbitrarily, this function offers a
    documented normalization.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices; batch dimensions broadcast against `A`.  For ``m > 1`` (several
        inputs together) only ``"hadamard"`` exists: ``sqrt(det(C_hat C_hat^H / m))`` with
        ``C_hat`` the ``n x nm`` Kalman matrix whose columns ``A^k b_j`` are scaled to unit
        length.  Its trace is ``n``, so by the AM-GM inequality the value lies in ``[0, 1]``
        (1 when ``C_hat C_hat^H = m I``); for ``m = 1`` it is the single-input value.
    normalize : {"hadamard", "none"}, optional
        ``"hadamard"`` (default) returns ``|det C| / prod_{k=0}^{n-1} ||A^k b||``.
        By Hadamard's inequality this lies in ``[0, 1]``; it is the volume of the
        parallelepiped spanned by the *unit* Krylov vectors (1 when they are
        mutually orthogonal, 0 when the system is uncontrollable).  It is invariant
        to scaling the input (``b -> c b``), to time scaling (``A -> c A``, c != 0)
        and to orthogonal changes of state coordinates; it is *not* invariant to
        non-orthogonal changes of coordinates or units (no determinant measure is).
        ``"none"`` returns ``|det C|`` itself.

    Returns
    -------
    numpy.ndarray or float, shape (...)
        The measure.  With ``"none"`` the value may underflow to 0 or overflow to
        ``inf``; use :func:`log10_degree_of_controllability` when that matters.

    Notes
    -----
    Single input: everything is evaluated in the log domain: ``log|det C|`` by
    :func:`kalman_log_det` (orthonormal Krylov basis, no Krylov matrix), and
    ``log ||A^k b||`` accumulated with renormalization of the Krylov vector after
    every multiplication, so nothing overflows.  The value is exponentiated only at
    the end.  A numerically uncontrollable system gives a value of order machine
    epsilon (or exactly 0), not necessarily 0.  Several inputs: the singular values of
    ``C_hat`` (unit columns, renormalized after each multiplication), each accurate to
    about ``eps sqrt(n m)`` in absolute terms, so a product far below machine epsilon is
    round-off; compare with :func:`controllable_dimension` and :func:`pbh`.

    Examples
    --------
    >>> import numpy as np
    >>> import scipy.linalg
    >>> osc = np.array([[0.0, 1.0], [-4.0, -0.1]])
    >>> A = scipy.linalg.block_diag(osc, osc)           # two identical oscillators
    >>> b = np.array([[0.0], [1.0], [0.0], [1.0]])        # driven by the same input
    >>> float(degree_of_controllability(A, b)) < 1e-12
    True
    >>> A2 = scipy.linalg.block_diag(osc, osc + [[0, 0], [-0.4, 0]])  # detuned by 10 %
    >>> print(f"{float(degree_of_controllability(A2, b)):.4f}")
    0.0022
    >>> bool(np.isclose(degree_of_controllability(3 * A2, 7 * b),
    ...                 degree_of_controllability(A2, b)))
    True

    A second input on the second oscillator makes the identical pair controllable:

    >>> B2 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    >>> print(f"{float(degree_of_controllability(A, B2)):.4f}")
    0.9817
    """
    with np.errstate(over="ignore"):  # "none" may overflow to inf, as documented
        return np.exp(_log_doc(A, B, normalize))


def log10_degree_of_controllability(A, B, normalize="hadamard"):
    """Base-10 logarithm of :func:`degree_of_controllability`, never over/underflowing.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices; batch dimensions broadcast against `A` (``m > 1``: ``"hadamard"``
        only, see :func:`degree_of_controllability`).
    normalize : {"hadamard", "none"}, optional
        See :func:`degree_of_controllability`.

    Returns
    -------
    numpy.ndarray or float, shape (...)
        ``log10`` of the measure; ``-inf`` for an exactly uncontrollable system.
        With ``"hadamard"`` the value is ``<= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.diag([1e-3, 1.0, 1e3])
    >>> b = np.ones((3, 1))
    >>> print(f"{float(log10_degree_of_controllability(A, b, 'none')):.6f}")
    5.999131
    >>> float(log10_degree_of_controllability(A, b)) <= 0
    True
    """
    return _log_doc(A, B, normalize) / np.log(10.0)


def controllable_dimension(A, B, tol=None):
    """Dimension of the controllable subspace (the Kalman rank of ``[B, AB, ..., A^{n-1}B]``).

    By the orthogonal staircase reduction (block Arnoldi with deflation): an orthonormal basis
    of ``range(B)``, then of the part of ``A`` times the newest block that is orthogonal to
    the basis so far, until no direction is left.  Unlike the rank of the Kalman matrix,
    whose columns ``A^k b`` become nearly parallel, each step only judges singular values of
    orthogonal-projection residuals against ``tol``.  Balancing first (an exact similarity)
    keeps badly scaled state units from hiding directions.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices; batch dimensions broadcast against `A`.
    tol : float, optional
        Singular values below ``tol`` count as zero; default
        ``n * eps * max(||A_bal||, ||B_bal||)`` (2-norms, per system).

    Returns
    -------
    numpy.ndarray of int, shape (...)
        ``n`` for a controllable system.

    Examples
    --------
    Two identical oscillators driven by one input are not controllable (rank 2 of 4); a
    second input on one of them makes them so:

    >>> import numpy as np
    >>> import scipy.linalg
    >>> osc = np.array([[0.0, 1.0], [-4.0, -0.1]])
    >>> A = scipy.linalg.block_diag(osc, osc)
    >>> b = np.array([[0.0], [1.0], [0.0], [1.0]])
    >>> int(controllable_dimension(A, b)), int(controllable_dimension(A, np.hstack([b, np.eye(4)[:, [3]]])))
    (2, 4)
    """
    A, B = _as_system(A, B)
    batch, n = A.shape[:-2], A.shape[-1]
    flat_A = A.reshape((-1, n, n))
    flat_B = B.reshape((-1, n, B.shape[-1]))
    out = np.empty(flat_A.shape[0], dtype=int)
    for k, (a, b) in enumerate(zip(flat_A, flat_B)):
        a_bal, (d, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
        b_bal = b / d[:, None]
        limit = tol if tol is not None else n * np.finfo(float).eps * max(
            np.linalg.norm(a_bal, 2), np.linalg.norm(b_bal, 2))
        basis = np.zeros((n, 0), dtype=a_bal.dtype)
        block = b_bal
        while basis.shape[1] < n:
            for _ in range(2):  # twice is enough (Kahan-Parlett) to make the residual orthogonal
                block = block - basis @ (_ct(basis) @ block)
            if block.shape[1] == 0:
                break
            u, sigma, _ = np.linalg.svd(block, full_matrices=False)
            new = u[:, sigma > limit]
            if new.shape[1] == 0:
                break
            basis = np.hstack([basis, new])[:, :n]
            block = a_bal @ new
        out[k] = basis.shape[1]
    return out.reshape(batch)[()] if batch else int(out[0])


# ----------------------------------------------------------------------------- PBH


@dataclass(frozen=True, eq=False)
class PBHResult:
    """Modal (PBH) controllability of stacked systems; see :func:`pbh`.

    Attributes
    ----------
    eigenvalues : numpy.ndarray, shape (..., n), complex
        Eigenvalues of ``A`` (in the order LAPACK returns them).
    sigma_min : numpy.ndarray, shape (..., n)
        Smallest singular value of ``[A - lambda_i I, B]`` for each eigenvalue.
        Zero iff ``lambda_i`` is an uncontrollable eigenvalue (PBH test).  It has
        the units of ``A`` / ``B``; compare it with ``||[A, B]||`` to judge
        "small".
    left_projection : numpy.ndarray, shape (..., n)
        ``||w_i^H B||_2`` (2-norm over the inputs) for the unit-norm left eigenvector
        ``w_i`` of ``lambda_i``.  Meaningful for simple eigenvalues only: for a
        repeated eigenvalue the left eigenvector LAPACK returns is an arbitrary
        vector of the left eigenspace, and the mode may be uncontrollable even
        though this projection is not small; ``sigma_min`` has no such ambiguity.
    least_controllable : numpy.ndarray of int, shape (...)
        Index (into `eigenvalues`) of the eigenvalue with the smallest
        ``sigma_min``.
    """

    eigenvalues: np.ndarray
    sigma_min: np.ndarray
    left_projection: np.ndarray
    least_controllable: np.ndarray

    @property
    def least_controllable_eigenvalue(self):
        """The eigenvalue with the smallest ``sigma_min``, shape (...), complex."""
        idx = np.asarray(self.least_controllable)[..., None]
        return np.take_along_axis(self.eigenvalues, idx, axis=-1)[..., 0]

    @property
    def least_sigma_min(self):
        """The smallest ``sigma_min`` over the eigenvalues, shape (...)."""
        return np.min(self.sigma_min, axis=-1)


def pbh(A, B):
    """Popov-Belevitch-Hautus (modal) controllability of every eigenvalue.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        State matrices.
    B : array_like, shape (..., n, m)
        Input matrices (any ``m >= 1``); batch dimensions broadcast against `A`.

    Returns
    -------
    PBHResult
        Eigenvalues, ``sigma_min([A - lambda_i I, B])``, ``||w_i^H B||`` for unit left
        eigenvectors, the index of the least controllable eigenvalue and (property
        ``least_controllable_eigenvalue``) that eigenvalue.

    Notes
    -----
    Eigenvalues and left eigenvectors come from ``scipy.linalg.eig(left=True)``
    (scipy's batch support), the singular values from stacked ``numpy.linalg.svd``
    calls on the ``(..., n, n + m)`` PBH matrices (one call per eigenvalue index).
    Because the eigenvalue is computed, ``sigma_min`` of an exactly uncontrollable
    semisimple eigenvalue is ``O(eps ||A||)``; for a defective (Jordan-block)
    eigenvalue the eigenvalue error and hence ``sigma_min`` can be as large as
    ``O(eps^(1/k) ||A||)`` for a k x k block.

    Examples
    --------
    Two identical undamped oscillators and a third, stiffer one, all driven by the
    same force: the shared frequency (``+-2j``) cannot be controlled.

    >>> import numpy as np
    >>> import scipy.linalg
    >>> def osc(w2):
    ...     return np.array([[0.0, 1.0], [-w2, 0.0]])
    >>> A = scipy.linalg.block_diag(osc(4.0), osc(4.0), osc(9.0))
    >>> b = np.array([[0.0], [1.0]] * 3)
    >>> res = pbh(A, b)
    >>> complex(np.round(abs(res.least_controllable_eigenvalue.imag), 12))
    (2+0j)
    >>> bool(res.least_sigma_min < 1e-12)
    True
    """
    A, B = _as_system(A, B)
    batch = A.shape[:-2]
    n, m = B.shape[-2:]
    if 0 in batch:
        empty = np.empty(batch + (n,))
        return PBHResult(
            empty.astype(complex), empty, empty.copy(), np.empty(batch, dtype=np.intp)
        )
    lam, vl = scipy.linalg.eig(A, left=True, right=False)
    lam = np.asarray(lam, dtype=complex)
    vl = vl / np.linalg.norm(vl, axis=-2, keepdims=True)
    left_projection = np.linalg.norm(_ct(vl) @ B, axis=-1)

    # one stacked SVD per eigenvalue index keeps memory at O(batch * n * (n + m))
    eye = np.eye(n)
    Bc = B.astype(np.result_type(B.dtype, complex), copy=False)
    sigma_min = np.empty(batch + (n,))
    for i in range(n):
        shifted = A - lam[..., i, None, None] * eye
        M = np.concatenate([shifted, Bc], axis=-1)  # (..., n, n + m)
        sigma_min[..., i] = np.linalg.svd(M, compute_uv=False)[..., -1]
    least = np.argmin(sigma_min, axis=-1)
    return PBHResult(lam, sigma_min, left_projection, least)


# ------------------------------------------------------------------------- Gramian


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
    A, B = _as_system(A, B)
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

    Q = B @ _ct(B)
    AH = _ct(A)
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
    W = _ct(F22) @ F12
    Phi = _ct(F22)  # e^{A tau}
    s = s[..., None, None]
    for j in range(int(np.max(s, initial=0))):
        todo = j < s  # each point doubles exactly s_i times
        W = np.where(todo, W + Phi @ W @ _ct(Phi), W)
        Phi = np.where(todo, Phi @ Phi, Phi)
    return 0.5 * (W + _ct(W))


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
