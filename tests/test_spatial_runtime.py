"""The spatial model at runtime (docs/theory/spatial.md): linearize, trim, sweeps, controllability per wheel,
the quaternion-form simulation; each checked by an independent route.

* the symmetric configuration's longitudinal block (pitch, θ_n; u_pitch) of A, B, F0 is the
  planar model's for the same values (the planar configuration loaded and linearized on its
  own), its lateral block decoupled (cross terms exactly 0);
* the per-wheel and three-wheel controllability of a sweep equal the measures computed
  directly on the linear model's columns;
* chart ↔ quaternion kinematics against finite differences of the rotation;
* energy and angular-momentum kernels against ``½ q̇ᵀ M q̇`` and ``R W⁻ᵀ (M q̇)_hub`` of the chart
  kernels; conservation in vacuum while tumbling; dissipation with dampers; a small motion
  against the linear model.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import random_config_dict, require

import flexaero_sym as fx
from flexaero_sym import cli
from flexaero_sym import controllability as ctr
from flexaero_sym.errors import EdgeOnError, InvalidInputError, TrimError
from flexaero_sym.simulation.spatial import (
    body_rates,
    chart_route,
    chart_to_quaternion_state,
    euler_321,
    quaternion_to_chart_state,
    rotation_321,
)

RTOL = 1e-12


def spatial_of(planar, **changes) -> fx.Config:
    """The spatial configuration with the planar one's values: [x, z] -> [x, 0, z]."""
    data = fx.load_config(planar).to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [data["body"]["aero_center"][0], 0.0, data["body"]["aero_center"][1]]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
    return fx.load_config(data).with_values(changes) if changes else fx.load_config(data)


def blocks(N):
    n = 3 + 2 * N
    lon = [1] + list(range(3, 3 + N))
    lat = [0, 2] + list(range(3 + N, n))
    return lon + [n + j for j in lon], lat + [n + j for j in lat]


