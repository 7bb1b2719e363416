"""The closed-loop pass (``simulate_pass``) against a sampled-data loop built here.

docs/theory/control.md §1-§3 and the sampled-data conventions of ``simulate_pass`` (sample
time ``T_s``, the torque held over each sample, the LQG torque computed from the estimate
*before* the current sample, the continuous Kalman filter discretized for inputs held over
the sample) are rebuilt in this file from the formulas: the linear plant and the filter are
discretized with ``scipy.signal.cont2discrete`` (zero-order hold) and the loop is stepped by
hand with the one-sample delay explicit. On a circular orbit (constant flight condition) the
frozen trim is an exact relative equilibrium, so about it the loop is linear and time
invariant; small noise-free perturbations then leave only the plant's nonlinearity (removed
to second order by the odd part of ±ε runs) and the Runge–Kutta error.

Also: the sensor noise per channel (σ from the ``[sensors]`` degrees, which channel gets
which), and the schedule's interpolation of K, L and the compensator in log q̄ against
designs made afresh at the grid points.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

import flexaero_sym as fx

PASS = "paper_2boom_pass"
T_S = 0.1
EPSILON = 1e-5  # rad: the perturbation of every angle (rates ε/10 rad/s)


def circular(window=(0.0, 40.0), **values):
    """The pass craft on a circular orbit at the perigee altitude: a constant condition."""
    cfg = fx.load_config(PASS)
    return cfg.with_values({"orbit.apogee_altitude": cfg.orbit["perigee_altitude"],
                            "orbit.window": list(window), **values})


def _zoh(A, B, dt):
    Ad, Bd, *_ = scipy.signal.cont2discrete((A, B, np.eye(A.shape[0]), np.zeros((A.shape[0], B.shape[1]))), dt,
                                            method="zoh")
    return Ad, Bd


def reference_loop(lin, ctrl, dx0, steps, dt):
    """The sampled-data loop stepped by hand: deviations from the operating point.

    Plant ``δx_{k+1} = Φ δx_k + Γ u_k`` (u held over the sample). LQG: the filter
    ``x̂̇ = (A − L C) x̂ + B u + L y`` with u and y held, ``u_k = −K x̂_k`` where ``x̂_k``
    has seen ``y_0..y_{k−1}`` only (the delay); static laws ``u_k = −K δx_k`` (full state)
    or ``D (C δx_k)``.
    """
    A, B = np.asarray(lin.A), np.asarray(lin.B)
    C = np.asarray(ctrl.measurement_matrix)
    Phi, Gam = _zoh(A, B, dt)
    lqg = ctrl.method == "lqg"
    if lqg:
        L = np.asarray(ctrl.L)
        Phi_e, Gam_e = _zoh(A - L @ C, np.hstack([B, L]), dt)
    K = np.atleast_2d(ctrl.K)
    D = np.atleast_2d(ctrl.compensator["D"])
    x, x_hat = np.array(dx0, float), np.zeros(A.shape[0])
    xs, est, us = [], [], []
    for _ in range(steps + 1):
        y = C @ x
        u = float(-(K @ x_hat)[0]) if lqg else float((D @ y)[0])
        xs.append(x.copy())
        est.append(x_hat.copy())
        us.append(u)
        x = Phi @ x + Gam[:, 0] * u
        if lqg:
            x_hat = Phi_e @ x_hat + Gam_e @ np.r_[u, y]
    return np.array(xs), np.array(est), np.array(us)


def _perturbation(n, sign):
    n_q = n // 2
    dx = np.r_[np.linspace(1.0, -0.6, n_q), np.linspace(0.05, -0.1, n_q)] * EPSILON
    return sign * dx


@pytest.fixture(scope="module")
def circular_plant():
    cfg = circular()
    frozen = cfg.at_time(0.0, frozen=True)
    assert frozen.value("flight.orbit_acceleration") == 0.0
    model = fx.model_for(frozen)
    lin = model.linearize(frozen, point="trim")
    # the frozen trim of a circular orbit is an equilibrium of the flown (unfrozen) plant
    flown = cfg.at_time(17.0)
    acc = model.accelerations(lin.x_op[:3], np.zeros(3), 0.0, model.parameter_array(flown))
    assert np.abs(acc).max() < 1e-12
    return cfg, frozen, lin


@pytest.mark.parametrize("method", ["lqg", "lqr", "pd"])
def test_closed_loop_pass_equals_the_sampled_data_reference(circular_plant, method):
    cfg, frozen, lin = circular_plant
    ctrl = fx.design_controller(frozen, method, point="trim")
    steps = round((cfg.orbit["window"][1] - cfg.orbit["window"][0]) / T_S)
    runs = [fx.simulate_pass(cfg, ctrl, sample_time=T_S, substeps=4, x0=lin.x_op + _perturbation(6, s))
            for s in (1.0, -1.0)]
    run = runs[0]
    assert run.t.size == steps + 1 and run.sample_time == pytest.approx(T_S)
    np.testing.assert_allclose(np.diff(run.t), T_S, rtol=1e-12)
    # odd part of the ±ε runs: the linear response, the quadratic nonlinearity cancelled
    dtheta = (runs[0].theta - runs[1].theta) / 2
    du = (runs[0].u - runs[1].u) / 2
    xs, est, us = reference_loop(lin, ctrl, _perturbation(6, 1.0), steps, T_S)
    amplitude = np.abs(xs[:, :3]).max()
    np.testing.assert_allclose(dtheta, xs[:, :3], rtol=0, atol=1e-6 * amplitude)
    np.testing.assert_allclose(du, us, rtol=0, atol=1e-6 * np.abs(us).max())
    if method == "lqg":
        dest = (runs[0].estimate - runs[1].estimate) / 2
        np.testing.assert_allclose(dest, est, rtol=0, atol=1e-6 * np.abs(est).max())
        # the delay: the first torque is computed from the initial estimate (zero deviation)
        assert us[0] == 0.0 and abs(du[0]) < 1e-12 * np.abs(us).max()
        # a loop without the delay (u_k from the estimate updated with y_k) is told apart
        assert np.abs(est[1:] - est[:-1]).max() > 1e3 * 1e-6 * np.abs(est).max()
    else:
        # static laws act on the current sample: the first torque already answers δx_0
        assert abs(du[0]) > 0.01 * np.abs(us).max()
    # the response is not trivial: the loop moved the state by a fair fraction of ε
    assert np.abs(xs[-1, :3] - xs[0, :3]).max() > 0.1 * amplitude


def _jacobians(model, x, u, p, step=1e-6):
    """∂ẋ/∂x and ∂ẋ/∂u of the model's right-hand side by central differences."""
    u = np.atleast_1d(float(u))

    def rhs(x_, u_):
        return np.ravel(model.rhs(x_, u_, p))

    A = np.column_stack([(rhs(x + step * e, u) - rhs(x - step * e, u)) / (2 * step) for e in np.eye(x.size)])
    B = ((rhs(x, u + 1e-3) - rhs(x, u - 1e-3)) / 2e-3)[:, None]
    return A, B


