"""The presented equations (``flexaero latex``, the docs' equations page) equal the emitted code.

The presentation rewrites each named quantity (trigonometric identities, collected terms);
here every presented form is evaluated at random states and parameters and compared with
the generated NumPy kernels (mass matrix, forcing) and with the emitted definition of the
quantity it names (everything else).
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import sympy as sp
from flexaero_sym.derive import latex
from flexaero_sym.derive import model as model_module
from flexaero_sym.derive.graph import sgn


class _Point:
    """Expressions of the model's symbols at one point, to 30 digits.

    Every named intermediate (and presented symbol) is evaluated once, from its definition,
    and reused by every expression that needs it: the expansion of each expression into the
    model's symbols has the same value, but is far too large a tree to walk for each one.
    """

    def __init__(self, model, values):
        self.graph = model.graph
        self.known = {s: sp.Float(v, 30) for s, v in values.items()}
        for symbol, definition in latex.presentation_definitions(model).items():
            self.known[symbol] = self.value(definition)

    def _substitute(self, expr):
        # The locally constant sign is numpy.sign in the kernels.
        return expr.replace(sgn, sp.sign).xreplace(self.known).evalf(30)

    def value(self, expr):
        """``expr`` (presented symbols and named intermediates allowed) at this point."""
        expr = sp.sympify(expr)
        for s in self.graph.closure([expr]):
            if s not in self.known:
                self.known[s] = self._substitute(self.graph.definitions[s])
        return complex(self._substitute(expr))


@pytest.mark.parametrize("n_booms", [1, 2])
def test_presented_forms_equal_emitted(n_booms):
    model = model_module.build(n_booms)
    kernels = importlib.import_module(f"flexaero_sym.generated.booms_{n_booms}")
    rng = np.random.default_rng(n_booms)
    for _ in range(2):
        q = rng.uniform(-1.0, 1.0, n_booms + 1)
        qd = rng.uniform(-0.1, 0.1, n_booms + 1)
        qdd = rng.uniform(-0.1, 0.1, n_booms + 1)  # E = f - M theta_ddot in the Jacobians
        u = float(rng.uniform(-1.0, 1.0))
        p = rng.uniform(0.5, 2.0, len(model.parameters))
        values = {**dict(zip(model.q, q)), **dict(zip(model.qd, qd)), **dict(zip(model.qdd, qdd)),
                  model.u: u,
                  **dict(zip(model.parameters, p))}
        emitted = {}
        M = kernels.mass_matrix(q, p)
        f = kernels.forcing(q, qd, u, p)
        for j in range(n_booms + 1):
            emitted[model.forcing[j]] = f[j]
            for k in range(n_booms + 1):
                emitted[model.mass_matrix[j][k]] = M[j, k]
        point = _Point(model, values)
        checked = 0
        for _, quantities in latex.presented(model):
            for quantity in quantities:
                if quantity.symbol is None or quantity.symbol not in model.graph.definitions:
                    continue
                want = emitted.get(quantity.symbol)
                if want is None:
                    want = point.value(quantity.symbol)
                got = point.value(quantity.rhs)
                assert got == pytest.approx(complex(want), rel=1e-9, abs=1e-9), quantity.lhs
                checked += 1
        assert checked >= len(emitted)
