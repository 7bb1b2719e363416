"""The density dispersions of a pass: the log-density process across seeds, the replayed profile,
and the configuration tables of the mission ([atmosphere.perturbation], [thermal],
[requirements], [dispersions])."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest
from conftest import FLEXAERO

import flexaero_sym as fx
from flexaero_sym.environment.perturbation import DensityFactor, with_perturbation_seed

SIGMA, TAU = 0.4, 10.0


def _mission_dict(**extra):
    data = fx.load_config("paper_2boom_pass").to_dict()
    data["atmosphere"]["perturbation"] = {"sigma": SIGMA, "correlation_time": TAU, "seed": 3}
    data.update(extra)
    return data


@pytest.fixture(scope="module")
def realizations():
    """4000 independent realizations (one seed each) on a 1 s grid over 30 s."""
    factors = [DensityFactor(sigma=SIGMA, correlation_time=TAU, time_step=1.0, window=(0.0, 30.0), seed=s)
               for s in range(4000)]
    return factors, np.stack([f.values for f in factors])


def test_density_factor_keeps_the_mean_at_grid_times_and_between(realizations):
    factors, values = realizations
    n = values.shape[0]
    # exp(δ − σ²/2) with δ ~ N(0, σ²): mean 1, standard deviation sqrt(e^{σ²} − 1)
    tolerance = 4 * math.sqrt(math.expm1(SIGMA**2)) / math.sqrt(n)
    for k in (0, 7, 30):
        assert abs(values[:, k].mean() - 1.0) < tolerance
    midway = np.array([f(12.5) for f in factors])  # linear between grid points: the mean is kept there too
    assert abs(midway.mean() - 1.0) < tolerance


def test_log_density_variance_and_correlation_at_lag_tau(realizations):
    _, values = realizations
    n = values.shape[0]
    delta = np.log(values) + 0.5 * SIGMA**2
    for k in (0, 15, 30):  # stationary from the first time on: δ_0 ~ N(0, σ²)
        # sampling error of a variance estimate of a normal: σ² sqrt(2/(n − 1))
        assert abs(delta[:, k].var(ddof=1) - SIGMA**2) < 4 * SIGMA**2 * math.sqrt(2 / (n - 1))
        assert abs(delta[:, k].mean()) < 4 * SIGMA / math.sqrt(n)
    lag = int(TAU)  # grid step 1 s
    rho = np.corrcoef(delta[:, 5], delta[:, 5 + lag])[0, 1]
    # large-sample standard error of a correlation coefficient: (1 − ρ²)/sqrt(n)
    assert abs(rho - math.exp(-1)) < 4 * (1 - math.exp(-2)) / math.sqrt(n)
    rho_two = np.corrcoef(delta[:, 0], delta[:, 2 * lag])[0, 1]
    assert abs(rho_two - math.exp(-2)) < 4 * (1 - math.exp(-4)) / math.sqrt(n)


def test_zero_sigma_is_the_smooth_model_and_the_factor_is_reproducible():
    flat = DensityFactor(sigma=0.0, correlation_time=TAU, time_step=2.0, window=(-10.0, 10.0), seed=1)
    assert np.array_equal(flat.values, np.ones(flat.times.size))
    a, b = (DensityFactor(sigma=0.2, correlation_time=TAU, time_step=2.0, window=(-10.0, 10.0), seed=5)
            for _ in range(2))
    assert np.array_equal(a.values, b.values)
    with pytest.raises(fx.InvalidInputError, match="outside orbit.window"):
        a(11.0)


def test_the_pass_flies_the_perturbed_density_everywhere():
    cfg = fx.load_config(_mission_dict())
    smooth = fx.load_config("paper_2boom_pass")
    window = cfg.orbit["window"]
    factor = DensityFactor(sigma=SIGMA, correlation_time=TAU, time_step=1.0, window=window, seed=3)
    t = np.array([-600.0, -123.4, 0.0, 250.5, 600.0])
    ratio = cfg.at_time(t).value("atmosphere.density") / smooth.at_time(t).value("atmosphere.density")
    np.testing.assert_allclose(ratio, factor(t), rtol=1e-13)
    ds = fx.flight_pass(cfg, times=t)
    np.testing.assert_allclose(ds["density"].values / smooth.at_time(t).value("atmosphere.density"), factor(t),
                               rtol=1e-13)
    other = with_perturbation_seed(cfg, 4)
    assert other.perturbation["seed"] == 4 and other.source == cfg.source
    assert not np.allclose(other.at_time(t).value("atmosphere.density"), cfg.at_time(t).value("atmosphere.density"),
                           rtol=1e-3, atol=0.0)


def test_cli_pass_seed_gives_the_perturbed_density(tmp_path):
    path = tmp_path / "mission.toml"
    text = fx.shipped_configs()["paper_2boom_pass"].read_text().replace(
        "window = [-600.0, 600.0]", "window = [-60.0, 60.0]")
    path.write_text(text + f"\n[atmosphere.perturbation]\nsigma = {SIGMA}\ncorrelation_time = {TAU}\n")

    def density(seed):
        out = subprocess.run(FLEXAERO + ["pass", str(path), "--points", "5", "--seed", str(seed), "--json"],
                             check=True, capture_output=True, text=True).stdout
        return np.array(json.loads(out)["density"])

    t = np.linspace(-60.0, 60.0, 5)
    smooth = fx.load_config("paper_2boom_pass").at_time(t).value("atmosphere.density")
    factor = DensityFactor(sigma=SIGMA, correlation_time=TAU, time_step=1.0, window=(-60.0, 60.0), seed=7)
    np.testing.assert_allclose(density(7) / smooth, factor(t), rtol=1e-12)


def test_time_table_atmosphere_replays_a_profile(tmp_path):
    # A log-linear profile: PCHIP in log ρ reproduces a straight line exactly between the samples.
    times = np.array([-100.0, -50.0, 0.0, 50.0, 100.0])
    rho = 6.7e-9 * np.exp(-(times + 100.0) / 40.0)
    table = tmp_path / "profile.csv"
    table.write_text("time_s,density\n" + "".join(f"{float(t)!r},{float(r)!r}\n" for t, r in zip(times, rho)))
    data = fx.load_config("paper_2boom_pass").to_dict()
    data["atmosphere"] = {"model": "time_table", "file": str(table), "thermal_speed": 700.0}
    data["orbit"]["window"] = [-100.0, 100.0]
    cfg = fx.load_config(data)
    t = np.array([-100.0, -75.0, -20.0, 30.0, 100.0])
    frozen = cfg.at_time(t)
    np.testing.assert_allclose(frozen.value("atmosphere.density"), 6.7e-9 * np.exp(-(t + 100.0) / 40.0), rtol=1e-12)
    assert np.all(frozen.value("atmosphere.thermal_speed") == 700.0)
    with pytest.raises(fx.InvalidInputError, match="outside the density profile"):
        fx.load_config({**data, "orbit": {**data["orbit"], "window": [-200.0, 100.0]}}).at_time(-150.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2,3\n4,5,6\n")
    with pytest.raises(fx.ConfigError, match="time_s, density") as err:
        fx.load_config({**data, "atmosphere": {**data["atmosphere"], "file": str(bad)}}).at_time(0.0)
    assert err.value.key == "atmosphere.file"
    with pytest.raises(fx.ConfigError) as err:
        fx.load_config({**data, "atmosphere": {**data["atmosphere"], "file": str(tmp_path / "none.csv")}})
    assert err.value.key == "atmosphere.file"


def test_mission_tables_round_trip_and_defaults():
    cfg = fx.load_config("paper_2boom_mission")
    assert fx.load_config(cfg.to_dict()) == cfg
    assert cfg != fx.load_config("paper_2boom_pass")
    plain = fx.load_config("paper_2boom_pass")
    assert dict(plain.thermal) == {"accommodation": 1.0, "wall_temperature_ratio": 0.6, "heat_capacity_ratio": 1.4}
    assert all(v == math.inf for v in plain.requirements.values())
    assert plain.perturbation is None and plain.dispersions is None
    assert "thermal" not in plain.to_dict() and "requirements" not in plain.to_dict()
    frozen = cfg.at_time(0.0)
    assert frozen.perturbation is None and frozen.dispersions is None  # a frozen condition is one time
    assert cfg.with_values({"thermal.accommodation": 0.5}).thermal["accommodation"] == 0.5


@pytest.mark.parametrize("change, key", [
    (lambda d: d["atmosphere"]["perturbation"].pop("sigma"), "atmosphere.perturbation.sigma"),
    (lambda d: d["atmosphere"]["perturbation"].update(model="gauss"), "atmosphere.perturbation.model"),
    (lambda d: d["atmosphere"]["perturbation"].update(correlation_time=0.0), "atmosphere.perturbation.correlation_time"),
    (lambda d: d["atmosphere"]["perturbation"].update(seed=-1), "atmosphere.perturbation.seed"),
    (lambda d: d["atmosphere"]["perturbation"].update(extra=1.0), "atmosphere.perturbation.extra"),
    (lambda d: d.update(thermal={"heat_capacity_ratio": 1.0}), "thermal.heat_capacity_ratio"),
    (lambda d: d.update(thermal={"accommodation": 1.5}), "thermal.accommodation"),
    (lambda d: d.update(requirements={"max_heat_load": -1.0}), "requirements.max_heat_load"),
    (lambda d: d.update(requirements={"max_g": 1.0}), "requirements.max_g"),
    (lambda d: d.update(dispersions={"parameters": {"body.mass": {"distribution": "cauchy", "std": 1.0}}}),
     "dispersions.parameters.body.mass.distribution"),
    (lambda d: d.update(dispersions={"parameters": {"body.mass": {"distribution": "uniform", "std": 1.0}}}),
     "dispersions.parameters.body.mass.half_width"),
    (lambda d: d.update(dispersions={"parameters": {"body.mass": {"distribution": "normal"}}}),
     "dispersions.parameters.body.mass.std"),
    (lambda d: d.update(dispersions={"parameters": {"body.mass": {"distribution": "lognormal", "std": 0.1,
                                                                  "relative": True}}}),
     "dispersions.parameters.body.mass.relative"),
    (lambda d: d.update(dispersions={"parameters": {"body.colour": {"distribution": "normal", "std": 1.0}}}),
     "dispersions.parameters.body.colour"),
    (lambda d: d.update(dispersions={"initial_state": {"theta_9": {"distribution": "normal", "std": 1.0}}}),
     "dispersions.initial_state.theta_9"),
])
def test_bad_mission_tables_name_the_field(change, key):
    data = _mission_dict()
    change(data)
    with pytest.raises(fx.ConfigError) as err:
        fx.load_config(data)
    assert err.value.key == key
    assert key in str(err.value)


def test_perturbation_needs_a_pass():
    data = fx.default_config().to_dict()
    data["atmosphere"]["perturbation"] = {"sigma": 0.1, "correlation_time": 10.0}
    with pytest.raises(fx.ConfigError) as err:
        fx.load_config(data)
    assert err.value.key == "atmosphere.perturbation"
