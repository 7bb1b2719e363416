"""Design optimization: the most stable configuration in a box, optionally over a pass.

The spectral abscissa α = max Re λ is a maximum over eigenvalues: smooth where one
eigenvalue (pair) is critical, with a kink where two are. It is minimised through its
epigraph — minimise ``s`` subject to ``s ≥ Re λ_(i)(v, t)`` for the ``rightmost`` largest
real parts ``λ_(1) ≥ λ_(2) ≥ …`` (one member per conjugate pair) at every frozen time
``t`` — by SciPy's SLSQP. Each constraint is an order statistic of the real parts, so it is
continuous and piecewise smooth, and where two modes compete SLSQP sees both with their
own gradients (the gradient of ``max`` alone would jump). The gradients are the exact
∂λ/∂p of the generated kernels (finite differences of the kernels where none exists,
e.g. the spatial model). The least damping ratio ``ζ = −Re λ/|λ|`` is maximised the same
way.

The *weighted margin* combines the two margins a GNC requirement states — every mode decays
at least at a rate σ and has at least a damping ratio ζ — into one number to maximise:

    M = w_σ · (−α) + w_ζ · ζ_min,

with ``α`` and ``ζ_min`` each the worst case over the frozen times (the guaranteed decay
rate and the guaranteed damping of the pass, possibly of different modes), ``w_σ`` in
seconds and ``w_ζ`` dimensionless. Its epigraph has one variable per margin,
``s_σ ≥ Re λ_(i)(v, t)`` and ``s_ζ ≥ −ζ_(i)(v, t)``, and minimises ``w_σ s_σ + w_ζ s_ζ``
(non-negative weights make that exact). By default each margin is counted in units of its
value at the start (``w_σ = 1/|α₀|``, ``w_ζ = 1/|ζ₀|``): each contributes ±1 there (M = 2 at a
stable start), and a gain of 1 in M is a gain of the start's whole decay rate or damping. Constraints on the degree of controllability and on the static deflection have no
∂/∂p kernel; their gradients are central differences of the kernels (2d extra stacked
evaluations per time and iterate), which the evaluation count includes.

SLSQP is local: it starts from the given configuration and from ``starts − 1`` Latin
hypercube points of the box; the best feasible end point is the answer, checked on a
local grid of ``3^d`` neighbours (1 % of each box width away).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ..analysis import controllability as ctr
from ..errors import InvalidInputError
from ..validation import integer
from .evaluation import Evaluator, counted

OBJECTIVES = ("spectral_abscissa", "damping_ratio", "weighted_margin")
#: The margins of ``objective="weighted_margin"``: the decay rate −α (1/s; weight in s) and the
#: least damping ratio ζ_min (weight dimensionless).
MARGINS = ("decay_rate", "damping_ratio")
#: What each epigraph term bounds per mode: Re λ, or Re λ/|λ| = −ζ.
_TERMS = {"spectral_abscissa": ("real",), "damping_ratio": ("damping",), "weighted_margin": ("real", "damping")}
#: Constraint quantities: log10 of the degree of controllability (a floor), the largest
#: |static deflection| of the booms in degrees (a maximum).
CONSTRAINTS = {"log10_doc": ">=", "deflection": "<="}
#: A constraint (or a box bound) within this of its limit is active (scaled units).
ACTIVE_TOLERANCE = 1e-6
#: The local grid check's neighbours sit this fraction of each box width away.
CHECK_FRACTION = 0.01


def parse_constraint(text: str) -> tuple[str, float]:
    """``"log10_doc>=-8"`` or ``"deflection<=5"`` → (name, limit).

    Parameters
    ----------
    text : str
        ``NAME>=VALUE`` or ``NAME<=VALUE`` with NAME in ``CONSTRAINTS``.

    Examples
    --------
    >>> parse_constraint("deflection<=5")
    ('deflection', 5.0)
    """
    match = re.fullmatch(r"\s*(\w+)\s*(>=|<=)\s*([-+0-9.eE]+)\s*", str(text))
    if not match or match.group(1) not in CONSTRAINTS or CONSTRAINTS[match.group(1)] != match.group(2):
        raise InvalidInputError(f"constraint {text!r}: expected log10_doc>=VALUE or deflection<=VALUE")
    return match.group(1), float(match.group(3))


@dataclass(frozen=True)
class DesignResult:
    """The optimum of a design search and how it was found.

    Attributes
    ----------
    values : dict
        Path → value at the optimum (configuration units).
    objective : float
        Spectral abscissa (1/s, minimised), least damping ratio or weighted margin
        (maximised) at the optimum: each margin the worst case over ``times``.
    start_objective : float
        The same at the given configuration (clipped into the box).
    evaluations : int
        Model evaluations, the local grid check included.
    converged : bool
        SLSQP reported success for the returned optimum.
    objective_name : str
    active : list of str
        Active constraints and box bounds (``"path=lo"``, ``"log10_doc>=-8"``, ...).
    constraints : dict
        Each constraint's value at the optimum (worst case over ``times``).
    starts : list of dict
        Per start: ``start`` (values), ``end``, ``objective``, ``feasible``, ``converged``, ``iterations``.
    check : dict
        The local grid check: ``neighbours``, ``best_neighbour_objective``, ``optimum_is_best``.
    derivative : str
        ``"exact"`` or ``"finite_difference"`` (the eigenvalue gradients).
    times : list of float or None
    notes : list of str
    weights : dict or None
        ``objective="weighted_margin"``: the weights used (``MARGINS`` → weight; decay rate in s).
    """

    values: dict
    objective: float
    start_objective: float
    evaluations: int
    converged: bool
    objective_name: str
    active: list
    constraints: dict
    starts: list
    check: dict
    derivative: str
    times: list | None = None
    notes: list = field(default_factory=list)
    weights: dict | None = None

    def to_json(self) -> dict:
        """``values``, ``objective``, ``start_objective``, ``evaluations``, ``converged``: ``flexaero optimize --json``."""
        return {"values": {k: float(v) for k, v in self.values.items()}, "objective": float(self.objective),
                "start_objective": float(self.start_objective), "evaluations": int(self.evaluations),
                "converged": bool(self.converged)}

    def summary(self) -> str:
        """A few lines for people."""
        lines = [f"{self.objective_name}: {self.start_objective:.6g} at the start → {self.objective:.6g}"]
        lines += [f"  {k} = {v:.10g}" for k, v in self.values.items()]
        lines.append(f"active: {', '.join(self.active) or 'none'}; constraints: {self.constraints}")
        lines.append(f"{self.evaluations} evaluations, {len(self.starts)} starts, converged: {self.converged}, "
                     f"gradients: {self.derivative}")
        lines.append(f"local grid check ({self.check['neighbours']} neighbours): "
                     f"{'no neighbour is better' if self.check['optimum_is_best'] else 'a neighbour is better'}")
        return "\n".join(lines + self.notes)


class _Problem:
    """The epigraph problem in scaled variables z ∈ [0, 1]^d (and one epigraph variable per term).

    ``terms`` are the bounded quantities (``"real"``: Re λ; ``"damping"``: Re λ/|λ| = −ζ) and
    ``weights`` theirs: the problem minimises ``Σ_k weights[k] · max_(t, i) q_k``.
    """

    def __init__(self, evaluators, lo, hi, terms, weights, constraints, rightmost):
        self.evaluators, self.lo, self.hi = evaluators, lo, hi
        self.terms, self.weights = tuple(terms), np.asarray(weights, dtype=float)
        self.constraints, self.rightmost = constraints, rightmost
        self._cache = {}
        self.units = np.ones(len(self.terms))  # the epigraph variables' units (set from the start)

    def values(self, z):
        return self.lo + np.asarray(z) * (self.hi - self.lo)

    def modes(self, z):
        """Per time and term: the mode quantities to bound (order statistics) and their z-gradients."""
        key = ("modes",) + tuple(np.round(z, 15))
        if key not in self._cache:
            out = []
            for ev in self.evaluators:
                lam, grad = ev.sensitivities(self.values(z))
                grad = grad * (self.hi - self.lo)
                keep = (lam.imag >= 0) & counted(lam, ev.neutral)
                lam, grad = lam[keep], grad[keep]
                per_term = []
                for term in self.terms:
                    if term == "real":
                        q, dq = lam.real, grad.real
                    else:  # −ζ = Re λ / |λ|
                        r = np.abs(lam)
                        dr = (lam.conj()[:, None] * grad).real / r[:, None]
                        q = lam.real / r
                        dq = (grad.real * r[:, None] - lam.real[:, None] * dr) / r[:, None] ** 2
                    # A fixed count per time (SLSQP wants a constant number of constraints): at
                    # least half the spectrum has Im ≥ 0, whatever pairs turn real.
                    order = np.argsort(-q)[:min(self.rightmost, ev.model.n_q - ev.neutral)]
                    per_term.append((q[order], dq[order]))
                out.append(per_term)
            self._cache[key] = out
        return self._cache[key]

    def term_worst(self, z) -> np.ndarray:
        """Per term: the max over times of its bounded quantity (α, −ζ_min)."""
        return np.array([max(float(per_term[k][0][0]) for per_term in self.modes(z)) for k in range(len(self.terms))])

    def worst(self, z) -> float:
        """The minimised objective: Σ weights · term_worst."""
        return float(self.weights @ self.term_worst(z))

    def gradient(self, z) -> np.ndarray:
        """z-gradient of ``worst`` where each term's maximum is attained by one mode at one time."""
        out = np.zeros(len(z))
        for k, w in enumerate(self.weights):
            q, dq = max((per_term[k] for per_term in self.modes(z)), key=lambda qd: qd[0][0])
            out += w * dq[0]
        return out

    def spectra_worst(self, points) -> np.ndarray:
        """The minimised objective at a batch of z points from their spectra alone (no gradients)."""
        worst = np.full((len(points), len(self.terms)), -np.inf)
        for ev in self.evaluators:
            lam = ev.spectra(self.values(points))
            keep = counted(np.nan_to_num(lam, nan=np.inf), ev.neutral)
            for k, term in enumerate(self.terms):
                q = lam.real if term == "real" else lam.real / np.abs(lam)
                worst[:, k] = np.maximum(worst[:, k], np.where(keep, q, -np.inf).max(axis=-1))
        return worst @ self.weights

    def measures(self, points):
        """Constraint quantities at a batch of z points (k, d), worst over times: (k, n_constraints)."""
        out = np.full((len(points), len(self.constraints)), -np.inf)
        for ev in self.evaluators:
            lin, ok = ev.linear(self.values(points))
            for c, (name, _) in enumerate(self.constraints):
                value = np.full(len(points), np.inf)
                if name == "log10_doc":  # a floor: worst = smallest, stored negated
                    value[ok] = -ctr.log10_degree_of_controllability(lin.A, lin.B)
                else:
                    value[ok] = np.abs(lin.static_deflection(degrees=True)[:, 1:]).max(axis=-1)
                out[:, c] = np.maximum(out[:, c], value)
        return out  # in "≤" form: −log10_doc ≤ −floor, deflection ≤ max

    def constraint_values(self, z):
        """The constraint quantities at z (one evaluation per time)."""
        key = ("measures",) + tuple(np.round(z, 15))
        if key not in self._cache:
            self._cache[key] = self.measures(np.asarray(z)[None, :])[0]
        return self._cache[key]

    def constraint_gradients(self, z):
        """Central differences of the constraint quantities (2d stacked evaluations per time),
        asked for only where SLSQP wants a Jacobian, not at every line-search point."""
        key = ("gradients",) + tuple(np.round(z, 15))
        if key not in self._cache:
            d, step = len(z), 1e-6
            m = self.measures(np.vstack([z + step * np.eye(d), z - step * np.eye(d)]))
            self._cache[key] = (m[:d] - m[d:]).T / (2 * step)
        return self._cache[key]

    def limits(self):
        return np.array([-limit if name == "log10_doc" else limit for name, limit in self.constraints])

    def scipy_constraints(self):
        """``s_k − q_k,i / unit_k ≥ 0`` per term k, time and mode; then the constraints. The
        variables are ``w = (z, s_1 … s_K)``."""
        d, n_terms = len(self.lo), len(self.terms)

        def epigraph(w):
            return np.concatenate([w[d + k] - q / self.units[k] for per_term in self.modes(w[:d])
                                   for k, (q, _) in enumerate(per_term)])

        def epigraph_jac(w):
            rows = []
            for per_term in self.modes(w[:d]):
                for k, (q, dq) in enumerate(per_term):
                    block = np.zeros((len(q), d + n_terms))
                    block[:, :d] = -dq / self.units[k]
                    block[:, d + k] = 1.0
                    rows.append(block)
            return np.vstack(rows)

        out = [{"type": "ineq", "fun": epigraph, "jac": epigraph_jac}]
        if self.constraints:
            limits = self.limits()
            out.append({"type": "ineq", "fun": lambda w: limits - self.constraint_values(w[:d]),
                        "jac": lambda w: np.hstack([-self.constraint_gradients(w[:d]),
                                                    np.zeros((len(limits), n_terms))])})
        return out

    def epigraph_objective(self):
        """The linear objective ``Σ_k weights_k units_k s_k`` (normalised to O(1)) and its gradient."""
        d = len(self.lo)
        c = np.concatenate([np.zeros(d), self.weights * self.units])
        c /= max(np.abs(c).sum(), 1e-300)
        return (lambda w: float(c @ w)), (lambda w: c)

    def feasible(self, z) -> bool:
        return not self.constraints or bool(np.all(self.constraint_values(z) <= self.limits() + 1e-9))