def test_closed_loop_pass_near_perigee_equals_the_time_varying_reference():
    """Elliptic orbit, ±10 s about perigee: the condition changes with time, so the reference is
    time varying. The plant over each sample is linearized along the unperturbed closed-loop
    run at the sample's midpoint (condition at that time, central differences of the model's
    right-hand side: the plant's own equations are checked against Kane's method and Basilisk
    elsewhere); the filter runs, as specified, on the frozen linear model at each sample's time.
    The odd part of ±ε runs is that linear response to ~1e-8; linearizing the plant at the
    frozen trim instead leaves 1e-5 to 1e-4 (measured), so 1e-6 tells the two apart."""
    cfg = fx.load_config(PASS).with_values({"orbit.window": [-10.0, 10.0]})
    frozen = cfg.at_time(0.0, frozen=True)
    model = fx.model_for(frozen)
    ctrl = fx.design_controller(frozen, "lqg", point="trim")
    x_start = model.linearize(cfg.at_time(-10.0, frozen=True), point="trim").x_op
    scale = 10.0
    runs = [fx.simulate_pass(cfg, ctrl, sample_time=T_S, substeps=4, x0=x_start + _perturbation(6, s) * scale)
            for s in (1.0, -1.0, 0.0)]
    t = runs[0].t
    nominal = np.hstack([runs[2].theta, runs[2].theta_dot])
    filter_model = model.linearize(cfg.at_time(t, frozen=True), point="trim")
    p_mid = model.parameter_array(cfg.at_time(t[:-1] + T_S / 2))
    C, K, L = np.asarray(ctrl.measurement_matrix), np.atleast_2d(ctrl.K), np.asarray(ctrl.L)
    x, x_hat = _perturbation(6, 1.0) * scale, np.zeros(6)
    xs, est = [x.copy()], [x_hat.copy()]
    for k in range(t.size - 1):
        y, u = C @ x, float(-(K @ x_hat)[0])
        A_k, B_k = _jacobians(model, (nominal[k] + nominal[k + 1]) / 2, runs[2].u[k], p_mid[k])
        Phi, Gam = _zoh(A_k, B_k, T_S)
        Phi_e, Gam_e = _zoh(filter_model.A[k] - L @ C, np.hstack([filter_model.B[k], L]), T_S)
        x = Phi @ x + Gam[:, 0] * u
        x_hat = Phi_e @ x_hat + Gam_e @ np.r_[u, y]
        xs.append(x.copy())
        est.append(x_hat.copy())
    xs, est = np.array(xs), np.array(est)
    dtheta = (runs[0].theta - runs[1].theta) / 2
    dest = (runs[0].estimate - runs[1].estimate) / 2
    np.testing.assert_allclose(dtheta, xs[:, :3], rtol=0, atol=1e-6 * np.abs(xs[:, :3]).max())
    np.testing.assert_allclose(dest, est, rtol=0, atol=1e-6 * np.abs(est).max())
    # the condition did change over the window (so a frozen reference would not do)
    q = fx.dynamic_pressure(cfg.at_time(np.array([-10.0, 0.0])))
    assert abs(q[0] / q[1] - 1) > 1e-3


