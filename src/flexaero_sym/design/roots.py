"""One-dimensional root and minimum finding of the design routines (no model inside).

:func:`refine_crossing`: Newton's method on a sign change, safeguarded by bisection (a
sign-change bracket is kept at every step). :func:`golden_minimum`: golden-section search,
to any tolerance (SciPy's bounded Brent stops at √ε relative). :func:`scan_points`: the
coarse scan of a bracket.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError

#: Iterations of the refinements before they give up (a safeguard).
MAX_ITERATIONS = 100


def scan_points(lo: float, hi: float, resolution: int, scale: str | None) -> np.ndarray:
    """The coarse scan of a bracket: linear, or logarithmic (``scale="log"``; default for
    0 < lo and hi/lo ≥ 100).

    Parameters
    ----------
    lo, hi : float
        The bracket.
    resolution : int
        Number of points (≥ 2).
    scale : {"linear", "log"} or None
        Spacing (None: chosen as above).
    """
    if scale is None:
        scale = "log" if lo > 0 and hi / lo >= 100 else "linear"
    if scale not in ("linear", "log"):
        raise InvalidInputError(f"scale must be 'linear' or 'log', got {scale!r}")
    if scale == "log":
        if lo <= 0:
            raise InvalidInputError(f"scale='log' needs a positive bracket, got lo = {lo:g}")
        return np.geomspace(lo, hi, resolution)
    return np.linspace(lo, hi, resolution)


def refine_crossing(fun, a: float, b: float, fa: float, fb: float, tolerance: float):
    """Newton's method on a sign change of ``fun`` in [a, b], safeguarded by bisection.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (f, df/dx, payload)``.
    a, b : float
        Bracket with ``fa * fb < 0``.
    fa, fb : float
        ``fun`` at ``a`` and ``b``.
    tolerance : float
        Absolute tolerance on the last correction ``|Δx|`` (or on the bracket width).

    Returns
    -------
    x, payload, step, iterations
        The root, ``fun``'s payload there, an error bound (the last Newton correction, which
        converges quadratically, or the width of the final bracket, whose end nearer zero
        ``x`` is), the calls of ``fun``.

    Notes
    -----
    The iteration stops on a Newton correction below ``tolerance`` (its result is evaluated
    once more, so the payload belongs to the returned point) or on a bracket narrower than
    ``tolerance``. A converged Newton point that rounds onto the end of the bracket it has
    just moved (its correction below one ulp) is converged, not a reason to bisect: bisecting
    from there walks back from the far end and stops wherever the bracket happens to be.
    """
    if not fa * fb < 0:
        raise InvalidInputError(f"no sign change in [{a:g}, {b:g}] ({fa:g}, {fb:g})")
    # Start from the regula falsi point: one interpolation from the scan's values.
    x = a - fa * (b - a) / (fb - fa)
    previous = abs(fa) if abs(fa) < abs(fb) else abs(fb)
    pa = pb = None  # fun's payloads at a and b, once evaluated there
    for iteration in range(1, MAX_ITERATIONS + 1):
        f, df, payload = fun(x)
        if f == 0:
            return x, payload, 0.0, iteration
        if np.sign(f) == np.sign(fa):
            a, fa, pa = x, f, payload
        else:
            b, fb, pb = x, f, payload
        newton = x - f / df if df != 0 and np.isfinite(df) else np.nan
        # A Newton step is trusted where |f| has at least halved and it stays in the bracket
        # (to the tolerance): that rules out the tiny steps of a steep branch far from a root.
        trusted = abs(f) <= 0.5 * previous and min(a, b) - tolerance <= newton <= max(a, b) + tolerance
        if trusted and abs(newton - x) <= tolerance:
            step = abs(newton - x)
            x_next = min(max(newton, min(a, b)), max(a, b))
            if x_next == x:
                return x, payload, step, iteration
            return x_next, fun(x_next)[2], step, iteration + 1
        if abs(b - a) <= tolerance:
            # the end of the final bracket nearer zero (where a function is not smooth across
            # the root, e.g. a square-root branch, the two ends differ much)
            ends = [(abs(fv), xv, pv) for fv, xv, pv in ((fa, a, pa), (fb, b, pb)) if pv is not None]
            _, x, payload = min(ends, key=lambda end: end[0])
            return x, payload, abs(b - a), iteration
        x = newton if trusted and min(a, b) < newton < max(a, b) else 0.5 * (a + b)
        previous = abs(f)
    return x, payload, abs(b - a), MAX_ITERATIONS


def golden_minimum(fun, a: float, b: float, tolerance: float):
    """Golden-section search for a minimum of ``fun`` in [a, b] to a bracket of ``tolerance``.

    Parameters
    ----------
    fun : callable
        Scalar function of one float.
    a, b : float
        The bracket.
    tolerance : float
        Final bracket width.

    Returns
    -------
    x, fun(x), calls

    Examples
    --------
    >>> x, value, calls = golden_minimum(lambda x: abs(x - 0.3), 0.0, 1.0, 1e-10)
    >>> round(float(x), 9)
    0.3
    """
    ratio = (np.sqrt(5.0) - 1) / 2
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = fun(c), fun(d)
    calls = 2
    while abs(b - a) > tolerance and calls < 4 * MAX_ITERATIONS:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = fun(c)
        else:
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = fun(d)
        calls += 1
    return (c, fc, calls) if fc <= fd else (d, fd, calls)


__all__ = ["MAX_ITERATIONS", "golden_minimum", "refine_crossing", "scan_points"]
