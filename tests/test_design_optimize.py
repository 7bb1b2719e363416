"""fx.optimize_design: the optimum against an exhaustive grid search by the plain sweep route."""

from __future__ import annotations

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym.design.optimize import design_objective, parse_constraint
from flexaero_sym.studies.common import base_config

VARY = {"pair.neutral_angle": (91.0, 179.0), "boom_defaults.hinge[0]": (-4.0, -0.5)}


def grid(cfg, measures=("stability", "deflection")):
    angles, hinges = np.linspace(91.0, 179.0, 89), np.linspace(-4.0, -0.5, 36)
    ds = fx.sweep(cfg, {"pair.neutral_angle": angles, "boom_defaults.hinge[0]": hinges}, measures=measures,
                  progress=False)
    return ds, angles, hinges


def plain_alpha(cfg, values):
    c = cfg.with_values(values)
    return float(fx.model_for(c).linearize(c).max_real_eigenvalue())


def test_two_variable_optimum_beats_the_grid():
    cfg = base_config("paper_2boom")
    result = fx.optimize_design(cfg, VARY, starts=3)
    ds, angles, hinges = grid(cfg, ("stability",))
    alpha = ds["max_real_eigenvalue"].values
    best = np.unravel_index(np.argmin(alpha), alpha.shape)
    # ours is at least as good as every grid point, and where the grid's best is
    assert result.objective <= alpha.min() + 1e-12 * abs(alpha.min())
    assert abs(result.values["pair.neutral_angle"] - angles[best[0]]) <= angles[1] - angles[0]
    assert abs(result.values["boom_defaults.hinge[0]"] - hinges[best[1]]) <= hinges[1] - hinges[0]
    assert result.objective == pytest.approx(plain_alpha(cfg, result.values), rel=1e-10)
    assert result.start_objective == pytest.approx(plain_alpha(cfg, {}), rel=1e-10)
    assert result.converged and result.check["optimum_is_best"]
    assert "boom_defaults.hinge[0]=lo" in result.active
    assert result.evaluations < alpha.size / 10
    assert set(result.to_json()) == {"values", "objective", "start_objective", "evaluations", "converged"}


def test_deflection_constraint_is_respected_and_the_optimum_beats_the_feasible_grid():
    cfg = base_config("paper_2boom")
    limit = 3.0  # the unconstrained optimum bends the booms by 4.1 deg
    result = fx.optimize_design(cfg, VARY, constraints=[f"deflection<={limit}"], starts=4)
    ds, angles, hinges = grid(cfg)
    alpha = ds["max_real_eigenvalue"].values
    deflection = np.abs(ds["static_deflection_deg"].values[..., 1:]).max(axis=-1)
    feasible = deflection <= limit
    assert feasible.any() and not feasible.all()
    c = cfg.with_values(result.values)
    ours = np.abs(fx.model_for(c).linearize(c).static_deflection(degrees=True)[1:]).max()
    assert ours <= limit + 1e-6
    assert f"deflection<={limit:g}" in result.active
    assert result.objective <= alpha[feasible].min() + 1e-9 * abs(alpha[feasible].min())


def test_worst_case_over_frozen_pass_times():
    cfg = fx.load_config("paper_2boom_pass")
    times = [-200.0, 0.0, 200.0]
    vary = {"pair.neutral_angle": (100.0, 170.0)}
    result = fx.optimize_design(cfg, vary, times=times, starts=2)
    worst = max(plain_alpha(cfg.at_time(t, frozen=True), result.values) for t in times)
    assert result.objective == pytest.approx(worst, rel=1e-10)
    # no angle of a fine plain grid does better in the worst case
    angles = np.linspace(100.0, 170.0, 141)
    per_time = [fx.sweep(cfg.at_time(t, frozen=True), {"pair.neutral_angle": angles}, measures=("stability",),
                         progress=False)["max_real_eigenvalue"].values for t in times]
    assert result.objective <= np.max(per_time, axis=0).min() + 1e-12


