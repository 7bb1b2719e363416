"""Named intermediates with forward-mode symbolic differentiation.

The equations of motion are written as a chain of small named quantities (positions, wind,
coefficients, forces, generalized forces) instead of one large expression per matrix entry.
Differentiating that chain by the chain rule, one intermediate at a time, keeps every
derivative as small as the quantity it came from and lets the emitted code reuse each
derivative wherever it appears. Expanding first and calling ``sympy.diff`` on the result
is what makes the obvious KanesMethod + ``linearize`` route produce millions of operations.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp


class sgn(sp.Function):
    """Sign of a flow quantity, treated as locally constant.

    ``|x| = sgn(x) x`` away from ``x = 0``; its derivative there is ``sgn(x) dx``. Declaring
    ``d sgn / dx = 0`` gives exactly that through the ordinary product rule. The runtime
    rejects the edge-on case ``x = 0`` where the aerodynamics is not differentiable.
    """

    nargs = 1

    def fdiff(self, argindex=1):
        return sp.S.Zero


@dataclass
class Graph:
    """An ordered set of named intermediates over a set of independent variables."""

    variables: tuple[sp.Symbol, ...]
    definitions: dict[sp.Symbol, sp.Expr] = field(default_factory=dict)
    latex_names: dict[sp.Symbol, str] = field(default_factory=dict)
    _depends_on: dict[sp.Symbol, frozenset] = field(default_factory=dict)
    _derivatives: dict[tuple[sp.Symbol, sp.Symbol], sp.Expr] = field(default_factory=dict)
    # ∂expr/∂s of an expression by one of its intermediates, shared by every variable that
    # reaches s: without it each of the N_Q (or N_params) variables redoes the same partials.
    _partials: dict[tuple[sp.Expr, sp.Symbol], sp.Expr] = field(default_factory=dict)

    def define(self, name: str, expr, latex: str | None = None):
        """Name ``expr``; trivial expressions (numbers, single symbols) are returned as-is."""
        expr = sp.sympify(expr)
        if expr.is_Number or expr.is_Symbol:
            return expr
        symbol = sp.Symbol(name, real=True)
        if symbol in self.definitions or symbol in self.variables:
            raise ValueError(f"intermediate {name!r} defined twice")
        self.definitions[symbol] = expr
        self._depends_on[symbol] = self.dependencies(expr)
        if latex is not None:
            self.latex_names[symbol] = latex
        return symbol

    def dependencies(self, expr) -> frozenset:
        """The independent variables that ``expr`` depends on, through any intermediate."""
        found = set()
        for s in expr.free_symbols:
            if s in self._depends_on:
                found |= self._depends_on[s]
            elif s in self.variables:
                found.add(s)
        return frozenset(found)

    def diff(self, expr, variable):
        """Total derivative of ``expr`` with respect to one independent variable."""
        expr = sp.sympify(expr)
        result = expr.diff(variable) if variable in expr.free_symbols else sp.S.Zero
        for s in sorted(expr.free_symbols & self.definitions.keys(), key=sp.default_sort_key):
            if variable not in self._depends_on[s]:
                continue
            inner = self.derivative(s, variable)
            if inner != 0:
                result += self._partial(expr, s) * inner
        return result

    def _partial(self, expr, symbol):
        key = (expr, symbol)
        if key not in self._partials:
            self._partials[key] = expr.diff(symbol)
        return self._partials[key]

    def derivative(self, symbol, variable):
        """Memoized derivative of one intermediate, itself named as an intermediate."""
        key = (symbol, variable)
        if key not in self._derivatives:
            value = self.diff(self.definitions[symbol], variable)
            self._derivatives[key] = self.define(f"{symbol.name}__d_{variable.name}", value)
        return self._derivatives[key]

    def closure(self, exprs) -> list[sp.Symbol]:
        """The intermediates that ``exprs`` need, in definition (dependency) order."""
        needed: set[sp.Symbol] = set()
        stack = [s for e in exprs for s in sp.sympify(e).free_symbols if s in self.definitions]
        while stack:
            s = stack.pop()
            if s in needed:
                continue
            needed.add(s)
            stack.extend(t for t in self.definitions[s].free_symbols if t in self.definitions)
        return [s for s in self.definitions if s in needed]

    def expand(self, expr):
        """``expr`` with every intermediate substituted (for LaTeX, baselines and tests only).

        Substitutes bottom-up with memoization, so shared sub-trees stay shared objects;
        the printed or counted result is the full, un-CSE'd tree.
        """
        expr = sp.sympify(expr)
        expanded: dict = {}
        for s in self.closure([expr]):
            definition = self.definitions[s]
            expanded[s] = definition.xreplace({t: expanded[t] for t in definition.free_symbols if t in expanded})
        return expr.xreplace({t: expanded[t] for t in expr.free_symbols if t in expanded})