def rel_err(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


# --------------------------------------------------------------------------- the key route


PLANAR_CHANGES = [
    {},
    {"body.cl0": 0.3, "body.cd_alpha": 0.4, "body.cl_alpha": -0.7, "body.aero_center[0]": 0.4,
     "body.aero_center[1]": -0.2, "booms[0].hinge[1]": 0.3, "booms[1].stiffness": 9.0,
     "booms[1].neutral_angle": -120.0, "booms[0].area": 0.35, "atmosphere.density": 4e-8},
]


@pytest.mark.parametrize("planar", ["paper_2boom", "paper_4boom"])
@pytest.mark.parametrize("changes", PLANAR_CHANGES)
def test_symmetric_longitudinal_block_is_the_planar_model(planar, changes):
    cp = fx.load_config(planar).with_values(changes) if changes else fx.load_config(planar)
    spatial_changes = {k.replace("hinge[1]", "hinge[2]").replace("aero_center[1]", "aero_center[2]"): v
                       for k, v in changes.items()}
    # lateral-only values (roll/yaw inertia, y-free products, side force, out-of-plane hinge)
    # must not reach the longitudinal block
    cs = spatial_of(planar, **spatial_changes, **{
        "body.inertia_xx": 7000.0, "body.inertia_zz": 9000.0, "body.inertia_xz": 300.0, "body.cy_beta": 1.5,
        "booms[0].out_of_plane_stiffness": 2.5, "booms[0].out_of_plane_damping": 0.3,
        "booms[1].axial_inertia": 0.05})
    lin_p = fx.model_for(cp).linearize(cp)
    lin_s = fx.model_for(cs).linearize(cs)
    lon, lat = blocks(cp.n_booms)
    assert lin_s.input_names == ("u_roll", "u_pitch", "u_yaw")
    assert [lin_s.state_names[i] for i in lon] == ["pitch", *lin_p.state_names[1:cp.n_booms + 1], "pitch_dot",
                                                  *lin_p.state_names[cp.n_booms + 2:]]
    assert rel_err(lin_s.A[np.ix_(lon, lon)], lin_p.A) < RTOL
    assert rel_err(lin_s.B[lon, 1], lin_p.B[:, 0]) < RTOL
    assert rel_err(lin_s.F0[lon], lin_p.F0) < RTOL
    # decoupled: the cross blocks, the other wheels' longitudinal rows, u_pitch's lateral rows
    assert np.all(lin_s.A[np.ix_(lon, lat)] == 0.0) and np.all(lin_s.A[np.ix_(lat, lon)] == 0.0)
    assert np.all(lin_s.B[lon][:, [0, 2]] == 0.0) and np.all(lin_s.B[lat, 1] == 0.0)
    assert np.all(lin_s.F0[lat] == 0.0)
    # the lateral block is not empty: the values that only it sees reach it
    assert np.max(np.abs(lin_s.A[np.ix_(lat, lat)])) > 0


@pytest.mark.parametrize("n_booms", [1, 2, 4])
def test_random_symmetric_configurations_are_the_planar_model(n_booms):
    """Random planar craft (every hub coefficient, aero centre and boom its own), their spatial
    twins; the neutral point and the trim point (the pieces route with θ̈ = 0)."""
    rng = np.random.default_rng(40 + n_booms)
    lon, lat = blocks(n_booms)
    compared = {"neutral": 0, "trim": 0}
    for _ in range(3):
        data = random_config_dict(rng, n_booms)
        cp = fx.load_config(data)
        cs = spatial_of(cp)
        for point in ("neutral", "trim"):
            try:
                lin_p = fx.model_for(cp).linearize(cp, point=point)
            except TrimError:
                continue  # a draw without a static equilibrium: nothing to compare at trim
            if abs(lin_p.x_op[0]) > np.pi:
                # a planar trim beyond ±180 deg (one draw: θ_b = 210 deg): the planar hub takes
                # α = θ_b unwrapped, the spatial one atan2 (α = −150 deg), so the loads differ there
                continue
            lin_s = fx.model_for(cs).linearize(cs, point=point)
            assert rel_err(lin_s.A[np.ix_(lon, lon)], lin_p.A) < 1e-11
            assert rel_err(lin_s.B[lon, 1], lin_p.B[:, 0]) < 1e-11
            assert np.max(np.abs(lin_s.F0[lon] - lin_p.F0)) <= 1e-11 * max(np.max(np.abs(lin_p.F0)), 1e-300)
            assert np.all(lin_s.A[np.ix_(lon, lat)] == 0.0) and np.all(lin_s.A[np.ix_(lat, lon)] == 0.0)
            assert np.all(lin_s.B[lon][:, [0, 2]] == 0.0) and np.all(lin_s.B[lat, 1] == 0.0)
            compared[point] += 1
    # every neutral point is compared, and most trims (a draw may have none, or one beyond 180 deg)
    assert compared["neutral"] == 3 and compared["trim"] >= 2, compared


def test_backends_agree_on_the_spatial_model():
    cfg = fx.load_config("six_boom_example").with_values({"booms[0].elevation": 12.0, "booms[2].plate_roll": 8.0,
                                                          "booms[5].hinge[1]": -0.4})
    c = fx.model_for(cfg, backend="c").linearize(cfg)
    py = fx.model_for(cfg, backend="numpy").linearize(cfg)
    for a, b in ((c.A, py.A), (c.B, py.B), (c.F0, py.F0)):
        assert rel_err(a, b) < 1e-12


def test_fused_linearization_equals_the_pieces():
    from flexaero_sym.model.linear import assemble

    cfg = fx.load_config("six_boom_example").with_values({"booms[1].elevation": -20.0})
    model = fx.model_for(cfg)
    fused = model.linearize(cfg)
    pieces = assemble(model, np.zeros(model.n_q), model.parameter_array(cfg))
    for a, b in ((fused.A, pieces.A), (fused.B, pieces.B), (fused.F0, pieces.F0)):
        assert rel_err(a, b) < 1e-11


def run_cli(capsys, *argv):
    status = cli.main(list(argv))
    captured = capsys.readouterr()
    assert status == 0, captured.err
    return captured.out


def test_linearize_json_cli(capsys):
    report = json.loads(run_cli(capsys, "linearize", "six_boom_example", "--json"))
    n = 3 + 2 * 6
    cfg = fx.load_config("six_boom_example")
    lin = fx.model_for(cfg).linearize(cfg)
    assert report["n_booms"] == 6 and report["state_names"] == list(lin.state_names)
    assert np.shape(report["B"]) == (2 * n, 3) and report["input_names"] == ["u_roll", "u_pitch", "u_yaw"]
    assert np.array_equal(report["B"], lin.B) and report["max_real_eigenvalue"] == float(lin.max_real_eigenvalue())
    pitch_only = json.loads(run_cli(capsys, "linearize", "six_boom_example", "--json", "--inputs", "u_pitch"))
    assert np.array_equal(np.array(pitch_only["B"])[:, 0], np.array(report["B"])[:, 1])
    assert cli.main(["linearize", "six_boom_example", "--inputs", "u_spin"]) == 2
    assert "inputs must be distinct names among u_roll, u_pitch, u_yaw" in capsys.readouterr().err


# --------------------------------------------------------------------------- edge-on, trim


def test_edge_on_spatial_boom_names_the_boom():
    cfg = fx.load_config("six_boom_example")
    # along +y the azimuth 0 turns the plate edge-on; in the x-z plane a plate rolled 90 deg is
    for changes, boom in (({"booms[4].neutral_angle": 0.0}, 4), ({"booms[1].plate_roll": 90.0}, 1)):
        with pytest.raises(EdgeOnError, match=rf"booms\[{boom}\] \(boom {boom + 1}\): the plate is edge-on"):
            fx.model_for(cfg).linearize(cfg.with_values(changes))
    # in free space there is no kink: it linearizes
    fx.model_for(cfg).linearize(cfg.with_values({"booms[4].neutral_angle": 0.0, "atmosphere.density": 0.0}))


def test_trim_of_the_symmetric_configuration_is_the_planar_trim():
    cp = fx.load_config("paper_2boom").with_values({"body.cl0": 0.2, "booms[1].neutral_angle": -110.0})
    cs = spatial_of("paper_2boom", **{"body.cl0": 0.2, "booms[1].neutral_angle": -110.0})
    planar, spatial = fx.trim(cp), fx.trim(cs)
    lon, lat = blocks(2)
    assert np.max(np.abs(spatial.theta[lon[:3]] - planar.theta)) < 1e-12
    assert np.all(spatial.theta[lat[:4]] == 0.0)
    lin = fx.model_for(cs).linearize(cs, point="trim")
    assert np.max(np.abs(lin.F0)) < 1e-10


def test_trim_without_roll_balance_says_there_is_no_equilibrium():
    cfg = spatial_of("paper_2boom", **{"booms[0].elevation": 20.0, "booms[1].elevation": -20.0})
    with pytest.raises(TrimError, match="no static equilibrium.*roll moment"):
        fx.trim(cfg)


def test_static_deflection_holds_the_neutral_roll():
    cp, cs = fx.load_config("paper_2boom"), spatial_of("paper_2boom")
    planar = fx.model_for(cp).linearize(cp)
    spatial = fx.model_for(cs).linearize(cs)
    lon, _ = blocks(2)
    assert spatial.held == (0,)
    # roll's column of A vanishes: one eigenvalue 0, left out of the stability margin
    assert np.min(np.abs(spatial.eigenvalues())) < 1e-12
    assert spatial.max_real_eigenvalue() < 0
    assert np.max(np.abs(spatial.static_deflection()[lon[:3]] - planar.static_deflection())) < 1e-12


# --------------------------------------------------------------------------- sweeps, controllability


def test_sweep_of_the_six_boom_example_with_per_wheel_controllability():
    cfg = fx.load_config("six_boom_example")
    grid = {"body.area": [1.0, 5.0], "atmosphere.density": [2e-9, 2e-8]}
    ds = fx.sweep(cfg, grid, measures=("stability", "deflection", "doc", "pbh"))
    assert ds.sizes["mode"] == 30 and list(ds["input"].values) == ["u_roll", "u_pitch", "u_yaw"]
    assert list(ds["angle"].values[-6:]) == [f"psi_{i}" for i in range(1, 7)]
    point = cfg.with_values({"body.area": 5.0, "atmosphere.density": 2e-9})
    lin = fx.model_for(point).linearize(point)
    got = ds.sel({"body.area": 5.0, "atmosphere.density": 2e-9})
    assert got.log10_doc.item() == pytest.approx(float(ctr.log10_degree_of_controllability(lin.A, lin.B)), rel=1e-9)
    for j, name in enumerate(lin.input_names):
        direct = float(ctr.log10_degree_of_controllability(lin.A, lin.B[:, [j]]))
        assert got.log10_doc_per_input.sel(input=name).item() == pytest.approx(direct, rel=1e-9)
    assert got.max_real_eigenvalue.item() == pytest.approx(float(lin.max_real_eigenvalue()), rel=1e-9)
    np.testing.assert_allclose(got.static_deflection_deg.values, lin.static_deflection(degrees=True), atol=1e-12)
    # one wheel: everything sees that column only
    pitch = fx.sweep(cfg, grid, measures=("pbh",), inputs=("u_pitch",))
    res = ctr.pbh(lin.A, lin.B[:, [1]])
    assert pitch.pbh_min_sigma.sel({"body.area": 5.0, "atmosphere.density": 2e-9}).item() == \
        pytest.approx(float(res.least_sigma_min), rel=1e-9)
    with pytest.raises(ValueError, match="inputs must be distinct names among u_roll, u_pitch, u_yaw"):
        fx.sweep(cfg, grid, inputs=("u_spin",))


def test_controllable_dimension_splits_into_the_decoupled_blocks():
    """The symmetric layout: u_pitch alone reaches what the planar wheel reaches (the
    symmetric boom pair hides the antisymmetric mode); the three wheels, decoupled, reach the
    longitudinal part through u_pitch and the lateral part through u_roll and u_yaw."""
    cs, cp = spatial_of("paper_2boom"), fx.load_config("paper_2boom")
    lin, planar = fx.model_for(cs).linearize(cs), fx.model_for(cp).linearize(cp)
    lon, lat = blocks(2)
    assert int(ctr.controllable_dimension(lin.A, lin.with_inputs("u_pitch").B)) == \
        int(ctr.controllable_dimension(planar.A, planar.B))
    lateral = int(ctr.controllable_dimension(lin.A[np.ix_(lat, lat)], lin.B[lat][:, [0, 2]]))
    assert lateral > 0
    assert int(ctr.controllable_dimension(lin.A, lin.B)) == int(ctr.controllable_dimension(planar.A, planar.B)) \
        + lateral


# --------------------------------------------------------------------------- simulation


def test_chart_kinematics_against_finite_differences():
    rng = np.random.default_rng(3)
    for _ in range(20):
        angles = np.r_[rng.uniform(-3, 3), rng.uniform(-1.4, 1.4), rng.uniform(-3, 3)]
        rates = rng.normal(size=3)
        h = 1e-6
        dR = (rotation_321(*(angles + h * rates)) - rotation_321(*(angles - h * rates))) / (2 * h)
        skew = rotation_321(*angles).T @ dR
        assert np.allclose(body_rates(angles, rates), [skew[2, 1], skew[0, 2], skew[1, 0]], atol=1e-8)
        x = np.r_[angles, rng.normal(size=4), rates, rng.normal(size=4)]
        xq = chart_to_quaternion_state(x, 2)
        assert abs(np.linalg.norm(xq[:4]) - 1.0) < 1e-15
        assert np.allclose(quaternion_to_chart_state(xq, 2), x, atol=1e-12)
        assert np.allclose(euler_321(xq[:4]), angles, atol=1e-12)


def asymmetric_vacuum(damped=False):
    cfg = fx.load_config("six_boom_example").with_values({
        "atmosphere.density": 0.0, "booms[0].elevation": 25.0, "booms[2].plate_roll": 30.0,
        "booms[5].hinge[1]": -0.6, "booms[3].mass": 2.5, "body.inertia_xz": 400.0,
        "body.inertia_xx": 7000.0, "body.inertia_zz": 8000.0, "booms[1].axial_inertia": 0.02,
        "boom_defaults.damping": 1.0 if damped else 0.0, "boom_defaults.out_of_plane_damping": 0.5 if damped else 0.0})
    n = 15
    x0 = np.zeros(2 * n)
    x0[:3] = [0.3, -0.2, 0.5]
    x0[3:n] = np.linspace(-0.2, 0.25, 12)
    x0[n:n + 3] = [0.9, 0.6, -0.7]   # fast enough to tumble through pitch ±90 deg
    x0[n + 3:] = np.linspace(0.1, -0.1, 12)
    return cfg, x0


def chart_energy_and_momentum(model, x, p):
    """½ q̇ᵀ M q̇ + springs and H = R W⁻ᵀ (M q̇)_hub in the configuration's own chart (no turned reference)."""
    n, N = model.n_q, model.n_booms
    q, qd = x[:n], x[n:]
    M = model.mass_matrix(q, p)
    k = p[[model.parameter_names.index(f"k_{i}") for i in range(1, N + 1)]]
    kp = p[[model.parameter_names.index(f"kp_{i}") for i in range(1, N + 1)]]
    energy = 0.5 * qd @ M @ qd + 0.5 * np.sum(k * q[3:3 + N] ** 2) + 0.5 * np.sum(kp * q[3 + N:] ** 2)
    # ∂T/∂q̇_hub = Wᵀ H_body with ω_b = W q̇_hub
    W = np.column_stack([body_rates(q[:3], e) for e in np.eye(3)])
    return energy, rotation_321(*q[:3]) @ np.linalg.solve(W.T, (M @ qd)[:3])


def test_quaternion_form_by_the_configuration_chart():
    """The turned-reference chart of chart_route (and the generated quaternion kernels, where
    the model has them) against the configuration's own chart, far from its singularity."""
    cfg, _ = asymmetric_vacuum()
    cfg = cfg.with_values({"atmosphere.density": 6.7e-9})  # with loads: the free stream matters
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    n, rng = model.n_q, np.random.default_rng(11)
    for _ in range(5):
        x = np.r_[rng.uniform(-2, 2), rng.uniform(-1.2, 1.2), rng.uniform(-2, 2), rng.uniform(-0.3, 0.3, 12),
                  rng.normal(scale=0.05, size=15)]
        xq = chart_to_quaternion_state(x, 6)
        u = rng.normal(size=3)
        xdot, energy, H = chart_route(model, xq, u, p)
        energy_ref, H_ref = chart_energy_and_momentum(model, x, p)
        assert energy == pytest.approx(energy_ref, rel=1e-12)
        np.testing.assert_allclose(H, H_ref, rtol=0, atol=1e-11 * np.linalg.norm(H_ref))
        # ẋ: the chart's own accelerations, carried to the quaternion form by finite differences of the kinematics
        chart_xdot = model.rhs(x, u, p)
        h = 1e-6
        forward = chart_to_quaternion_state(x + h * chart_xdot, 6)
        backward = chart_to_quaternion_state(x - h * chart_xdot, 6)
        np.testing.assert_allclose(xdot, (forward - backward) / (2 * h), rtol=0, atol=1e-7)
        if "rhs_quaternion" in model.manifest_functions:
            np.testing.assert_allclose(model.rhs_quaternion(xq, u, p), xdot, rtol=0, atol=1e-12 * np.abs(xdot).max())
            assert model.energy(xq, p) == pytest.approx(energy, rel=1e-12)
            np.testing.assert_allclose(model.angular_momentum(xq, p), H, rtol=0, atol=1e-11 * np.linalg.norm(H))


def test_vacuum_tumbling_conserves_energy_and_angular_momentum():
    cfg, x0 = asymmetric_vacuum()
    res = fx.simulate(cfg, 30.0, x0=x0, t_eval=np.linspace(0.0, 30.0, 301), rtol=1e-12, atol=1e-13,
                      linear_point=None)
    assert np.max(np.abs(res.euler_321[:, 1])) > np.radians(80)  # through (near) the chart's singularity
    energy_drift = np.max(np.abs(res.energy - res.energy[0])) / abs(res.energy[0])
    H0 = res.angular_momentum[0]
    momentum_drift = np.max(np.linalg.norm(res.angular_momentum - H0, axis=-1)) / np.linalg.norm(H0)
    assert energy_drift < 1e-9 and momentum_drift < 1e-9
    # the output quaternion is unit; the drift of the integrated one is measured (an explicit
    # integrator never holds |q| = 1 exactly) and small, and it grows at a loose tolerance
    np.testing.assert_allclose(np.linalg.norm(res.quaternion, axis=1), 1.0, rtol=0, atol=1e-15)
    assert 0.0 < res.info["quaternion_norm_drift"] < 1e-9
    loose = fx.simulate(cfg, 30.0, x0=x0, t_eval=np.linspace(0.0, 30.0, 301), rtol=1e-5, atol=1e-7,
                        linear_point=None)
    assert loose.info["quaternion_norm_drift"] > 10 * res.info["quaternion_norm_drift"]


def test_dampers_never_increase_the_energy():
    cfg, x0 = asymmetric_vacuum(damped=True)
    res = fx.simulate(cfg, 30.0, x0=x0, t_eval=np.linspace(0.0, 30.0, 301), linear_point=None)
    assert np.all(np.diff(res.energy) <= 1e-9 * res.energy[0])
    # the dampers take the relative motion's energy, not the tumble's
    assert res.energy[0] - res.energy[-1] > 1e-3 * res.energy[0]


def test_small_motion_follows_the_linear_model():
    """A small motion about the trim (the aeroassist, loads on): the nonlinear run and the linear
    model's response agree to second order in the amplitude, frequencies and damping included."""
    cfg = fx.load_config("six_boom_example")
    lin = fx.model_for(cfg).linearize(cfg, point="trim")
    n = 15
    for amplitude in (1e-3, 2e-3):
        x0 = lin.x_op.copy()
        x0[3:n] += amplitude * np.linspace(-1.0, 1.0, 12)
        x0[n:n + 3] += amplitude * np.array([0.02, -0.01, 0.015])
        res = fx.simulate(cfg, 200.0, x0=x0, t_eval=np.linspace(0.0, 200.0, 401), linear_point="trim")
        error = np.max(np.abs(res.x_chart - res.linear)) / amplitude
        if amplitude == 1e-3:
            first = error
    assert first < 2e-2       # relative to the amplitude: the linear model is right to first order
    assert error == pytest.approx(2 * first, rel=0.2)   # and the error is quadratic in it


def test_simulate_checks_its_spatial_arguments():
    cfg = fx.load_config("six_boom_example")
    with pytest.raises(InvalidInputError, match=r"x0 must have 30 entries \(roll, pitch, yaw"):
        fx.simulate(cfg, 1.0, x0=np.zeros(14))
    with pytest.raises(InvalidInputError, match="torque must be None, three finite numbers"):
        fx.simulate(cfg, 1.0, torque=1.0)
    with pytest.raises(InvalidInputError, match="pitch = ±90 deg"):
        fx.simulate(cfg, 1.0, x0=np.r_[0.0, np.pi / 2, np.zeros(28)])


def test_only_a_zero_eigenvalue_is_left_out_of_the_stability_margin():
    from flexaero_sym.model.linear import max_real_part

    # a roll pair away from equilibrium (elevated booms on one side: the chart couples roll in)
    assert float(max_real_part(np.array([-1.0, 1e-3 + 2e-3j, 1e-3 - 2e-3j]), neutral=1)) == 1e-3
    assert float(max_real_part(np.array([-1.0, 3e-17, -0.2 + 1j, -0.2 - 1j]), neutral=1)) == -0.2
    cfg = spatial_of("paper_2boom", **{"booms[0].elevation": 20.0, "booms[1].elevation": 20.0})
    lin = fx.model_for(cfg).linearize(cfg)
    assert float(lin.max_real_eigenvalue()) == float(lin.eigenvalues().real.max())


def test_sweep_cli_with_inputs(capsys, tmp_path):
    out = tmp_path / "six.nc"
    run_cli(capsys, "sweep", "six_boom_example", "--grid", "body.area=values:1,3", "--out", str(out),
            "--measures", "stability,doc", "--inputs", "u_roll,u_yaw", "--no-progress")
    ds = fx.load_dataset(out)
    assert list(ds["input"].values) == ["u_roll", "u_yaw"] and ds.attrs["inputs"] == "u_roll,u_yaw"
    cfg = fx.load_config("six_boom_example").with_values({"body.area": 3.0})
    lin = fx.model_for(cfg).linearize(cfg).with_inputs(("u_roll", "u_yaw"))
    assert float(ds.log10_doc.sel({"body.area": 3.0})) == pytest.approx(
        float(ctr.log10_degree_of_controllability(lin.A, lin.B)), rel=1e-9)


def test_what_the_spatial_model_cannot_do_yet_is_an_error():
    cfg = fx.load_config("six_boom_example")
    with pytest.raises(InvalidInputError, match="without the d/dp kernels"):
        fx.eigenvalue_sensitivities(cfg)
    # the orbital terms are there: a flight condition linearizes (tests/test_spatial_orbit.py)
    assert "flight.orbit_rate" in {row["path"] for row in fx.model_for(cfg).parameters}


def test_free_space_trim_pins_the_hub_and_python_control_sees_three_inputs():
    control = require("control", "control")
    cfg = fx.load_config("six_boom_example").with_values({"atmosphere.density": 0.0})
    result = fx.trim(cfg)
    assert result.pinned_hub and np.all(result.theta == 0.0)
    lin = fx.model_for(cfg).linearize(cfg)
    system = lin.to_control()
    assert system.ninputs == 3 and list(system.input_labels) == ["u_roll", "u_pitch", "u_yaw"]
    # python-control's own Kalman matrix has the rank the staircase finds
    assert np.linalg.matrix_rank(control.ctrb(lin.A, lin.B)) == int(ctr.controllable_dimension(lin.A, lin.B))


def test_simulate_cli_on_a_spatial_configuration(capsys, tmp_path):
    out = json.loads(run_cli(capsys, "simulate", "six_boom_example", "--t-end", "20", "--samples", "5", "--json"))
    assert np.shape(out["quaternion"]) == (5, 4) and np.shape(out["angular_momentum"]) == (5, 3)
    assert np.shape(out["theta_deg"]) == (5, 6) and np.shape(out["psi_deg"]) == (5, 6)
    text = run_cli(capsys, "simulate", "six_boom_example", "--t-end", "20", "--samples", "5",
                   "--csv", str(tmp_path / "run.csv"), "--plot", str(tmp_path / "run.png"))
    assert "quaternion norm drift" in text and (tmp_path / "run.png").stat().st_size > 0
    header = (tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert header[:8] == ["t_s", "q_w", "q_x", "q_y", "q_z", "roll_deg", "pitch_deg", "yaw_deg"]
    assert header[-3:] == [f"angular_momentum_{a}_kg_m2_s" for a in "xyz"]


def test_flight_condition_gives_roll_a_stiffness():
    """With gravity gradient roll is no longer neutral: trim solves for it (the windmill pair of
    test_trim_without_roll_balance_says_there_is_no_equilibrium settles at a roll angle where the
    gravity-gradient torque balances its roll moment) and the chart route refuses the condition."""
    cfg = spatial_of("paper_2boom", **{"booms[0].elevation": 20.0, "booms[1].elevation": -20.0,
                                       "flight.gravity_gradient": 1e-5,
                                       "body.inertia_xx": 7000.0, "body.inertia_zz": 6000.0})
    result = fx.trim(cfg)
    assert not result.pinned_hub and abs(result.theta[0]) > 1e-6
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    # an equilibrium: the accelerations at rest vanish
    assert np.max(np.abs(model.rhs(np.r_[result.theta, np.zeros(model.n_q)], np.zeros(3), p))) < 1e-12
    with pytest.raises(InvalidInputError, match="flight condition"):
        chart_route(model, chart_to_quaternion_state(np.zeros(2 * model.n_q), 2), np.zeros(3), p)


def test_symmetric_spatial_pass_flies_like_the_planar_pass():
    """A pass (time-varying condition, orbital frame, gravity gradient): the symmetric spatial
    craft's pitch and θ_n follow the planar simulation of the same craft; roll, yaw and ψ_n stay 0."""
    cp = fx.load_config("paper_2boom_pass")
    cs = spatial_of("paper_2boom_pass")
    t_eval = np.linspace(-600.0, -200.0, 41)
    planar = fx.simulate(cp, -200.0, t_eval=t_eval, linear_point=None)
    spatial = fx.simulate(cs, -200.0, t_eval=t_eval)
    scale = np.max(np.abs(planar.theta))
    np.testing.assert_allclose(spatial.euler_321[:, 1], planar.theta[:, 0], rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(spatial.theta, planar.theta[:, 1:], rtol=0, atol=1e-8 * scale)
    assert np.max(np.abs(spatial.euler_321[:, [0, 2]])) < 1e-12 and np.max(np.abs(spatial.psi)) < 1e-12


# --------------------------------------------------------------------------- the pass and controllers


def test_frozen_pass_analysis_of_the_symmetric_spatial_craft_matches_the_planar_one():
    """fx.flight_pass on the spatial twin of the shipped pass: the longitudinal block of every
    frozen trim model is the planar model's (the planar pass is the independent route), so the
    trims agree and the planar eigenvalues are among the spatial ones at every time."""
    t = np.linspace(-600.0, 600.0, 13)
    planar = fx.flight_pass(fx.load_config("paper_2boom_pass"), times=t)
    spatial = fx.flight_pass(spatial_of("paper_2boom_pass"), times=t)
    assert spatial.sizes["t"] == planar.sizes["t"]
    lon = [1, 3, 4]  # pitch, theta_1, theta_2 among roll, pitch, yaw, theta_1, theta_2, psi_1, psi_2
    trimmed = np.isfinite(planar["trim"].values).all(axis=1)
    assert trimmed.sum() >= 9
    np.testing.assert_allclose(spatial["trim"].values[trimmed][:, lon], planar["trim"].values[trimmed],
                               rtol=0, atol=1e-10)
    for k in np.flatnonzero(trimmed):
        eig_s = spatial["eigenvalues"].values[k]
        for lam in planar["eigenvalues"].values[k]:
            assert np.min(np.abs(eig_s - lam)) <= 1e-9 * max(1.0, abs(lam)), (t[k], lam)


def test_controllers_refuse_the_spatial_model_naming_the_kind():
    with pytest.raises(fx.ConfigError, match="model.kind: a controller design takes a planar"):
        fx.design_controller("six_boom_example", "lqr")
    with pytest.raises(fx.ConfigError, match="model.kind: a closed-loop pass simulation"):
        fx.simulate_pass(spatial_of("paper_2boom_pass"), fx.design_controller(
            fx.load_config("paper_2boom_pass").at_time(0.0, frozen=True), "pd"))
