"""The generator's own differentiation and its worker steps.

``graph.partial_derivative`` replaces ``sympy.diff`` inside the chain rule; here it is checked
against ``sympy.diff`` itself (structurally where SymPy's evaluation agrees, numerically
always) on the model's real definitions and on hand-made expressions with every node type.
``lowering.op_count`` replaces ``sympy.count_ops`` for the op counts the emitted files quote;
it is checked against ``sympy.count_ops`` on hand-made expressions with every branch of its
rules and on every lowered expression of the N = 1 models (planar and spatial).
``workers.run`` must give the serial results in order. That a rendering does not depend on
the number of workers is checked in tests/test_cli.py: ``flexaero generate`` on two workers
reproduces the committed files, which were rendered on one.
"""

from __future__ import annotations

import random

import pytest
import sympy as sp
from flexaero_sym.derive import linearize, lowering, spatial, workers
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


def test_op_count_is_sympy_count_ops_on_every_branch():
    x, y, z = sp.symbols("x y z", real=True)
    expressions = [sp.S.One, sp.S.Zero, sp.Integer(-3), sp.Rational(-2, 3), sp.Rational(1, 2), x, -x, -2 * x,
                   x - y, -x - y, -x + y, x * y * z, -x * y / z, 2 / x, -2 / (x * y), x / 3, x ** 2, 1 / x,
                   x ** -2 * y, sp.exp(x), sp.exp(-x) * y, sp.E, sp.E * x, sp.sqrt(x + y), 1 / sp.sqrt(x),
                   sp.sin(x) ** 2 - sp.cos(y) / (x + 1), sp.atan2(-x, y), sgn(x - y) * (y - x), sp.erf(x / y),
                   sp.Max(x, y, z), -3 * x * (y + 2 * z), (x - y) / (x + y) - 1, sp.Float(-1.5) * x]
    for expr in expressions:
        assert lowering.op_count([expr]) == sp.count_ops(expr), expr
    assert lowering.op_count(expressions) == sum(sp.count_ops(e) for e in expressions)


@pytest.mark.parametrize("build", [lambda: model_module.build(1, "sentman"), lambda: spatial.build(1)],
                         ids=["planar_sentman", "spatial"])
def test_op_count_is_sympy_count_ops_on_the_lowered_model(build):
    model = build()
    jac = linearize.jacobians(model)
    checked = 0
    for nested in (model.mass_matrix, model.forcing, jac["jacobian_q"], model.boom_force, model.boom_flow_angle):
        entries = [e for row in nested for e in (row if isinstance(row, (list, tuple)) else [row])]
        assignments, outputs = lowering.lower(model, entries)
        for expr in [rhs for _, rhs in assignments] + list(outputs):
            assert lowering.op_count([expr]) == sp.count_ops(expr), expr
            checked += 1
    assert checked > 300
