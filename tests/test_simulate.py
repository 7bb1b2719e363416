"""Validation of ``flexaero_sym.simulation.planar`` (nonlinear integration) and ``flexaero simulate``.

Validation test description
---------------------------
Every check is a physical law or an independent computation, never a number copied from
the code:

* free space, no dampers, large motion: total mechanical energy and angular momentum
  about the system centre of mass are constants of the motion;
* the angular momentum from positions (``Σ m ρ × ρ̇ + Σ J ω``) equals the generalized
  momentum conjugate to the hub angle, ``(M θ̇)_b`` (two independent routes), and a rigid
  rotation gives ``H = +I ω`` with I from the positions (sign convention);
* with dampers the energy never increases, and the loss equals ``∫ Σ b_n θ̇_n² dt``;
* a constant wheel torque u changes H at the rate u and E at the rate u θ̇_b;
* with aerodynamics and dampers the motion settles on the nonlinear trim;
* small oscillations have the frequencies (and decay rates) of the linear model, read
  off the simulated record by Prony's method (no initial guess from the eigenvalues);
* a configuration the linear model calls unstable diverges from its (unstable)
  equilibrium at the rate of the unstable eigenvalue;
* the linear overlay, input validation, the backend fallback, and the CLI.

Test parameters
---------------
paper_2boom with the changes named in each test. Tolerances are explained where they
are set. The C backend is used for speed; one test compares the NumPy backend.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

import flexaero_sym as fx
from flexaero_sym import cli
from flexaero_sym.simulation.planar import angular_momentum, energies

DEG = np.pi / 180.0
FREE = {"atmosphere.density": 0.0}
LARGE_MOTION_X0 = np.array([0.0, 20.0 * DEG, -20.0 * DEG, 5.0 * DEG, 0.0, 0.0])


@pytest.fixture(scope="module")
def model():
    return fx.load_model(2, backend="c")


def config(**values):
    return fx.default_config().with_values(values)


def relative_spread(values):
    values = np.asarray(values)
    return np.ptp(values) / np.abs(values).max()


def prony(y, dt):
    """Eigenvalues λ of a sampled single damped sinusoid y_k = Re(a e^{λ k dt}).

    Such a signal obeys the exact two-term recurrence y_{k+1} = c1 y_k + c2 y_{k-1}; the
    least-squares c1, c2 give z = e^{λ dt} as the roots of z² − c1 z − c2.
    """
    rows = np.column_stack([y[1:-1], y[:-2]])
    (c1, c2), *_ = np.linalg.lstsq(rows, y[2:], rcond=None)
    z = np.roots([1.0, -c1, -c2]).astype(complex)
    lam = np.log(z) / dt
    return lam[np.argmax(lam.imag)]


# --------------------------------------------------------------------------- conservation


@pytest.fixture(scope="module")
def conservative_run():
    cfg = config(**FREE, **{"boom_defaults.damping": 0.0})
    t = np.linspace(0.0, 200.0, 2001)
    return cfg, fx.simulate(cfg, 200.0, x0=LARGE_MOTION_X0, t_eval=t, rtol=1e-12, atol=1e-14)


def test_energy_and_momentum_conserved_in_free_space(conservative_run):
    """ρ = 0, b = 0, u = 0, booms ±20° and hub 5°/s for 200 s (about 11 boom periods):
    E and H (about the system CM) are constant to 1e-9 relative.

    The integration error (rtol 1e-12) bounds the drift at ~1e-12 per period; the
    angular-momentum stencil is accurate to ~1e-14. The motion is large: the booms swing
    through tens of degrees, so the velocity-quadratic terms matter (checked below).
    """
    cfg, res = conservative_run
    assert relative_spread(res.energy) < 1e-9
    assert relative_spread(res.angular_momentum) < 1e-9
    assert res.angular_momentum[0] > 0  # counter-clockwise spin: H > 0
    # Most of E is the hub's spin; the flexible motion exchanges ~0.5 J between kinetic and
    # spring forms: E must be constant to 1e-9 of that exchange too, not only of the total.
    assert np.ptp(res.spring_energy) > 0.5 * res.spring_energy.max()
    assert np.ptp(res.energy) < 1e-9 * np.ptp(res.spring_energy)
    assert np.ptp(np.degrees(res.theta[:, 1])) > 20.0
    np.testing.assert_allclose(res.energy, res.kinetic_energy + res.spring_energy, rtol=1e-15)


def test_angular_momentum_two_routes(model, conservative_run):
    """H from positions and velocities equals (M θ̇)_b, the momentum conjugate to θ_b.

    θ_b rotates every body (the boom angles are relative to the hub), so ∂T/∂θ̇_b is the
    total angular momentum about the centre of mass. The two routes share no code beyond
    the generated kernels' geometry: one uses M, the other body_positions.
    """
    cfg, res = conservative_run
    p = model.parameter_array(cfg)
    conjugate = np.einsum("tij,tj->ti", model.mass_matrix(res.theta, p), res.theta_dot)[:, 0]
    np.testing.assert_allclose(res.angular_momentum, conjugate, rtol=1e-11)


def test_rigid_rotation_sign_convention(model):
    """A rigid rotation at rate ω (angles from +x toward +z) gives H = +I ω, I from positions.

    I = Σ m_i |ρ_i|² + J_b + Σ J_n about the system CM, with ρ_i from body_positions.
    Also the kinetic energy is ½ I ω² (König: relative to the CM).
    """
    cfg = config(**{"booms[1].neutral_angle": -100.0, "booms[0].mass": 2.0})
    p = model.parameter_array(cfg)
    theta = np.array([0.3, 0.2, -0.4])
    omega = 0.05
    r = model.body_positions(theta, p)
    masses = np.array([500.0, 2.0, 1.0])
    rho = r - masses @ r / masses.sum()
    inertia = masses @ np.sum(rho ** 2, axis=1) + 11080.0 + 2 * 8.333333333333334
    H = angular_momentum(model, p, theta, np.array([omega, 0.0, 0.0]))
    np.testing.assert_allclose(H, inertia * omega, rtol=1e-12)
    kinetic, _ = energies(model, p, theta, np.array([omega, 0.0, 0.0]))
    np.testing.assert_allclose(kinetic, 0.5 * inertia * omega ** 2, rtol=1e-12)
    np.testing.assert_allclose(angular_momentum(model, p, theta, np.array([-omega, 0, 0])), -inertia * omega,
                               rtol=1e-12)


def test_damping_dissipates_energy(model):
    """ρ = 0 with dampers b = 1: E never increases, and E(0) − E(t) = ∫ Σ b θ̇_n² dt.

    Monotone to 1e-12 relative (the integration accuracy at rtol 1e-12); the dissipation
    integral by cumulative Simpson on 4001 samples is accurate to ~1e-9 relative. H stays
    constant: the dampers are internal torques.
    """
    cfg = config(**FREE)
    t = np.linspace(0.0, 200.0, 4001)
    res = fx.simulate(cfg, 200.0, x0=LARGE_MOTION_X0, t_eval=t, rtol=1e-12, atol=1e-14)
    assert np.all(np.diff(res.energy) <= 1e-12 * res.energy[0])
    dissipated = cumulative_simpson(np.sum(1.0 * res.theta_dot[:, 1:] ** 2, axis=1), x=t, initial=0.0)
    np.testing.assert_allclose(res.energy[0] - res.energy, dissipated, rtol=0, atol=1e-9 * res.energy[0])
    assert dissipated[-1] > 1e-3 * res.energy[0]  # a real loss
    assert relative_spread(res.angular_momentum) < 1e-10


def test_wheel_torque_changes_momentum_and_energy():
    """Free space, constant wheel torque u0: H(t) = H(0) + u0 t, and dE/dt = u0 θ̇_b
    (the wheel torque is the only torque on the hub-and-booms system from outside)."""
    u0 = 0.02
    cfg = config(**FREE)
    t = np.linspace(0.0, 60.0, 1201)
    res = fx.simulate(cfg, 60.0, x0=LARGE_MOTION_X0, torque=lambda time, x: u0, t_eval=t,
                      rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(res.angular_momentum, res.angular_momentum[0] + u0 * t, rtol=1e-10)
    work = cumulative_simpson(u0 * res.theta_dot[:, 0] - np.sum(res.theta_dot[:, 1:] ** 2, axis=1), x=t,
                              initial=0.0)
    np.testing.assert_allclose(res.energy - res.energy[0], work, rtol=0, atol=1e-8 * np.abs(res.energy).max())
    # A constant given as a number is the same input.
    again = fx.simulate(cfg, 60.0, x0=LARGE_MOTION_X0, torque=u0, t_eval=t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(again.theta, res.theta, rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- aerodynamics


def test_steady_state_is_the_trim(model):
    """paper_2boom with stronger dampers (b = 5, boom modes decay at ~0.07/s): after
    600 s from the neutral configuration the motion has settled on the nonlinear trim.

    Tolerance 1e-8 rad: the residual transient is ~0.07 rad × e^{−0.074·600} ≈ 1e-21, so
    the limit is the integration accuracy. The linear static deflection differs from the
    trim by ~4e-6 rad here (second order in the load), so the test distinguishes them.
    """
    cfg = config(**{"boom_defaults.damping": 5.0})
    res = fx.simulate(cfg, 600.0, t_eval=np.linspace(0.0, 600.0, 61))
    theta_star = fx.trim(cfg, model=model).theta
    np.testing.assert_allclose(res.theta[-1], theta_star, rtol=0, atol=1e-8)
    assert np.abs(res.theta_dot[-1]).max() < 1e-9
    linear = model.linearize(cfg).static_deflection()
    assert np.abs(linear - theta_star).max() > 1e-6


# --------------------------------------------------------------------------- small oscillations


@pytest.mark.parametrize("case", ["free_space", "aeroassist"])
def test_small_oscillation_frequencies(model, case):
    """Excite one flexible mode (1e-4 rad) about the equilibrium and read ω and σ off the
    simulated boom angle with Prony's method: they equal Im λ and Re λ of the linear model
    at that equilibrium (free space: neutral; aeroassist: trim).

    The amplitude-dependent shift is O(1e-4²) relative, so frequency agreement is required
    to 1e-5 (the brief's 0.5 % would pass even the neutral-point model, checked too) and
    the decay rate to 1e-4.
    """
    cfg = config(**FREE) if case == "free_space" else fx.default_config()
    lin = model.linearize(cfg, point="neutral" if case == "free_space" else "trim")
    eigenvalues, vectors = np.linalg.eig(lin.A)
    modes = np.flatnonzero(eigenvalues.imag > 0.1)
    assert modes.size == 2   # the two boom modes (the hub mode is slow or absent)
    for k in modes:
        v = (vectors[:, k] / vectors[1, k]).real
        period = 2 * np.pi / eigenvalues[k].imag
        t = np.linspace(0.0, 10 * period, 1001)
        res = fx.simulate(cfg, t[-1], x0=lin.x_op + 1e-4 * v, t_eval=t)
        for boom in (1, 2):
            measured = prony(res.theta[:, boom] - lin.x_op[boom], t[1] - t[0])
            assert measured.imag == pytest.approx(eigenvalues[k].imag, rel=1e-5)
            assert measured.real == pytest.approx(eigenvalues[k].real, rel=1e-4)
            if case == "aeroassist":
                neutral = np.linalg.eigvals(model.linearize(cfg).A)
                closest = neutral[np.argmin(np.abs(neutral - eigenvalues[k]))]
                assert measured.imag == pytest.approx(closest.imag, rel=5e-3)


def test_unstable_configuration_grows_at_the_eigenvalue_rate(model):
    """A big hub (S_b = 300 m²) with far-back booms (±165°): the linear model says unstable
    (max Re λ > 0, a real, divergent hub-pitch mode). Start 1e-7 rad off the equilibrium
    in hub pitch only (no eigenvector information) and fit the log of the deviation over
    200–550 s, where the other modes have decayed and the deviation is still < 1e-3 rad.

    Against the linearization at the (unstable) trim the rate must agree to 1 %: the
    deviation grows as e^{σ t} to O(deviation) relative. The paper's neutral-point linear
    model also calls it unstable and its rate is within 10 % (it is ~6 % high, because the
    booms are deflected by 5° at the trim: a second-order effect that is not small here).
    """
    cfg = config(**{"body.area": 300.0, "pair.neutral_angle": 165.0})
    neutral = model.linearize(cfg)
    assert neutral.max_real_eigenvalue() > 0
    at_trim = model.linearize(cfg, point="trim")
    sigma = at_trim.max_real_eigenvalue()
    assert sigma > 0
    t = np.linspace(0.0, 550.0, 551)
    x0 = at_trim.x_op + np.r_[1e-7, 0, 0, 0, 0, 0]
    res = fx.simulate(cfg, t[-1], x0=x0, t_eval=t)
    deviation = np.linalg.norm(res.theta - at_trim.x_op[:3], axis=1)
    window = t >= 200.0
    assert deviation[window].max() < 1e-3
    rate = np.polyfit(t[window], np.log(deviation[window]), 1)[0]
    assert rate == pytest.approx(sigma, rel=1e-2)
    assert rate == pytest.approx(neutral.max_real_eigenvalue(), rel=0.10)


# --------------------------------------------------------------------------- linear overlay


def test_linear_overlay(model):
    """The overlay is the neutral linear model's response: it solves ẋ = A x + F0 (checked
    against the torque path, which integrates with solve_ivp instead of the exponential),
    and for the small motion of paper_2boom it tracks the nonlinear response to second
    order (booms deflect ~5°: differences < 1 % of the motion)."""
    cfg = fx.default_config()
    t = np.linspace(0.0, 100.0, 201)
    res = fx.simulate(cfg, 100.0, t_eval=t)
    lin = res.linear
    assert lin.theta.shape == res.theta.shape and np.array_equal(lin.t, res.t)
    integrated = fx.simulate(cfg, 100.0, t_eval=t, torque=lambda time, x: 0.0).linear
    np.testing.assert_allclose(lin.theta, integrated.theta, rtol=0, atol=1e-10)
    motion = np.abs(res.theta).max()
    assert np.abs(res.theta - lin.theta).max() < 1e-2 * motion
    # and d/dt of the overlay angles is its rates
    np.testing.assert_allclose(np.gradient(lin.theta[:, 1], t)[1:-1], lin.theta_dot[1:-1, 1], atol=2e-3 * motion)
    assert fx.simulate(cfg, 1.0, linear_point=None).linear is None


def test_start_at_trim_stays_there(model):
    """Released at rest at the trim, the nonlinear motion and the trim-point linear model
    (F0 = 0) both stay there: the trim is an equilibrium of the simulated equations."""
    cfg = fx.default_config()
    theta_star = fx.trim(cfg, model=model).theta
    x0 = np.concatenate([theta_star, np.zeros(3)])
    res = fx.simulate(cfg, 50.0, x0=x0, t_eval=np.linspace(0.0, 50.0, 11), linear_point="trim")
    np.testing.assert_allclose(res.theta, np.broadcast_to(theta_star, res.theta.shape), rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.linear.theta, np.broadcast_to(theta_star, res.theta.shape), rtol=0,
                               atol=1e-14)


def test_numpy_backend_agrees():
    """Both backends integrate the same equations."""
    cfg = fx.default_config()
    t = np.linspace(0.0, 20.0, 5)
    c = fx.simulate(cfg, 20.0, x0=LARGE_MOTION_X0, t_eval=t, backend="c")
    n = fx.simulate(cfg, 20.0, x0=LARGE_MOTION_X0, t_eval=t, backend="numpy")
    assert (c.backend, n.backend) == ("c", "numpy")
    np.testing.assert_allclose(n.theta, c.theta, rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize("kwargs, match", [
    ({"t_end": 0.0}, "t_end"), ({"t_end": -1.0}, "t_end"), ({"t_end": float("inf")}, "t_end"),
    ({"t_end": float("nan")}, "t_end"), ({"x0": [0.0] * 5}, "6 entries"),
    ({"x0": [0.0, np.nan, 0, 0, 0, 0]}, r"x0\[1\] \(theta_1\)"), ({"x0": "abc"}, "x0"),
    ({"t_eval": [0.0, 20.0]}, "t_eval"), ({"t_eval": [1.0, 0.5]}, "t_eval"),
    ({"torque": "strong"}, "torque"), ({"rtol": 0.0}, "rtol"), ({"linear_point": "x"}, "linear_point"),
    ({"max_nfev": 0}, "max_nfev"),
])
def test_invalid_inputs(kwargs, match):
    args = {"t_end": 10.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        fx.simulate(fx.default_config(), args.pop("t_end"), **args)


def test_bad_torque_value():
    with pytest.raises(ValueError, match="torque"):
        fx.simulate(fx.default_config(), 1.0, torque=lambda t, x: [1.0, 2.0])


def test_edge_on_neutral_gives_no_overlay():
    """Booms straight back (180°) without lift (ε = 0) are edge-on at the neutral point: the
    nonlinear simulation runs (the drag's |sin α| kink is continuous), the linear overlay
    does not exist and a warning says why."""
    cfg = config(**{"pair.neutral_angle": 180.0, "boom_defaults.rebound": 0.0})
    with pytest.warns(RuntimeWarning, match="edge-on"):
        res = fx.simulate(cfg, 20.0, x0=[0.0, 1.0 * DEG, 0.5 * DEG, 0.0, 0.0, 0.0])
    assert res.linear is None and np.isfinite(res.theta).all()


def test_chattering_on_the_lift_jump_is_stopped():
    """With lift (ε = 0.5) a boom edge-on to the flow sits on the jump of C_L (sgn(sin α))
    and chatters: the integrator would crawl forever. simulate must stop early with a
    SimulationError that names the boom."""
    cfg = config(**{"pair.neutral_angle": 180.0})
    with pytest.raises(fx.SimulationError, match=r"booms\[\d\] \(boom \d\) is edge-on"):
        fx.simulate(cfg, 5.0, linear_point=None)


# --------------------------------------------------------------------------- CLI


def test_cli_json_keys_and_units(capsys):
    """--json prints exactly the five keys, angles in degrees (x0 given in degrees)."""
    code = cli.main(["simulate", "paper_2boom", "--t-end", "2", "--samples", "5", "--json",
                     "--x0=0,5,-5,0,0,0"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"t", "theta_deg", "theta_dot_deg_s", "energy", "angular_momentum"}
    assert len(data["t"]) == 5 and np.shape(data["theta_deg"]) == (5, 3)
    assert np.shape(data["theta_dot_deg_s"]) == (5, 3)
    np.testing.assert_allclose(data["theta_deg"][0], [0.0, 5.0, -5.0], atol=1e-12)
    assert len(data["energy"]) == len(data["angular_momentum"]) == 5


@pytest.mark.parametrize("x0, fragment", [("1,2,3", "expected 6"), ("0,0,x,0,0,0", "'x' is not a number"),
                                          ("0,0,nan,0,0,0", "not finite")])
def test_cli_bad_x0(capsys, x0, fragment):
    code = cli.main(["simulate", "paper_2boom", "--t-end", "1", f"--x0={x0}"])
    assert code == 2
    err = capsys.readouterr().err
    assert "--x0" in err and fragment in err


def test_cli_csv_and_plot(tmp_path, capsys):
    csv_path, png_path = tmp_path / "run.csv", tmp_path / "run.png"
    code = cli.main(["simulate", "paper_2boom", "--t-end", "3", "--samples", "4",
                     "--csv", str(csv_path), "--plot", str(png_path)])
    assert code == 0
    lines = csv_path.read_text().splitlines()
    header = lines[0].split(",")
    assert header[:2] == ["t_s", "theta_b_deg"] and "angular_momentum_kg_m2_s" in header
    assert len(lines) == 1 + 4
    table = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    assert table.shape == (4, len(header))
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "energy" in capsys.readouterr().out


def test_cli_bad_t_end(capsys):
    assert cli.main(["simulate", "paper_2boom", "--t-end", "0"]) == 2
    assert "--t-end" in capsys.readouterr().err


def test_runtime_does_not_import_sympy():
    import subprocess

    code = ("import sys, flexaero_sym as fx; fx.simulate(fx.default_config(), 1.0, backend='numpy'); "
            "fx.trim(fx.default_config(), backend='numpy'); print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
