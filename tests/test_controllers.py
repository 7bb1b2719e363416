"""Controllers (docs/theory/control.md §2-§4): designs, closed loop, margins, robustness, files, CLI."""

from __future__ import annotations

import contextlib
import importlib
import doctest
import inspect
import io
import json
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from conftest import random_config, require
from scipy.optimize import linear_sum_assignment

import flexaero_sym as fx
from flexaero_sym import cli
from flexaero_sym.control import closed_loop as closed_loop_module
from flexaero_sym.control import controllers as controllers_module
from flexaero_sym.control.margins import frequency_grid, frequency_response

try:  # python-control is an optional extra: only the comparisons with it need it
    import control
except ImportError:  # pragma: no cover
    control = None
needs_control = pytest.mark.requires("control", "control")


@pytest.fixture(scope="module")
def nominal():
    cfg = fx.default_config()
    return cfg, fx.model_for(cfg).linearize(cfg)


def _plants():
    """The nominal plant, free space, and random plants with nonzero hub aerodynamics."""
    rng = np.random.default_rng(7)
    cfgs = [fx.default_config(), fx.default_config().with_values({"atmosphere.density": 0.0})]
    cfgs += [random_config(rng, n) for n in (1, 2, 3)]
    return cfgs


def _match(a, b):
    """Largest distance after pairing two eigenvalue sets one to one (Hungarian)."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


# --------------------------------------------------------------------------- LQR / LQG


def _care_residual(A, B, Q, R, P):
    """Residual of ``AᵀP + PA − PBR⁻¹BᵀP + Q = 0`` relative to its largest term."""
    quad = P @ B @ np.linalg.solve(R, B.T @ P)
    scale = max(np.abs(A.T @ P).max(), np.abs(quad).max(), np.abs(Q).max())
    return np.abs(A.T @ P + P @ A - quad + Q).max() / scale


@needs_control
@pytest.mark.parametrize("index", range(5))
def test_lqr_solves_the_riccati_equation_and_equals_python_control(index):
    cfg = _plants()[index]
    lin = fx.model_for(cfg).linearize(cfg)
    A, B = lin.A, lin.B
    n = lin.n_states
    q_diag = np.linspace(1.0, 50.0, n)
    ctrl = fx.design_controller(cfg, "lqr", q_diag=q_diag.tolist(), r=0.3)
    Q, R, K = np.diag(q_diag), np.array([[0.3]]), ctrl.K
    # P of this gain, from the closed-loop Lyapunov equation (no Riccati solver involved)
    P = scipy.linalg.solve_continuous_lyapunov((A - B @ K).T, -(Q + K.T @ R @ K))
    assert np.allclose(np.linalg.solve(R, B.T @ P), K, rtol=1e-8, atol=1e-10 * np.abs(K).max())
    assert _care_residual(A, B, Q, R, P) < 1e-12
    assert np.linalg.eigvals(A - B @ K).real.max() < 0
    P_sp = scipy.linalg.solve_continuous_are(A, B, Q, R)  # SciPy's Schur method alone
    assert np.allclose(K, np.linalg.solve(R, B.T @ P_sp), rtol=1e-6, atol=1e-9 * np.abs(K).max())
    K_pc, _S_pc, E_pc = control.lqr(A, B, Q, R)  # slycot SB02MD when installed: another solver
    # (slycot's own relative residual here is ~1e-9, ours < 1e-12: agreement to ~1e-6 is what they share)
    assert np.allclose(K, K_pc, rtol=1e-6, atol=1e-9 * np.abs(K_pc).max())
    assert _match(np.linalg.eigvals(A - B @ K), E_pc) <= 1e-7 * np.abs(E_pc).max()


def test_lqr_default_weights_are_bryson(nominal):
    cfg, _lin = nominal
    ctrl = fx.design_controller(cfg, "lqr")
    expected = 1.0 / np.radians([1.0, 5.0, 5.0, 0.1, 1.0, 1.0]) ** 2
    assert np.allclose(np.diag(ctrl.weights["Q"]), expected, rtol=1e-14)
    assert ctrl.weights["R"] == [[1.0]]  # unlimited wheel: torque scale 1 N m
    limited = fx.design_controller(cfg.with_values({"actuator.max_torque": 0.5}), "lqr")
    assert limited.weights["R"] == [[4.0]]  # 1 / u_max^2


def _filter_residual(A, C, W, V, P):
    """Residual of ``AP + PAᵀ − PCᵀV⁻¹CP + W = 0`` relative to its largest term."""
    quad = P @ C.T @ np.linalg.solve(V, C @ P)
    scale = max(np.abs(A @ P).max(), np.abs(quad).max(), np.abs(W).max())
    return np.abs(A @ P + P @ A.T - quad + W).max() / scale


@pytest.mark.parametrize("index", [0, 1, 2, 3, 4])
@needs_control
def test_lqg_kalman_gain_and_separation_principle(index):
    cfg = _plants()[index]
    lin = fx.model_for(cfg).linearize(cfg)
    A, B = lin.A, lin.B
    V = np.diag([1e-8, 1e-10])
    ctrl = fx.design_controller(cfg, "lqg", process_noise=2e-6, measurement_noise=[1e-8, 1e-10])
    C = ctrl.measurement_matrix
    assert C.shape == (2, lin.n_states)
    W = 2e-6 * B @ B.T
    # P of this gain, from the estimator-error Lyapunov equation (no Riccati solver involved)
    P = scipy.linalg.solve_continuous_lyapunov(A - ctrl.L @ C, -(W + ctrl.L @ V @ ctrl.L.T))
    assert np.allclose(P @ C.T @ np.linalg.inv(V), ctrl.L, rtol=1e-8, atol=1e-10 * np.abs(ctrl.L).max())
    assert _filter_residual(A, C, W, V, P) < 1e-12
    L_pc, P_pc, _ = control.lqe(A, B, C, 2e-6 * np.eye(1), V)
    if _filter_residual(A, C, W, V, P_pc) < 1e-9:  # python-control's own answer is accurate here
        assert np.allclose(ctrl.L, L_pc, rtol=1e-6, atol=1e-9 * np.abs(L_pc).max())
    else:  # the symmetric pair and free space: slycot leaves ~1e-5 residuals, ours is better
        assert _filter_residual(A, C, W, V, P) < 1e-3 * _filter_residual(A, C, W, V, P_pc)
    closed = fx.closed_loop_eigenvalues(lin, ctrl)
    union = np.concatenate([np.linalg.eigvals(A - B @ ctrl.K), np.linalg.eigvals(A - ctrl.L @ C)])
    assert closed.shape == (2 * lin.n_states,)
    assert _match(closed, union) <= 1e-7 * np.abs(union).max()


def test_lqg_on_the_symmetric_pair_solves_the_filter_riccati_equation(nominal):
    cfg, lin = nominal
    A, B = lin.A, lin.B
    ctrl = fx.design_controller(cfg, "lqg", process_noise=2e-6, measurement_noise=[1e-8, 1e-10])
    C, V, W = ctrl.measurement_matrix, np.diag([1e-8, 1e-10]), 2e-6 * B @ B.T
    P = scipy.linalg.solve_continuous_lyapunov(A - ctrl.L @ C, -(W + ctrl.L @ V @ ctrl.L.T))
    assert _filter_residual(A, C, W, V, P) < 1e-12
    # the two booms of the symmetric pair get the same filter gains (to the conditioning)
    assert np.allclose(ctrl.L[1], ctrl.L[2], rtol=1e-3) and np.allclose(ctrl.L[4], ctrl.L[5], rtol=1e-3)
    assert np.linalg.eigvals(A - ctrl.L @ C).real.max() < 0


# --------------------------------------------------------------------------- uncontrollable mode


@pytest.fixture(scope="module")
def fig9():
    from flexaero_sym.studies.reproduce import k2_uncontrollable

    base = fx.default_config()
    k2 = k2_uncontrollable(base, 0.3, backend="numpy")
    cfg = base.with_values({"booms[1].area": 0.3, "booms[1].stiffness": k2})
    return k2, cfg, fx.model_for(cfg).linearize(cfg)


def test_fig9_uncontrollable_mode_keeps_its_eigenvalue_under_state_feedback(fig9):
    k2, cfg, lin = fig9
    assert abs(k2 - 3.69977) < 1e-4
    A, B = lin.A, lin.B
    lam, W, V = scipy.linalg.eig(A, left=True, right=True)
    pbh = fx.controllability.pbh(A, B)
    target = pbh.eigenvalues[pbh.least_controllable]
    i = int(np.argmin(np.abs(lam - target)))
    w, v = W[:, i], V[:, i]
    # How uncontrollable the root is: |wᴴB| against the other modes' (unit left vectors).
    projection = np.abs(W.conj().T @ B)[:, 0] / np.linalg.norm(W, axis=0)
    assert projection[i] < 5e-3 * np.delete(projection, [i, i ^ 1]).min()
    rng = np.random.default_rng(3)
    gains = [fx.design_controller(cfg, "lqr").K,
             fx.design_controller(cfg, "lqr", q_diag=[1e4, 1e3, 1e3, 1e6, 1e3, 1e3], r=1e-2).K,
             fx.design_controller(cfg, "pd", k_p=300.0, k_d=3000.0).K]
    gains += [rng.normal(size=(1, 6)) * np.array([100, 100, 100, 3000, 3000, 3000]) for _ in range(3)]
    for K in gains:
        closed = np.linalg.eigvals(A - B @ K)
        moved = np.abs(closed - lam[i]).min()
        # First-order eigenvalue perturbation of the mode by −B K: |wᴴ B K v| / |wᴴ v|.
        bound = abs((w.conj() @ B @ K @ v) / (w.conj() @ v))
        assert moved <= 2 * bound + 1e-12 * abs(lam[i])
        # ... while the feedback does move the controllable modes (the test has teeth).
        others = np.delete(lam, [i, i ^ 1] if lam[i ^ 1] == lam[i].conj() else [i])
        assert max(np.abs(closed[:, None] - others[None, :]).min(axis=0)) > 10 * bound


# --------------------------------------------------------------------------- limits and energy


def test_saturation_never_exceeds_the_limits():
    rng = np.random.default_rng(0)
    u_max, h_max, dt = 0.2, 1.5, 0.1
    h = 0.0
    for u_cmd in rng.normal(scale=1.0, size=5000):
        u = fx.saturate(u_cmd, h, u_max, h_max, dt=dt)
        assert abs(u) <= u_max
        if abs(u_cmd) <= u_max and abs(h - u_cmd * dt) <= h_max:
            assert u == u_cmd
        h -= u * dt
        assert abs(h) <= h_max + 1e-15
    # the continuous-time rule: no torque that drives |h| further past h_max
    assert fx.saturate(1.0, -h_max, u_max, h_max) == 0.0
    assert fx.saturate(-1.0, h_max, u_max, h_max) == 0.0
    assert fx.saturate(-1.0, -h_max, u_max, h_max) == -u_max
    cfg = fx.default_config().with_values({"actuator.max_torque": u_max, "actuator.max_momentum": h_max})
    law = fx.design_controller(cfg, "saturating", k_p=50.0, k_d=2000.0, k_i=0.5)
    lqr = fx.design_controller(cfg, "lqr")
    for x in rng.normal(scale=0.5, size=(500, 6)):
        assert abs(law.torque(x, h_w=rng.uniform(-2, 2), xi=rng.normal())) <= u_max
        h = rng.uniform(-2, 2)
        u = lqr.torque(x, h_w=h)
        assert abs(u) <= u_max and not (h >= h_max and u < 0) and not (h <= -h_max and u > 0)


def _free_space_energy_run(ctrl, cfg, x0, t_end=400.0):
    return fx.simulate(cfg, t_end, x0=x0, torque=lambda t, x: ctrl.torque(x), t_eval=np.linspace(0, t_end, 801),
                       backend="numpy", linear_point=None)


def test_pd_energy_plus_hub_potential_never_increases_in_free_space():
    cfg = fx.default_config().with_values({"atmosphere.density": 0.0})
    ctrl = fx.design_controller(cfg, "pd", k_p=30.0, k_d=800.0)
    run = _free_space_energy_run(ctrl, cfg, np.array([0.2, 0.3, -0.1, 0.01, 0.05, -0.02]))
    storage = run.energy + 0.5 * 30.0 * run.theta[:, 0] ** 2
    assert np.diff(storage).max() <= 1e-9 * storage[0]
    assert storage[-1] < 0.5 * storage[0]  # and it does dissipate


def test_saturating_law_lyapunov_function_never_increases_in_free_space():
    u_max = 0.5
    cfg = fx.default_config().with_values({"atmosphere.density": 0.0, "actuator.max_torque": u_max})
    k_p, k_d = 30.0, 800.0
    ctrl = fx.design_controller(cfg, "saturating", k_p=k_p, k_d=k_d)
    u_p = ctrl.gains["proportional_limit"]
    assert u_p == u_max / 2 and ctrl.gains["u_ff"] == 0.0
    run = _free_space_energy_run(ctrl, cfg, np.array([0.3, 0.2, -0.2, 0.002, 0.0, 0.0]))
    e = np.abs(run.theta[:, 0])
    potential = np.where(k_p * e <= u_p, 0.5 * k_p * e**2, u_p * e - u_p**2 / (2 * k_p))
    storage = run.energy + potential
    assert np.diff(storage).max() <= 1e-9 * storage[0]
    torques = np.array([ctrl.torque(x) for x in run.x])
    assert np.abs(torques).max() <= u_max and np.isclose(np.abs(torques).max(), u_max)  # it saturates


def test_saturating_integrator_does_not_wind_up():
    cfg = fx.default_config().with_values({"actuator.max_torque": 0.5})
    law = fx.design_controller(cfg, "saturating", k_p=30.0, k_d=800.0, k_i=0.2)
    x = np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0])   # a large, held error: the wheel saturates
    assert law.torque(x) == pytest.approx(-0.25)   # the proportional part alone stops at u_p = u_max / 2
    xi, dt = 0.0, 1.0
    history = []
    for _ in range(20000):
        xi += dt * law.integrator_rate(x, xi)
        history.append(xi)
    # bounded at the back-calculation equilibrium v − sat(v) = k_i T_aw e, not growing like e t
    g = law.gains
    v = g["proportional_limit"] + g["k_i"] * xi
    assert v - 0.5 == pytest.approx(g["k_i"] * g["antiwindup_time"] * 0.2, rel=1e-9)
    assert abs(history[-1] - history[-2]) < 1e-12 and abs(xi) < 0.2 * 20000 * dt / 100
    assert abs(law.torque(x, xi=xi)) == pytest.approx(0.5, abs=1e-15)  # u_ff ~ 1e-17 here


def test_pd_from_bandwidth_uses_the_rigid_body_inertia(nominal):
    cfg, _ = nominal
    ctrl = fx.design_controller(cfg, "pd", bandwidth=0.04, damping_ratio=0.8)
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    pos = model.body_positions(np.zeros(3), p)  # hub and boom centres of mass
    masses = np.array([cfg.body["mass"]] + [b["mass"] for b in cfg.booms])
    rel = pos - masses @ pos / masses.sum()
    J = cfg.body["inertia"] + sum(b["inertia"] for b in cfg.booms) + float(masses @ (rel**2).sum(axis=1))
    assert math.isclose(ctrl.gains["inertia"], J, rel_tol=1e-12)
    assert math.isclose(ctrl.gains["k_p"], J * 0.04**2, rel_tol=1e-12)
    assert math.isclose(ctrl.gains["k_d"], 2 * 0.8 * 0.04 * J, rel_tol=1e-12)


def test_saturating_feedforward_holds_the_hub_at_the_reference():
    cfg = fx.default_config().with_values({"body.aero_center[0]": 0.3, "body.cl_alpha": 0.5})
    ctrl = fx.design_controller(cfg, "saturating", k_p=30.0, k_d=800.0, theta_ref=0.05)
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    from flexaero_sym.control.design import trim_feedforward

    u, q = trim_feedforward(model, cfg, 0.05)
    assert u == ctrl.gains["u_ff"] and u != 0.0
    x = np.concatenate([q, np.zeros(3)])
    assert ctrl.torque(x) == pytest.approx(u, abs=1e-15)
    assert np.abs(model.accelerations(q, np.zeros(3), u, p)).max() < 1e-12
    assert np.abs(model.forcing(q, np.zeros(3), np.float64(u), p)).max() < 1e-10 * abs(u)
    # The same equilibrium by another route: MINPACK's hybrid method on the forcing kernel
    # (the values the feed-forward had before it shared the trim's Newton iteration).
    def forces(z):
        return model.forcing(np.concatenate([[0.05], z[:-1]]), np.zeros(3), np.float64(z[-1]), p)

    z = scipy.optimize.fsolve(forces, np.zeros(3), xtol=1e-14)
    assert u == pytest.approx(z[-1], rel=1e-9)
    np.testing.assert_allclose(q, np.concatenate([[0.05], z[:-1]]), rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- files


@pytest.mark.parametrize("suffix", [".toml", ".json"])
@pytest.mark.parametrize("method", ["pd", "lqr", "lqg", "saturating", "saturating_unlimited", "scheduled"])
def test_save_load_round_trip(tmp_path, method, suffix):
    cfg = fx.default_config().with_values({"actuator.max_torque": 0.8, "sensors.attitude_noise": 0.002})
    if method == "saturating_unlimited":
        cfg, method = fx.default_config(), "saturating"
    if method == "scheduled":
        ctrl = fx.design_schedule(cfg, "atmosphere.density", [1e-9, 5e-9, 2e-8], "lqg")
    elif method == "saturating":
        ctrl = fx.design_controller(cfg, method, k_i=0.1)
    else:
        ctrl = fx.design_controller(cfg, method)
    back = fx.load_controller(ctrl.save(tmp_path / f"ctrl{suffix}"))
    assert back.to_dict() == ctrl.to_dict()
    for a, b in [(back, ctrl)] + list(zip(back.schedule, ctrl.schedule)):
        assert a.method == b.method and a.state_names == b.state_names
        assert np.array_equal(a.K, b.K)
        assert (a.L is None) == (b.L is None) and (a.L is None or np.array_equal(a.L, b.L))
        assert all(np.array_equal(a.compensator[k], b.compensator[k]) for k in "ABCD")
        assert a.gains == b.gains
    assert fx.load_config(back.design_point["config"]) == cfg
    assert np.array_equal(fx.closed_loop_eigenvalues(cfg, back), fx.closed_loop_eigenvalues(cfg, ctrl))


def test_load_controller_errors(tmp_path):
    with pytest.raises(fx.ControllerError, match="not found"):
        fx.load_controller(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('format = "something-else"\n')
    with pytest.raises(fx.ControllerError, match="format") as err:
        fx.load_controller(bad)
    assert err.value.argument == "format"


# --------------------------------------------------------------------------- margins


@pytest.mark.parametrize("case", ["pd", "pd_stiff", "lqr", "lqg", "saturating", "random_lqg"])
@needs_control
def test_margins_equal_python_control(case):
    cfg = random_config(np.random.default_rng(11), 2) if case == "random_lqg" else fx.default_config()
    method = {"pd_stiff": "pd", "random_lqg": "lqg"}.get(case, case)
    weights = {"k_p": 300.0, "k_d": 2000.0} if case == "pd_stiff" else {}
    ctrl = fx.design_controller(cfg, method, **weights)
    lin = fx.model_for(cfg).linearize(cfg)
    ours = fx.margins(lin, ctrl)
    assert ours.closed_loop_stable
    L = control.ss(*fx.loop_transfer(lin.A, lin.B, ctrl))
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L)
    gm_db = 20 * np.log10(gm)
    if np.isinf(gm_db):
        assert math.isinf(ours.gain_margin_db)
    else:
        assert ours.gain_margin_db == pytest.approx(gm_db, rel=1e-8)
        assert ours.phase_crossover == pytest.approx(wpc, rel=1e-8)
    assert ours.phase_margin_deg == pytest.approx(pm, rel=1e-8)
    assert ours.gain_crossover == pytest.approx(wgc, rel=1e-8)
    if hasattr(control, "disk_margins"):
        w = np.unique(np.concatenate([np.geomspace(1e-5, 1e2, 20000), frequency_grid(L.A)]))
        dm, dgm, dpm = control.disk_margins(L, w)
        # ours maximizes |S − ½| continuously: never above the grid value, and equal to it here
        assert ours.disk_margin <= dm * (1 + 1e-9)
        assert ours.disk_margin == pytest.approx(dm, rel=1e-6)
        assert ours.disk_gain_margin_db == pytest.approx(dgm, rel=1e-5)
        assert ours.disk_phase_margin_deg == pytest.approx(dpm, rel=1e-5)


def test_gain_margin_puts_a_closed_loop_pole_on_the_imaginary_axis():
    """Independent route: scale the loop by the gain margin and look at the eigenvalues."""
    cfg = fx.default_config()
    ctrl = fx.design_controller(cfg, "lqg")
    lin = fx.model_for(cfg).linearize(cfg)
    m = fx.margins(lin, ctrl)
    AL, BL, CL, _ = fx.loop_transfer(lin.A, lin.B, ctrl)
    k = 10 ** (m.gain_margin_db / 20)
    eig = np.linalg.eigvals(AL - k * BL @ CL)
    i = int(np.argmax(eig.real))
    assert abs(eig[i].real) < 1e-8 * abs(eig[i])
    assert abs(abs(eig[i].imag) - m.phase_crossover) < 1e-6 * m.phase_crossover
    assert np.linalg.eigvals(AL - 0.9 * k * BL @ CL).real.max() < 0
    # and the gain crossover is where |L| = 1, by our own frequency response
    assert abs(abs(frequency_response(AL, BL, CL, np.array([m.gain_crossover]))[0]) - 1) < 1e-10


def test_free_space_pd_has_no_gain_margin_limit():
    """The free hub is a double integrator: PD holds it for any loop gain, so no crossing."""
    cfg = fx.default_config().with_values({"atmosphere.density": 0.0})
    ctrl = fx.design_controller(cfg, "pd")
    lin = fx.model_for(cfg).linearize(cfg)
    m = fx.margins(lin, ctrl)
    assert m.closed_loop_stable and math.isinf(m.gain_margin_db) and m.phase_crossover is None
    AL, BL, CL, _ = fx.loop_transfer(lin.A, lin.B, ctrl)
    for k in np.geomspace(1e-3, 1e3, 13):
        assert np.linalg.eigvals(AL - k * BL @ CL).real.max() < 0


# --------------------------------------------------------------------------- schedule


def test_schedule_interpolates_in_log_dynamic_pressure():
    cfg = fx.default_config()
    densities = [1e-9, 4e-9, 2e-8]
    sched = fx.design_schedule(cfg, "atmosphere.density", densities, "lqr")
    q = [s.design_point["dynamic_pressure"] for s in sched.schedule]
    assert q == sorted(q) and [s.design_point["values"]["atmosphere.density"] for s in sched.schedule] == densities
    for d, s in zip(densities, sched.schedule):
        direct = fx.design_controller(cfg.with_values({"atmosphere.density": d}), "lqr")
        assert np.array_equal(s.K, direct.K)
        assert np.array_equal(sched.at(s.design_point["dynamic_pressure"]).K, s.K)
    lo, hi = sched.schedule[:2]
    t = 0.3
    between = q[0] ** (1 - t) * q[1] ** t
    assert np.allclose(sched.at(between).K, (1 - t) * lo.K + t * hi.K, rtol=1e-12)
    assert np.array_equal(sched.at(q[0] / 10).K, lo.K)           # nearest outside
    assert np.array_equal(sched.at(0.0).K, lo.K)                 # free space: the lowest q
    assert np.array_equal(sched.at(q[-1] * 10).K, sched.schedule[-1].K)
    # a batch is evaluated point by point at its own q̄
    rho = np.array([0.0, 2e-9, 6.7e-9, 3e-8])
    batch = cfg.with_values({"atmosphere.density": rho})
    stacked = fx.closed_loop_eigenvalues(batch, sched)
    for i, r in enumerate(rho):
        point = cfg.with_values({"atmosphere.density": float(r)})
        single = fx.closed_loop_eigenvalues(point, sched.at(fx.dynamic_pressure(point)))
        assert np.allclose(stacked[i], single, rtol=1e-12, atol=1e-15)


def test_schedule_rejects_free_space_grid():
    with pytest.raises(fx.ControllerError) as err:
        fx.design_schedule(fx.default_config(), "atmosphere.density", [0.0, 1e-9])
    assert err.value.argument == "values"


# --------------------------------------------------------------------------- closed loop over batches


def test_closed_loop_batch_equals_single_points(nominal):
    cfg, _ = nominal
    ctrl = fx.design_controller(cfg, "lqg")
    areas = np.array([0.5, 3.0, 30.0, 200.0])
    stacked = fx.closed_loop_eigenvalues(cfg.with_values({"body.area": areas}), ctrl)
    for i, a in enumerate(areas):
        lin = fx.model_for(cfg).linearize(cfg.with_values({"body.area": float(a)}))
        n = lin.n_states
        big = np.block([[lin.A, -lin.B @ ctrl.K], [ctrl.L @ ctrl.measurement_matrix, ctrl.compensator["A"]]])
        assert big.shape == (2 * n, 2 * n)
        assert _match(stacked[i], np.linalg.eigvals(big)) <= 1e-10


def test_sweep_with_a_fixed_controller(tmp_path, nominal):
    cfg, _ = nominal
    ctrl = fx.design_controller(cfg, "lqr")
    path = ctrl.save(tmp_path / "ctrl.toml")
    grid = {"body.area": np.geomspace(0.1, 300, 4), "pair.neutral_angle": [100.0, 150.0, 180.0]}
    ds = fx.sweep(cfg, grid, backend="numpy", measures=("stability",), controller=path, chunk_size=5,
                  progress=False)
    assert ds.closed_loop_eigenvalues.dims == ("body.area", "pair.neutral_angle", "closed_loop_mode")
    assert np.isnan(ds.closed_loop_max_real_eigenvalue.values[:, 2]).all()  # 180 deg: edge-on
    for i, a in enumerate(grid["body.area"]):
        for j, theta in enumerate(grid["pair.neutral_angle"][:2]):
            point = cfg.with_values({"body.area": float(a), "pair.neutral_angle": theta})
            lin = fx.model_for(point).linearize(point)
            expected = np.sort(np.linalg.eigvals(lin.A - lin.B @ ctrl.K))
            assert np.allclose(ds.closed_loop_eigenvalues.values[i, j], expected, rtol=1e-10, atol=1e-14)
    plain = fx.sweep(cfg, grid, backend="numpy", measures=("stability",), chunk_size=5, progress=False)
    assert np.array_equal(plain.max_real_eigenvalue.values, ds.max_real_eigenvalue.values, equal_nan=True)
    with pytest.raises(ValueError, match="controller"):
        fx.sweep(cfg, grid, backend="numpy", measures=("stability", "closed_loop"), progress=False)


# --------------------------------------------------------------------------- robustness


@pytest.fixture(scope="module")
def lqr_design():
    cfg = fx.default_config()
    return cfg, fx.design_controller(cfg, "lqr")


def test_robustness_is_reproducible_and_matches_single_points(lqr_design):
    cfg, ctrl = lqr_design
    a = fx.robustness(cfg, ctrl, draws=600, seed=5)
    b = fx.robustness(cfg, ctrl, draws=600, seed=5, chunk_size=77)
    assert np.array_equal(a.max_real_eigenvalue, b.max_real_eigenvalue)
    assert a.to_json() == b.to_json()
    c = fx.robustness(cfg, ctrl, draws=600, seed=6)
    assert not np.array_equal(a.max_real_eigenvalue, c.max_real_eigenvalue)
    assert a.stable_fraction == float(np.mean(a.max_real_eigenvalue < 0))
    assert a.worst[0]["max_real_eigenvalue"] == a.worst_max_real_eigenvalue == a.max_real_eigenvalue.max()
    # the draws follow docs/theory/control.md §3
    p = a.parameters
    assert set(p) >= {"booms[0].stiffness", "booms[1].damping", "booms[1].area", "atmosphere.density",
                      "booms[0].rebound", "body.aero_center[0]"}
    assert 0.7 * 4.0 <= p["booms[0].stiffness"].min() and p["booms[0].stiffness"].max() <= 1.3 * 4.0
    assert 0.5 <= p["booms[1].damping"].min() and p["booms[1].damping"].max() <= 2.0
    assert 0.5 * 6.7e-9 <= p["atmosphere.density"].min() and p["atmosphere.density"].max() <= 2 * 6.7e-9
    # the worst draw, rebuilt as one scalar configuration, gives the same max Re λ
    worst = a.worst[0]
    point = cfg.with_values(worst["parameters"])
    single = fx.closed_loop_eigenvalues(point, ctrl).real.max()
    assert single == pytest.approx(worst["max_real_eigenvalue"], rel=1e-9, abs=1e-14)


def test_robustness_finds_unstable_draws_of_a_marginal_design():
    """Backward booms near the buckling onset: the uncertainty pushes some draws unstable."""
    cfg = fx.default_config().with_values({"pair.neutral_angle": 165.0, "body.area": 80.0})
    ctrl = fx.design_controller(cfg, "pd", bandwidth=0.01)
    assert fx.closed_loop_eigenvalues(cfg, ctrl).real.max() < 0
    res = fx.robustness(cfg, ctrl, draws=400, seed=2)
    assert 0.0 < res.stable_fraction < 1.0
    assert res.worst_max_real_eigenvalue > 0
    # the hub aero centre ahead of the centre of mass is what breaks it (drag moment arm)
    x_ac = res.parameters["body.aero_center[0]"]
    unstable = res.max_real_eigenvalue > 0
    assert x_ac[unstable].mean() > x_ac[~unstable].mean()


def test_robustness_same_across_executors(lqr_design):
    cfg, ctrl = lqr_design
    local = fx.robustness(cfg, ctrl, draws=300, seed=9, chunk_size=100)
    procs = fx.robustness(cfg, ctrl, draws=300, seed=9, chunk_size=100, executor="processes", workers=2)
    assert np.array_equal(local.max_real_eigenvalue, procs.max_real_eigenvalue)
    require("distributed", "dask")
    dask = fx.robustness(cfg, ctrl, draws=300, seed=9, chunk_size=100, executor="dask", workers=1)
    assert np.array_equal(local.max_real_eigenvalue, dask.max_real_eigenvalue)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("method, weights, argument", [
    ("hinf", {}, "method"),
    ("lqr", {"q_diag": [1.0, 1.0, 1.0]}, "q_diag"),
    ("lqr", {"q_diag": [1.0, -1.0, 1.0, 1.0, 1.0, 1.0]}, "q_diag"),
    ("lqr", {"r": 0.0}, "r"),
    ("lqr", {"r": -1.0}, "r"),
    ("lqr", {"k_p": 1.0}, "k_p"),
    ("pd", {"k_p": -1.0}, "k_p"),
    ("pd", {"bandwidth": -0.1}, "bandwidth"),
    ("pd", {"k_p": 1.0, "bandwidth": 0.1}, "bandwidth"),
    ("lqg", {"process_noise": -1.0}, "process_noise"),
    ("lqg", {"measurement_noise": [1e-8]}, "measurement_noise"),
    ("saturating", {"k_i": -0.1}, "k_i"),
])
def test_bad_design_inputs_name_the_argument(method, weights, argument):
    with pytest.raises(fx.ControllerError) as err:
        fx.design_controller(fx.default_config(), method, **weights)
    assert err.value.argument == argument
    assert str(err.value).startswith(argument)
    assert isinstance(err.value, ValueError) and isinstance(err.value, fx.FlexaeroError)


def test_controller_for_another_model_is_rejected():
    ctrl = fx.design_controller(fx.load_config("paper_4boom"), "lqr")
    with pytest.raises(fx.ControllerError, match="designed for"):
        fx.closed_loop_eigenvalues(fx.default_config(), ctrl)


@pytest.mark.parametrize("values, key", [
    ({"actuator.max_torque": 0.0}, "actuator.max_torque"),
    ({"actuator.max_momentum": -1.0}, "actuator.max_momentum"),
    ({"sensors.attitude_noise": -0.1}, "sensors.attitude_noise"),
    ({"sensors.seed": -3}, "sensors.seed"),
    ({"sensors.gyro": 1.0}, "sensors.gyro"),
    ({"actuator.max_momentum": 2.0, "actuator.initial_momentum": -3.0}, "actuator.initial_momentum"),
    ({"actuator.initial_momentum": math.nan}, "actuator.initial_momentum"),
])
def test_hardware_config_validation(values, key):
    with pytest.raises(fx.ConfigError) as err:
        fx.default_config().with_values(values)
    assert err.value.key == key and str(err.value).startswith(key)


def test_hardware_config_defaults_and_round_trip(tmp_path):
    cfg = fx.default_config()
    assert cfg.actuator["max_torque"] == math.inf and cfg.actuator["initial_momentum"] == 0.0
    assert cfg.sensors["rate_noise"] == 0.0 and cfg.sensors["seed"] is None
    assert "actuator" not in cfg.to_dict()  # defaults are not written: sweep hashes unchanged
    from conftest import write_toml

    path = write_toml(tmp_path / "hw.toml", cfg.to_dict())
    path.write_text(path.read_text() + "\n[actuator]\nmax_torque = 0.2\nmax_momentum = 4.0\n"
                    "\n[sensors]\nattitude_noise = 0.01\nseed = 42\n")
    loaded = fx.load_config(path)
    assert loaded.actuator["max_torque"] == 0.2 and loaded.sensors["seed"] == 42
    assert fx.load_config(loaded.to_dict()) == loaded and loaded != cfg


# --------------------------------------------------------------------------- CLI


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("method", ["lqr", "lqg", "pd"])
@needs_control
def test_cli_control_json(tmp_path, method):
    argv = ["control", "paper_2boom", "--method", method, "--json", "--out", str(tmp_path / "c.toml")]
    if method == "lqr":
        argv += ["--q-diag", "1,1,1,1,1,1", "--r", "1"]
    code, out, _ = _run(argv)
    assert code == 0
    report = json.loads(out)
    keys = {"method", "state_names", "K", "closed_loop_eigenvalues", "open_loop_eigenvalues",
            "gain_margin_db", "phase_margin_deg", "disk_margin"} | ({"L"} if method == "lqg" else set())
    assert set(report) == keys
    assert np.shape(report["K"]) == (1, 6)
    if method == "lqg":
        assert np.shape(report["L"]) == (6, 2)
    for name in ("closed_loop_eigenvalues", "open_loop_eigenvalues"):
        pairs = [tuple(z) for z in report[name]]
        assert pairs == sorted(pairs)
    assert len(report["closed_loop_eigenvalues"]) == (12 if method == "lqg" else 6)
    ctrl = fx.load_controller(tmp_path / "c.toml")
    assert np.array_equal(np.array(report["K"]), ctrl.K)
    if method == "lqr":
        lin = fx.model_for(fx.default_config()).linearize(fx.default_config())
        K, _, _ = control.lqr(lin.A, lin.B, np.eye(6), np.eye(1))
        assert np.allclose(report["K"], K, rtol=1e-6)


@pytest.mark.parametrize("argv, flag", [
    (["--method", "lqr", "--q-diag", "1,1,1"], "--q-diag"),
    (["--method", "lqr", "--q-diag", "1,1,1,-1,1,1"], "--q-diag"),
    (["--method", "lqr", "--q-diag", "1,x,1,1,1,1"], "--q-diag"),
    (["--method", "lqr", "--r", "-1"], "--r"),
    (["--method", "pd", "--kp", "-2"], "--kp"),
    (["--method", "pd", "--r", "1"], "--r"),
    (["--time", "100"], "--time"),
])
def test_cli_control_bad_input(argv, flag):
    code, out, err = _run(["control", "paper_2boom"] + argv)
    assert code == 2 and out == ""
    assert f"error: {flag}:" in err


def test_cli_control_at_a_time_of_the_pass():
    """``--time T`` designs on the frozen condition of the pass at T: the LQR gain of that
    linear model (by SciPy's Riccati solver here), at the pass's density there."""
    import scipy.linalg

    code, out, err = _run(["control", "paper_2boom_pass", "--method", "lqr", "--q-diag", "1,1,1,1,1,1", "--r", "1",
                           "--time", "150", "--json"])
    assert code == 0, err
    frozen = fx.load_config("paper_2boom_pass").at_time(150.0, frozen=True)
    lin = fx.model_for(frozen).linearize(frozen)
    P = scipy.linalg.solve_continuous_are(lin.A, lin.B, np.eye(6), np.eye(1))
    np.testing.assert_allclose(json.loads(out)["K"], lin.B.T @ P, rtol=1e-6)
    assert frozen.value("atmosphere.density") < 6.7e-9  # 150 s after perigee: higher, thinner air


def test_cli_control_unknown_method():
    code, _, err = _run(["control", "paper_2boom", "--method", "hinf"])
    assert code == 2 and "--method" in err and "hinf" in err


def test_cli_robustness_and_sweep(tmp_path):
    ctrl = tmp_path / "c.toml"
    assert _run(["control", "paper_2boom", "--method", "lqr", "--out", str(ctrl)])[0] == 0
    code, out, _ = _run(["robustness", "paper_2boom", "--controller", str(ctrl), "--draws", "200",
                         "--seed", "4", "--json"])
    assert code == 0
    report = json.loads(out)
    assert report["draws"] == 200 and report["seed"] == 4
    direct = fx.robustness(fx.default_config(), fx.load_controller(ctrl), draws=200, seed=4)
    assert report["stable_fraction"] == direct.stable_fraction
    assert report["worst_max_real_eigenvalue"] == direct.worst_max_real_eigenvalue
    code, out, _ = _run(["sweep", "paper_2boom", "--grid", "body.area=values:1,30", "--out",
                         str(tmp_path / "s.nc"), "--controller", str(ctrl), "--backend", "numpy", "--no-progress"])
    assert code == 0
    ds = fx.load_dataset(tmp_path / "s.nc")
    assert "closed_loop_max_real_eigenvalue" in ds and ds.attrs["controller"]
    code, _, err = _run(["robustness", "paper_2boom", "--controller", str(tmp_path / "none.toml")])
    assert code == 2 and "not found" in err


# --------------------------------------------------------------------------- docs


# fx.margins is the function; the module of that name is reached by its full name.
margins_module = importlib.import_module("flexaero_sym.control.margins")
plant_module = importlib.import_module("flexaero_sym.control.plant")
CONTROL_MODULES = (controllers_module, closed_loop_module, plant_module, margins_module)


@pytest.mark.parametrize("module", CONTROL_MODULES, ids=lambda m: m.__name__)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("module", CONTROL_MODULES, ids=lambda m: m.__name__)
def test_public_api_documented_and_exported(module):
    for name in module.__all__:
        obj = getattr(module, name)
        if inspect.isfunction(obj) or inspect.isclass(obj):
            assert "Examples" in (obj.__doc__ or ""), name
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if not attr.startswith("_") and (inspect.isfunction(member) or isinstance(member, (property,
                                                                                                    classmethod))):
                    doc = (member.fget if isinstance(member, property) else getattr(member, "__func__", member)).__doc__
                    assert "Examples" in (doc or ""), f"{name}.{attr}"
        if not name.isupper() and name not in ("ControllerError", "linearized_for", "batch_margins"):
            assert name in fx.__all__ or name in ("CONTROLLER_FORMAT",), name


def test_one_nominal_pd_design_holds_the_fig7_grid():
    """The open-loop instabilities of the paper's map are hub-coupled divergences the wheel holds."""
    cfg = fx.default_config()
    ctrl = fx.design_controller(cfg, "pd")
    grid = {"body.area": np.geomspace(0.1, 300, 6), "pair.neutral_angle": np.linspace(5, 175, 8)}
    ds = fx.sweep(cfg, grid, backend="numpy", measures=("stability",), controller=ctrl, progress=False)
    assert (ds.max_real_eigenvalue > 0).any()
    assert (ds.closed_loop_max_real_eigenvalue < 0).all()
