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
way. Constraints on the degree of controllability and on the static deflection have no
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
from scipy.optimize import minimize
from scipy.stats import qmc

from ..analysis import controllability as ctr
from ..errors import InvalidInputError
from ..validation import integer
from .evaluation import Evaluator, counted

OBJECTIVES = ("spectral_abscissa", "damping_ratio")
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
        Spectral abscissa (1/s, minimised) or least damping ratio (maximised) at the
        optimum: the worst case over ``times``.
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
    """The epigraph problem in scaled variables z ∈ [0, 1]^d (and the epigraph variable s)."""

    def __init__(self, evaluators, lo, hi, objective, constraints, rightmost):
        self.evaluators, self.lo, self.hi = evaluators, lo, hi
        self.objective, self.constraints, self.rightmost = objective, constraints, rightmost
        self._cache = {}
        self.unit = 1.0  # the epigraph variable's unit (set from the start's objective)

    def values(self, z):
        return self.lo + np.asarray(z) * (self.hi - self.lo)

    def modes(self, z):
        """Per time: the mode quantities to bound (order statistics) and their z-gradients."""
        key = ("modes",) + tuple(np.round(z, 15))
        if key not in self._cache:
            out = []
            for ev in self.evaluators:
                lam, grad = ev.sensitivities(self.values(z))
                grad = grad * (self.hi - self.lo)
                keep = (lam.imag >= 0) & counted(lam, ev.neutral)
                lam, grad = lam[keep], grad[keep]
                if self.objective == "spectral_abscissa":
                    q, dq = lam.real, grad.real
                else:  # ζ = −Re λ / |λ|, to be maximised: bound −ζ
                    r = np.abs(lam)
                    dr = (lam.conj()[:, None] * grad).real / r[:, None]
                    q = lam.real / r
                    dq = (grad.real * r[:, None] - lam.real[:, None] * dr) / r[:, None] ** 2
                # A fixed count per time (SLSQP wants a constant number of constraints): at
                # least half the spectrum has Im ≥ 0, whatever pairs turn real.
                order = np.argsort(-q)[:min(self.rightmost, ev.model.n_q - ev.neutral)]
                out.append((q[order], dq[order]))
            self._cache[key] = out
        return self._cache[key]

    def worst(self, z) -> float:
        """max over times of the bounded quantity (α, or −ζ_min)."""
        return max(float(q[0]) for q, _ in self.modes(z))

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
        def epigraph(w):
            return np.concatenate([w[-1] - q / self.unit for q, _ in self.modes(w[:-1])])

        def epigraph_jac(w):
            return np.vstack([np.hstack([-dq / self.unit, np.ones((len(q), 1))]) for q, dq in self.modes(w[:-1])])

        out = [{"type": "ineq", "fun": epigraph, "jac": epigraph_jac}]
        if self.constraints:
            limits = self.limits()
            out.append({"type": "ineq", "fun": lambda w: limits - self.constraint_values(w[:-1]),
                        "jac": lambda w: np.hstack([-self.constraint_gradients(w[:-1]),
                                                    np.zeros((len(limits), 1))])})
        return out

    def feasible(self, z) -> bool:
        return not self.constraints or bool(np.all(self.constraint_values(z) <= self.limits() + 1e-9))


