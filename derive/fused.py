"""Fused kernels: one pass over the shared intermediates, with the solve by M inside.

``linearization(q, p)`` evaluates M, f, ∂E/∂θ, ∂f/∂θ̇ and ∂f/∂u about ``(θ, θ̇ = 0, u = 0)``
under one CSE, factors M = L Lᵀ (unrolled Cholesky: M is symmetric positive definite)
and writes

    A = [[0, I], [M⁻¹ ∂E/∂θ, M⁻¹ ∂f/∂θ̇]],  B = [0; M⁻¹ ∂f/∂u],  F0 = [0; θ̈_op],

with ``θ̈_op = M⁻¹ f`` computed in the same kernel and fed into ∂E/∂θ (which depends on
θ̈), and each boom's ``sin α`` (of ``boom_flow_angle``), from which a sweep tells the
edge-on points without a second pass over the geometry. ``rhs(x, u, p)`` writes
``ẋ = [θ̇, M⁻¹ f(θ, θ̇, u)]`` the same way, for integrators; ``rhs_quaternion(x, u, p)``
does so for the spatial model's body-rate form (``x = [𝐪, θ_n, ψ_n, ν]``,
``ẋ = [½ 𝐪 ⊗ (0, ω_b), θ̇_n, ψ̇_n, M_ν⁻¹ f_ν]``).

Everything is built from ``model.mass_matrix``, ``model.forcing`` and the Jacobian pieces
of :mod:`derive.linearize`, so new terms or parameters of the model reach the fused
kernels without any change here. Nothing is inverted symbolically: the Cholesky steps
are emitted as numeric assignments on the evaluated entries.
"""

from __future__ import annotations

import sympy as sp

from .lowering import order_assignments

__all__ = ["cholesky_factor", "cholesky_solve", "lower", "output_arrays"]

def output_arrays(name: str, n_q: int, n_u: int, n_booms: int) -> list[tuple[str, tuple[int, ...]]]:
    """The arrays a fused kernel writes, in argument order, with their per-point shapes.

    ``n_u`` is the number of inputs (columns of B): 1 for the planar wheel, 3 for the
    spatial model's wheels.
    """
    n = 2 * n_q
    if name == "linearization":
        return [("A", (n, n)), ("B", (n, n_u)), ("F0", (n,)), ("sin_alpha", (n_booms,))]
    if name == "rhs":
        return [("xdot", (n,))]
    if name == "rhs_quaternion":  # 4 quaternion entries for the hub's 3 angles
        return [("xdot", (n + 1,))]
    raise ValueError(f"no fused kernel {name!r}")


def _symbol(name):
    return sp.Symbol(name, real=True)


class _Code:
    """Straight-line numeric assignments emitted by the Cholesky steps."""

    def __init__(self):
        self.assignments = []

    def let(self, name, expr):
        s = _symbol(name)
        self.assignments.append((s, expr))
        return s


def cholesky_factor(code, mass):
    """Emit ``M = L Lᵀ`` into ``code``; returns ``(L, r)`` with ``r_j = 1 / L_jj``.

    ``mass`` is an n x n nested list (its lower triangle is read). The reciprocal pivots
    are kept so every later step multiplies; a non-positive pivot gives NaN (sqrt of a
    negative number), as LAPACK's failure would.
    """
    n = len(mass)
    low = [[None] * n for _ in range(n)]
    inv_pivot = [None] * n
    for j in range(n):
        pivot = mass[j][j] - sum((low[j][k] ** 2 for k in range(j)), sp.S.Zero)
        inv_pivot[j] = code.let(f"chol_r{j}", 1 / sp.sqrt(pivot))
        for i in range(j + 1, n):
            entry = mass[i][j] - sum((low[i][k] * low[j][k] for k in range(j)), sp.S.Zero)
            low[i][j] = code.let(f"chol_l{i}_{j}", entry * inv_pivot[j])
    return low, inv_pivot


def cholesky_solve(code, factor, column, tag):
    """Emit the forward and back substitutions of one right-hand side; its solution symbols."""
    low, inv_pivot = factor
    n = len(inv_pivot)
    forward = [None] * n
    for i in range(n):
        rest = column[i] - sum((low[i][k] * forward[k] for k in range(i)), sp.S.Zero)
        forward[i] = code.let(f"{tag}_y{i}", rest * inv_pivot[i])
    back = [None] * n
    for i in reversed(range(n)):
        rest = forward[i] - sum((low[k][i] * back[k] for k in range(i + 1, n)), sp.S.Zero)
        back[i] = code.let(f"{tag}_s{i}", rest * inv_pivot[i])
    return back


def _cse(model, groups, substitutions, defined=frozenset(), prefix="x"):
    """One CSE over the named intermediates the ``groups`` of outputs need.

    ``substitutions`` (θ̇ = 0, u = 0 for the linearization) are applied to every
    definition first; named intermediates in ``defined`` (assigned by an earlier CSE) are
    used, not defined again; the temporaries are ``prefix`` + a number. Returns the ordered
    assignments and the reduced groups.
    """
    g = model.graph
    entries = [e for group in groups for e in group]
    named = [s for s in g.closure(entries) if s not in defined]
    exprs = [g.definitions[s].xreplace(substitutions) for s in named]
    exprs += [sp.sympify(e).xreplace(substitutions) for e in entries]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), order="none")
    assignments, out = order_assignments(named, replacements, reduced)
    reduced_groups, start = [], 0
    for group in groups:
        reduced_groups.append(list(out[start:start + len(group)]))
        start += len(group)
    return assignments, reduced_groups


