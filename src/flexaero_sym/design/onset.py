"""Exact onsets along one configuration path: stability, controllability, static deflection.

``measure="stability"``: where the spectral abscissa α(p) = max Re λ crosses zero. A coarse
scan (one stacked batch of ``resolution`` points) brackets every sign change; each bracket
is refined by Newton's method on the real part of the critical eigenvalue with its exact
derivative ∂λ/∂p (eigenvector perturbation of the generated ∂/∂p kernels, or central
differences of the kernels where no such kernel exists), safeguarded by bisection: a
sign-change bracket is kept at every step, and a Newton step that leaves it or does not
halve ``|α|`` is replaced by the bisection point. α is a maximum over eigenvalues and only
piecewise smooth; the bracket makes that harmless.

``measure="deflection"``: the sign change of one angle of the static deflection (default
the first boom, θ_1); refined by Brent's method (derivative-free). A sign change through
a pole (A singular: a divergence) is not a zero of the deflection and is reported apart.

``measure="controllability"``: where the paper's Kalman determinant measure vanishes
(:func:`flexaero_sym.analysis.controllability.log10_degree_of_controllability`). It is an absolute
value: at a symmetric point (identical booms) it goes to zero exactly, elsewhere a complex
pair becomes nearly uncontrollable and the measure dips to a sharp minimum without ever
reaching zero (both Re and Im of wᴴb would have to vanish). Either way there is no sign
change to bracket, so the onsets are the local minima of log10 of the measure that lie at
least ``depth`` decades below the scan's median once refined (each local minimum of the scan
is refined by golden-section search on log10 of the measure, which handles its cusp at a
zero, log ``|p − p₀|``, to any tolerance; SciPy's bounded Brent stops at √ε relative).
At an exact zero the minimum is found to the tolerance; a minimum that stays above zero is
smooth and flat to round-off over a span that limits how well it is defined: about √ε
relative for a broad minimum, far less for the sharp dip of a nearly uncontrollable pair
(at S₂ = 0.3 a parabola through the measure puts it within 1e-11 of the search's answer).

What a scan of n points can miss: two crossings (or a minimum narrower than) closer than
one scan step, and tangencies (α touching 0 without changing sign). The result says the
step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..analysis import controllability as ctr
from ..errors import InvalidInputError
from ..validation import integer
from .evaluation import Evaluator, critical_index, is_real
from .roots import golden_minimum, refine_crossing, scan_points

MEASURES = ("stability", "controllability", "deflection")
#: Onsets are refined to |Δp| ≤ RELATIVE_TOLERANCE · max(|p|, the bracket width · 1e-6).
RELATIVE_TOLERANCE = 1e-10
#: |α| below this fraction of the spectral radius is zero to round-off.
ROUND_OFF = 1e-12
#: A minimum of log10 of the Kalman measure below this is zero to round-off (uncontrollable).
EXACT_ZERO_LOG10 = -14.0


@dataclass(frozen=True)
class Onset:
    """One crossing: where it is, what kind, the eigenvalue that decides it.

    Attributes
    ----------
    value : float
        The parameter value, configuration units.
    kind : str
        ``"divergence"`` (a real eigenvalue through 0), ``"flutter"`` (a complex pair through
        the imaginary axis), ``"uncontrollable"`` (a minimum of the Kalman measure) or
        ``"sign_change"`` (the static deflection).
    eigenvalue : complex
        Stability: the critical eigenvalue; controllability: the least controllable one (PBH);
        deflection: the critical eigenvalue at that point.
    frequency_hz : float
        ``|Im λ| / 2π``.
    measure_value : float
        α (1/s), log10 of the measure, or the deflection (deg) at ``value``.
    step : float
        The last correction ``|Δp|`` (or the final bracket width).
    iterations : int
        Refinement iterations.
    """

    value: float
    kind: str
    eigenvalue: complex
    frequency_hz: float
    measure_value: float
    step: float
    iterations: int

    def to_json(self) -> dict:
        """``value``, ``kind``, ``eigenvalue`` [re, im]: the CLI's onset object."""
        return {"value": float(self.value), "kind": self.kind,
                "eigenvalue": [float(self.eigenvalue.real), float(self.eigenvalue.imag)]}


