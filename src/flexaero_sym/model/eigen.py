"""Eigenvalues of stacks of small real matrices: the generated batched C solver, LAPACK where it flags a point.

The generator emits one C unit per matrix size n (``derive/eigen.py``,
``generated/eigensolvers/eigen_n{n}.c``): balancing, Householder reduction to Hessenberg
form and Francis double-shift QR specialised to that n, with checks that flag a point whose
answer may be poor (non-finite input or output, no convergence, eigenvalues so close that
they are ill-conditioned or that their sorted order is a matter of round-off). Flagged
points are recomputed by LAPACK (``numpy.linalg.eigvals``) and counted
(docs/theory/eigensolver.md). A size that was not shipped is generated into the user cache
on first use, as a model is; without Jinja2 (or with generation turned off) that size is
solved by LAPACK throughout.

The C call releases the GIL (ctypes), so the sweep's threads evaluate chunks in parallel.
"""

from __future__ import annotations

import ctypes
import json
import os
import sys
import threading
from functools import cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import GenerationUnavailableError, InvalidInputError
from .cache import cache_dir, shipped_models_dir
from .generation import NO_GENERATE_VARIABLE, generator
from .kernels import C_FLAGS, compile_c, default_backend

__all__ = ["EIGEN_BACKENDS", "FLAGS", "AbscissaResult", "EigenResult", "batched_eigvals",
           "batched_spectral_abscissa", "generated_eigvals", "lapack_eigvals", "solver_available", "solver_lanes"]

#: ``"c"``: the generated solver (LAPACK for the points it flags); ``"numpy"``: LAPACK for all.
EIGEN_BACKENDS = ("c", "numpy")
#: Why the solver flags a point (bits of the flags; the same in every size's manifest).
FLAGS = {"NOT_FINITE": 1, "NO_CONVERGENCE": 2, "CONDITIONING": 4, "ORDER": 8, "TRACE": 16}
_FOLDER = "eigensolvers"
_LOCK = threading.Lock()


class EigenResult(NamedTuple):
    """What :func:`batched_eigvals` returns: ``eig, n_fallback = batched_eigvals(A)``."""

    eigenvalues: np.ndarray  #: complex128, shape (..., n), sorted by real then imaginary part
    n_fallback: int  #: matrices LAPACK answered (flagged by the solver, or no solver for n)


class AbscissaResult(NamedTuple):
    """What :func:`batched_spectral_abscissa` returns."""

    max_real: np.ndarray  #: float64, shape (...): the largest real part of each matrix's eigenvalues
    eigenvalue: np.ndarray  #: complex128, shape (...): an eigenvalue with that real part (the last in the sort)
    n_fallback: int  #: matrices LAPACK answered (flagged by the solver, or no solver for n)


