"""Controllability measures for linear systems ``x' = A x + B u`` (docs/theory/model.md §4).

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

from ..errors import InvalidInputError
# The Gramian measures are part of this module's API (fx.controllability.gramian_measures).
from .gramian import GramianMeasures, default_horizon, finite_horizon_gramian, gramian_measures
from .linear_systems import as_system, ct, krylov_subdiagonals, log_krylov_norms, norm, pow2_exponent, scale_pow2, single_input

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
    A, B = as_system(A, B)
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
    import scipy.linalg
    A, B = as_system(A, B)
    b = single_input(B, "kalman_log_det")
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
    ea = pow2_exponent(A_bal, (-2, -1))
    eb = pow2_exponent(b_bal, -1)
    As = scale_pow2(np.asarray(A_bal, dtype=A.dtype), -ea[..., None, None])
    bs = scale_pow2(b_bal, -eb[..., None])
    beta, sub = krylov_subdiagonals(As, bs)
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
            s = norm(np.swapaxes(v, -1, -2))[..., None, :]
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
        return _log_doc_multi(*as_system(A, B))
    logdet = kalman_log_det(A, B)
    if normalize == "none":
        return logdet
    A, B = as_system(A, B)
    b = B[..., 0]
    lognorms = log_krylov_norms(A, b)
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
    import scipy.linalg
    A, B = as_system(A, B)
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
                block = block - basis @ (ct(basis) @ block)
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
    import scipy.linalg
    A, B = as_system(A, B)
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
    left_projection = np.linalg.norm(ct(vl) @ B, axis=-1)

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


