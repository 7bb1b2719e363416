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
from functools import reduce

import sympy as sp
from sympy.core.function import ArgumentIndexError


class sgn(sp.Function):
    """Sign of a flow quantity, treated as locally constant.

    ``|x| = sgn(x) x`` away from ``x = 0``; its derivative there is ``sgn(x) dx``. Declaring
    ``d sgn / dx = 0`` gives exactly that through the ordinary product rule. The runtime
    rejects the edge-on case ``x = 0`` where the aerodynamics is not differentiable.
    """

    nargs = 1

    def fdiff(self, argindex=1):
        return sp.S.Zero


def _free_symbols(expr, cache: dict) -> frozenset:
    """``expr.free_symbols``, memoized per sub-expression (SymPy walks the whole tree each call)."""
    found = cache.get(expr)
    if found is None:
        if type(expr) in (sp.Add, sp.Mul, sp.Pow) or isinstance(expr, sp.Function):
            found = frozenset().union(*(_free_symbols(a, cache) for a in expr.args))
        else:
            found = frozenset(expr.free_symbols)
        cache[expr] = found
    return found


def partial_derivative(expr, symbol, free: dict):
    """``expr.diff(symbol)`` by the same rules, without SymPy's ``Derivative`` machinery on
    every node and with the free symbols memoized in ``free`` (a third of the time).

    Sums, products, powers and functions differentiate by the rules of SymPy's own
    ``_eval_derivative``, so the result is SymPy's expression (in rare products its automatic
    evaluation groups a sign differently: equal in value); anything else is left to SymPy.

    Examples
    --------
    >>> x, y = sp.symbols("x y")
    >>> partial_derivative(x**2 * sp.sin(x * y), x, {})
    x**2*y*cos(x*y) + 2*x*sin(x*y)
    """
    memo = {}

    def d(e):
        if symbol not in _free_symbols(e, free):
            return sp.S.Zero
        if e == symbol:
            return sp.S.One
        if e in memo:
            return memo[e]
        kind = type(e)
        if kind is sp.Add:
            result = sp.Add(*[d(a) for a in e.args])
        elif kind is sp.Mul:
            args, terms = list(e.args), []
            for i in range(len(args)):
                da = d(args[i])
                if da:
                    terms.append(reduce(lambda x, y: x * y, args[:i] + [da] + args[i + 1:], sp.S.One))
            result = sp.Add.fromiter(terms)
        elif kind is sp.Pow:
            base, exponent = e.args
            result = e * (d(exponent) * sp.log(base) + d(base) * exponent / base)
        elif isinstance(e, sp.Function) and kind._eval_derivative is sp.Function._eval_derivative:
            terms = []
            for i, a in enumerate(e.args, 1):
                da = d(a)
                if da.is_zero:
                    continue
                try:
                    df = e.fdiff(i)
                except ArgumentIndexError:
                    df = sp.Function.fdiff(e, i)
                terms.append(df * da)
            result = sp.Add(*terms)
        else:
            result = e.diff(symbol)
        memo[e] = result
        return result

    return d(sp.sympify(expr))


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
    _free: dict[sp.Expr, frozenset] = field(default_factory=dict)
    # The intermediates each definition uses directly, for closure (walked once per definition,
    # not once per emitted function that needs it).
    _uses: dict[sp.Symbol, frozenset] = field(default_factory=dict)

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
        self._uses[symbol] = self._free_symbols(expr) & self.definitions.keys()
        if latex is not None:
            self.latex_names[symbol] = latex
        return symbol

    def dependencies(self, expr) -> frozenset:
        """The independent variables that ``expr`` depends on, through any intermediate."""
        found = set()
        for s in self._free_symbols(expr):
            if s in self._depends_on:
                found |= self._depends_on[s]
            elif s in self.variables:
                found.add(s)
        return frozenset(found)

    def diff(self, expr, variable):
        """Total derivative of ``expr`` with respect to one independent variable."""
        expr = sp.sympify(expr)
        terms = [self._partial(expr, variable)]
        for s in sorted(self._free_symbols(expr) & self.definitions.keys(), key=sp.default_sort_key):
            if variable not in self._depends_on[s]:
                continue
            inner = self.derivative(s, variable)
            if inner != 0:
                terms.append(self._partial(expr, s) * inner)
        # One sum of every term (adding them one at a time re-sorts the growing sum each time).
        return sp.Add(*terms)

    def _free_symbols(self, expr) -> frozenset:
        return _free_symbols(expr, self._free)

    def _partial(self, expr, symbol):
        key = (expr, symbol)
        if key not in self._partials:
            self._partials[key] = partial_derivative(expr, symbol, self._free)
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
        stack = [s for e in exprs for s in self._free_symbols(sp.sympify(e)) if s in self.definitions]
        while stack:
            s = stack.pop()
            if s in needed:
                continue
            needed.add(s)
            stack.extend(self._uses[s] - needed)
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
