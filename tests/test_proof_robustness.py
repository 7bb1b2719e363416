"""Robustness draws (docs/theory/control.md §3) recomputed and tested for their distributions.

Each draw's closed loop is rebuilt here from its drawn parameters: the configuration with
those values, its linear model, and the closed-loop matrix written out in this file (state
feedback ``A − B K``; LQG's block matrix of plant and estimator), whose eigenvalues give the
draw's max Re λ and, counted, the stable fraction. The drawn values are tested against the
distributions the page names with Kolmogorov–Smirnov tests (``scipy.stats.kstest``), the
log-uniform ones on their logarithm; clipping of unit fractions (an atom of the right mass
at the bound, uniform below it), the hub aero-centre offset, and the accommodation draws of
every gas-surface model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.stats

import flexaero_sym as fx

# A draw is rejected only below this p-value: with the seeds fixed the tests are
# deterministic, and a wrong width or shape of the distribution gives p < 1e-10 at 4000 draws.
P_MIN = 1e-3
DRAWS = 4000


def _ks(sample, low, high):
    return scipy.stats.kstest(sample, scipy.stats.uniform(loc=low, scale=high - low).cdf).pvalue


def _design():
    cfg = fx.default_config()
    return cfg, fx.design_controller(cfg, "pd", k_p=0.5, k_d=100.0)


@pytest.fixture(scope="module")
def paper_draws():
    cfg, ctrl = _design()
    return cfg, fx.robustness(cfg, ctrl, draws=DRAWS, seed=7)


def test_every_draw_has_the_distribution_of_the_page(paper_draws):
    cfg, res = paper_draws
    v = res.parameters
    for i in range(cfg.n_booms):
        boom = f"booms[{i}]"
        cases = [
            (v[f"{boom}.stiffness"] / cfg.value(f"{boom}.stiffness"), 0.7, 1.3),  # ±30 %
            (np.log(v[f"{boom}.damping"] / cfg.value(f"{boom}.damping")), math.log(0.5), math.log(2.0)),
            (v[f"{boom}.area"] / cfg.value(f"{boom}.area"), 0.8, 1.2),  # ±20 %
            (v[f"{boom}.rebound"] - cfg.value(f"{boom}.rebound"), -0.25, 0.25),
            (v[f"{boom}.specular_fraction"] - cfg.value(f"{boom}.specular_fraction"), -0.2, 0.2),
        ]
        for sample, low, high in cases:
            assert sample.shape == (DRAWS,)
            assert _ks(sample, low, high) > P_MIN
            assert low <= sample.min() and sample.max() <= high
    assert _ks(np.log(v["atmosphere.density"] / cfg.value("atmosphere.density")), math.log(0.5),
               math.log(2.0)) > P_MIN
    # the hub aero-centre offset: ±0.25 m on x about the nominal
    assert _ks(v["body.aero_center[0]"] - cfg.value("body.aero_center[0]"), -0.25, 0.25) > P_MIN
    # a uniform (not log-uniform) damping draw, or a ±30 % width on the area, is told apart
    damping = v["booms[0].damping"] / cfg.value("booms[0].damping")
    assert _ks(damping, 0.5, 2.0) < 1e-10
    assert _ks(v["booms[0].area"] / cfg.value("booms[0].area"), 0.7, 1.3) < 1e-10
    # every parameter and every boom drawn independently
    stack = np.array([np.argsort(np.argsort(x)) for x in v.values()], float)
    rank_corr = np.corrcoef(stack)
    assert np.abs(rank_corr - np.eye(len(v))).max() < 4 / math.sqrt(DRAWS) * 1.5


def test_draws_recomputed_by_hand_and_the_stable_fraction_counted():
    """Every draw's max Re λ from ``A − B K`` of its own configuration (PD: K = [k_p, 0, 0,
    k_d, 0, 0] with k_p = 0); the stable fraction is the count of those below zero. The design is chosen
    (the hub's aero centre 1 m ahead of its centre of mass, rate feedback only) so that the
    aero-centre and density draws put a fair share of the plants on each side."""
    cfg = fx.default_config().with_values({"body.aero_center": [1.0, 0.0]})
    ctrl = fx.design_controller(cfg, "pd", k_p=0.0, k_d=100.0)
    draws = 60
    res = fx.robustness(cfg, ctrl, draws=draws, seed=3)
    K = np.zeros((1, 6))
    K[0, 3] = 100.0
    model = fx.model_for(cfg)
    by_hand = []
    for i in range(draws):
        one = cfg.with_values({path: float(values[i]) for path, values in res.parameters.items()})
        lin = model.linearize(one)
        by_hand.append(scipy.linalg.eigvals(lin.A - lin.B @ K).real.max())
    by_hand = np.array(by_hand)
    np.testing.assert_allclose(res.max_real_eigenvalue, by_hand, rtol=1e-9, atol=1e-13)
    stable = int((by_hand < 0).sum())
    assert 0.2 * draws < stable < 0.8 * draws
    assert res.stable_fraction == stable / draws
    assert res.worst_max_real_eigenvalue == pytest.approx(by_hand.max(), rel=1e-9)
    assert res.worst[0]["index"] == int(np.argmax(by_hand))


def test_lqg_draws_by_hand_from_the_block_matrix():
    """LQG: the closed loop of plant and filter, ``[[A, −B K], [L C, A − B K − L C]]``
    with x̂ the estimate and the filter on the nominal (design) model, for a sample of draws."""
    cfg = fx.default_config()
    ctrl = fx.design_controller(cfg, "lqg")
    res = fx.robustness(cfg, ctrl, draws=12, seed=5)
    comp = {k: np.asarray(ctrl.compensator[k]) for k in "ABCD"}
    C = np.asarray(ctrl.measurement_matrix)
    K, L = np.atleast_2d(ctrl.K), np.asarray(ctrl.L)
    nominal = fx.model_for(cfg).linearize(cfg)
    model = fx.model_for(cfg)
    for i in range(12):
        one = cfg.with_values({path: float(values[i]) for path, values in res.parameters.items()})
        lin = model.linearize(one)
        A, B = lin.A, lin.B
        # the filter is built on the nominal (design) model: A_c = A₀ − B₀ K − L C
        np.testing.assert_allclose(comp["A"], nominal.A - nominal.B @ K - L @ C, rtol=1e-10,
                                   atol=1e-12 * np.abs(comp["A"]).max())
        block = np.block([[A, -B @ K], [L @ C, nominal.A - nominal.B @ K - L @ C]])
        assert scipy.linalg.eigvals(block).real.max() == pytest.approx(res.max_real_eigenvalue[i], rel=1e-8)


@pytest.mark.parametrize("rebound, specular", [(0.9, 0.05)])
def test_unit_fractions_are_clipped_with_an_atom_at_the_bound(rebound, specular):
    """Rebound 0.9 + U(−0.25, 0.25) is cut at 1: mass (0.9 + 0.25 − 1)/0.5 = 0.3 there and
    uniform on [0.65, 1) below; specular fraction 0.05 + U(−0.2, 0.2) cut at 0: mass 0.375."""
    cfg = fx.default_config().with_values({"booms[0].rebound": rebound, "booms[1].specular_fraction": specular})
    ctrl = fx.design_controller(cfg, "pd", k_p=28.0, k_d=800.0)
    v = fx.robustness(cfg, ctrl, draws=DRAWS, seed=11).parameters
    _check_clipped(v["booms[0].rebound"], rebound, 0.25)
    _check_clipped(v["booms[1].specular_fraction"], specular, 0.2)


def _check_clipped(sample, nominal, half):
    low, high = nominal - half, nominal + half
    assert 0.0 <= sample.min() and sample.max() <= 1.0
    if high > 1.0:
        atom, mass, inside = sample == 1.0, (high - 1.0) / (2 * half), (low, 1.0)
    else:
        atom, mass, inside = sample == 0.0, (0.0 - low) / (2 * half), (0.0, high)
    n = sample.size
    assert abs(atom.mean() - mass) < 4 * math.sqrt(mass * (1 - mass) / n)
    assert _ks(sample[~atom], *inside) > P_MIN


@pytest.mark.parametrize("model, nominal", [
    ("sentman", {"energy_accommodation": 0.98, "wall_temperature_ratio": 0.3}),
    ("schaaf_chambre", {"normal_accommodation": 0.5, "tangential_accommodation": 0.97,
                        "wall_temperature_ratio": 0.3}),
])
def test_accommodation_draws_of_every_gas_surface_model(model, nominal):
    """±0.05 on each accommodation coefficient, clipped to [0, 1]; the paper model's rebound and
    specular fraction are not drawn for the other models (they do not use them)."""
    data = fx.default_config().to_dict()
    data["gas_surface"] = {"model": model, **nominal}
    cfg = fx.load_config(data)
    ctrl = fx.design_controller(cfg, "pd", k_p=28.0, k_d=800.0)
    res = fx.robustness(cfg, ctrl, draws=DRAWS, seed=13)
    v = res.parameters
    keys = {k for k in nominal if k.endswith("accommodation")}
    assert {p for p in v if p.startswith("gas_surface.")} == {f"gas_surface.{k}" for k in keys}
    assert not any(p.endswith(("rebound", "specular_fraction")) for p in v)
    for key in keys:
        sample = v[f"gas_surface.{key}"]
        if nominal[key] + 0.05 > 1.0:
            _check_clipped(sample, nominal[key], 0.05)
        else:
            assert _ks(sample - nominal[key], -0.05, 0.05) > P_MIN


def test_paper_model_draws_no_accommodation(paper_draws):
    _, res = paper_draws
    assert not any(p.startswith("gas_surface.") for p in res.parameters)
