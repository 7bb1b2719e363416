"""Control along the pass: schedules over frozen conditions, margins along the pass, the closed-loop
pass simulation (limits, noise, estimator), robustness at pass times, the CLI."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import flexaero_sym as fx
from flexaero_sym import cli
from flexaero_sym.flight.closed_loop import expm_held

try:  # python-control is an optional extra: only the comparisons with it need it
    import control
except ImportError:  # pragma: no cover
    control = None
needs_control = pytest.mark.requires("control", "control")

PASS = "paper_2boom_pass"


def _short(window=(-60.0, 60.0), **values):
    return fx.load_config(PASS).with_values({"orbit.window": list(window), **values})


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


# --------------------------------------------------------------------------- schedules over the pass


def test_schedule_at_a_design_time_is_the_design_there_and_the_riccati_gain():
    cfg = fx.load_config(PASS)
    times = np.linspace(-600.0, 0.0, 7)
    sched = fx.design_schedule(cfg, method="lqr", times=times)
    T = -200.0
    frozen = cfg.at_time(T, frozen=True)
    single = fx.design_controller(frozen, "lqr")
    at = sched.at(fx.dynamic_pressure(frozen))
    np.testing.assert_allclose(at.K, single.K, rtol=1e-12, atol=0)
    # the Riccati solution on an independent implementation's A, B (the NumPy kernels)
    lin = fx.model_for(frozen, "numpy").linearize(frozen)
    Q, R = np.array(single.weights["Q"]), np.array(single.weights["R"])
    P = scipy.linalg.solve_continuous_are(lin.A, lin.B, Q, R)
    np.testing.assert_allclose(at.K, np.linalg.solve(R, lin.B.T @ P), rtol=1e-6)


def test_pass_schedule_saves_and_loads(tmp_path):
    sched = fx.design_schedule(PASS, method="lqg", times=[-400.0, -200.0, 0.0])
    for suffix in (".toml", ".json"):
        back = fx.load_controller(sched.save(tmp_path / f"s{suffix}"))
        assert back.scheduled and back.design_point["schedule_times"] == [-400.0, -200.0, 0.0]
        for a, b in zip(back.schedule, sched.schedule):
            np.testing.assert_array_equal(a.L, b.L)
            np.testing.assert_array_equal(a.compensator["A"], b.compensator["A"])


def test_pass_schedule_refuses_both_sides_of_perigee():
    with pytest.raises(fx.ControllerError, match="symmetric about perigee") as err:
        fx.design_schedule(PASS, times=[-100.0, 100.0])
    assert err.value.argument == "times"
    with pytest.raises(fx.ControllerError) as err:
        fx.design_schedule(PASS, "atmosphere.density", [1e-9], times=[0.0])
    assert err.value.argument == "times"


# --------------------------------------------------------------------------- margins along the pass


@needs_control
def test_margins_along_the_pass_equal_python_control_on_the_frozen_loop():
    cfg = fx.load_config(PASS)
    sched = fx.design_schedule(cfg, method="lqg", times=np.linspace(-600.0, 0.0, 7))
    times = np.array([-250.0, 0.0, 130.0])  # between design times, at one, and after perigee
    ds = fx.flight_pass(cfg, times=times, controller=sched)
    for k, T in enumerate(times):
        frozen = cfg.at_time(T, frozen=True)
        lin = fx.model_for(frozen, "numpy").linearize(frozen)
        design = sched.at(fx.dynamic_pressure(frozen))
        c = design.compensator
        plant = control.ss(lin.A, lin.B, design.measurement_matrix, np.zeros((2, 1)))
        comp = control.ss(c["A"], c["B"], c["C"], c["D"])
        loop = -control.series(plant, comp)  # broken at the torque: L = −K_c P
        gm, pm, _, _, _, _ = control.stability_margins(loop)
        assert float(ds["gain_margin_db"][k]) == pytest.approx(20 * np.log10(gm), rel=1e-6)
        assert float(ds["phase_margin_deg"][k]) == pytest.approx(pm, rel=1e-6)
        closed = control.feedback(plant, comp, sign=1)  # u = K_c y: positive feedback of the compensator
        assert float(ds["closed_loop_max_real_eigenvalue"][k]) == pytest.approx(closed.poles().real.max(), rel=1e-8)


# --------------------------------------------------------------------------- the closed-loop pass


def test_estimator_discretization_equals_scipy_expm():
    rng = np.random.default_rng(0)
    M = rng.standard_normal((5, 8, 8)) * np.array([0.02, 0.05, 0.06, 0.3, 2.0])[:, None, None]
    np.testing.assert_allclose(expm_held(M), scipy.linalg.expm(M), rtol=1e-13, atol=1e-15)


def test_zero_gain_loop_is_the_adaptive_pass_simulation():
    """Fixed-step RK4 at the samples against DOP853 at rtol 1e-10 (the existing pass simulation)."""
    cfg = _short()
    ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "pd", k_p=0.0, k_d=0.0)
    run = fx.simulate_pass(cfg, ctrl)
    ref = fx.simulate(cfg, t_eval=run.t)
    assert np.all(run.u == 0)
    np.testing.assert_allclose(run.theta, ref.theta, atol=1e-9)
    np.testing.assert_allclose(run.theta_dot, ref.theta_dot, atol=1e-10)


def test_saturated_pass_never_exceeds_the_wheel_limits():
    u_max, h_max = 2e-3, 0.05
    cfg = _short((-120.0, 120.0), **{"actuator.max_torque": u_max, "actuator.max_momentum": h_max,
                                     "sensors.attitude_noise": 0.01, "sensors.rate_noise": 0.001})
    ctrl = fx.design_schedule(cfg, method="lqg", times=np.linspace(-120.0, 0.0, 4))
    run = fx.simulate_pass(cfg, ctrl, seed=3, x0=[0.1, 0, 0, 0.002, 0, 0])
    assert run.saturated.any()
    assert np.all(np.abs(run.u) <= u_max)
    assert np.all(np.abs(run.wheel_momentum) <= h_max * (1 + 1e-12))
    # the momentum limit is reached and then no torque pushes it further
    at_limit = np.abs(run.wheel_momentum) >= h_max * (1 - 1e-9)
    assert at_limit.any()
    assert np.all(run.u[at_limit] * np.sign(run.wheel_momentum[at_limit]) >= -1e-15)
    # saturated = the command was changed
    np.testing.assert_array_equal(run.saturated, run.u != run.u_command)


def test_same_seed_same_run_other_seed_differs():
    cfg = _short(**{"sensors.attitude_noise": 0.02, "sensors.rate_noise": 0.002})
    ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqg")
    a, b, c = (fx.simulate_pass(cfg, ctrl, seed=s) for s in (5, 5, 6))
    for name in ("theta", "u", "wheel_momentum", "estimate"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.u, c.u)
    # sensors.seed is the default seed
    d = fx.simulate_pass(cfg.with_values({"sensors.seed": 5}), ctrl)
    np.testing.assert_array_equal(d.u, a.u)


def test_estimator_converges_without_noise():
    cfg = _short((-60.0, 240.0))
    ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqg")
    x0 = fx.model_for(cfg).linearize(cfg.at_time(-60.0, frozen=True), point="trim").x_op.copy()
    x0[0] += 0.02  # a hub offset the filter (starting at the operating point) does not know
    run = fx.simulate_pass(cfg, ctrl, x0=x0)
    x = np.c_[run.theta, run.theta_dot]
    error = np.linalg.norm(run.estimate - x, axis=1)  # the booms start deflected 3.6 deg, unknown to the filter
    hub = np.abs(run.estimate[:, 0] - x[:, 0])
    # what is left is the frozen linear model's mismatch with the time-varying nonlinear pass
    assert error[-1] < 1e-2 * error[0] and hub[-1] < 1e-2 * hub[0]
    # it decays: the worst error of each later third is below that of the one before
    thirds = np.array_split(error, 3)
    assert thirds[1].max() < thirds[0].max() and thirds[2].max() < thirds[1].max()


def test_lqg_holds_the_hub_through_the_shipped_pass():
    cfg = fx.load_config(PASS).with_values({"actuator.max_torque": 0.05, "actuator.max_momentum": 5.0,
                                            "sensors.attitude_noise": 0.01, "sensors.rate_noise": 0.001})
    sched = fx.design_schedule(cfg, method="lqg", times=np.linspace(-600.0, 0.0, 13))
    run = fx.simulate_pass(cfg, sched, seed=0)
    free = fx.simulate(cfg, t_eval=run.t)
    assert run.t[0] == -600.0 and run.t[-1] == 600.0
    # open loop the hub weathercocks and drifts by degrees; closed loop it stays within a fraction of one
    assert np.abs(np.degrees(free.theta[:, 0])).max() > 5 * np.abs(np.degrees(run.theta[:, 0])).max()
    assert np.abs(run.u).max() <= 0.05 and np.abs(run.wheel_momentum).max() <= 5.0


def test_simulate_pass_errors_name_the_argument():
    ctrl = fx.design_controller(fx.default_config(), "pd")
    with pytest.raises(fx.ConfigError, match="orbit"):
        fx.simulate_pass(fx.default_config(), ctrl)
    with pytest.raises(fx.InvalidInputError, match="sample_time"):
        fx.simulate_pass(_short(), ctrl, sample_time=-1.0)
    with pytest.raises(fx.ControllerError, match="designed for"):
        fx.simulate_pass(_short(), fx.design_controller("paper_4boom", "pd"))
    about_trim = fx.design_controller(fx.load_config(PASS).at_time(0.0, frozen=True), "lqr", point="trim")
    with pytest.raises(fx.ControllerError, match="neutral point") as err:  # no frozen trim near ±425 s
        fx.simulate_pass(PASS, about_trim)
    assert err.value.argument == "controller"


# --------------------------------------------------------------------------- CLI


def test_cli_pass_controller_simulate_json_keys(tmp_path):
    ctrl = tmp_path / "c.toml"
    cfg = tmp_path / "pass.toml"
    shipped = Path(fx.load_config(PASS).source).read_text()
    cfg.write_text(shipped.replace("window = [-600.0, 600.0]", "window = [-30.0, 30.0]") + "\n".join(
        ["", "[actuator]", "max_torque = 0.05", "max_momentum = 5.0",
         "[sensors]", "attitude_noise = 0.01", "rate_noise = 0.001", "seed = 2", ""]))
    fx.design_controller(fx.load_config(cfg).at_time(0.0, frozen=True), "lqg").save(ctrl)
    code, out, err = _run(["pass", str(cfg), "--controller", str(ctrl), "--simulate", "--json", "--points", "5",
                           "--plot", str(tmp_path / "run.png")])
    assert code == 0, err
    report = json.loads(out)
    assert set(report) == {"t", "altitude_km", "density", "speed", "flight_path_angle_deg", "orbit_rate",
                           "dynamic_pressure", "max_real_eigenvalue", "static_deflection_deg", "state_names",
                           "heat_flux", "heat_load", "delta_v", "apogee_after_km", "perigee_after_km",
                           "margins", "simulation"}
    assert set(report["simulation"]) == {"t", "theta_deg", "u", "wheel_momentum", "saturated"}
    assert set(report["margins"]) == {"gain_margin_db", "phase_margin_deg", "disk_margin",
                                      "closed_loop_max_real_eigenvalue"}
    assert len(report["margins"]["disk_margin"]) == 5
    sim = report["simulation"]
    assert len(sim["theta_deg"]) == len(sim["t"]) == 601 and len(sim["theta_deg"][0]) == 3
    assert all(isinstance(s, bool) for s in sim["saturated"])
    assert (tmp_path / "run.png").stat().st_size > 0
    again = json.loads(_run(["pass", str(cfg), "--controller", str(ctrl), "--simulate", "--json",
                             "--points", "5"])[1])
    assert again["simulation"] == sim  # sensors.seed: reproducible
    code, _, err = _run(["pass", str(cfg), "--simulate"])
    assert code == 2 and "--controller" in err


# --------------------------------------------------------------------------- robustness at pass times


def test_robustness_at_pass_times_repeats_with_the_seed_and_matches_a_direct_evaluation():
    cfg = fx.load_config(PASS)
    sched = fx.design_schedule(cfg, method="lqr", times=np.linspace(-600.0, 0.0, 5))
    times = [-400.0, 0.0, 250.0]
    a = fx.robustness(cfg, sched, draws=30, seed=4, times=times, chunk_size=7)
    b = fx.robustness(cfg, sched, draws=30, seed=4, times=times, chunk_size=30)
    np.testing.assert_array_equal(a.max_real_eigenvalue_by_time, b.max_real_eigenvalue_by_time)
    assert a.to_json() == b.to_json() and a.to_json()["times"] == times
    c = fx.robustness(cfg, sched, draws=30, seed=5, times=times)
    assert not np.array_equal(a.max_real_eigenvalue, c.max_real_eigenvalue)
    # draw 3 at t = 250 s, by hand: the frozen condition, the drawn parameters, the nominal q̄ schedule
    i, k = 3, 2
    frozen = cfg.at_time(times[k], frozen=True)
    drawn = {path: float(v[i]) for path, v in a.parameters.items() if path != "atmosphere.density_factor"}
    drawn["atmosphere.density"] = float(frozen.value("atmosphere.density")) * a.parameters[
        "atmosphere.density_factor"][i]
    lin = fx.model_for(frozen, "numpy").linearize(frozen.with_values(drawn))
    expected = np.linalg.eigvals(fx.closed_loop_matrix(lin.A, lin.B, sched.at(fx.dynamic_pressure(frozen)))).real.max()
    assert a.max_real_eigenvalue_by_time[i, k] == pytest.approx(expected, rel=1e-9)
    assert a.max_real_eigenvalue[i] == a.max_real_eigenvalue_by_time[i].max()


def test_robustness_of_a_pass_needs_times():
    cfg = fx.load_config(PASS)
    ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "pd")
    with pytest.raises(fx.ConfigError, match="times"):
        fx.robustness(cfg, ctrl, draws=5)
    with pytest.raises(fx.ConfigError, match="orbit"):
        fx.robustness(fx.default_config(), ctrl, draws=5, times=[0.0])


def test_cli_control_schedule_over_the_pass(tmp_path):
    out = tmp_path / "sched.toml"
    code, text, err = _run(["control", PASS, "--method", "lqr", "--schedule-times=-600:0:7", "--time", "-250",
                            "--out", str(out), "--json"])
    assert code == 0, err
    report = json.loads(text)
    sched = fx.load_controller(out)
    assert sched.scheduled and sched.design_point["schedule_times"] == list(np.linspace(-600.0, 0.0, 7))
    frozen = fx.load_config(PASS).at_time(-250.0, frozen=True)
    np.testing.assert_allclose(report["K"], sched.at(fx.dynamic_pressure(frozen)).K, rtol=1e-14)
    code, _, err = _run(["control", PASS, "--schedule-times=-100,100"])
    assert code == 2 and "--schedule-times" in err and "symmetric" in err
    code, _, err = _run(["control", "paper_2boom", "--schedule-times=-100:0:3"])
    assert code == 2 and "[orbit]" in err


def test_cli_robustness_at_pass_times(tmp_path):
    ctrl = tmp_path / "c.toml"
    fx.design_controller(fx.load_config(PASS).at_time(0.0, frozen=True), "lqr").save(ctrl)
    code, text, err = _run(["robustness", PASS, "--controller", str(ctrl), "--draws", "20", "--times=-300:300:3",
                            "--json"])
    assert code == 0, err
    report = json.loads(text)
    assert report["times"] == [-300.0, 0.0, 300.0] and report["draws"] == 20
    direct = fx.robustness(PASS, ctrl, draws=20, seed=0, times=[-300.0, 0.0, 300.0])
    assert report["worst_max_real_eigenvalue"] == direct.worst_max_real_eigenvalue
    code, _, err = _run(["robustness", PASS, "--controller", str(ctrl), "--draws", "5"])
    assert code == 2 and "times" in err


def test_saturating_law_through_the_pass_respects_the_limits():
    u_max, h_max = 1e-3, 0.02
    cfg = _short((-120.0, 120.0), **{"actuator.max_torque": u_max, "actuator.max_momentum": h_max,
                                     "sensors.attitude_noise": 0.005, "sensors.rate_noise": 0.0005})
    law = fx.design_controller(cfg.at_time(0.0, frozen=True), "saturating", k_p=30.0, k_d=800.0, k_i=0.5)
    run = fx.simulate_pass(cfg, law, seed=1, x0=[0.05, 0, 0, 0, 0, 0])
    assert run.saturated.any() and run.estimate is None
    assert np.all(np.abs(run.u) <= u_max) and np.all(np.abs(run.wheel_momentum) <= h_max * (1 + 1e-12))
    # the wheel momentum is the integral of -u (held over each sample)
    np.testing.assert_allclose(np.diff(run.wheel_momentum), -run.u[:-1] * run.sample_time, atol=1e-15)


def test_full_state_lqr_reads_noisy_boom_sensors():
    cfg = _short(**{"sensors.deflection_noise": 0.05})
    ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqr")
    quiet = fx.simulate_pass(cfg.with_values({"sensors.deflection_noise": 0.0}), ctrl, seed=2)
    noisy = fx.simulate_pass(cfg, ctrl, seed=2)
    assert not np.array_equal(quiet.u, noisy.u)  # only the strain gauges are noisy: LQR feeds them back
    # without noise the law is u = -K (x - x_op) at every sample (x_op = 0: the neutral point)
    x = np.c_[quiet.theta, quiet.theta_dot]
    np.testing.assert_allclose(quiet.u, -(x @ ctrl.K[0]), rtol=1e-12, atol=1e-18)