def lapack_eigvals(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of the stacked matrices by LAPACK (``numpy.linalg.eigvals``), sorted.

    Sorted as the sweep sorts them: by real part, then imaginary part (numpy's complex order).

    Parameters
    ----------
    A : ndarray, shape (..., n, n)
        Real square matrices.

    Returns
    -------
    ndarray, shape (..., n), complex128
        NaN for a matrix with a non-finite entry or on which LAPACK does not converge.

    Examples
    --------
    >>> import numpy as np
    >>> np.round(lapack_eigvals(np.array([[0.0, 1.0], [-4.0, 0.0]])), 12).tolist()
    [-2j, 2j]
    """
    A = np.asarray(A)
    try:
        eig = np.linalg.eigvals(A).astype(np.complex128, copy=False)
    except np.linalg.LinAlgError:  # a non-finite entry or no convergence somewhere: point by point
        flat = A.reshape((-1,) + A.shape[-2:])
        eig = np.full(flat.shape[:-1], np.nan, dtype=np.complex128)
        for k, matrix in enumerate(flat):
            if np.isfinite(matrix).all():
                try:
                    eig[k] = np.linalg.eigvals(matrix)
                except np.linalg.LinAlgError:
                    pass  # stays NaN
        eig = eig.reshape(A.shape[:-1])
    eig.sort(axis=-1)
    return eig


def _manifest(n: int) -> Path | None:
    """Size n's manifest: shipped, else in the user cache, else generated there (or None)."""
    for folder in (shipped_models_dir() / _FOLDER, cache_dir() / _FOLDER):
        path = folder / f"eigen_n{n}.json"
        if path.is_file():
            return path
    if os.environ.get(NO_GENERATE_VARIABLE, "") not in ("", "0"):
        return None
    try:
        eigen = generator("eigen")
    except GenerationUnavailableError:
        return None
    print(f"flexaero-sym: no eigen-solver for {n} x {n} matrices was shipped; generating it into "
          f"{cache_dir() / _FOLDER} (once; {NO_GENERATE_VARIABLE}=1 turns this off)", file=sys.stderr)
    return eigen.generate(n, cache_dir() / _FOLDER)


def _c_function(library, symbol: str, takes_lanes: bool = False):
    function = getattr(library, symbol)
    function.restype = ctypes.c_long
    function.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p] + [ctypes.c_int] * takes_lanes
    return function


@cache
def _kernel(n: int):
    """Size n's ctypes functions ``{"eigvals": f, "abscissa": f or None, "eigvals_lanes": f or
    None}`` and the lanes ``eigvals`` uses here (``"lanes"``), or None where they cannot be had
    (LAPACK then). A solver generated into the cache by an older version may lack the later
    entries (it has two lanes): :func:`batched_spectral_abscissa` then takes the full solver's
    last, and :func:`generated_eigvals` cannot choose the lanes."""
    manifest_path = _manifest(n)
    if manifest_path is None:
        return None
    manifest = json.loads(manifest_path.read_text())
    library = ctypes.CDLL(str(compile_c(manifest_path.parent / manifest["c_source"], C_FLAGS)))
    abscissa, lanes, width = (manifest.get(key) for key in ("c_symbol_abscissa", "c_symbol_lanes", "c_symbol_width"))
    if width:
        width = getattr(library, width)
        width.restype, width.argtypes = ctypes.c_int, []
    return {"eigvals": _c_function(library, manifest["c_symbol"]),
            "abscissa": _c_function(library, abscissa) if abscissa else None,
            "eigvals_lanes": _c_function(library, lanes, takes_lanes=True) if lanes else None,
            "lanes": width() if width else 2}


def _solver(n: int):
    with _LOCK:  # one generation and compilation per size, whichever thread asks first
        return _kernel(n)


def solver_available(n: int) -> bool:
    """Whether the generated solver for ``n x n`` matrices can be used here (shipped, cached or
    generated now, and compiled).

    Parameters
    ----------
    n : int
        Matrix size.

    Examples
    --------
    >>> solver_available(6)
    True
    """
    return _solver(int(n)) is not None


def solver_lanes(n: int) -> int | None:
    """How many points the ``n x n`` solver takes at once on this CPU (the lanes of one SIMD
    vector: 4 with AVX2, else 2), or None where it cannot be used (as :func:`solver_available`).

    Parameters
    ----------
    n : int
        Matrix size.

    Examples
    --------
    >>> solver_lanes(6) in (2, 4)
    True
    """
    kernels = _solver(int(n))
    return None if kernels is None else kernels["lanes"]


def _checked(A) -> np.ndarray:
    A = np.asarray(A)
    if A.ndim < 2 or A.shape[-1] != A.shape[-2] or A.shape[-1] == 0:
        raise InvalidInputError(f"A must be a stack of square matrices, shape (..., n, n), got shape {A.shape}")
    if not (np.issubdtype(A.dtype, np.floating) or np.issubdtype(A.dtype, np.integer)):
        raise InvalidInputError(f"A must be real (float64), got dtype {A.dtype}")
    return A


def _eigen_backend(backend: str | None) -> str:
    backend = default_backend() if backend is None else backend
    if backend not in EIGEN_BACKENDS:
        raise InvalidInputError(f"backend must be one of {EIGEN_BACKENDS}, got {backend!r}")
    return backend


def batched_eigvals(A, backend: str | None = None, out: np.ndarray | None = None) -> EigenResult:
    """Eigenvalues of a stack of real square matrices, sorted by real then imaginary part.

    With the C backend every matrix goes through the generated solver of its size; the
    points it flags (non-finite entries, no convergence, ill-conditioned or order-ambiguous
    eigenvalues: docs/theory/eigensolver.md) are recomputed by LAPACK and counted. Where
    the solver agrees it matches LAPACK to ~1e-13 of the spectral radius.

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        Real matrices (for example ``LinearModel.A``).
    backend : {"c", "numpy"}, optional
        ``"c"``: the generated solver; ``"numpy"``: LAPACK for every point. Default: the
        models' default backend (:func:`flexaero_sym.model.kernels.default_backend`).
    out : ndarray, shape (..., n), complex128, C-contiguous, optional
        Where to write the eigenvalues (a sweep passes the rows of its result, so that
        nothing is copied afterwards); returned as ``eigenvalues``.

    Returns
    -------
    EigenResult
        ``(eigenvalues, n_fallback)``: complex128 of shape (..., n), sorted as the sweep
        sorts them, and the number of matrices LAPACK answered because the solver flagged
        them or had no kernel for this size (0 with the NumPy backend).

    Raises
    ------
    InvalidInputError
        When ``A`` is not a stack of real square matrices, ``backend`` is unknown or ``out``
        is not a C-contiguous complex128 array of shape ``A.shape[:-1]``.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[[0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0],
    ...                [-24.0, -50.0, -35.0, -10.0]]])  # (s + 1)(s + 2)(s + 3)(s + 4)
    >>> eig, n_fallback = batched_eigvals(A, backend="c")
    >>> np.round(eig.real, 10).tolist(), n_fallback
    ([[-4.0, -3.0, -2.0, -1.0]], 0)
    """
    A, backend = _checked(A), _eigen_backend(backend)
    _check_out(out, A.shape[:-1])
    solved = generated_eigvals(A, out) if backend == "c" else None
    if solved is None:  # the NumPy backend, or no solver of this size here
        eig = lapack_eigvals(A)
        if out is not None:
            out[...] = eig
            eig = out
        return EigenResult(eig, 0 if backend == "numpy" else int(np.prod(A.shape[:-2])))
    eig, flags = solved
    n = A.shape[-1]
    flat = eig.reshape((-1, n))
    flagged = np.flatnonzero(flags)
    if flagged.size:
        flat[flagged] = lapack_eigvals(A.reshape((-1, n, n))[flagged])
    return EigenResult(eig, flagged.size)


def _check_out(out, shape) -> None:
    if out is not None and not (isinstance(out, np.ndarray) and out.shape == tuple(shape)
                                and out.dtype == np.complex128 and out.flags.c_contiguous):
        got = f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray) else type(out).__name__
        raise InvalidInputError(f"out must be a C-contiguous complex128 array of shape {tuple(shape)}, got {got}")


