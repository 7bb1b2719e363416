"""The fused kernels (docs/CONTRACT.md) against the separate ones.

* ``linearization(q, p)`` gives the A, B, F0 that :func:`linear.assemble` builds from M, f
  and the Jacobian pieces, to round-off, in both backends and for the gas-surface models;
* ``rhs(x, u, p)`` gives ``[θ̇, Model.accelerations]``;
* the C kernel writes into strided caller arrays; bad ``out`` arrays are refused.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from conftest import BOOM_COUNTS, random_config

import flexaero_sym as fx
from flexaero_sym.errors import InvalidInputError
from flexaero_sym.gas_surface import GAS_SURFACE_MODELS
from flexaero_sym.model.linear import assemble, assemble_fused

P = 6
RTOL = 1e-12
BACKENDS = ("numpy", "c") if shutil.which("cc") else ("numpy",)


def _points(rng, model, n_booms, gas_surface="paper"):
    cfgs = [random_config(rng, n_booms) for _ in range(P)]
    if gas_surface != "paper":
        cfgs = [c.with_values(GAS_SURFACE_MODELS[gas_surface].typical_values()) for c in cfgs]
    p = np.stack([model.parameter_array(c) for c in cfgs])
    q = rng.uniform(-0.6, 0.6, (P, model.n_q))
    return q, p


def _assert_close(got, expected, name):
    scale = np.max(np.abs(expected.reshape(P, -1)), axis=1)
    err = np.max(np.abs(got - expected).reshape(P, -1), axis=1)
    assert np.all(err <= RTOL * np.maximum(scale, 1e-300)), (name, err / scale)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_linearization_matches_separate_kernels(n_booms, backend):
    rng = np.random.default_rng(700 + n_booms)
    model = fx.load_model(n_booms, backend)
    q, p = _points(rng, model, n_booms)
    fused, separate = assemble_fused(model, q, p), assemble(model, q, p)
    for name in ("A", "B", "F0"):
        _assert_close(getattr(fused, name), getattr(separate, name), name)
    np.testing.assert_array_equal(fused.x_op, separate.x_op)


@pytest.mark.parametrize("gas_surface", ["sentman", "schaaf_chambre"])
def test_linearization_of_gas_surface_models(gas_surface):
    rng = np.random.default_rng(710)
    model = fx.load_model(2, BACKENDS[-1], gas_surface=gas_surface)
    q, p = _points(rng, model, 2, gas_surface)
    fused, separate = assemble_fused(model, q, p), assemble(model, q, p)
    for name in ("A", "B", "F0"):
        _assert_close(getattr(fused, name), getattr(separate, name), name)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_rhs_matches_accelerations(n_booms, backend):
    rng = np.random.default_rng(720 + n_booms)
    model = fx.load_model(n_booms, backend)
    q, p = _points(rng, model, n_booms)
    qd = rng.uniform(-0.5, 0.5, q.shape)
    u = rng.uniform(-1.0, 1.0, P)
    xdot = model.rhs(np.concatenate([q, qd], axis=-1), u, p)
    np.testing.assert_array_equal(xdot[:, :model.n_q], qd)
    _assert_close(xdot[:, model.n_q:], model.accelerations(q, qd, u, p), "rhs")
    bound, out = model.bind_rhs(u, p), np.empty((P, 2 * model.n_q))
    bound(np.ascontiguousarray(np.concatenate([q, qd], axis=-1)), out)
    np.testing.assert_array_equal(out, xdot)


def test_c_and_numpy_fused_kernels_agree():
    if "c" not in BACKENDS:
        pytest.skip("no C compiler")
    rng = np.random.default_rng(730)
    numpy_model, c_model = fx.load_model(3, "numpy"), fx.load_model(3, "c")
    q, p = _points(rng, numpy_model, 3)
    for got, expected, name in zip(c_model.linearization(q, p), numpy_model.linearization(q, p), "AB0"):
        _assert_close(got, expected, name)


@pytest.mark.parametrize("backend", BACKENDS)
def test_linearization_writes_strided_outputs(backend):
    rng = np.random.default_rng(740)
    model = fx.load_model(2, backend)
    q, p = _points(rng, model, 2)
    expected = model.linearization(q, p)
    A = np.full((2 * P, 6, 6), -1.0)[::2]  # every other block of a larger buffer
    B, F0 = np.empty((P, 6, 1)), np.empty((P, 8))[:, :6]
    model.linearization(q, p, out=(A, B, F0))
    for got, want in zip((A, B, F0), expected):
        np.testing.assert_array_equal(got, want)


def test_bad_out_arrays_are_refused():
    model = fx.load_model(2)
    p = model.parameter_array(fx.default_config())
    with pytest.raises(InvalidInputError, match="out"):
        model.linearization(np.zeros(3), p, out=(np.empty((5, 5)), np.empty((6, 1)), np.empty(6)))
    with pytest.raises(InvalidInputError, match="'x'"):
        model.rhs(np.zeros(5), 0.0, p)
    with pytest.raises(InvalidInputError, match="bind_rhs"):
        model.bind_rhs(np.zeros(2), p[None, :])