def _weights(objective, weights, problem: _Problem, z0) -> np.ndarray:
    """The weights of the objective's terms: 1 for a single margin; for the weighted margin
    ``(w_σ, w_ζ)`` as given (a mapping over ``MARGINS`` or a pair), or each margin's reciprocal
    value at z0 (they weigh the same there)."""
    if objective != "weighted_margin":
        if weights is not None:
            raise InvalidInputError(f"weights: only objective='weighted_margin' takes weights, not {objective!r}")
        return np.ones(1)
    if weights is None:
        return 1.0 / np.maximum(np.abs(problem.term_worst(z0)), 1e-300)
    if isinstance(weights, dict):
        unknown = set(weights) - set(MARGINS)
        if unknown:
            raise InvalidInputError(f"weights: unknown margin(s) {sorted(unknown)}; use {', '.join(MARGINS)}")
        weights = [weights.get(name, 0.0) for name in MARGINS]
    try:
        values = np.array([float(w) for w in weights])
    except (TypeError, ValueError):
        raise InvalidInputError(f"weights: expected (w_decay_rate, w_damping_ratio) numbers, got {weights!r}") \
            from None
    if values.shape != (2,) or not np.all(np.isfinite(values)) or np.any(values < 0) or not values.any():
        raise InvalidInputError(f"weights: two finite non-negative numbers, not both 0 "
                                f"({', '.join(MARGINS)}), got {weights!r}")
    return values


