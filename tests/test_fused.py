"""The fused kernels (docs/CONTRACT.md) against the separate ones.

* ``linearization(q, p)`` gives the A, B, F0 that :func:`linear.assemble` builds from M, f
  and the Jacobian pieces, to round-off, in both backends and for the gas-surface models;
* ``rhs(x, u, p)`` gives ``[θ̇, Model.accelerations]``;
* the C kernel writes into strided caller arrays; bad ``out`` arrays are refused;
* ``linearization``'s ``sin α`` output against the flow-angle kernel, and the one-pass
  neutral linearization with the edge-on points dropped against the test-first route.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
from conftest import BOOM_COUNTS, random_config

import flexaero_sym as fx
from flexaero_sym.errors import InvalidInputError
from flexaero_sym.gas_surface import GAS_SURFACE_MODELS
from flexaero_sym.model.linear import (assemble, assemble_fused, assemble_neutral, assemble_neutral_off_edge,
                                      edge_on_booms)
from flexaero_sym.model.models import Model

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


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("n_booms, gas_surface", [(4, "paper"), (2, "sentman")])
def test_linearization_writes_sin_alpha(backend, n_booms, gas_surface):
    """Each boom's sin α from the fused kernel (its own CSE: y / √(x² + y²)) against sin of the
    flow-angle kernel's atan2(y, x); asking for it leaves A, B, F0 as they were, to the bit."""
    rng = np.random.default_rng(745)
    model = fx.load_model(n_booms, backend, gas_surface=gas_surface)
    assert model.fused_outputs("linearization") == ("A", "B", "F0", "sin_alpha")
    q, p = _points(rng, model, n_booms, gas_surface)
    sin_alpha = np.full((P, n_booms), np.nan)
    with_sin = model.linearization(q, p, sin_alpha=sin_alpha)
    np.testing.assert_allclose(sin_alpha, np.sin(model.boom_flow_angle(q, np.zeros_like(q), p)), rtol=0, atol=4e-16)
    assert np.ptp(np.abs(sin_alpha)) > 0.1  # booms at different incidences
    for got, want in zip(with_sin, model.linearization(q, p)):
        assert got.tobytes() == want.tobytes()


def _without_sin_alpha(tmp_path, n_booms):
    """A copy of a shipped model whose manifest predates the sin α output (NumPy backend)."""
    source = fx.load_model(n_booms, "numpy").directory
    target = tmp_path / source.name
    shutil.copytree(source, target)
    manifest_path = target / "manifest.json"
    manifest = json.loads(manifest_path.read_text())
    for function in manifest["functions"]:
        if function["name"] == "linearization":
            function["outputs"] = function["outputs"][:3]
    manifest_path.write_text(json.dumps(manifest))
    return Model(target, "numpy")


@pytest.mark.parametrize("backend", BACKENDS)
def test_neutral_points_off_edge(backend, tmp_path):
    """One pass (linearize, then drop the edge-on points by the kernel's sin α) against the
    edge-on test first (edge_on_booms), then the other points: same mask, same bits; and the
    second route for a model generated before the sin α output."""
    model = fx.load_model(2, backend)
    angles = np.array([[30.0, 0.0], [180.0, 45.0], [10.0, -20.0], [0.0, 180.0], [90.0, 135.0]])
    cfg = fx.default_config()
    p = np.stack([model.parameter_array(cfg.with_values({"booms[0].neutral_angle": a, "booms[1].neutral_angle": b}))
                  for a, b in angles])
    q = np.zeros((len(p), 3))
    expected_ok = ~edge_on_booms(model, q, q, p).any(axis=-1)
    assert expected_ok.tolist() == [False, False, True, False, True]
    expected = assemble_neutral(model, p[expected_ok])
    older = _without_sin_alpha(tmp_path, 2)
    with pytest.raises(InvalidInputError, match="sin_alpha.*regenerate"):
        older.linearization(q, p, sin_alpha=np.empty((len(p), 2)))
    for route in (model, older):
        ok, lin = assemble_neutral_off_edge(route, p)
        assert ok.tolist() == expected_ok.tolist()
        for got, want in zip((lin.A, lin.B, lin.F0), (expected.A, expected.B, expected.F0)):
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=0)
            if route is model:
                assert got.tobytes() == want.tobytes()
        ok, lin = assemble_neutral_off_edge(route, p[~expected_ok])
        assert not ok.any() and lin is None
    # into caller arrays: with no edge-on point the linear model holds their rows
    out = (np.empty((2, 6, 6)), np.empty((2, 6, 1)), np.empty((2, 6)), np.empty((2, 2)))
    ok, lin = assemble_neutral_off_edge(model, p[expected_ok], out)
    assert ok.all() and lin.A is out[0]


def test_bad_out_arrays_are_refused():
    model = fx.load_model(2)
    p = model.parameter_array(fx.default_config())
    with pytest.raises(InvalidInputError, match="out"):
        model.linearization(np.zeros(3), p, out=(np.empty((5, 5)), np.empty((6, 1)), np.empty(6)))
    with pytest.raises(InvalidInputError, match="'x'"):
        model.rhs(np.zeros(5), 0.0, p)
    with pytest.raises(InvalidInputError, match="bind_rhs"):
        model.bind_rhs(np.zeros(2), p[None, :])
