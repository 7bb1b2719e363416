"""The pass (docs/theory/pass.md §3-5): orbital-frame kernels, libration, Jacobi integral, frozen-time analysis."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym import cli
from flexaero_sym.flight.frozen import pass_to_json
from flexaero_sym.simulation.planar import gravity_gradient_potential

PASS = "paper_2boom_pass"
MU = 3.986004418e14
R_E = 6378137.0


def sort_eig(z):
    return z[np.lexsort((z.imag, z.real))]


# ----------------------------------------------------------------------------- zero-orbit limit


@pytest.mark.parametrize("name, eig_re, eig_im, deflection", [
    ("paper_2boom", [-1.5173130618e-02, -1.5030694540e-02, -1.7862648405e-06],
     [3.7248460650e-01, 3.7106703712e-01, 1.1259259545e-02], [0.0, 4.23520930, -4.23520930]),
    ("paper_4boom", [-1.5174600651e-02, -1.5075469106e-02, -1.5030864065e-02, -1.5030413400e-02,
                     -4.0331695286e-06],
     [3.7246838925e-01, 3.2047494358e-01, 3.7104440985e-01, 3.1973803757e-01, 6.5226296672e-03],
     [0.0, 4.22114025, -4.22114025, 5.68395720, -5.68395720]),
])
def test_zero_orbit_terms_give_the_model_md_vectors(name, eig_re, eig_im, deflection):
    """docs/theory/vectors.md (an independent implementation of docs/theory/model.md), with the flight condition set to
    zero explicitly and the hub second moments far from the default (no effect without mu/r^3)."""
    cfg = fx.load_config(name).with_values({
        "flight.flight_path_angle": 0.0, "flight.orbit_rate": 0.0, "flight.orbit_acceleration": 0.0,
        "flight.gravity_gradient": 0.0, "body.inertia_xx": 9000.0, "body.inertia_zz": 100.0})
    for backend in ("numpy", "c"):
        lin = fx.load_model(cfg.n_booms, backend).linearize(cfg)
        eig = lin.eigenvalues()
        upper = eig[eig.imag > 0]
        expected = sort_eig(np.array(eig_re) + 1j * np.array(eig_im))
        np.testing.assert_allclose(sort_eig(upper).real, expected.real, rtol=0, atol=1e-10)
        np.testing.assert_allclose(sort_eig(upper).imag, expected.imag, rtol=1e-9)
        np.testing.assert_allclose(lin.static_deflection(degrees=True), deflection, rtol=0, atol=5e-8)


# ----------------------------------------------------------------------------- docs/theory/vectors.md pass values


@pytest.mark.parametrize("t, eigs, f0", [
    (0.0, [(-1.517313e-02, 3.725019e-01), (-1.503070e-02, 3.710844e-01), (-1.788207e-06, 1.126217e-02)],
     [6.27e-13, 1.019980e-02, -1.019975e-02]),
    (150.0, [(-1.516900e-02, 3.558844e-01), (-1.502508e-02, 3.543121e-01), (-2.277198e-07, 6.567939e-03)],
     [-7.374454e-09, 3.328179e-03, -3.090880e-03]),
])
def test_pass_neutral_point_matches_vectors(t, eigs, f0):
    """The instantaneous condition at t (with the frame's angular acceleration), neutral point."""
    cfg = fx.load_config(PASS).at_time(t)
    lin = fx.load_model(2, "c").linearize(cfg)
    upper = sort_eig(lin.eigenvalues()[lin.eigenvalues().imag > 0])
    expected = sort_eig(np.array([complex(*z) for z in eigs]))
    np.testing.assert_allclose(upper.real, expected.real, rtol=1e-5, atol=1e-12)  # 7 digits given
    np.testing.assert_allclose(upper.imag, expected.imag, rtol=2e-6)
    np.testing.assert_allclose(lin.F0[3:], f0, rtol=2e-6, atol=1e-14)


# ----------------------------------------------------------------------------- FD of the kernels


def orbit_parameters(model, gas_surface):
    """A pass condition with every orbit term on and far from zero, and an asymmetric hub."""
    data = fx.load_config(PASS).to_dict()
    data["body"].update(inertia_xx=7000.0, inertia_zz=2500.0, cd_alpha=0.3, cl_alpha=0.8, cl0=0.1,
                        aero_center=[0.2, -0.1])
    if gas_surface == "sentman":
        data["gas_surface"] = {"model": "sentman", "energy_accommodation": 0.9, "wall_temperature_ratio": 0.3}
    elif gas_surface == "schaaf_chambre":
        data["gas_surface"] = {"model": "schaaf_chambre", "normal_accommodation": 0.8,
                               "tangential_accommodation": 0.9, "wall_temperature_ratio": 0.3}
    cfg = fx.load_config(data).at_time(-80.0).with_values({
        "flight.flight_path_angle": 0.3, "flight.orbit_rate": -0.05, "flight.orbit_acceleration": 2e-3,
        "flight.gravity_gradient": 3e-4})  # exaggerated so each term is visible above round-off
    return model.parameter_array(cfg)


@pytest.mark.parametrize("gas_surface", ["paper", "sentman", "schaaf_chambre"])
def test_jacobians_against_central_differences_with_orbit_terms(gas_surface):
    model = fx.load_model(2, "numpy", gas_surface)
    p = orbit_parameters(model, gas_surface)
    rng = np.random.default_rng(5)
    for _ in range(4):
        q = rng.uniform(-0.4, 0.4, 3)
        qd = rng.uniform(-0.05, 0.05, 3)
        qdd = rng.uniform(-0.01, 0.01, 3)
        u = 0.3

        def residual(qq, qqd):
            return model.forcing(qq, qqd, u, p) - model.mass_matrix(qq, p) @ qdd

        h = 1e-6
        eye = np.eye(3)
        dq = np.stack([(residual(q + h * e, qd) - residual(q - h * e, qd)) / (2 * h) for e in eye], axis=-1)
        dqd = np.stack([(model.forcing(q, qd + h * e, u, p) - model.forcing(q, qd - h * e, u, p)) / (2 * h)
                        for e in eye], axis=-1)
        scale_q = np.abs(dq).max()
        scale_qd = np.abs(dqd).max()
        np.testing.assert_allclose(model.jacobian_q(q, qd, qdd, u, p), dq, rtol=0, atol=1e-7 * scale_q)
        np.testing.assert_allclose(model.jacobian_qd(q, qd, p), dqd, rtol=0, atol=1e-7 * scale_qd)


def test_gravity_gradient_forcing_is_minus_the_gradient_of_the_potential():
    """Generated Q_gg against −∂U_gg/∂θ of the potential built here from body positions."""
    model = fx.load_model(2, "numpy")
    cfg = fx.default_config().with_values({
        "atmosphere.density": 0.0, "boom_defaults.stiffness": 0.0, "boom_defaults.damping": 0.0,
        "body.inertia_xx": 8000.0, "body.inertia_zz": 1500.0, "booms[1].mass": 2.5,
        "flight.gravity_gradient": 1.4e-6})
    p = model.parameter_array(cfg)
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = rng.uniform(-1.5, 1.5, 3)
        h = 1e-5
        grad = np.array([(gravity_gradient_potential(model, p, q + h * e) - gravity_gradient_potential(model, p, q - h * e))
                         / (2 * h) for e in np.eye(3)])
        forcing = model.forcing(q, np.zeros(3), 0.0, p)
        np.testing.assert_allclose(forcing, -grad, rtol=0, atol=1e-8 * np.abs(grad).max())
        assert np.abs(forcing).max() > 1e-4  # the gravity-gradient torque is really there


# ----------------------------------------------------------------------------- libration


def circular_vacuum(**booms):
    data = fx.load_config(PASS).to_dict()
    data["orbit"] = {"perigee_altitude": 400.0, "apogee_altitude": 400.0, "window": [0.0, 6000.0]}
    data["atmosphere"].update(ref_density=1e-300)  # vacuum: no aerodynamic load survives
    data["body"].update(inertia_xx=9000.0, inertia_zz=3000.0)
    for boom in data["booms"]:
        boom.update(booms)
    return fx.load_config(data)


def test_locked_pitch_libration_frequency():
    """ω = n sqrt(3 (I_x − I_z)/I_y) of the locked system, the inertias by hand from the geometry."""
    cfg = circular_vacuum(stiffness=1e6, damping=10.0)
    r = R_E + 400e3
    n = np.sqrt(MU / r**3)
    # bodies at θ = 0: hub at the origin, boom centres at hinge + (L/2)(cos θ_o, sin θ_o)
    m_b, m_n, J_n, L = 500.0, 1.0, 8.333333333333334, 10.0
    angles = np.radians([135.0, -135.0])
    centres = np.stack([-2.5 + L / 2 * np.cos(angles), L / 2 * np.sin(angles)], axis=-1)
    masses = np.array([m_b, m_n, m_n])
    points = np.vstack([[0.0, 0.0], centres])
    rho = points - masses @ points / masses.sum()
    s_xx = np.sum(masses * rho[:, 0] ** 2) + np.sum(J_n * np.cos(angles) ** 2)
    s_zz = np.sum(masses * rho[:, 1] ** 2) + np.sum(J_n * np.sin(angles) ** 2)
    # hub: s_x − s_z = I_zz − I_xx
    hub_sz_minus_sx = 9000.0 - 3000.0
    ix_minus_iz = (s_zz - s_xx) + hub_sz_minus_sx
    i_y = 11080.0 + 2 * J_n + np.sum(masses * np.sum(rho**2, axis=-1))
    omega = n * np.sqrt(3 * ix_minus_iz / i_y)
    # docs/theory/vectors.md's independent numbers for the same case
    assert n == pytest.approx(1.131366654e-03, rel=1e-9)
    assert i_y == pytest.approx(11194.231745, rel=1e-10)
    assert ix_minus_iz == pytest.approx(5952.434921, rel=1e-9)
    assert omega == pytest.approx(1.428940622e-03, rel=1e-9)

    lin = fx.load_model(2, "c").linearize(cfg.at_time(0.0, frozen=True), point="trim")
    eig = lin.eigenvalues()
    slow = eig[np.argmin(np.abs(eig))]
    # booms 1e6 N m/rad: their flexibility shifts ω by ~(ω/ω_boom)² ~ 1e-13 relative
    assert abs(slow.imag) == pytest.approx(omega, rel=1e-8)
    assert abs(slow.real) < 1e-9


def test_jacobi_integral_conserved_in_a_circular_orbit():
    cfg = circular_vacuum(damping=0.0)
    x0 = np.radians([3.0, 4.0, -2.0, 0.05, 0.5, 0.3])
    res = fx.simulate(cfg, 6000.0, x0=x0, t_eval=np.linspace(0.0, 6000.0, 301), rtol=1e-11, atol=1e-13)
    jacobi = res.jacobi_integral
    spread = np.ptp(jacobi)
    assert spread <= 1e-9 * np.abs(res.kinetic_energy + res.spring_energy).max()
    # not trivially constant: the relative energy alone is exchanged with the frame and gravity
    assert np.ptp(res.energy) > 1e3 * spread
    assert "jacobi_integral" in res.to_json()
    # an elliptic orbit has no Jacobi integral
    assert fx.simulate(fx.load_config(PASS), -590.0, t_eval=[-600.0, -590.0]).jacobi_integral is None


# ----------------------------------------------------------------------------- frozen-time analysis


def test_flight_pass_dataset_against_pointwise_linearizations():
    cfg = fx.load_config(PASS)
    times = np.array([-300.0, -60.0, 0.0, 150.0, 420.0])
    ds = fx.flight_pass(cfg, times=times, controllability=True)
    assert ds.sizes == {"t": 5, "state": 3, "mode": 6, "surface": 3}
    for k, t in enumerate(times):
        lin = fx.load_model(2, "c").linearize(cfg.at_time(t, frozen=True), point="trim")
        np.testing.assert_allclose(ds["eigenvalues"].values[k], lin.eigenvalues(), rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(ds["static_deflection"].values[k], np.degrees(lin.x_op[:3]), rtol=1e-12,
                                   atol=1e-12)
    # the frozen trim is an equilibrium of the frozen condition
    model = fx.load_model(2, "c")
    p = model.parameter_array(cfg.at_time(times, frozen=True))
    acc = model.accelerations(ds["trim"].values, np.zeros((5, 3)), np.zeros(5), p)
    assert np.abs(acc).max() < 1e-11
    q = 0.5 * ds["density"] * ds["speed"] ** 2
    np.testing.assert_allclose(ds["dynamic_pressure"], q, rtol=1e-15)
    assert float(ds["altitude"].sel(t=0.0)) == pytest.approx(130.0, abs=1e-9)
    assert "slowest mode" in ds.attrs["notes"].lower()
    assert np.isfinite(ds["log10_doc"]).all() and np.isfinite(ds["gramian_lambda_min"]).all()


def test_flight_pass_reports_times_without_a_trim():
    """The default grid passes through the climb-out/descent times where the pitch stiffness of the
    frozen condition crosses zero: reported as untrimmed, not hidden."""
    ds = fx.flight_pass(fx.load_config(PASS))
    assert ds.sizes["t"] == 241
    untrimmed = ~ds["trimmed"].values
    assert np.isnan(ds["max_real_eigenvalue"].values[untrimmed]).all()
    assert np.isfinite(ds["max_real_eigenvalue"].values[~untrimmed]).all()
    if untrimmed.any():
        assert "No frozen trim" in ds.attrs["notes"]
    # around perigee aerodynamics dominates: stable (its deflection, gravity gradient on and
    # off, against an independent trim: test_proof_pass_condition.py)
    near = ds.sel(t=0.0)
    assert float(near["max_real_eigenvalue"]) < 0


def test_flight_pass_needs_an_orbit():
    with pytest.raises(fx.ConfigError, match="orbit") as err:
        fx.flight_pass(fx.default_config())
    assert err.value.key == "orbit"


# ----------------------------------------------------------------------------- command line


def test_cli_pass_json_and_plot(tmp_path, capsys):
    plot = tmp_path / "pass.png"
    assert cli.main(["pass", PASS, "--points", "7", "--json", "--plot", str(plot)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report) == {"t", "altitude_km", "density", "speed", "flight_path_angle_deg", "orbit_rate",
                           "dynamic_pressure", "max_real_eigenvalue", "static_deflection_deg", "state_names",
                           "heat_flux", "heat_load", "delta_v", "apogee_after_km", "perigee_after_km"}
    assert len(report["t"]) == 7 and len(report["static_deflection_deg"][0]) == 3
    assert report == json.loads(json.dumps(pass_to_json(fx.flight_pass(fx.load_config(PASS), points=7))))
    assert plot.stat().st_size > 10_000
    out = tmp_path / "pass.nc"
    assert cli.main(["pass", PASS, "--points", "5", "--out", str(out)]) == 0
    assert "Frozen-time validity" in capsys.readouterr().out
    saved = fx.load_dataset(out)
    fresh = fx.flight_pass(fx.load_config(PASS), points=5)
    np.testing.assert_array_equal(saved["eigenvalues"].values, fresh["eigenvalues"].values)
    assert saved.attrs["notes"] == fresh.attrs["notes"]
    assert cli.main(["pass", "paper_2boom"]) == 2


def test_cli_linearize_at_a_time(capsys):
    assert cli.main(["linearize", PASS, "--time", "150", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    lin = fx.load_model(2).linearize(fx.load_config(PASS).at_time(150.0))
    np.testing.assert_allclose(report["A"], lin.A, rtol=1e-13, atol=1e-18)
    assert cli.main(["linearize", PASS, "--time", "0", "--point", "trim", "--json"]) == 0
    trimmed = json.loads(capsys.readouterr().out)
    assert np.abs(trimmed["F0"]).max() < 1e-11
    assert cli.main(["linearize", PASS]) == 2
    assert "--time" in capsys.readouterr().err
    assert cli.main(["linearize", "paper_2boom", "--time", "0"]) == 2


def test_cli_simulate_pass(capsys):
    assert cli.main(["simulate", PASS, "--t-end", "-580", "--samples", "3", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["t"] == [-600.0, -590.0, -580.0] and "jacobi_integral" not in report
    # starts from the frozen trim at the window start
    start = fx.load_model(2).linearize(fx.load_config(PASS).at_time(-600.0, frozen=True), point="trim")
    np.testing.assert_allclose(np.radians(report["theta_deg"][0]), start.x_op[:3], rtol=0, atol=1e-15)


def test_docstring_examples():
    import doctest
    import importlib

    module = importlib.import_module("flexaero_sym.flight.frozen")

    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