def _setup(cfg, paths, lo, hi, objective, weights, times, constraints, rightmost, backend, clip=True):
    """The evaluators, the problem and the start of one search: the configuration's own values,
    clipped into the box (or not: ``clip=False``), where default weights are taken."""
    if objective not in OBJECTIVES:
        raise InvalidInputError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    configs = [cfg] if times is None else [cfg.at_time(float(t), frozen=True) for t in times]
    evaluators = [Evaluator(c, paths, backend, widths=hi - lo) for c in configs]
    terms = _TERMS[objective]
    problem = _Problem(evaluators, lo, hi, terms, np.ones(len(terms)), constraints, rightmost)
    z0 = (evaluators[0].nominal - lo) / (hi - lo)
    z0 = np.clip(z0, 0.0, 1.0) if clip else z0
    problem.weights = _weights(objective, weights, problem, z0)
    return evaluators, problem, z0


def _sign(objective: str) -> float:
    """+1 where the objective reported is the minimised one (α), −1 where it is maximised."""
    return 1.0 if objective == "spectral_abscissa" else -1.0


def optimize_design(cfg, vary, objective: str = "spectral_abscissa", *, times=None, constraints=(),
                    weights=None, starts: int = 4, rightmost: int = 4, seed: int = 0, max_iterations: int = 100,
                    backend: str | None = None) -> DesignResult:
    """Minimise the spectral abscissa, maximise the least damping ratio or a weighted margin over configuration paths.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        The configuration (with ``[orbit]`` when ``times`` is given).
    vary : dict
        Path → ``(lo, hi)`` box, configuration units.
    objective : {"spectral_abscissa", "damping_ratio", "weighted_margin"}
        What to optimise (each margin the worst case over ``times``): α = max Re λ (1/s,
        minimised), ``ζ_min = min −Re λ/|λ|`` (maximised), or ``M = w_σ·(−α) + w_ζ·ζ_min``
        (maximised; see the module notes).
    times : sequence of float, optional
        Seconds from perigee: the frozen conditions ``cfg.at_time(t, frozen=True)`` over
        which the worst case is taken (None: the configuration's own condition).
    constraints : sequence of str or (name, limit)
        ``"log10_doc>=F"`` (a floor on log10 of the degree of controllability) and/or
        ``"deflection<=D"`` (the largest static deflection of the booms in absolute value, degrees).
    weights : dict or pair of float, optional
        ``objective="weighted_margin"`` only: ``{"decay_rate": w_σ, "damping_ratio": w_ζ}``
        (a missing one is 0) or ``(w_σ, w_ζ)``; ``w_σ`` in seconds, both ≥ 0. Default: each
        margin's reciprocal value at the start (the configuration clipped into the box).
    starts : int
        SLSQP runs: the given configuration, then Latin hypercube points of the box.
    rightmost : int
        Modes in the epigraph (one per conjugate pair), per margin.
    seed : int
        Seed of the Latin hypercube.
    max_iterations : int
        SLSQP iterations per start.
    backend : {"c", "numpy"}, optional
        Kernel backend.

    Returns
    -------
    DesignResult

    Raises
    ------
    InvalidInputError
        For an empty or inverted box, an unknown objective or constraint, bad weights.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> result = fx.optimize_design(fx.load_config("paper_2boom"), {"pair.neutral_angle": (100.0, 170.0)},
    ...                             starts=1)
    >>> result.objective < result.start_objective
    True
    """
    from scipy.optimize import minimize
    from scipy.stats import qmc
    if not vary:
        raise InvalidInputError("vary: give at least one path with its (lo, hi)")
    paths = list(vary)
    lo = np.array([float(vary[p][0]) for p in paths])
    hi = np.array([float(vary[p][1]) for p in paths])
    if not np.all(lo < hi):
        raise InvalidInputError(f"vary: every box needs lo < hi, got {vary}")
    parsed = [parse_constraint(c) if isinstance(c, str) else (str(c[0]), float(c[1])) for c in constraints]
    starts = integer(starts, "starts", minimum=1)
    evaluators, problem, first = _setup(cfg, paths, lo, hi, objective, weights, times, parsed,
                                        integer(rightmost, "rightmost", minimum=1), backend)
    points = [first] + list(qmc.LatinHypercube(d=len(paths), seed=seed).random(starts - 1))
    # The epigraph variables in units of the start's margins: α may be ~1e-6 1/s (a pitch
    # mode damped only by the thin flow), far below SLSQP's absolute tolerances otherwise.
    problem.units = np.maximum(np.abs(problem.term_worst(first)), 1e-12)
    fun, jac = problem.epigraph_objective()
    d = len(paths)
    runs = []
    for z0 in points:
        w0 = np.concatenate([z0, problem.term_worst(z0) / problem.units + 1e-9])
        res = minimize(fun, w0, jac=jac, method="SLSQP",
                       bounds=[(0.0, 1.0)] * d + [(None, None)] * len(problem.terms),
                       constraints=problem.scipy_constraints(), options={"maxiter": max_iterations, "ftol": 1e-10})
        z = np.clip(res.x[:d], 0.0, 1.0)
        runs.append({"start": problem.values(z0), "end": problem.values(z), "z": z, "objective": problem.worst(z),
                     "feasible": problem.feasible(z), "converged": bool(res.success), "iterations": int(res.nit)})
    pool = [r for r in runs if r["feasible"]] or runs
    best = min(pool, key=lambda r: r["objective"])
    sign = _sign(objective)
    check = _grid_check(problem, best["z"], best["objective"], sign)
    active = [f"{p}={'lo' if z <= ACTIVE_TOLERANCE else 'hi'}" for p, z in zip(paths, best["z"])
              if z <= ACTIVE_TOLERANCE or z >= 1 - ACTIVE_TOLERANCE]
    constraint_report = {}
    if parsed:
        values = problem.constraint_values(best["z"])
        for (name, limit), value in zip(parsed, values):
            shown = -value if name == "log10_doc" else value
            constraint_report[f"{name}{CONSTRAINTS[name]}{limit:g}"] = float(shown)
            if abs(shown - limit) <= ACTIVE_TOLERANCE * max(1.0, abs(limit)):
                active.append(f"{name}{CONSTRAINTS[name]}{limit:g}")
    notes = [] if best["feasible"] else ["no start reached a feasible point: the least infeasible end is returned"]
    if objective == "weighted_margin":
        notes.append(f"weights: {dict(zip(MARGINS, problem.weights.tolist()))} (decay rate in s)")
    return DesignResult(
        values=dict(zip(paths, best["end"].tolist())), objective=sign * best["objective"],
        start_objective=sign * problem.worst(first), evaluations=sum(ev.evaluations for ev in evaluators),
        converged=best["converged"], objective_name=objective, active=active, constraints=constraint_report,
        starts=[{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items() if k != "z"}
                for r in runs],
        check=check, derivative=evaluators[0].derivative, times=None if times is None else [float(t) for t in times],
        notes=notes, weights=None if objective != "weighted_margin" else dict(zip(MARGINS, problem.weights.tolist())))