def optimize_design(cfg, vary, objective: str = "spectral_abscissa", *, times=None, constraints=(),
                    starts: int = 4, rightmost: int = 4, seed: int = 0, max_iterations: int = 100,
                    backend: str | None = None) -> DesignResult:
    """Minimise the spectral abscissa (or maximise the least damping ratio) over configuration paths.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        The configuration (with ``[orbit]`` when ``times`` is given).
    vary : dict
        Path → ``(lo, hi)`` box, configuration units.
    objective : {"spectral_abscissa", "damping_ratio"}
        What to optimise (the worst case over ``times``).
    times : sequence of float, optional
        Seconds from perigee: the frozen conditions ``cfg.at_time(t, frozen=True)`` over
        which the worst case is taken (None: the configuration's own condition).
    constraints : sequence of str or (name, limit)
        ``"log10_doc>=F"`` (a floor on log10 of the degree of controllability) and/or
        ``"deflection<=D"`` (the largest static deflection of the booms in absolute value, degrees).
    starts : int
        SLSQP runs: the given configuration, then Latin hypercube points of the box.
    rightmost : int
        Modes in the epigraph (one per conjugate pair).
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
        For an empty or inverted box, an unknown objective or constraint.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> result = fx.optimize_design(fx.load_config("paper_2boom"), {"pair.neutral_angle": (100.0, 170.0)},
    ...                             starts=1)
    >>> result.objective < result.start_objective
    True
    """
    if objective not in OBJECTIVES:
        raise InvalidInputError(f"objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if not vary:
        raise InvalidInputError("vary: give at least one path with its (lo, hi)")
    paths = list(vary)
    lo = np.array([float(vary[p][0]) for p in paths])
    hi = np.array([float(vary[p][1]) for p in paths])
    if not np.all(lo < hi):
        raise InvalidInputError(f"vary: every box needs lo < hi, got {vary}")
    parsed = [parse_constraint(c) if isinstance(c, str) else (str(c[0]), float(c[1])) for c in constraints]
    starts = integer(starts, "starts", minimum=1)
    configs = [cfg] if times is None else [cfg.at_time(float(t), frozen=True) for t in times]
    evaluators = [Evaluator(c, paths, backend, widths=hi - lo) for c in configs]
    problem = _Problem(evaluators, lo, hi, objective, parsed, integer(rightmost, "rightmost", minimum=1))
    first = np.clip((evaluators[0].nominal - lo) / (hi - lo), 0.0, 1.0)
    points = [first] + list(qmc.LatinHypercube(d=len(paths), seed=seed).random(starts - 1))
    # The epigraph variable in units of the start's objective: α may be ~1e-6 1/s (a pitch
    # mode damped only by the thin flow), far below SLSQP's absolute tolerances otherwise.
    problem.unit = max(abs(problem.worst(first)), 1e-12)
    runs = []
    for z0 in points:
        w0 = np.append(z0, problem.worst(z0) / problem.unit + 1e-9)
        res = minimize(lambda w: w[-1], w0, jac=lambda w: np.eye(len(w))[-1], method="SLSQP",
                       bounds=[(0.0, 1.0)] * len(paths) + [(None, None)], constraints=problem.scipy_constraints(),
                       options={"maxiter": max_iterations, "ftol": 1e-10})
        z = np.clip(res.x[:-1], 0.0, 1.0)
        runs.append({"start": problem.values(z0), "end": problem.values(z), "z": z, "objective": problem.worst(z),
                     "feasible": problem.feasible(z), "converged": bool(res.success), "iterations": int(res.nit)})
    pool = [r for r in runs if r["feasible"]] or runs
    best = min(pool, key=lambda r: r["objective"])
    sign = 1.0 if objective == "spectral_abscissa" else -1.0
    check = _grid_check(problem, best["z"], best["objective"])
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
    return DesignResult(
        values=dict(zip(paths, best["end"].tolist())), objective=sign * best["objective"],
        start_objective=sign * problem.worst(first), evaluations=sum(ev.evaluations for ev in evaluators),
        converged=best["converged"], objective_name=objective, active=active, constraints=constraint_report,
        starts=[{k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items() if k != "z"}
                for r in runs],
        check=check, derivative=evaluators[0].derivative, times=None if times is None else [float(t) for t in times],
        notes=notes)


def _grid_check(problem: _Problem, z, value) -> dict:
    """The 3^d neighbours of z (CHECK_FRACTION of each width away, inside the box): is any better and feasible?"""
    d = len(z)
    offsets = np.stack(np.meshgrid(*[[-1, 0, 1]] * d, indexing="ij"), axis=-1).reshape(-1, d)
    offsets = offsets[np.any(offsets != 0, axis=1)]
    neighbours = np.unique(np.clip(z + CHECK_FRACTION * offsets, 0, 1), axis=0)
    neighbours = neighbours[np.any(np.abs(neighbours - z) > 0, axis=1)]
    worst = np.full(len(neighbours), -np.inf)
    for ev in problem.evaluators:
        lam = ev.spectra(problem.values(neighbours))
        keep = counted(np.nan_to_num(lam, nan=np.inf), ev.neutral)
        q = lam.real if problem.objective == "spectral_abscissa" else lam.real / np.abs(lam)
        q = np.where(keep, q, -np.inf).max(axis=-1)
        worst = np.maximum(worst, q)
    feasible = np.ones(len(neighbours), dtype=bool)
    if problem.constraints:
        feasible = np.all(problem.measures(neighbours) <= problem.limits() + 1e-9, axis=1)
    candidates = worst[feasible]
    best = float(candidates.min()) if candidates.size else float("nan")
    sign = 1.0 if problem.objective == "spectral_abscissa" else -1.0
    return {"neighbours": int(len(neighbours)), "best_neighbour_objective": sign * best,
            "optimum_is_best": bool(not candidates.size or best >= value - 1e-9 * max(1.0, abs(value)))}


__all__ = ["CONSTRAINTS", "DesignResult", "OBJECTIVES", "optimize_design", "parse_constraint"]