def _split(assignments, late):
    """Assignments that do not depend on the symbols ``late`` (in order), then the others."""
    tainted = set(late)
    early, after = [], []
    for s, rhs in assignments:
        if rhs.free_symbols & tainted:
            tainted.add(s)
            after.append((s, rhs))
        else:
            early.append((s, rhs))
    return early, after


def _square(entries, n):
    """Rows of an n x n matrix given row-major ``entries``."""
    return [entries[i * n:(i + 1) * n] for i in range(n)]


def _lower_triangle(mass):
    return [mass[i][j] for i in range(len(mass)) for j in range(i + 1)]


def _symmetric(lower_entries, n):
    """The full symmetric matrix from its row-major lower triangle."""
    mass = [[None] * n for _ in range(n)]
    entries = iter(lower_entries)
    for i in range(n):
        for j in range(i + 1):
            mass[i][j] = mass[j][i] = next(entries)
    return mass


def lower(model, jac, name):
    """``(assignments, outputs, arrays)`` of the fused kernel ``name`` (see the module doc).

    ``outputs`` is the flat list of every array's entries, in :func:`output_arrays` order.
    """
    n = len(model.q)
    inputs = model.u if isinstance(model.u, tuple) else (model.u,)
    zero = sp.S.Zero
    code = _Code()
    arrays = output_arrays(name, n, len(inputs), len(model.boom_flow_angle))
    if name == "rhs":
        assignments, (mass, forcing) = _cse(model, [_lower_triangle(model.mass_matrix), model.forcing], {})
        factor = cholesky_factor(code, _symmetric(mass, n))
        qdd = cholesky_solve(code, factor, forcing, "qdd")
        return assignments + code.assignments, list(model.qd) + qdd, arrays
    if name == "rhs_quaternion":
        # Body-rate model (derive.spatial.build(..., body_rates=True)): x = [𝐪, θ, ψ, ν].
        groups = [_lower_triangle(model.mass_matrix), model.forcing, model.quaternion_rate]
        assignments, (mass, forcing, quaternion_rate) = _cse(model, groups, {})
        factor = cholesky_factor(code, _symmetric(mass, n))
        nu_dot = cholesky_solve(code, factor, forcing, "nudot")
        outputs = quaternion_rate + list(model.qd[3:]) + nu_dot
        return assignments + code.assignments, outputs, arrays
    if name != "linearization":
        raise ValueError(f"no fused kernel {name!r}")
    at_rest = {s: zero for s in model.qd + inputs}
    # jacobian_u is (n,) for one input, (n, m) for several: column-major, one solve per input.
    control = jac["jacobian_u"] if isinstance(model.u, tuple) else [[e] for e in jac["jacobian_u"]]
    groups = [_lower_triangle(model.mass_matrix), model.forcing,
              [e for row in jac["jacobian_q"] for e in row],
              [e for row in jac["jacobian_qd"] for e in row],
              [row[c] for c in range(len(inputs)) for row in control]]
    assignments, (mass, forcing, stiffness, damping, control) = _cse(model, groups, at_rest)
    # sin α of each boom under a CSE of its own: in the one above it would regroup products
    # that A shares and move A's rounding.
    flow, (sin_alpha,) = _cse(model, [[sp.sin(alpha) for alpha in model.boom_flow_angle]], at_rest,
                              defined={s for s, _ in assignments}, prefix="xa")
    # ∂E/∂θ depends on θ̈_op, known only after the first solve: its share of the CSE waits.
    early, late = _split(assignments, model.qdd)
    factor = cholesky_factor(code, _symmetric(mass, n))
    qdd = cholesky_solve(code, factor, forcing, "qdd")
    code.assignments += list(zip(model.qdd, qdd)) + late
    columns = [[row[j] for row in _square(stiffness, n)] for j in range(n)]
    columns += [[row[j] for row in _square(damping, n)] for j in range(n)]
    columns += [control[c * n:(c + 1) * n] for c in range(len(inputs))]
    solved = [cholesky_solve(code, factor, col, f"col{c}") for c, col in enumerate(columns)]
    A = [[zero] * (2 * n) for _ in range(2 * n)]
    for i in range(n):
        A[i][n + i] = sp.S.One
        for j in range(n):
            A[n + i][j] = solved[j][i]
            A[n + i][n + j] = solved[n + j][i]
    B = [[zero] * len(inputs) for _ in range(n)]
    B += [[solved[2 * n + c][i] for c in range(len(inputs))] for i in range(n)]
    outputs = [e for row in A for e in row] + [e for row in B for e in row] + [zero] * n + qdd + sin_alpha
    return early + code.assignments + flow, outputs, arrays