def test_damping_ratio_objective_against_the_grid():
    cfg = base_config("paper_2boom")
    vary = {"pair.neutral_angle": (100.0, 170.0)}
    result = fx.optimize_design(cfg, vary, objective="damping_ratio", starts=2)
    angles = np.linspace(100.0, 170.0, 141)
    lam = fx.sweep(cfg, {"pair.neutral_angle": angles}, measures=("stability",), progress=False)["eigenvalues"].values
    least = (-lam.real / np.abs(lam)).min(axis=-1)  # ζ = −Re λ / |λ|, the least per angle
    assert result.objective >= least.max() - 1e-12


def test_constraint_parsing_and_errors():
    assert parse_constraint("log10_doc>=-8") == ("log10_doc", -8.0)
    with pytest.raises(fx.InvalidInputError, match="constraint"):
        parse_constraint("deflection>=3")
    with pytest.raises(fx.InvalidInputError, match="objective"):
        fx.optimize_design(base_config("paper_2boom"), VARY, objective="bogus")
    with pytest.raises(fx.InvalidInputError, match="vary"):
        fx.optimize_design(base_config("paper_2boom"), {"body.area": (2.0, 1.0)})


def test_spatial_model_by_finite_differences_against_the_grid():
    data = base_config("paper_2boom").to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [data["body"]["aero_center"][0], 0.0, data["body"]["aero_center"][1]]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
    cfg = fx.load_config(data)
    vary = {"pair.neutral_angle": (100.0, 170.0)}
    result = fx.optimize_design(cfg, vary, starts=2)
    assert result.derivative == "finite_difference"
    angles = np.linspace(100.0, 170.0, 141)
    # the spatial model's neutral roll is left out of α, as in the sweep's max_real_eigenvalue
    alpha = fx.sweep(cfg, {"pair.neutral_angle": angles}, measures=("stability",),
                     progress=False)["max_real_eigenvalue"].values
    assert result.objective <= alpha.min() + 1e-12
    assert result.objective == pytest.approx(plain_alpha(cfg, result.values), rel=1e-8)


def plain_margins(cfg, values):
    """(α, ζ_min) at each point of a stacked configuration, from numpy's eigenvalues of the plain
    route's A (with_values + Model.linearize), the test's own formula ζ = −Re λ/|λ|."""
    c = cfg.with_values(values)
    A = np.asarray(fx.model_for(c).linearize(c).A)
    lam = np.linalg.eigvals(A.reshape(-1, *A.shape[-2:]))
    return lam.real.max(axis=-1), (-lam.real / np.abs(lam)).min(axis=-1)


WEIGHTS = {"decay_rate": 4e5, "damping_ratio": 1e4}  # s, and dimensionless: both margins count


def weighted(alpha, zeta):
    return WEIGHTS["decay_rate"] * -alpha + WEIGHTS["damping_ratio"] * zeta


def test_weighted_margin_optimum_against_an_exhaustive_eigvals_grid():
    cfg = base_config("paper_2boom")
    result = fx.optimize_design(cfg, VARY, "weighted_margin", weights=WEIGHTS, starts=3)
    angles, hinges = np.linspace(91.0, 179.0, 89), np.linspace(-4.0, -0.5, 36)
    A, H = np.meshgrid(angles, hinges, indexing="ij")
    alpha, zeta = plain_margins(cfg, {"pair.neutral_angle": A.ravel(), "boom_defaults.hinge[0]": H.ravel()})
    margin = weighted(alpha, zeta).reshape(A.shape)
    best = np.unravel_index(np.argmax(margin), margin.shape)
    assert result.objective >= margin.max() - 1e-12 * abs(margin.max())
    assert abs(result.values["pair.neutral_angle"] - angles[best[0]]) <= angles[1] - angles[0]
    assert abs(result.values["boom_defaults.hinge[0]"] - hinges[best[1]]) <= hinges[1] - hinges[0]
    at = plain_margins(cfg, result.values)
    assert result.objective == pytest.approx(weighted(*at)[0], rel=1e-10)
    assert result.weights == WEIGHTS and result.check["optimum_is_best"]
    # the combination lies between the two single-margin optima in the pair angle
    single = [fx.optimize_design(cfg, VARY, name, starts=3).values["pair.neutral_angle"]
              for name in ("spectral_abscissa", "damping_ratio")]
    assert min(single) - 1e-6 <= result.values["pair.neutral_angle"] <= max(single) + 1e-6


