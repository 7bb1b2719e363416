"""Kepler orbit of docs/theory/pass.md §1, each quantity against an independent route."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.optimize

import flexaero_sym as fx
from flexaero_sym.errors import FlexaeroError
from flexaero_sym.environment.orbit import EARTH_RADIUS, MU_EARTH, Orbit

ORBIT = Orbit.from_altitudes(130.0, 2000.0)
TIMES = np.linspace(-600.0, 600.0, 25)


def test_perigee_state_and_elements():
    state = ORBIT.at(0.0)
    assert state.radius == pytest.approx(EARTH_RADIUS + 130e3, rel=0, abs=1e-6)
    assert float(state.flight_path_angle) == 0.0
    assert float(state.radial_rate) == 0.0
    # period from Kepler's third law written out, not the class property
    a = (2 * EARTH_RADIUS + 130e3 + 2000e3) / 2
    assert ORBIT.period == pytest.approx(2 * np.pi * np.sqrt(a**3 / MU_EARTH), rel=1e-14)


def test_vis_viva_and_flight_path_angle_from_the_position_derivative():
    """Velocity by differentiating the perifocal position (x = a(cos E − e), y = b sin E)."""
    a, e = ORBIT.semi_major_axis, ORBIT.eccentricity
    b = a * np.sqrt(1 - e**2)

    def position(t):
        E = ORBIT.eccentric_anomaly(t)
        return np.stack([a * (np.cos(E) - e), b * np.sin(E)], axis=-1)

    h = 1e-2
    velocity = (position(TIMES + h) - position(TIMES - h)) / (2 * h)
    r = position(TIMES)
    state = ORBIT.at(TIMES)
    speed = np.linalg.norm(velocity, axis=-1)
    np.testing.assert_allclose(state.speed, speed, rtol=1e-9)
    np.testing.assert_allclose(state.radius, np.linalg.norm(r, axis=-1), rtol=1e-14)
    # γ: angle of the velocity above the local horizontal
    radial = np.sum(r * velocity, axis=-1) / np.linalg.norm(r, axis=-1)
    np.testing.assert_allclose(state.flight_path_angle, np.arcsin(radial / speed), rtol=0, atol=1e-9)
    # vis-viva as the energy integral
    energy = speed**2 / 2 - MU_EARTH / np.linalg.norm(r, axis=-1)
    np.testing.assert_allclose(energy, -MU_EARTH / (2 * a), rtol=1e-9)


def test_kepler_solution_against_root_finding():
    e, n = ORBIT.eccentricity, ORBIT.mean_motion
    times = np.array([-2500.0, -600.0, -1.0, 0.0, 37.0, 600.0, 3000.0])
    expected = [scipy.optimize.brentq(lambda E: E - e * np.sin(E) - n * t, n * t - 1, n * t + 1, xtol=1e-15)
                for t in times]
    np.testing.assert_allclose(ORBIT.eccentric_anomaly(times), expected, rtol=0, atol=1e-14)


def test_against_the_integrated_two_body_problem():
    r_p = ORBIT.perigee_radius
    v_p = np.sqrt(MU_EARTH * (2 / r_p - 1 / ORBIT.semi_major_axis))

    def rhs(t, y):
        r = np.hypot(y[0], y[1])
        return [y[2], y[3], -MU_EARTH * y[0] / r**3, -MU_EARTH * y[1] / r**3]

    for sign in (1.0, -1.0):
        times = sign * np.linspace(0.0, 600.0, 7)
        sol = scipy.integrate.solve_ivp(rhs, (0.0, times[-1]), [r_p, 0.0, 0.0, v_p], t_eval=times,
                                        rtol=1e-12, atol=1e-6, method="DOP853")
        x, y, vx, vy = sol.y
        r = np.hypot(x, y)
        state = ORBIT.at(times)
        np.testing.assert_allclose(state.radius, r, rtol=1e-10)
        np.testing.assert_allclose(state.speed, np.hypot(vx, vy), rtol=1e-10)
        np.testing.assert_allclose(state.true_anomaly, np.arctan2(y, x), rtol=0, atol=1e-10)
        np.testing.assert_allclose(state.true_anomaly_rate, (x * vy - y * vx) / r**2, rtol=1e-10)
        np.testing.assert_allclose(state.gravity_gradient, MU_EARTH / r**3, rtol=1e-10)


def test_true_anomaly_acceleration_is_the_derivative_of_its_rate():
    h = 1e-2
    numeric = (ORBIT.at(TIMES + h).true_anomaly_rate - ORBIT.at(TIMES - h).true_anomaly_rate) / (2 * h)
    np.testing.assert_allclose(ORBIT.at(TIMES).true_anomaly_acceleration, numeric, rtol=1e-6, atol=1e-16)


def test_periodicity_and_symmetry_about_perigee():
    state, later = ORBIT.at(TIMES), ORBIT.at(TIMES + ORBIT.period)
    np.testing.assert_allclose(later.radius, state.radius, rtol=1e-12)
    mirror = ORBIT.at(-TIMES)
    np.testing.assert_allclose(mirror.flight_path_angle, -state.flight_path_angle, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(mirror.radius, state.radius, rtol=1e-15)
    assert np.all(state.flight_path_angle[TIMES > 0] > 0)  # climbing after perigee
    frozen = fx.load_config("paper_2boom_pass").at_time(TIMES)
    rho = frozen.value("atmosphere.density")
    np.testing.assert_allclose(rho, rho[::-1], rtol=1e-12)
    gamma = frozen.value("flight.flight_path_angle")
    np.testing.assert_allclose(gamma, -gamma[::-1], rtol=1e-12, atol=1e-18)


def test_vectors_flight_condition():
    """docs/theory/vectors.md 'Flying the pass' table (independent implementation)."""
    state = ORBIT.at(np.array([0.0, 150.0]))
    np.testing.assert_allclose(state.altitude / 1e3, [130.0, 143.249951789], rtol=1e-11)
    np.testing.assert_allclose(state.speed, [8303.023499292, 8288.022795425], rtol=1e-12)
    np.testing.assert_allclose(np.degrees(state.flight_path_angle), [0.0, 1.216855829], atol=1e-9)
    np.testing.assert_allclose(state.true_anomaly_rate, [1.275791136e-03, 1.270612177e-03], rtol=1e-9)
    np.testing.assert_allclose(state.true_anomaly_acceleration, [0.0, -6.858637046e-08], rtol=1e-9, atol=1e-20)
    np.testing.assert_allclose(state.gravity_gradient, [1.445998080e-06, 1.437202173e-06], rtol=1e-9)


def test_scalar_condition_equals_the_vectorized_orbit():
    for t in (-600.0, -1.5, 0.0, 433.0):
        s = ORBIT.at(t)
        assert ORBIT.condition(t) == pytest.approx(
            (s.altitude, s.speed, s.flight_path_angle, s.true_anomaly_rate, s.true_anomaly_acceleration,
             s.gravity_gradient), rel=1e-14, abs=1e-300)


def test_invalid_orbit():
    with pytest.raises(FlexaeroError, match="perigee radius <= apogee"):
        Orbit(7e6, 6.9e6)


def test_docstring_examples():
    import doctest

    from flexaero_sym.environment import orbit as module

    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
