"""Eigenvalue sensitivities from symbolic Jacobians against finite differences of eigenvalues."""

import json

import numpy as np
import pytest
from conftest import random_config

import flexaero_sym as fx
from flexaero_sym.analysis.eigen_perturbation import eigenvalue_derivatives
from flexaero_sym.cli import main
from flexaero_sym.model.linear import assemble


def _matched_eigenvalues(model, cfg):
    return model.linearize(cfg).eigenvalues()


def _finite_difference(model, cfg, path, value, index, base_eigs):
    """Central difference of eigenvalue `index` in the configuration value at `path`."""
    h = 1e-6 * abs(value) if value != 0 else 1e-6
    plus = _matched_eigenvalues(model, cfg.with_values({path: value + h}))
    minus = _matched_eigenvalues(model, cfg.with_values({path: value - h}))
    target = base_eigs[index]
    # Follow the eigenvalue by proximity (the sorted order may swap between modes).
    lam_plus = plus[np.argmin(abs(plus - target))]
    lam_minus = minus[np.argmin(abs(minus - target))]
    return (lam_plus - lam_minus) / (2 * h)


@pytest.mark.parametrize("n_booms,seed", [(1, 0), (2, 1), (3, 2), (4, 3)])
def test_sensitivities_match_finite_differences(n_booms, seed):
    cfg = random_config(np.random.default_rng(seed), n_booms)
    model = fx.model_for(cfg, "c")
    result = fx.eigenvalue_sensitivities(cfg)
    eigs = model.linearize(cfg).eigenvalues()
    np.testing.assert_allclose(result.eigenvalues, eigs, rtol=1e-10, atol=1e-12)
    index = result.least_stable
    assert not result.repeated[index]
    scale = np.abs(result.derivatives[index]).max()
    for k, path in enumerate(result.paths):
        fd = _finite_difference(model, cfg, path, result.values[k], index, eigs)
        assert abs(result.derivatives[index, k] - fd) <= 1e-5 * scale + 1e-6 * abs(fd), path


def test_raw_derivatives_match_differences_of_the_raw_parameter_array():
    """The model-level derivatives (used by the design tools) in raw units, by central
    differences of A assembled straight from the parameter array: no configuration in between."""
    cfg = random_config(np.random.default_rng(7), 2)
    model = fx.model_for(cfg, "c")
    p = model.parameter_array(cfg)
    result = eigenvalue_derivatives(model, p)
    q = np.zeros(model.n_q)
    eigs = assemble(model, q, p).eigenvalues()
    np.testing.assert_allclose(result.eigenvalues, eigs, rtol=1e-10, atol=1e-12)
    assert len(result.rows) == result.derivatives.shape[1] < len(p)  # the flight condition is not differentiated
    for j, k in enumerate(result.rows):
        h = 1e-6 * abs(p[k]) if p[k] != 0 else 1e-6
        moved = []
        for sign in (1, -1):
            shifted = p.copy()
            shifted[k] += sign * h
            lam = assemble(model, q, shifted).eigenvalues()
            moved.append(lam[np.argmin(np.abs(lam[:, None] - eigs[None, :]), axis=0)])
        fd = (moved[0] - moved[1]) / (2 * h)
        scale = np.abs(result.derivatives).max(axis=1)
        assert np.all(np.abs(result.derivatives[:, j] - fd) <= 1e-5 * scale + 1e-6 * np.abs(fd)), model.parameters[k]["path"]


def test_all_modes_and_gas_surface_model():
    cfg = fx.default_config().with_values({
        "gas_surface.model": "schaaf_chambre", "gas_surface.normal_accommodation": 0.9,
        "gas_surface.tangential_accommodation": 0.8, "gas_surface.wall_temperature_ratio": 0.5,
        "booms[1].stiffness": 3.3})
    model = fx.model_for(cfg, "c")
    result = fx.eigenvalue_sensitivities(cfg)
    eigs = model.linearize(cfg).eigenvalues()
    for index in range(eigs.size):
        scale = np.abs(result.derivatives[index]).max()
        for path in ("body.area", "booms[1].stiffness", "gas_surface.normal_accommodation",
                     "booms[0].neutral_angle", "body.aero_center[0]"):
            k = result.paths.index(path)
            fd = _finite_difference(model, cfg, path, result.values[k], index, eigs)
            assert abs(result.derivatives[index, k] - fd) <= 1e-5 * scale, (index, path)


def test_cli_json_and_plot(tmp_path, capsys):
    plot = tmp_path / "bars.png"
    assert main(["sensitivity", "paper_2boom", "--json", "--plot", str(plot)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {"eigenvalue", "eigenvalue_index", "repeated", "parameters"}
    # 12 globals + the hub's two second moments + 11 per boom; the flight condition (flight.*) is not
    # differentiated
    assert len(report["parameters"]) == 12 + 2 + 11 * 2
    assert not any(r["path"].startswith("flight.") for r in report["parameters"])
    scaled = [abs(r["scaled_real"]) for r in report["parameters"]]
    assert scaled == sorted(scaled, reverse=True)
    assert plot.stat().st_size > 5_000
    assert main(["sensitivity", "paper_2boom", "--top", "0"]) == 2


def test_batched_configuration_rejected():
    cfg = fx.default_config().with_values({"body.area": np.array([1.0, 2.0])})
    with pytest.raises(ValueError, match="batched"):
        fx.eigenvalue_sensitivities(cfg)