def test_weighted_margin_over_pass_times_takes_each_margins_worst_case():
    cfg = fx.load_config("paper_2boom_pass")
    times = [-200.0, 0.0, 200.0]
    vary = {"pair.neutral_angle": (100.0, 170.0)}
    result = fx.optimize_design(cfg, vary, "weighted_margin", weights=WEIGHTS, times=times, starts=2)
    angles = np.linspace(100.0, 170.0, 141)
    per_time = [plain_margins(cfg.at_time(t, frozen=True), {"pair.neutral_angle": angles}) for t in times]
    grid = weighted(np.max([a for a, _ in per_time], axis=0), np.min([z for _, z in per_time], axis=0))
    assert result.objective >= grid.max() - 1e-12 * abs(grid.max())
    at = [plain_margins(cfg.at_time(t, frozen=True), result.values) for t in times]
    assert result.objective == pytest.approx(
        weighted(max(a[0] for a, _ in at), min(z[0] for _, z in at)), rel=1e-10)


def test_default_weights_count_each_margin_in_its_start_value():
    cfg = base_config("paper_2boom")
    vary = {"pair.neutral_angle": (100.0, 170.0)}
    result = fx.optimize_design(cfg, vary, "weighted_margin", starts=1)
    alpha, zeta = (float(v[0]) for v in plain_margins(cfg, {}))
    assert result.weights["decay_rate"] == pytest.approx(1 / abs(alpha), rel=1e-10)
    assert result.weights["damping_ratio"] == pytest.approx(1 / abs(zeta), rel=1e-10)
    assert result.start_objective == pytest.approx(2.0, rel=1e-10)  # stable start: 1 + 1
    assert result.objective > result.start_objective


@pytest.mark.parametrize("objective", ["spectral_abscissa", "damping_ratio", "weighted_margin"])
def test_objective_gradient_against_central_differences_of_eigvals(objective):
    cfg = base_config("paper_2boom")
    point = {"pair.neutral_angle": 150.0, "boom_defaults.hinge[0]": -2.0}
    weights = WEIGHTS if objective == "weighted_margin" else None
    value, gradient = design_objective(cfg, point, objective, weights=weights)

    def plain(values):
        alpha, zeta = (float(v[0]) for v in plain_margins(cfg, values))
        return {"spectral_abscissa": alpha, "damping_ratio": zeta, "weighted_margin": weighted(alpha, zeta)}[objective]

    assert value == pytest.approx(plain(point), rel=1e-10)
    for path, h in (("pair.neutral_angle", 1e-4), ("boom_defaults.hinge[0]", 1e-5)):
        up, down = dict(point), dict(point)
        up[path] += h
        down[path] -= h
        assert gradient[path] == pytest.approx((plain(up) - plain(down)) / (2 * h), rel=1e-5)


def test_bad_weights_name_the_argument():
    cfg = base_config("paper_2boom")
    for weights in ({"decay": 1.0}, (1.0, -1.0), (0.0, 0.0), (1.0,), "x"):
        with pytest.raises(fx.InvalidInputError, match="weights"):
            fx.optimize_design(cfg, VARY, "weighted_margin", weights=weights)
    with pytest.raises(fx.InvalidInputError, match="weights"):
        fx.optimize_design(cfg, VARY, "spectral_abscissa", weights=(1.0, 1.0))
