"""Monte Carlo of the pass: the bulk path against single simulate_pass calls draw by draw, the
same seed on two executors, probabilities against their binomial law, and the clear errors."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest
import scipy.stats
import xarray as xr
from conftest import FLEXAERO

import flexaero_sym as fx
from flexaero_sym.flight.delta_v import pass_delta_v
from flexaero_sym.flight.dispersions import draw, nominal_config
from flexaero_sym.environment.perturbation import with_perturbation_seed
from flexaero_sym.flight.heating import heat_load, pass_heat_flux

WINDOW = [-20.0, 20.0]


@pytest.fixture(scope="module")
def mission():
    return fx.load_config("paper_2boom_mission").with_values({"orbit.window": WINDOW})


@pytest.fixture(scope="module")
def lqg(mission):
    return fx.design_controller(nominal_config(mission).at_time(0.0, frozen=True), "lqg")


def _single(cfg, controller, drawn, i):
    """Draw i flown alone: its values, density seed, noise seed and initial offset by hand."""
    flown = with_perturbation_seed(cfg.with_values({k: float(v[i]) for k, v in drawn.values.items()}),
                                   int(drawn.perturbation_seeds[i]))
    model = fx.model_for(flown)
    x0 = model.linearize(flown.at_time(WINDOW[0], frozen=True), point="trim").x_op + drawn.initial_state[i]
    run = fx.simulate_pass(flown, controller, seed=int(drawn.noise_seeds[i]), x0=x0,
                           design_config=nominal_config(cfg))
    p = model.parameter_array(flown.at_time(run.t))
    flux = pass_heat_flux(model, flown.thermal, run.theta, run.theta_dot, p)
    return run.summary(), pass_delta_v(model, run.t, run.theta, run.theta_dot, p), heat_load(run.t, flux)


def test_bulk_equals_single_passes_draw_by_draw(mission, lqg):
    res = fx.monte_carlo(mission, lqg, draws=4, seed=11, chunk_size=3)
    ds = res.dataset
    drawn = draw(mission, 0, 4, 11)
    np.testing.assert_array_equal(ds["drawn"].values, np.stack([drawn.values[p] for p in ds["parameter"].values], -1))
    for i in range(4):
        summary, dv, load = _single(mission, lqg, drawn, i)
        assert float(ds["peak_pointing_error_deg"][i]) == pytest.approx(summary["pointing_error_max_deg"], abs=1e-9)
        assert float(ds["peak_deflection_deg"][i]) == pytest.approx(max(summary["boom_deflection_max_deg"]), abs=1e-9)
        assert float(ds["max_abs_torque"][i]) == pytest.approx(summary["max_abs_torque"], abs=1e-12)
        assert float(ds["saturated_time"][i]) == pytest.approx(summary["saturated_time_s"], abs=1e-9)
        assert float(ds["delta_v"][i]) == pytest.approx(dv, rel=1e-10)
        np.testing.assert_allclose(ds["heat_load"].values[i], load, rtol=1e-10)
    req = mission.requirements
    expected = ((ds["peak_pointing_error_deg"] > req["max_pointing_error_deg"])
                | (ds["peak_deflection_deg"] > req["max_deflection_deg"])
                | (ds["heat_load"].max("surface") > req["max_heat_load"]))
    np.testing.assert_array_equal(ds["failed"].values, expected.values)


def test_same_seed_same_numbers_on_two_executors(mission, lqg):
    local = fx.monte_carlo(mission, lqg, draws=4, seed=5, chunk_size=2).dataset
    procs = fx.monte_carlo(mission, lqg, draws=4, seed=5, chunk_size=2, executor="processes", workers=2).dataset
    for name in ("drawn", "peak_pointing_error_deg", "peak_deflection_deg", "delta_v", "heat_load",
                 "pointing_error_band"):
        np.testing.assert_array_equal(local[name].values, procs[name].values)
    # another split into chunks: the same draws (the kernels see other batch sizes: rounding only)
    one_chunk = fx.monte_carlo(mission, lqg, draws=4, seed=5, chunk_size=4).dataset
    np.testing.assert_array_equal(local["drawn"].values, one_chunk["drawn"].values)
    np.testing.assert_allclose(local["peak_pointing_error_deg"].values, one_chunk["peak_pointing_error_deg"].values,
                               rtol=1e-12)


def test_failure_probability_within_its_binomial_interval():
    # Open loop, only the accommodation dispersed: every heat flux is α times the one at α = 1,
    # the hub's (face-on) the hottest, so P(fail) = P(α > 0.7) = 0.25 for α ~ U(0.1, 0.9).
    base = fx.load_config("paper_2boom_pass").with_values({"orbit.window": WINDOW})
    nominal_load = float(fx.monte_carlo(base, draws=1).dataset["heat_load"].sel(surface="hub")[0])
    data = base.to_dict()
    data["thermal"] = {"accommodation": 0.5}
    data["requirements"] = {"max_heat_load": 0.7 * nominal_load}
    data["dispersions"] = {"parameters": {"thermal.accommodation": {"distribution": "uniform", "half_width": 0.4}}}
    draws = 400
    ds = fx.monte_carlo(fx.load_config(data), draws=draws, seed=2).dataset
    alpha = ds["drawn"].sel(parameter="thermal.accommodation").values
    np.testing.assert_allclose(ds["heat_load"].sel(surface="hub").values, alpha * nominal_load, rtol=1e-12)
    np.testing.assert_array_equal(ds["failed"].values, alpha * nominal_load > 0.7 * nominal_load)
    count = int(ds["failure_count"].sel(requirement="any"))
    # the count against the binomial law of p = 0.25 (two-sided 99.9 %: a deterministic seed, no flake)
    low, high = scipy.stats.binom.ppf([0.0005, 0.9995], draws, 0.25)
    assert low <= count <= high
    # Clopper–Pearson from the beta quantiles
    ci = [float(ds["failure_ci_low"].sel(requirement="any")), float(ds["failure_ci_high"].sel(requirement="any"))]
    assert ci == pytest.approx([scipy.stats.beta.ppf(0.025, count, draws - count + 1),
                                scipy.stats.beta.ppf(0.975, count + 1, draws - count)], rel=1e-10)
    assert ci[0] < 0.25 < ci[1]
    assert int(ds["failure_count"].sel(requirement="pointing")) == 0  # no limit: never fails
    out = fx.MonteCarloResult(ds).to_json()
    assert out["failures"] == {"count": count, "probability": count / draws, "ci95": ci}
    assert out["heat_load"]["max"] == pytest.approx(float(ds["heat_load"].max()))
    assert out["heat_load"]["p95"] == pytest.approx(np.percentile(ds["heat_load"].max("surface"), 95))


def test_percentile_bands_start_at_the_dispersed_initial_state():
    base = fx.load_config("paper_2boom_pass").with_values({"orbit.window": WINDOW})
    data = base.to_dict()
    data["dispersions"] = {"initial_state": {"theta_b": {"distribution": "normal", "std": 0.5}}}
    ds = fx.monte_carlo(fx.load_config(data), draws=50, seed=4).dataset
    trim = fx.trim(base.at_time(WINDOW[0], frozen=True)).theta[0]
    start = np.degrees(trim + ds["initial_offset"].sel(state="theta_b").values)
    np.testing.assert_allclose(ds["pointing_error_band"].values[:, 0], np.percentile(start, [5, 50, 95]), rtol=1e-10)
    assert ds["initial_offset"].sel(state="theta_b").std() == pytest.approx(math.radians(0.5), rel=0.3)


def test_save_and_cli(tmp_path, mission):
    res = fx.monte_carlo(mission, draws=3, seed=1)
    back = xr.open_dataset(res.save(tmp_path / "mc.nc"))
    np.testing.assert_array_equal(back["delta_v"].values, res.dataset["delta_v"].values)
    res.plot(tmp_path / "mc.png")
    assert (tmp_path / "mc.png").stat().st_size > 0
    path = tmp_path / "mission.toml"
    path.write_text(fx.shipped_configs()["paper_2boom_mission"].read_text().replace(
        "window = [-600.0, 600.0]", f"window = {WINDOW}"))
    out = subprocess.run(FLEXAERO + ["montecarlo", str(path), "--draws", "3", "--seed", "1", "--json",
                                     "--out", str(tmp_path / "cli.nc")], check=True, capture_output=True, text=True)
    report = json.loads(out.stdout)
    assert sorted(report) == ["delta_v", "draws", "failures", "heat_load", "peak_deflection_deg",
                              "peak_pointing_error_deg", "seed"]
    assert sorted(report["failures"]) == ["ci95", "count", "probability"]
    assert sorted(report["delta_v"]) == ["max", "p50", "p95", "p99"]
    assert report["delta_v"] == pytest.approx(res.to_json()["delta_v"], rel=1e-12)  # the same draws


def test_clipped_draws_warn_and_stay_valid():
    data = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-5.0, 5.0]}).to_dict()
    data["dispersions"] = {"parameters": {"booms[0].damping": {"distribution": "normal", "std": 5.0}}}
    cfg = fx.load_config(data)
    with pytest.warns(RuntimeWarning, match=r"booms\[0\].damping"):
        ds = fx.monte_carlo(cfg, draws=20, seed=0).dataset
    assert float(ds["drawn"].min()) >= 0.0  # damping >= 0


def test_bad_input_names_the_field(mission, lqg):
    with pytest.raises(fx.InvalidInputError, match="draws"):
        fx.monte_carlo(mission, draws=0)
    with pytest.raises(fx.InvalidInputError, match="seed"):
        fx.monte_carlo(mission, draws=2, seed=-1)
    with pytest.raises(fx.ConfigError) as err:
        fx.monte_carlo(fx.default_config(), draws=2)
    assert err.value.key == "orbit"
    data = mission.to_dict()
    data["dispersions"]["parameters"]["orbit.perigee_altitude"] = {"distribution": "normal", "std": 1.0}
    with pytest.raises(fx.ConfigError) as err:
        fx.monte_carlo(fx.load_config(data), draws=2)
    assert err.value.key == "dispersions.parameters.orbit.perigee_altitude"
    saturating = fx.design_controller(nominal_config(mission).at_time(0.0, frozen=True), "saturating")
    with pytest.raises(fx.ControllerError, match="saturating"):
        fx.monte_carlo(mission, saturating, draws=2)
    with pytest.raises(fx.InvalidInputError, match="out"):
        fx.monte_carlo(mission, draws=1).save("mc.csv")
