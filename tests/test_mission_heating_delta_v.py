"""Free-molecular heating, the drag Δv of a pass, the orbit after it and the campaign, each
against its own route: the Schaaf–Chambre formula written here, its limits, a quadrature of
the drag of the paper's gas-surface model along the orbit with a trim solved here, vis-viva
through energy and angular momentum."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

import flexaero_sym as fx
from flexaero_sym.flight.delta_v import orbit_after
from flexaero_sym.flight.heating import heat_flux
from flexaero_sym.environment.orbit import EARTH_RADIUS, MU_EARTH, Orbit


def schaaf_chambre(rho, V, c, theta, alpha=1.0, ratio=0.6, gamma=1.4):
    """Schaaf and Chambre's heat flux, one number at a time, with math.erf."""
    c_mp = math.sqrt(math.pi) * c / 2
    s = V / c_mp
    x = s * math.sin(theta)
    energy = s * s + gamma / (gamma - 1) - (gamma + 1) / (2 * (gamma - 1)) * ratio
    return alpha * rho * c_mp**3 / (4 * math.sqrt(math.pi)) * (
        energy * (math.exp(-x * x) + math.sqrt(math.pi) * x * (1 + math.erf(x))) - 0.5 * math.exp(-x * x))


def test_heat_flux_is_the_schaaf_chambre_formula():
    rng = np.random.default_rng(3)
    for _ in range(200):
        args = (10 ** rng.uniform(-11, -7), rng.uniform(2e3, 9e3), rng.uniform(300.0, 1200.0),
                rng.uniform(-0.2, math.pi / 2))
        kw = {"alpha": rng.uniform(0.2, 1.0), "ratio": rng.uniform(0.1, 2.0), "gamma": rng.uniform(1.1, 1.7)}
        got = heat_flux(*args, accommodation=kw["alpha"], wall_temperature_ratio=kw["ratio"],
                        heat_capacity_ratio=kw["gamma"])
        assert got == pytest.approx(schaaf_chambre(*args, **kw), rel=1e-12)


def test_heat_flux_limits():
    rho, theta = 1e-9, math.radians(35.0)
    gamma, ratio = 1.4, 0.6
    K = gamma / (gamma - 1) - (gamma + 1) / (2 * (gamma - 1)) * ratio
    # s → ∞: q = ½ α ρ V³ sin θ (1 + K/s² + O(e^{−s²}) + O(1/s⁴)); here s = 2000
    V, c = 7800.0, 7800.0 / 2000 / (math.sqrt(math.pi) / 2)
    ratio_to_limit = heat_flux(rho, V, c, theta) / (0.5 * rho * V**3 * math.sin(theta))
    assert ratio_to_limit - 1 == pytest.approx(K / 2000**2, rel=1e-4)
    # grazing face (θ = 0): only the thermal flux, α ρ c_mp³ (E − ½)/(4√π) with E = s² + K
    V, c = 7800.0, 700.0
    c_mp = math.sqrt(math.pi) * c / 2
    s = V / c_mp
    assert heat_flux(rho, V, c, 0.0, accommodation=0.7) == pytest.approx(
        0.7 * rho * c_mp**3 * (s**2 + K - 0.5) / (4 * math.sqrt(math.pi)), rel=1e-13)
    assert heat_flux(0.0, V, c, theta) == 0.0


def test_pass_heat_flux_and_load_of_hub_and_booms():
    cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-200.0, 200.0]})
    ds = fx.flight_pass(cfg, points=401)
    assert list(ds["surface"].values) == ["hub", "boom_1", "boom_2"]
    rho, V, c = ds["density"].values, ds["speed"].values, ds["thermal_speed"].values
    gamma = np.radians(ds["flight_path_angle"].values)
    trim = ds["trim"].values
    neutral = np.radians([b["neutral_angle"] for b in cfg.booms])
    for k in (0, 150, 200, 333):
        assert ds["heat_flux"].values[k, 0] == pytest.approx(schaaf_chambre(rho[k], V[k], c[k], math.pi / 2),
                                                             rel=1e-12)
        for n in range(2):
            # the boom's line at φ = θ_b + θ_on + θ_n against a stream along γ + π: sin θ = |sin(φ − γ)|
            phi = trim[k, 0] + neutral[n] + trim[k, n + 1]
            incidence = math.asin(abs(math.sin(phi - gamma[k])))
            # the frame's rotation adds L ω_o / V ≈ 1e-6 rad to the boom's own wind
            assert ds["heat_flux"].values[k, n + 1] == pytest.approx(
                schaaf_chambre(rho[k], V[k], c[k], incidence), rel=1e-5)
    # the hub's load, by quadrature of the formula along the orbit (exponential density)
    orbit = Orbit.from_altitudes(130.0, 2000.0)

    def hub(t):
        s = orbit.at(t)
        return schaaf_chambre(6.7e-9 * math.exp(-(float(s.altitude) - 130e3) / 11.5e3), float(s.speed), 640.0,
                              math.pi / 2)

    load, _ = scipy.integrate.quad(hub, -200.0, 200.0, epsabs=0.0, epsrel=1e-10, limit=200)
    assert float(ds["heat_load"].sel(surface="hub")) == pytest.approx(load, rel=2e-5)  # trapezoids, 1 s steps


def _paper_boom_drag_coefficient(alpha, c_over_v, rebound, specular):
    f = abs(math.sin(alpha)) + c_over_v / 4
    spec = 2 * f * (1 - rebound * math.cos(2 * alpha))
    diff = 2 * f * (1 + 2 / 3 * rebound * abs(math.sin(alpha)))
    return specular * spec + (1 - specular) * diff


