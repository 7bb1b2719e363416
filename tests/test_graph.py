"""The generator's own differentiation and its worker steps.

``graph.partial_derivative`` replaces ``sympy.diff`` inside the chain rule; here it is checked
against ``sympy.diff`` itself (structurally where SymPy's evaluation agrees, numerically
always) on the model's real definitions and on hand-made expressions with every node type.
``workers.run`` must give the serial results in order. That a rendering does not depend on
the number of workers is checked in tests/test_cli.py: ``flexaero generate`` on two workers
reproduces the committed files, which were rendered on one.
"""

from __future__ import annotations

import random

import pytest
import sympy as sp
from flexaero_sym.derive import workers
from flexaero_sym.derive import model as model_module
from flexaero_sym.derive.graph import partial_derivative, sgn


def _equal_in_value(a, b, symbols, rng) -> bool:
    """``a == b`` at a few random points (sgn as SymPy's sign)."""
    a, b = (sp.sympify(e).replace(sgn, sp.sign) for e in (a, b))
    for _ in range(3):
        point = {s: sp.Float(rng.uniform(0.3, 1.7)) for s in symbols}
        scale = 1 + abs(complex(a.xreplace(point).evalf(30)))
        if abs(complex((a - b).xreplace(point).evalf(30))) > 1e-20 * scale:
            return False
    return True


def test_partial_derivative_matches_sympy_on_every_node_type():
    x, y, z = sp.symbols("x y z", real=True)
    rng = random.Random(0)
    expressions = [x ** 2 * sp.sin(x * y), sp.sqrt(x ** 2 + y ** 2), 1 / (x + z) ** 3, x ** y, sp.atan2(x, y),
                   sp.erf(x * z) * sp.exp(-x ** 2), sgn(x - y) * (x - y), sp.Abs(x) * y, -3 * x * (y + 2 * z),
                   sp.cos(x) ** 2 - sp.sin(y) / x]
    for expr in expressions:
        for s in (x, y, z):
            ours, theirs = partial_derivative(expr, s, {}), sp.diff(expr, s)
            assert _equal_in_value(ours, theirs, (x, y, z), rng), (expr, s)


def test_partial_derivative_is_sympy_diff_on_the_model():
    model = model_module.build(1)
    rng = random.Random(1)
    free = {}
    checked = 0
    for symbol, definition in list(model.graph.definitions.items())[:200]:
        for s in sorted(definition.free_symbols, key=lambda t: t.name)[:3]:
            ours, theirs = partial_derivative(definition, s, free), sp.diff(definition, s)
            assert ours == theirs or _equal_in_value(ours, theirs, ours.free_symbols | theirs.free_symbols, rng)
            checked += 1
    assert checked > 100


def test_workers_return_the_serial_results_in_order():
    steps = [(pow, (i, 2)) for i in range(7)]
    assert workers.run(steps, workers=2) == workers.run(steps, workers=1) == [i * i for i in range(7)]
