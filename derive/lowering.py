"""Lower output expressions to straight-line code: named intermediates plus one CSE.

``lower(model, outputs)`` gives the assignments ``(symbol, expr)`` in dependency order and
the reduced outputs; :func:`order_assignments` is the ordering step alone, shared with the
fused kernels (:mod:`derive.fused`), which run their own CSE over several output groups.
The order is deterministic: the CSE walks each sum and product in SymPy's canonical argument
order (``order="none"`` only skips sorting them once more, which costs a third of the CSE),
ties are broken by symbol name.
"""

from __future__ import annotations

import sympy as sp

__all__ = ["lower", "order_assignments"]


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
