"""Lower output expressions to straight-line code: named intermediates plus one CSE.

``lower(model, outputs)`` gives the assignments ``(symbol, expr)`` in dependency order and
the reduced outputs; :func:`order_assignments` is the ordering step alone, shared with the
fused kernels (:mod:`derive.fused`), which run their own CSE over several output groups;
:func:`op_count` counts the operations of the lowered code (the emitted files quote it).
The order is deterministic: the CSE walks each sum and product in SymPy's canonical argument
order (``order="none"`` only skips sorting them once more, which costs a third of the CSE),
ties are broken by symbol name.
"""

from __future__ import annotations

import sympy as sp
from sympy.core.function import _coeff_isneg
from sympy.core.operations import LatticeOp
from sympy.simplify.radsimp import fraction

__all__ = ["lower", "op_count", "order_assignments"]


def _postorder(roots, rhs_of):
    """Dependency-first order of the assignments reachable from ``roots`` (iterative DFS)."""
    order, done = [], set()
    for root in roots:
        if root in done:
            continue
        stack = [(root, False)]
        while stack:
            s, expanded = stack.pop()
            if expanded:
                order.append(s)
                continue
            if s in done:
                continue
            done.add(s)
            stack.append((s, True))
            deps = sorted(rhs_of[s].free_symbols & rhs_of.keys(), key=lambda t: t.name, reverse=True)
            stack.extend((t, False) for t in deps if t not in done)
    return order


def order_assignments(named, replacements, reduced):
    """Assignments of ``named`` intermediates and CSE ``replacements`` in dependency order.

    ``reduced`` is the CSE's output list: first the reduced definitions of ``named``, then
    the reduced outputs, which are returned.
    """
    rhs_of = dict(replacements)
    rhs_of.update(zip(named, reduced[: len(named)]))
    out = reduced[len(named):]
    roots = list(named) + sorted({s for e in out for s in e.free_symbols if s in rhs_of}, key=lambda t: t.name)
    return [(s, rhs_of[s]) for s in _postorder(roots, rhs_of)], out


def lower(model, outputs):
    """Assignments (symbol, expr) in dependency order and the reduced outputs."""
    g = model.graph
    named = g.closure(outputs)
    exprs = [g.definitions[s] for s in named] + list(outputs)
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), order="none")
    return order_assignments(named, replacements, reduced)


def op_count(exprs) -> int:
    """``sum(sympy.count_ops(e) for e in exprs)``, by the same rules, in integers and memoized
    per sub-expression (SymPy builds a symbolic sum of named operations for every expression:
    more than twice the time).

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> op_count([x - 2 * y / (x + 1), sp.exp(-x)]), sp.count_ops(x - 2 * y / (x + 1)) + sp.count_ops(sp.exp(-x))
    (6, 6)
    """
    memo: dict = {}

    def count(a) -> int:
        found = memo.get(a)
        if found is not None:
            return found
        key, ops, children = a, 0, ()
        # The branches of sympy.count_ops(visual=False), each operation counting 1 (n-ary: n − 1).
        if a.is_Rational and a is not sp.S.One:
            ops = int(a.p < 0) + int(a.q != 1)  # NEG, DIV
        elif a.is_Add:
            # One ADD or SUB between terms, a NEG when every term is negative.
            negative = [_coeff_isneg(t) for t in a.args]
            ops = len(a.args) - 1 + int(all(negative))
            children = [-t if neg else t for t, neg in zip(a.args, negative)]
        else:
            fraction_done = False
            if a.is_Mul:
                if _coeff_isneg(a):
                    ops += 1
                    a = a.as_two_terms()[1] if a.args[0] is sp.S.NegativeOne else -a
                numerator, denominator = fraction(a)
                if numerator.is_Integer:
                    ops += 1 + int(numerator.p < 0)
                    children, fraction_done = (denominator,), True
                elif denominator is not sp.S.One:
                    ops += 1
                    children = (numerator,) if denominator.is_Integer else (denominator, numerator)
                    fraction_done = True
            if fraction_done:
                pass
            elif a.is_Pow and a.exp is sp.S.NegativeOne:
                ops, children = ops + 1, (a.base,)
            elif a is sp.S.Exp1:
                ops += 1
            elif a.is_Pow and a.base is sp.S.Exp1:
                ops, children = ops + 1, (a.exp,)
            else:
                if a.is_Mul or isinstance(a, LatticeOp):
                    ops += len(a.args) - 1
                elif a.args and (a.is_Pow or a.is_Function or isinstance(a, (sp.Derivative, sp.Integral, sp.Sum))):
                    ops += 1
                if not a.is_Symbol:
                    children = a.args
        total = ops + sum(count(c) for c in children)
        memo[key] = total
        return total

    return sum(count(sp.sympify(e)) for e in exprs)