@dataclass(frozen=True)
class OnsetResult:
    """Every onset of a measure in a bracket, with the cost and what the scan can miss.

    Attributes
    ----------
    param, measure : str
    bracket : tuple of float
    onsets : list of Onset
        In increasing ``value``.
    evaluations : int
        Model evaluations (linearization + eigen-solve of one point each).
    scan : ndarray
        The scan's points; ``scan_step`` its largest spacing (crossings closer than it may
        be missed, and tangencies are).
    derivative : str
        ``"exact"``, ``"finite_difference"`` or ``"none"`` (Brent's method).
    notes : list of str
        Poles of the deflection, edge-on scan points left out, tolerances not reached.
    """

    param: str
    measure: str
    bracket: tuple
    onsets: list
    evaluations: int
    scan: np.ndarray
    derivative: str
    notes: list = field(default_factory=list)

    @property
    def scan_step(self) -> float:
        return float(np.max(np.diff(self.scan)))

    def to_json(self) -> dict:
        """``param``, ``measure``, ``onsets``, ``evaluations``: the keys of ``flexaero onset --json``."""
        return {"param": self.param, "measure": self.measure, "onsets": [o.to_json() for o in self.onsets],
                "evaluations": int(self.evaluations)}

    def summary(self) -> str:
        """A few lines for people: the onsets, the cost, what the scan could miss."""
        lines = [f"{self.measure} onsets of {self.param} in [{self.bracket[0]:g}, {self.bracket[1]:g}]:"]
        lines += [f"  {o.value:.12g}  {o.kind}  λ = {o.eigenvalue.real:.6g} {o.eigenvalue.imag:+.6g}j "
                  f"({o.frequency_hz:.4g} Hz), |Δp| = {o.step:.2g}" for o in self.onsets] or ["  none"]
        lines.append(f"{self.evaluations} evaluations ({len(self.scan)}-point scan, step ≤ {self.scan_step:.3g}: "
                     f"crossings closer than that and tangencies can be missed; derivative: {self.derivative})")
        return "\n".join(lines + self.notes)


def onset(cfg, path: str, bracket, measure: str = "stability", *, resolution: int = 64, scale: str | None = None,
          angle: int = 1, depth: float = 3.0, backend: str | None = None) -> OnsetResult:
    """Every onset of a measure along one configuration path inside a bracket.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration (planar or spatial; no array values; a pass: ``cfg.at_time(t, frozen=True)``).
    path : str
        The configuration path varied (e.g. ``"body.area"``, ``"pair.neutral_angle"``).
    bracket : tuple of float
        ``(lo, hi)``, configuration units.
    measure : {"stability", "controllability", "deflection"}
        Zero of the spectral abscissa, minimum of the Kalman measure, or sign change of the
        static deflection (see the module notes).
    resolution : int
        Points of the coarse scan (one stacked batch).
    scale : {"linear", "log"}, optional
        Spacing of the scan (default: log for 0 < lo, hi/lo ≥ 100).
    angle : int
        ``measure="deflection"``: index of the angle (0 hub, 1 first boom, ...).
    depth : float
        ``measure="controllability"``: decades below the scan's median a refined minimum must reach.
    backend : {"c", "numpy"}, optional
        Kernel backend.

    Returns
    -------
    OnsetResult

    Raises
    ------
    InvalidInputError
        For an empty bracket, an unknown measure or a bad resolution.

    Examples
    --------
    The buckling-like onset of the ±165° pair (the paper's Fig 7):

    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom").with_values({"pair.neutral_angle": 165.0})
    >>> result = fx.onset(cfg, "body.area", (10.0, 300.0), resolution=16)
    >>> [o.kind for o in result.onsets]
    ['divergence']
    """
    if measure not in MEASURES:
        raise InvalidInputError(f"measure must be one of {', '.join(MEASURES)}, got {measure!r}")
    lo, hi = (float(v) for v in bracket)
    if not lo < hi:
        raise InvalidInputError(f"bracket must have lo < hi, got ({lo:g}, {hi:g})")
    resolution = integer(resolution, "resolution", minimum=2)
    scan = scan_points(lo, hi, resolution, scale)
    ev = Evaluator(cfg, [path], backend, widths=[hi - lo])
    run = {"stability": _stability, "deflection": _deflection, "controllability": _controllability}[measure]
    onsets, derivative, notes = run(ev, scan, angle=angle, depth=depth)
    return OnsetResult(path, measure, (lo, hi), sorted(onsets, key=lambda o: o.value), ev.evaluations, scan,
                       derivative, notes)


def _tolerance(x: float, width: float) -> float:
    return RELATIVE_TOLERANCE * max(abs(x), 1e-6 * width)


def _brackets(scan, values, notes):
    """Adjacent scan points with a sign change; NaN (edge-on) points noted and skipped."""
    bad = np.isnan(values)
    if bad.any():
        notes.append(f"{int(bad.sum())} scan points are edge-on (not linearized): {scan[bad].tolist()}")
    s = np.sign(values)
    return [i for i in range(len(scan) - 1) if s[i] * s[i + 1] < 0]