def test_the_filter_is_fed_the_applied_torque_and_the_noisy_samples(circular_plant):
    """With the torque limit active and sensor noise on, the estimate of every sample is the
    ZOH filter recursion driven by the torque actually applied (not the command) and the
    measured samples (``result.measurements``, deviations from the operating point)."""
    cfg, frozen, lin = circular_plant
    cfg = cfg.with_values({"actuator.max_torque": 2e-3, "sensors.attitude_noise": 0.01,
                           "sensors.rate_noise": 0.001})
    ctrl = fx.design_controller(frozen, "lqg", point="trim")
    run = fx.simulate_pass(cfg, ctrl, seed=4, sample_time=T_S, x0=lin.x_op + _perturbation(6, 1.0) * 3e3)
    assert run.saturated[:-1].any() and not run.saturated[:-1].all()
    C, L = np.asarray(ctrl.measurement_matrix), np.asarray(ctrl.L)
    Phi_e, Gam_e = _zoh(lin.A - L @ C, np.hstack([lin.B, L]), T_S)
    x_hat = np.zeros(6)
    for k in range(run.t.size):
        np.testing.assert_allclose(run.estimate[k] - lin.x_op, x_hat, rtol=0, atol=1e-12)
        assert run.u_command[k] == pytest.approx(float(-(np.atleast_2d(ctrl.K) @ x_hat)[0]), rel=1e-10, abs=1e-16)
        y = run.measurements[k] - C @ lin.x_op
        x_hat = Phi_e @ x_hat + Gam_e @ np.r_[run.u[k], y]
    # fed the command instead, the recursion would leave the run's estimate
    x_cmd = np.zeros(6)
    for k in range(run.t.size - 1):
        x_cmd = Phi_e @ x_cmd + Gam_e @ np.r_[run.u_command[k], run.measurements[k] - C @ lin.x_op]
    assert np.abs(x_cmd - (run.estimate[-1] - lin.x_op)).max() > 1e-6 * np.abs(run.estimate[-1] - lin.x_op).max()


# ------------------------------------------------------------------ sensor noise

NOISE_DEG = {"attitude_noise": 0.02, "rate_noise": 0.003, "deflection_noise": 0.05}


@pytest.mark.parametrize("method, channels", [
    ("lqr", {"theta_b": "attitude_noise", "theta_1": "deflection_noise", "theta_2": "deflection_noise",
             "theta_dot_b": "rate_noise", "theta_dot_1": "rate_noise", "theta_dot_2": "rate_noise"}),
    ("lqg", {"theta_b": "attitude_noise", "theta_dot_b": "rate_noise"}),
    ("pd", {"theta_b": "attitude_noise", "theta_dot_b": "rate_noise"}),
])
def test_sensor_noise_per_channel(method, channels):
    """σ of every channel within 4 % over 10⁴ seeded samples (σ's standard error there is
    0.7 %), in radians from the configuration's degrees; channels independent, mean zero."""
    samples = 10_000
    cfg = circular(window=(0.0, samples * 0.01), **{f"sensors.{k}": v for k, v in NOISE_DEG.items()})
    frozen = cfg.at_time(0.0, frozen=True)
    ctrl = fx.design_controller(frozen, method, point="trim")
    run = fx.simulate_pass(cfg, ctrl, seed=12345, sample_time=0.01, substeps=1)
    assert run.measurements.shape == (samples + 1, len(channels))
    assert run.measurement_names == tuple(channels)
    names = list(run.state_names) + [f"theta_dot_{s.split('_', 1)[1]}" for s in run.state_names]
    state = np.hstack([run.theta, run.theta_dot])
    truth = state[:, [names.index(c) for c in channels]]
    noise = run.measurements - truth
    sigma = np.array([math.radians(NOISE_DEG[channels[c]]) for c in channels])
    np.testing.assert_allclose(noise.std(axis=0), sigma, rtol=0.04)
    assert (np.abs(noise.mean(axis=0)) < 4 * sigma / math.sqrt(samples)).all()
    corr = np.corrcoef(noise.T)
    assert np.abs(corr - np.eye(len(channels))).max() < 0.05
    # the same seed, the same noise; another seed, other noise
    again = fx.simulate_pass(cfg, ctrl, seed=12345, sample_time=0.01, substeps=1, t_end=1.0)
    np.testing.assert_array_equal(again.measurements, run.measurements[:again.t.size])
    other = fx.simulate_pass(cfg, ctrl, seed=1, sample_time=0.01, substeps=1, t_end=1.0)
    assert not np.allclose(other.measurements, again.measurements)