def design_objective(cfg, values, objective: str = "spectral_abscissa", *, weights=None, times=None,
                     rightmost: int = 4, backend: str | None = None):
    """The objective of :func:`optimize_design` at one point, and its gradient.

    The gradient is the one SLSQP sees: the exact ∂λ/∂p (finite differences of the kernels
    where no ∂/∂p kernel exists) of the mode, and time, that attains each margin. It is the
    objective's gradient wherever that mode is unique (a margin is a max over modes: at a
    point where two compete it has a kink).

    Parameters
    ----------
    cfg : flexaero_sym.Config
        The configuration (with ``[orbit]`` when ``times`` is given).
    values : dict
        Path → value (configuration units): the point, and the paths differentiated.
    objective : {"spectral_abscissa", "damping_ratio", "weighted_margin"}
        As in :func:`optimize_design` (the value has its sign: α, ζ_min or M).
    weights : dict or pair of float, optional
        As in :func:`optimize_design`; default: each margin's reciprocal value at ``cfg`` as
        given (not moved to ``values``).
    times : sequence of float, optional
        Frozen times of a pass (the worst case over them).
    rightmost : int
        Modes considered per margin.
    backend : {"c", "numpy"}, optional
        Kernel backend.

    Returns
    -------
    value : float
    gradient : dict
        Path → ∂value/∂path, configuration units.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> value, gradient = design_objective(fx.load_config("paper_2boom"), {"pair.neutral_angle": 135.0})
    >>> value < 0 and list(gradient) == ["pair.neutral_angle"]
    True
    """
    if not values:
        raise InvalidInputError("values: give at least one path with its value")
    paths = list(values)
    point = np.array([float(values[p]) for p in paths])
    # the box [v, v + 1]: z = 0 is the point and z-gradients are per configuration unit
    evaluators, problem, _ = _setup(cfg, paths, point, point + 1.0, objective, weights, times, [],
                                    integer(rightmost, "rightmost", minimum=1), backend, clip=False)
    z = np.zeros(len(paths))
    sign = _sign(objective)
    return sign * problem.worst(z), dict(zip(paths, (sign * problem.gradient(z)).tolist()))