def generated_eigvals(A, out: np.ndarray | None = None, lanes: int | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """The generated solver alone: eigenvalues, NaN where it flags a point, and the flags.

    :func:`batched_eigvals` recomputes the flagged points with LAPACK; this is the solver
    without that step (for tests and benchmarks).

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        Real matrices.
    out : ndarray, shape (..., n), complex128, C-contiguous, optional
        Where the solver writes the eigenvalues (returned); as for :func:`batched_eigvals`.
    lanes : {None, 2, 4}, optional
        How many points the solver takes at once, in the lanes of one SIMD vector: 2 (SSE2,
        every x86-64) or 4 (AVX2). Default: the most this CPU runs, as
        :func:`batched_eigvals` does. The answer is the same, bit for bit.

    Returns
    -------
    (ndarray, ndarray) or None
        Eigenvalues (complex128, shape (..., n), sorted by real then imaginary part; NaN at
        flagged points) and the flags (uint8, shape (...): 0, or the sum of the reasons in
        :data:`FLAGS`); ``None`` where no solver of size n can be had (not shipped, and
        generation unavailable or turned off).

    Raises
    ------
    InvalidInputError
        When ``A`` is not a stack of real square matrices, ``out`` is not as described, or
        ``lanes`` is not a number of lanes this CPU (or this size's solver) runs.

    Examples
    --------
    >>> import numpy as np
    >>> eig, flags = generated_eigvals(np.diag([3.0, 1.0, 2.0, 4.0])[None])
    >>> eig.real.tolist(), flags.tolist()
    ([[1.0, 2.0, 3.0, 4.0]], [0])
    >>> generated_eigvals(np.diag([3.0, 1.0, 2.0, 4.0])[None], lanes=2)[0].real.tolist()
    [[1.0, 2.0, 3.0, 4.0]]
    >>> generated_eigvals(np.full((1, 4, 4), np.nan))[1].tolist() == [FLAGS["NOT_FINITE"]]
    True
    """
    A = _checked(A)
    batch, n = A.shape[:-2], A.shape[-1]
    _check_out(out, A.shape[:-1])
    kernels = _solver(n)
    if kernels is None:
        return None
    if lanes is not None and not (isinstance(lanes, (int, np.integer)) and not isinstance(lanes, bool)
                                  and kernels["eigvals_lanes"] is not None and lanes in (2, kernels["lanes"])):
        raise InvalidInputError(f"lanes must be None or a number of lanes the {n} x {n} solver runs on this CPU "
                                f"(2, up to {kernels['lanes']} here), got {lanes!r}")
    flat = np.ascontiguousarray(A.reshape((-1, n, n)), dtype=np.float64)
    eig = np.empty(batch + (n,), dtype=np.complex128) if out is None else out
    flags = np.empty(flat.shape[0], dtype=np.uint8)
    arguments = (flat.shape[0], flat.ctypes.data, eig.ctypes.data, flags.ctypes.data)
    if lanes is None:
        kernels["eigvals"](*arguments)
    else:
        kernels["eigvals_lanes"](*arguments, int(lanes))
    return eig, flags.reshape(batch)


def batched_spectral_abscissa(A, backend: str | None = None) -> AbscissaResult:
    """Stability only: the largest real part of each matrix's eigenvalues, and that eigenvalue.

    The same solve, checks and LAPACK fallback as :func:`batched_eigvals` (so the same
    points fall back, and the answer is ``batched_eigvals(A).eigenvalues[..., -1]``), without
    storing and returning every eigenvalue. Of the eigenvalues with the largest real part it
    returns the last in the sort, the one of largest imaginary part (of a complex pair, the
    one with positive imaginary part).

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        Real matrices (for example ``LinearModel.A``).
    backend : {"c", "numpy"}, optional
        ``"c"``: the generated solver; ``"numpy"``: LAPACK for every point. Default: the
        models' default backend (:func:`flexaero_sym.model.kernels.default_backend`).

    Returns
    -------
    AbscissaResult
        ``(max_real, eigenvalue, n_fallback)``: float64 and complex128 arrays of shape
        (...), and the number of matrices LAPACK answered (0 with the NumPy backend). NaN
        for a matrix with a non-finite entry.

    Raises
    ------
    InvalidInputError
        When ``A`` is not a stack of real square matrices or ``backend`` is unknown.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.array([[[-1.0, 2.0, 0.0, 0.0], [-2.0, -1.0, 0.0, 0.0],
    ...                [0.0, 0.0, -3.0, 0.0], [0.0, 0.0, 0.0, -4.0]]])  # -1 +- 2i, -3, -4
    >>> res = batched_spectral_abscissa(A, backend="c")
    >>> res.max_real.round(12).tolist(), res.eigenvalue.round(12).tolist(), res.n_fallback
    ([-1.0], [(-1+2j)], 0)
    """
    A, backend = _checked(A), _eigen_backend(backend)
    n = A.shape[-1]
    kernels = _solver(n) if backend == "c" else None
    if kernels is None or kernels["abscissa"] is None:
        eig, n_fallback = batched_eigvals(A, backend)
        last = eig[..., -1]
        return AbscissaResult(last.real.copy(), last, n_fallback)
    flat = np.ascontiguousarray(A.reshape((-1, n, n)), dtype=np.float64)
    last = np.empty(flat.shape[0], dtype=np.complex128)
    flags = np.empty(flat.shape[0], dtype=np.uint8)
    kernels["abscissa"](flat.shape[0], flat.ctypes.data, last.ctypes.data, flags.ctypes.data)
    flagged = np.flatnonzero(flags)
    if flagged.size:
        last[flagged] = lapack_eigvals(flat[flagged])[:, -1]
    last = last.reshape(A.shape[:-2])
    return AbscissaResult(last.real.copy(), last, flagged.size)