def test_quiet_sensors_measure_the_state():
    cfg = circular(window=(0.0, 2.0))
    frozen = cfg.at_time(0.0, frozen=True)
    run = fx.simulate_pass(cfg, fx.design_controller(frozen, "lqg", point="trim"), seed=3)
    np.testing.assert_array_equal(run.measurements, np.column_stack([run.theta[:, 0], run.theta_dot[:, 0]]))


# ------------------------------------------------------------------ schedules

SCHEDULE_TIMES = [-240.0, -120.0, -60.0, 0.0]


@pytest.fixture(scope="module")
def lqg_schedule():
    cfg = fx.load_config(PASS)
    sched = fx.design_schedule(cfg, method="lqg", times=SCHEDULE_TIMES)
    fresh = [fx.design_controller(cfg.at_time(t, frozen=True), "lqg") for t in SCHEDULE_TIMES]
    q = [0.5 * c.value("atmosphere.density") * c.value("atmosphere.speed") ** 2
         for c in (cfg.at_time(t, frozen=True) for t in SCHEDULE_TIMES)]
    order = np.argsort(q)
    return sched, [fresh[i] for i in order], np.array(q)[order]


def _matrices(ctrl):
    return {"K": np.asarray(ctrl.K), "L": np.asarray(ctrl.L),
            **{k: np.asarray(ctrl.compensator[k]) for k in "ABCD"}}


@pytest.mark.parametrize("w", [0.13, 0.5, 0.87])
def test_schedule_interpolates_every_matrix_in_log_qbar(lqg_schedule, w):
    """At q̄ = q_lo^(1−w) q_hi^w inside every interval, each of K, L, A_c, B_c, C_c, D_c is
    (1 − w) M_lo + w M_hi of the designs made afresh at the grid points."""
    sched, fresh, q = lqg_schedule
    assert len(sched.schedule) == len(fresh)
    for lo, hi in zip(range(len(q) - 1), range(1, len(q))):
        qbar = math.exp((1 - w) * math.log(q[lo]) + w * math.log(q[hi]))
        got = _matrices(sched.at(qbar))
        m_lo, m_hi = _matrices(fresh[lo]), _matrices(fresh[hi])
        for name in got:
            expected = (1 - w) * m_lo[name] + w * m_hi[name]
            scale = max(np.abs(m_lo[name]).max(), np.abs(m_hi[name]).max(), 1e-300)
            np.testing.assert_allclose(got[name], expected, rtol=0, atol=1e-10 * scale, err_msg=name)
            if name in ("K", "L") and w == 0.5:
                # interpolation in q̄ itself would be told apart at the midpoint in log q̄
                linear_w = (qbar - q[lo]) / (q[hi] - q[lo])
                assert np.abs((1 - linear_w) * m_lo[name] + linear_w * m_hi[name] - expected).max() \
                    > 1e-6 * scale
    # nearest design outside the grid
    for qbar, end in ((q[0] / 3, 0), (q[-1] * 3, -1)):
        got, expected = _matrices(sched.at(qbar)), _matrices(fresh[end])
        for name in got:
            np.testing.assert_allclose(got[name], expected[name], rtol=1e-12, atol=0, err_msg=name)


def test_schedule_in_the_loop_uses_the_gains_at_each_samples_qbar(lqg_schedule):
    """A scheduled LQG flown through an interval of the grid: the torque of every sample is
    −K(q̄(t_k)) x̂_k with K interpolated by hand from the fresh designs."""
    sched, fresh, q = lqg_schedule
    cfg = fx.load_config(PASS).with_values({"orbit.window": [-200.0, -180.0]})
    run = fx.simulate_pass(cfg, sched, sample_time=T_S)
    qbar = fx.dynamic_pressure(cfg.at_time(run.t))
    x = np.log(qbar)
    grid = np.log(q)
    assert (grid[0] < x).all() and (x < grid[1]).all()
    w = (x - grid[0]) / (grid[1] - grid[0])
    K = (1 - w)[:, None] * np.ravel(fresh[0].K) + w[:, None] * np.ravel(fresh[1].K)
    x_op = fx.model_for(cfg.at_time(0.0, frozen=True)).linearize(cfg.at_time(run.t, frozen=True)).x_op
    u = -np.einsum("ij,ij->i", K, run.estimate - x_op)
    np.testing.assert_allclose(run.u, u, rtol=1e-9, atol=1e-12 * np.abs(u).max())