def _grid_check(problem: _Problem, z, value, sign) -> dict:
    """The 3^d neighbours of z (CHECK_FRACTION of each width away, inside the box): is any better and feasible?"""
    d = len(z)
    offsets = np.stack(np.meshgrid(*[[-1, 0, 1]] * d, indexing="ij"), axis=-1).reshape(-1, d)
    offsets = offsets[np.any(offsets != 0, axis=1)]
    neighbours = np.unique(np.clip(z + CHECK_FRACTION * offsets, 0, 1), axis=0)
    neighbours = neighbours[np.any(np.abs(neighbours - z) > 0, axis=1)]
    worst = problem.spectra_worst(neighbours)
    feasible = np.ones(len(neighbours), dtype=bool)
    if problem.constraints:
        feasible = np.all(problem.measures(neighbours) <= problem.limits() + 1e-9, axis=1)
    candidates = worst[feasible]
    best = float(candidates.min()) if candidates.size else float("nan")
    return {"neighbours": int(len(neighbours)), "best_neighbour_objective": sign * best,
            "optimum_is_best": bool(not candidates.size or best >= value - 1e-9 * max(1.0, abs(value)))}


__all__ = ["CONSTRAINTS", "DesignResult", "MARGINS", "OBJECTIVES", "design_objective", "optimize_design",
           "parse_constraint"]
