"""The spatial model's orbital-frame terms (docs/theory/pass.md §3 in 3-D) by independent routes.

- symmetric configuration with a flight condition (γ, ω_o, ω̇_o, μ/r³ all nonzero): the
  longitudinal A, B, F0 equal the planar ``derive.model``'s (which carries the same terms
  in its own derivation) and the lateral block stays decoupled;
- the quaternion form with a flight condition equals the chart form mapped through S;
- vacuum, undamped, wheels off, constant ω_o and μ/r³: Jacobi's integral (the ``energy``
  kernel: relative kinetic energy + springs + gravity gradient − centrifugal potential) is
  conserved along a tumbling motion; with μ/r³ = 0 the angular momentum in *inertial*
  axes (the orbital frame's components turned back by ω_o t) is conserved.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE.parent):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from test_spatial import (RTOL, linear_model, planar_kernels, random_cases, random_parameters,  # noqa: E402
                          random_state, rel_err, spatial_kernels, vector)
from test_spatial_generated import numpy_module  # noqa: E402
from test_spatial_quaternion import body_state  # noqa: E402


def flight_condition(rng, values, steady=False):
    """A flight condition of a pass: γ up to ±10°, ω_o ~ orbit rate, ω̇_o, μ/r³ ~ ω_o².

    The rates are exaggerated (×10..30 a low orbit's) so their terms are not lost in the
    aero and spring terms. ``steady``: ω̇_o = 0 (a circular orbit's frame)."""
    omega = float(rng.uniform(0.01, 0.03) * rng.choice([-1.0, 1.0]))
    return {**values, "gamma": float(np.deg2rad(rng.uniform(-10.0, 10.0))), "omega_o": omega,
            "omega_o_dot": 0.0 if steady else float(rng.uniform(-1.0, 1.0) * 1e-3),
            "mu_r3": float(omega**2 * rng.uniform(0.5, 1.5))}


@pytest.mark.parametrize("n_booms", [1, 2])
def test_symmetric_case_with_a_flight_condition_is_the_planar_model(n_booms):
    """As tests/test_spatial.py's symmetric test, with the four flight-condition inputs set.
    The hub's product of inertia I_xz and the booms' axial inertia are 0: the planar gravity
    gradient has neither (its boom second moment is J t̂t̂ᵀ, the spatial one
    (J_a/2) E + (J − J_a) t̂t̂ᵀ)."""
    kernels = spatial_kernels(n_booms, True)
    plane = planar_kernels(n_booms)
    N, n = n_booms, 3 + 2 * n_booms
    longitudinal = [1] + list(range(3, 3 + N))
    lateral = [0, 2] + list(range(3 + N, n))
    lon = longitudinal + [n + j for j in longitudinal]
    lat = lateral + [n + j for j in lateral]
    rng = np.random.default_rng(70 + N)
    for _ in range(3):
        values = flight_condition(rng, random_parameters(rng, N, symmetric=True))
        values["I_xz"] = 0.0
        values.update({f"Ja_{k}": 0.0 for k in range(1, N + 1)})
        A, B, F0 = linear_model(kernels, np.zeros(n), vector(kernels.model, values))
        A_p, B_p, F0_p = linear_model(plane, np.zeros(N + 1), vector(plane.model, values))
        scale = np.max(np.abs(A))
        assert rel_err(A[np.ix_(lon, lon)], A_p) < RTOL
        assert rel_err(B[lon, 1], B_p[:, 0]) < RTOL
        assert rel_err(F0[lon], F0_p) < RTOL
        assert np.max(np.abs(A[np.ix_(lon, lat)])) < 1e-12 * scale
        assert np.max(np.abs(A[np.ix_(lat, lon)])) < 1e-12 * scale
        assert np.max(np.abs(F0[lat])) < 1e-12 * np.max(np.abs(F0))
        # the terms are really there: without them the planar model differs
        no_flight = {**values, "gamma": 0.0, "omega_o": 0.0, "omega_o_dot": 0.0, "mu_r3": 0.0}
        _, _, F0_still = linear_model(plane, np.zeros(N + 1), vector(plane.model, no_flight))
        assert rel_err(F0_still, F0_p) > 1e-6


@pytest.mark.parametrize("n_booms", [1, 2])
def test_quaternion_form_with_a_flight_condition_is_the_chart_form(n_booms):
    module, kernels = numpy_module(n_booms), spatial_kernels(n_booms)
    N, n = n_booms, 3 + 2 * n_booms
    rng = np.random.default_rng(80 + N)
    for angles, rates, wheel, values in random_cases(n_booms, 1500 + n_booms, 3):
        p = vector(kernels.model, flight_condition(rng, values))
        x_body, _ = body_state(kernels, angles, rates, p)
        xdot = module.rhs_quaternion(x_body, wheel, p)
        qdd = module.rhs(np.r_[angles, rates], wheel, p)[n:]
        omega_dot = kernels("hub_angular_velocity", angles, qdd, p=p) + kernels("hub_angular_velocity_rate",
                                                                                angles, rates, p=p)
        assert rel_err(xdot[4 + 2 * N:], np.r_[omega_dot, qdd[3:]]) < RTOL
        springs = sum(values[f"k_{k}"] * angles[2 + k] ** 2 + values[f"kp_{k}"] * angles[2 + N + k] ** 2
                      for k in range(1, N + 1))
        relative_kinetic = 0.5 * rates @ kernels("mass_matrix", angles, p=p) @ rates
        # chart and body forms give the same Jacobi integral; it is not T + V in a turning frame
        assert module.energy(x_body, p) == pytest.approx(kernels("energy", angles, rates, p=p)[0], rel=RTOL)
        assert abs(module.energy(x_body, p) - relative_kinetic - 0.5 * springs) > 1e-9 * relative_kinetic


def vacuum_motion(module, p, x0, duration):
    sol = solve_ivp(lambda _t, x: module.rhs_quaternion(x, np.zeros(3), p), (0.0, duration), x0,
                    method="DOP853", rtol=1e-13, atol=1e-13, t_eval=np.linspace(0.0, duration, 401))
    assert sol.success
    return sol.t, sol.y.T


def free_craft(rng, N, kernels, steady_values):
    values = random_parameters(rng, N)
    values.update(steady_values)
    values["rho"] = 0.0
    for k in range(1, N + 1):
        values[f"b_{k}"] = values[f"bp_{k}"] = 0.0
    p = vector(kernels.model, values)
    angles, rates = random_state(rng, N, rate_scale=0.3, angle_deg=30.0)
    x0, _ = body_state(kernels, angles, rates, p)
    x0[4 + 2 * N:7 + 2 * N] = (0.4, -0.8, 0.3)
    return p, x0


def test_jacobi_integral_is_conserved_in_a_steadily_turning_frame():
    """ω_o, μ/r³ constant (and exaggerated), vacuum, undamped: ``energy`` (Jacobi's integral)
    stays constant along an 8 s tumbling motion."""
    N = 2
    module, kernels = numpy_module(N), spatial_kernels(N)
    rng = np.random.default_rng(91)
    p, x0 = free_craft(rng, N, kernels, {"omega_o": 0.3, "omega_o_dot": 0.0, "mu_r3": 0.12, "gamma": 0.1})
    _, trajectory = vacuum_motion(module, p, x0, 8.0)
    E = np.array([module.energy(x, p) for x in trajectory])
    assert np.ptp(E) < 1e-10 * np.max(np.abs(E))
    # and T + V alone (the same kernel with the flight condition zeroed) is not conserved
    names = [s.name for s in kernels.model.parameters]
    inertial = p.copy()
    inertial[[names.index(k) for k in ("gamma", "omega_o", "omega_o_dot", "mu_r3")]] = 0.0
    T_V = np.array([module.energy(x, inertial) for x in trajectory])
    assert np.ptp(T_V) > 1e-6 * np.max(np.abs(T_V))


def test_inertial_angular_momentum_is_conserved_without_gravity_gradient():
    """μ/r³ = 0, ω_o constant: H in inertial axes = Ry(−ω_o t)-turned orbital components is
    constant; the orbital-frame components themselves turn."""
    N = 2
    module, kernels = numpy_module(N), spatial_kernels(N)
    rng = np.random.default_rng(93)
    omega_o = 0.3
    p, x0 = free_craft(rng, N, kernels, {"omega_o": omega_o, "omega_o_dot": 0.0, "mu_r3": 0.0, "gamma": -0.2})
    t, trajectory = vacuum_motion(module, p, x0, 8.0)
    H = np.array([module.angular_momentum(x, p) for x in trajectory])
    # the orbital frame turns about −ŷ at ω_o: inertial components = rotation about +ŷ by −ω_o t
    c, s = np.cos(-omega_o * t), np.sin(-omega_o * t)
    H_inertial = np.column_stack([c * H[:, 0] + s * H[:, 2], H[:, 1], -s * H[:, 0] + c * H[:, 2]])
    size = np.max(np.linalg.norm(H, axis=1))
    assert np.max(np.ptp(H_inertial, axis=0)) < 1e-10 * size
    assert np.max(np.ptp(H, axis=0)) > 1e-3 * size