def _stability(ev, scan, **_):
    notes = []
    alpha, critical, radius = ev.scan(scan[:, None])
    onsets = []
    width = scan[-1] - scan[0]
    for i in _brackets(scan, alpha, notes):
        # Newton on the crossing function of the kind seen at the unstable end (a divergence's
        # is smooth where α has a square-root branch: Critical.crossing_function); α itself
        # if that does not bracket or does not converge to α = 0.
        unstable = i if alpha[i] > 0 else i + 1
        kind = "divergence" if is_real(critical[unstable], radius[unstable]) else "flutter"
        found = None
        for attempt in dict.fromkeys((kind, "flutter")):
            def fun(x, attempt=attempt):
                c = ev.critical([x])
                value, gradient = c.crossing_function(attempt)
                return value, gradient[0].real, c

            ends = [fun(scan[i])[0], fun(scan[i + 1])[0]] if attempt != "flutter" else alpha[i:i + 2]
            if not ends[0] * ends[1] < 0:
                continue
            # the end nearer zero: 1e-10 of it is at most 1e-10 of the onset's |p|
            tolerance = _tolerance(min(abs(scan[i]), abs(scan[i + 1])), width)
            x, crit, step, iterations = refine_crossing(fun, scan[i], scan[i + 1], ends[0], ends[1], tolerance)
            if abs(crit.eigenvalue.real) <= ROUND_OFF * crit.scale or step <= _tolerance(x, width):
                found = (x, crit, step, iterations)
                break
        if found is None:
            notes.append(f"no onset converged in [{scan[i]:.10g}, {scan[i + 1]:.10g}]")
            continue
        x, crit, step, iterations = found
        if step > _tolerance(x, width):
            notes.append(f"onset near {x:.12g}: |Δp| = {step:.2g} (the eigenvalue's round-off limits it)")
        onsets.append(Onset(x, crit.kind, crit.eigenvalue, abs(crit.eigenvalue.imag) / (2 * np.pi),
                            crit.eigenvalue.real, step, iterations))
    return onsets, ev.derivative, notes


def _deflection(ev, scan, angle=1, **_):
    from scipy.optimize import brentq
    n_q = ev.model.n_q
    if not 0 <= angle < n_q:
        raise InvalidInputError(f"angle must be in 0..{n_q - 1} (0 hub, 1.. booms), got {angle}")
    notes = []

    def deflection(values):
        lin, ok = ev.linear(np.atleast_2d(values))
        out = np.full(len(ok), np.nan)
        out[ok] = lin.static_deflection(degrees=True)[:, angle]
        return out

    values = deflection(scan[:, None])
    onsets = []
    for i in _brackets(scan, values, notes):
        iterations = [0]

        def scalar(x):
            iterations[0] += 1
            return float(deflection([[x]])[0])

        tol = _tolerance(scan[i], scan[-1] - scan[0])
        x = brentq(scalar, scan[i], scan[i + 1], xtol=tol, rtol=4 * np.finfo(float).eps)
        at = scalar(x)
        if abs(at) > 1e-6 * max(abs(values[i]), abs(values[i + 1])):  # through infinity: A singular there
            notes.append(f"the deflection changes sign through a pole near {x:.10g} (a divergence, A singular)")
            continue
        lam = ev.spectra([[x]])[0]
        crit = complex(lam[critical_index(lam, ev.neutral)])
        onsets.append(Onset(x, "sign_change", crit, abs(crit.imag) / (2 * np.pi), at, tol, iterations[0]))
    return onsets, "none", notes


def _controllability(ev, scan, depth=3.0, **_):
    notes = []

    def measure(values):
        lin, ok = ev.linear(np.atleast_2d(values))
        out = np.full(len(ok), np.nan)
        out[ok] = ctr.log10_degree_of_controllability(lin.A, lin.B)
        return out

    values = measure(scan[:, None])
    _brackets(scan, values, notes)  # notes edge-on points
    finite = values[np.isfinite(values)]
    floor = np.median(finite) - depth if finite.size else -np.inf
    onsets = []
    # Every local minimum of the scan is refined: the dip of |det| at a zero is a cusp
    # (log|p − p₀|) narrower than a scan step, so the scan value says little about its depth.
    for i in range(1, len(scan) - 1):
        if not (values[i] <= values[i - 1] and values[i] <= values[i + 1]):
            continue
        if np.isneginf(values[i]):  # exactly uncontrollable at a scan point
            x, at, iterations = scan[i], values[i], 0
        else:
            tol = _tolerance(scan[i], scan[-1] - scan[0])
            x, at, iterations = golden_minimum(lambda x: float(measure([[x]])[0]), scan[i - 1], scan[i + 1], tol)
        if not at < floor:
            continue
        if at > EXACT_ZERO_LOG10:
            notes.append(f"minimum at {x:.10g} (log10 measure {at:.3g}) is not zero to round-off: a smooth "
                         "minimum, located to the tolerance unless flat to round-off over a wider span "
                         "(up to about 1e-8 relative for a broad one)")
        lin, _ = ev.linear([[x]])
        pbh = ctr.pbh(lin.A, lin.B)
        lam = complex(np.asarray(pbh.least_controllable_eigenvalue).ravel()[0])
        if lam.imag < 0:
            lam = lam.conjugate()
        onsets.append(Onset(x, "uncontrollable", lam, abs(lam.imag) / (2 * np.pi), at,
                            RELATIVE_TOLERANCE * max(abs(x), 1.0), iterations))
    notes.append(f"minima counted: log10 measure below the scan median − {depth:g} = {floor:.3g}")
    return onsets, "none", notes


__all__ = ["MEASURES", "Onset", "OnsetResult", "onset"]