def test_delta_v_against_a_quadrature_of_the_drag_with_its_own_trim():
    cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-150.0, 150.0]})
    ds = fx.flight_pass(cfg, points=601)
    model = fx.model_for(cfg.at_time(0.0))
    body, booms = cfg.body, cfg.booms
    mass = body["mass"] + sum(b["mass"] for b in booms)
    guess = np.zeros(3)

    def drag_over_mass(t):
        nonlocal guess
        frozen = cfg.at_time(float(t), frozen=True)
        p = model.parameter_array(frozen)
        # the static equilibrium of the frozen condition, by scipy's root finder on the accelerations
        sol = scipy.optimize.root(lambda q: model.accelerations(q, np.zeros(3), 0.0, p), guess, tol=1e-13)
        assert sol.success
        guess = sol.x
        rho, V = frozen.value("atmosphere.density"), frozen.value("atmosphere.speed")
        c, gamma = frozen.value("atmosphere.thermal_speed"), frozen.value("flight.flight_path_angle")
        total = body["area"] * (body["cd0"] + body["cd_alpha"] * (sol.x[0] - gamma))
        for n, boom in enumerate(booms):
            alpha = sol.x[0] + math.radians(boom["neutral_angle"]) + sol.x[n + 1] - gamma  # flow angle at rest
            total += boom["area"] * _paper_boom_drag_coefficient(alpha, c / V, boom["rebound"],
                                                                 boom["specular_fraction"])
        return 0.5 * rho * V**2 * total / mass

    expected, _ = scipy.integrate.quad(drag_over_mass, -150.0, 150.0, epsabs=0.0, epsrel=1e-9, limit=200)
    assert ds.attrs["delta_v"] == pytest.approx(expected, rel=1e-4)  # trapezoids at 0.5 s; ω_o terms ~1e-6


def _vis_viva_orbit(perigee_km, apogee_km, delta_v):
    """Apsides after the burn, through the specific energy and angular momentum."""
    r_p, r_a = EARTH_RADIUS + 1e3 * perigee_km, EARTH_RADIUS + 1e3 * apogee_km
    v = math.sqrt(2 * MU_EARTH * r_a / (r_p * (r_p + r_a))) - delta_v  # perigee speed from h = r_p v_p = r_a v_a
    energy = v * v / 2 - MU_EARTH / r_p
    a = -MU_EARTH / (2 * energy)
    e = math.sqrt(1 + 2 * energy * (r_p * v) ** 2 / MU_EARTH**2)
    return sorted(((a * (1 - e) - EARTH_RADIUS) / 1e3, (a * (1 + e) - EARTH_RADIUS) / 1e3))


@pytest.mark.parametrize("perigee, apogee, dv", [(130.0, 2000.0, 0.7), (130.0, 2000.0, -3.0),
                                                 (300.0, 300.0, 5.0), (130.0, 400.0, 150.0)])
def test_orbit_after_the_pass_is_vis_viva(perigee, apogee, dv):
    low, high = orbit_after(perigee, apogee, dv)
    assert [low, high] == pytest.approx(_vis_viva_orbit(perigee, apogee, dv), abs=1e-6)
    if 0 < dv < 100 and apogee > perigee:
        assert low == perigee and high < apogee  # a small burn at perigee lowers the apogee only
    elif 0 < dv and apogee == perigee:
        assert high == pytest.approx(perigee, abs=1e-9) and low < perigee  # the burn point becomes the apogee
    with pytest.raises(fx.InvalidInputError, match="delta_v"):
        orbit_after(perigee, apogee, 1e5)


def test_campaign_walks_the_apogee_down():
    cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-150.0, 150.0]})
    ds = fx.campaign(cfg, passes=3, points=61)
    assert list(ds["pass_number"].values) == [1, 2, 3]
    np.testing.assert_array_equal(ds["apogee_altitude"].values[1:], ds["apogee_after"].values[:-1])
    assert np.all(np.diff(ds["apogee_altitude"].values) < 0) and np.all(ds["delta_v"] > 0)
    first = fx.flight_pass(cfg, points=61)
    assert float(ds["delta_v"][0]) == first.attrs["delta_v"]
    np.testing.assert_array_equal(ds["heat_load"].values[0], first["heat_load"].values)
    assert float(ds["peak_dynamic_pressure"][0]) == float(first["dynamic_pressure"].max())
    with pytest.raises(fx.InvalidInputError, match="passes"):
        fx.campaign(cfg, passes=0)
    with pytest.raises(fx.ConfigError):
        fx.campaign(fx.default_config(), passes=1)


def test_pass_json_has_heating_and_delta_v():
    ds = fx.flight_pass(fx.load_config("paper_2boom_pass"), times=[-100.0, 0.0, 100.0])
    from flexaero_sym.flight.frozen import pass_to_json

    out = pass_to_json(ds)
    assert np.shape(out["heat_flux"]) == (3, 3) and len(out["heat_load"]) == 3
    assert out["delta_v"] > 0 and out["perigee_after_km"] == 130.0 and out["apogee_after_km"] < 2000.0


def test_the_spatial_twin_of_the_pass_buys_the_same():
    planar = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-100.0, 100.0]})
    data = planar.to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [data["body"]["aero_center"][0], 0.0, data["body"]["aero_center"][1]]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
    a, b = fx.flight_pass(planar, points=21), fx.flight_pass(fx.load_config(data), points=21)
    # the spatial model's force is (x, y, z): the drag and the flow angles must read the same plane
    assert b.attrs["delta_v"] == pytest.approx(a.attrs["delta_v"], rel=1e-10)
    np.testing.assert_allclose(b["heat_load"].values, a["heat_load"].values, rtol=1e-10)
