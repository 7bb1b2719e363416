"""Atmosphere models of docs/theory/pass.md §2 against their formulas, and the [atmosphere]/[orbit] schema."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from conftest import require

import flexaero_sym as fx
from flexaero_sym.environment.atmosphere import TableAtmosphere, evaluate
from flexaero_sym.environment.orbit import Orbit

R = 8.314462618  # J/(mol K), CODATA 2018


def pass_dict(**atmosphere):
    data = fx.load_config("paper_2boom").to_dict()
    data["orbit"] = {"perigee_altitude": 130.0, "apogee_altitude": 2000.0}
    data["atmosphere"] = atmosphere or {"model": "exponential", "ref_altitude": 130.0, "ref_density": 6.7e-9,
                                        "scale_height": 11.5, "thermal_speed": 640.0}
    return data


def test_exponential_through_the_configuration():
    times = np.linspace(-600.0, 600.0, 9)
    frozen = fx.load_config("paper_2boom_pass").at_time(times)
    h = Orbit.from_altitudes(130.0, 2000.0).at(times).altitude
    np.testing.assert_allclose(frozen.value("atmosphere.density"), 6.7e-9 * np.exp(-(h / 1e3 - 130.0) / 11.5),
                               rtol=1e-13)
    np.testing.assert_array_equal(frozen.value("atmosphere.thermal_speed"), 640.0)


def write_table(path, altitude_km, density, temperature, molar, header=True):
    rows = ["altitude_km,density,temperature_K,mean_molar_mass_kg_per_mol"] if header else []
    rows += [f"{float(a)!r},{float(d)!r},{float(t)!r},{float(m)!r}" for a, d, t, m in zip(altitude_km, density, temperature, molar)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_table_interpolates_log_density_monotonically(tmp_path):
    altitude = np.array([100.0, 120.0, 150.0, 200.0, 300.0, 500.0])
    # exactly exponential data: log ρ is linear, which a monotone cubic reproduces exactly
    density = 1e-7 * np.exp(-(altitude - 100.0) / 9.0)
    temperature = np.full(altitude.size, 800.0)
    molar = np.full(altitude.size, 0.022)
    table = TableAtmosphere(write_table(tmp_path / "atm.csv", altitude, density, temperature, molar))
    h = np.linspace(100e3, 500e3, 57)
    rho, c = table(h)
    np.testing.assert_allclose(rho, 1e-7 * np.exp(-(h / 1e3 - 100.0) / 9.0), rtol=1e-12)
    np.testing.assert_allclose(c, np.sqrt(8 * R * 800.0 / (np.pi * 0.022)), rtol=1e-14)
    # nodes reproduced, and no overshoot for a table that is not log-linear
    bent = density * np.array([1.0, 3.0, 0.5, 2.0, 1.0, 1.0])
    bent_table = TableAtmosphere(write_table(tmp_path / "bent.csv", altitude, bent, temperature, molar, header=False))
    np.testing.assert_allclose(bent_table(altitude * 1e3)[0], bent, rtol=1e-13)
    fine = bent_table(np.linspace(100e3, 500e3, 2001))[0]
    assert np.all(np.diff(fine[(np.linspace(100e3, 500e3, 2001) >= 200e3)]) <= 0)


def test_table_through_the_configuration_and_its_errors(tmp_path):
    altitude = np.array([100.0, 200.0, 400.0])
    path = write_table(tmp_path / "atm.csv", altitude, [1e-7, 1e-9, 1e-12], [300.0, 700.0, 900.0],
                       [0.028, 0.024, 0.018])
    cfg = fx.load_config(pass_dict(model="table", file=str(path)))
    rho, c = evaluate(cfg.atmosphere, np.array([100e3, 400e3]))
    np.testing.assert_allclose(rho, [1e-7, 1e-12], rtol=1e-13)
    np.testing.assert_allclose(c, np.sqrt(8 * R * np.array([300.0, 900.0]) / (np.pi * np.array([0.028, 0.018]))),
                               rtol=1e-13)
    with pytest.raises(fx.FlexaeroError, match="outside the atmosphere table"):
        evaluate(cfg.atmosphere, 450e3)
    with pytest.raises(fx.ConfigError, match="no such file") as err:
        fx.load_config(pass_dict(model="table", file=str(tmp_path / "missing.csv")))
    assert err.value.key == "atmosphere.file"
    bad = tmp_path / "bad.csv"
    bad.write_text("altitude_km,density\n100,1e-7\n200,1e-9\n")
    with pytest.raises(fx.ConfigError) as err:
        TableAtmosphere(bad)
    assert err.value.key == "atmosphere.file"


def test_table_file_is_relative_to_the_configuration(tmp_path):
    from conftest import write_toml

    write_table(tmp_path / "atm.csv", [100.0, 600.0], [1e-7, 1e-13], [500.0, 900.0], [0.025, 0.017])
    toml = write_toml(tmp_path / "pass.toml", pass_dict(model="table", file="atm.csv"))
    cfg = fx.load_config(toml)
    assert cfg.atmosphere["file"] == str((tmp_path / "atm.csv").resolve())


def test_msis_against_pymsis_directly():
    pymsis = require("pymsis", "msis")
    settings = {"date": "2002-08-01T12:00", "latitude": 10.0, "longitude": -40.0, "f107": 150.0,
                "f107a": 140.0, "ap": 4.0}
    cfg = fx.load_config(pass_dict(model="msis", **settings))
    frozen = cfg.at_time(np.array([0.0, 200.0]))
    h_km = Orbit.from_altitudes(130.0, 2000.0).at(np.array([0.0, 200.0])).altitude / 1e3
    out = pymsis.calculate(np.datetime64("2002-08-01T12:00"), -40.0, 10.0, h_km, 150.0, 140.0, [[4.0] * 7])
    out = out.reshape(2, -1)
    np.testing.assert_allclose(frozen.value("atmosphere.density"), out[:, pymsis.Variable.MASS_DENSITY], rtol=1e-12)
    # mean molar mass of the species by hand (g/mol of N2, O2, O, He, H, Ar, N, anomalous O, NO)
    grams = {pymsis.Variable.N2: 28.0134, pymsis.Variable.O2: 31.9988, pymsis.Variable.O: 15.9994,
             pymsis.Variable.HE: 4.002602, pymsis.Variable.H: 1.00794, pymsis.Variable.AR: 39.948,
             pymsis.Variable.N: 14.0067, pymsis.Variable.ANOMALOUS_O: 15.9994, pymsis.Variable.NO: 30.0061}
    n = np.stack([np.nan_to_num(out[:, v]) for v in grams], axis=-1)
    molar = (n @ np.array(list(grams.values()))) / n.sum(axis=-1) * 1e-3
    c = np.sqrt(8 * R * out[:, pymsis.Variable.TEMPERATURE] / (np.pi * molar))
    np.testing.assert_allclose(frozen.value("atmosphere.thermal_speed"), c, rtol=1e-12)
    assert 500 < c[0] < 800


def test_msis_without_pymsis_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pymsis", None)
    cfg = fx.load_config(pass_dict(model="msis", date="2002-08-01", latitude=0.0, longitude=0.0, f107=150.0,
                                   f107a=150.0, ap=4.0))
    with pytest.raises(fx.OptionalDependencyError, match=r"extra 'msis'.*flexaero-sym\[msis\]"):
        cfg.at_time(0.0)


@pytest.mark.parametrize("change, key, message", [
    (lambda d: d["atmosphere"].update(model="isa"), "atmosphere.model", "known models: 'constant', 'exponential'"),
    (lambda d: d["atmosphere"].pop("ref_density"), "atmosphere.ref_density", "missing"),
    (lambda d: d["atmosphere"].update(scale_height=-1.0), "atmosphere.scale_height", "> 0"),
    (lambda d: d["atmosphere"].update(density=1.0), "atmosphere.density", "unknown key"),
    (lambda d: d.pop("orbit"), "atmosphere.model", r"needs an \[orbit\] section"),
    (lambda d: d.update(atmosphere={"density": 1e-9, "speed": 8e3, "thermal_speed": 640.0}), "orbit",
     "altitude-dependent atmosphere"),
    (lambda d: d["orbit"].update(apogee_altitude=100.0), "orbit.apogee_altitude", ">= orbit.perigee_altitude"),
    (lambda d: d["orbit"].update(window=[600.0, -600.0]), "orbit.window", "start < end"),
    (lambda d: d["orbit"].update(window=[0.0]), "orbit.window", "exactly 2 numbers"),
    (lambda d: d["orbit"].update(gravity_gradient=1.0), "orbit.gravity_gradient", "true or false"),
    (lambda d: d["orbit"].update(perigee_altitude=0.0), "orbit.perigee_altitude", "> 0"),
    (lambda d: d["orbit"].update(perigee_altitude=np.array([130.0, 140.0])), "orbit.perigee_altitude",
     "single number"),
    (lambda d: d["orbit"].update(eccentricity=0.1), "orbit.eccentricity", "unknown key"),
    (lambda d: d.update(flight={"orbit_rate": 1e-3}), "flight", r"either \[orbit\] or \[flight\]"),
    (lambda d: d["body"].update(inertia_xx=0.0), "body.inertia_xx", "> 0"),
])
def test_pass_configuration_errors_name_the_key(change, key, message):
    data = pass_dict()
    change(data)
    with pytest.raises(fx.ConfigError, match=message) as err:
        fx.load_config(data)
    assert err.value.key == key


def test_msis_date_validation():
    data = pass_dict(model="msis", date="yesterday", latitude=0.0, longitude=0.0, f107=150.0, f107a=150.0, ap=4.0)
    with pytest.raises(fx.ConfigError, match="ISO 8601") as err:
        fx.load_config(data)
    assert err.value.key == "atmosphere.date"


def test_pass_configuration_defaults_and_round_trip():
    cfg = fx.load_config(pass_dict())
    assert cfg.orbit["window"] == (-600.0, 600.0) and cfg.orbit["gravity_gradient"] is True
    assert cfg.value("body.inertia_xx") == cfg.value("body.inertia_zz") == 11080.0 / 2
    assert fx.load_config(cfg.to_dict()) == cfg
    with pytest.raises(fx.ConfigError, match="at_time") as err:
        fx.load_model(2).parameter_array(cfg)
    assert err.value.key == "orbit"
    off = cfg.with_values({"orbit.gravity_gradient": False}).at_time(0.0)
    assert off.value("flight.gravity_gradient") == 0.0 and off.value("flight.orbit_rate") < 0
    # without [orbit] the flight condition is zero and settable for sweeps
    plain = fx.default_config()
    assert all(plain.value(f"flight.{k}") == 0.0 for k in ("flight_path_angle", "orbit_rate",
                                                            "orbit_acceleration", "gravity_gradient"))
    swept = plain.with_values({"flight.orbit_rate": np.array([0.0, -1e-3])})
    assert swept.batch_shape == (2,) and fx.load_config(swept.to_dict()) == swept


def test_docstring_examples():
    import doctest

    from flexaero_sym.environment import atmosphere as module

    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
