"""The flight condition of a pass (``Config.at_time``) against an evaluation written here.

The orbit and the atmosphere are evaluated in this file from docs/theory/pass.md §1-§3
(Kepler's equation by Newton's method, the true anomaly from the half-angle formula, ν̇, ν̈,
vis-viva, γ, the exponential atmosphere), sharing nothing with ``flexaero_sym.environment.orbit`` or
``flexaero_sym.environment.atmosphere``; the tabulated values of docs/theory/vectors.md ("Flying the
pass") come from an independent implementation. The perigee trim is solved here with the
independent Kane reference (tests/kane_reference.py) plus the orbital terms of
docs/theory/pass.md §3 written out, with and without gravity gradient.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

import flexaero_sym as fx

MU = 3.986004418e14  # docs/theory/pass.md §1
R_EARTH = 6378137.0
PASS = "paper_2boom_pass"


def kepler(h_p_km, h_a_km, t):
    """docs/theory/pass.md §1 at times ``t`` from perigee: a dict of the orbit's quantities."""
    r_p, r_a = R_EARTH + 1e3 * h_p_km, R_EARTH + 1e3 * h_a_km
    a = (r_p + r_a) / 2
    e = (r_a - r_p) / (r_a + r_p)
    p = a * (1 - e**2)
    n = math.sqrt(MU / a**3)
    out = {k: [] for k in ("r", "nu_dot", "nu_ddot", "speed", "gamma", "altitude")}
    for time in np.atleast_1d(t):
        M = n * time
        M_wrapped = math.remainder(M, 2 * math.pi)  # E − M is periodic; solve in (−π, π]
        E = M_wrapped if e < 0.8 else math.pi
        for _ in range(60):
            step = (E - e * math.sin(E) - M_wrapped) / (1 - e * math.cos(E))
            E -= step
            if abs(step) < 1e-16:
                break
        assert abs(E - e * math.sin(E) - M_wrapped) < 1e-14
        r = a * (1 - e * math.cos(E))
        nu = 2 * math.atan(math.sqrt((1 + e) / (1 - e)) * math.tan(E / 2))
        nu_dot = math.sqrt(MU * p) / r**2
        r_dot = math.sqrt(MU / p) * e * math.sin(nu)
        out["r"].append(r)
        out["nu_dot"].append(nu_dot)
        out["nu_ddot"].append(-2 * r_dot * nu_dot / r)
        out["speed"].append(math.sqrt(MU * (2 / r - 1 / a)))
        out["gamma"].append(math.atan2(e * math.sin(nu), 1 + e * math.cos(nu)))
        out["altitude"].append(r - R_EARTH)
    return {k: np.array(v) for k, v in out.items()}


def pass_config(h_p=130.0, h_a=2000.0, rho_ref=6.7e-9, h_ref=130.0, scale=11.5, c=640.0, gravity=True):
    data = fx.load_config(PASS).to_dict()
    data["orbit"].update(perigee_altitude=h_p, apogee_altitude=h_a, gravity_gradient=gravity)
    data["atmosphere"] = {"model": "exponential", "ref_altitude": h_ref, "ref_density": rho_ref,
                          "scale_height": scale, "thermal_speed": c}
    return fx.load_config(data)


def _random_orbits():
    rng = np.random.default_rng(2024)
    for _ in range(4):
        h_p = float(rng.uniform(100.0, 200.0))
        yield h_p, h_p + float(rng.uniform(50.0, 30000.0)), rng


@pytest.mark.parametrize("case", range(4))
def test_at_time_equals_the_kepler_orbit_and_the_atmosphere_at_random_times(case):
    h_p, h_a, rng = list(_random_orbits())[case]
    rho_ref, h_ref, scale, c = 10 ** rng.uniform(-10, -8), rng.uniform(100, 200), rng.uniform(5, 40), \
        rng.uniform(400, 900)
    cfg = pass_config(h_p, h_a, rho_ref, h_ref, scale, c)
    period = 2 * math.pi * math.sqrt(((2 * R_EARTH + 1e3 * (h_p + h_a)) / 2) ** 3 / MU)
    # both sides of perigee, near it and far (up to 1.5 periods: Kepler's equation wraps)
    t = np.concatenate([rng.uniform(-600, 600, 8), rng.uniform(-1.5, 1.5, 8) * period, [-1e-3, 1e-3]])
    ref = kepler(h_p, h_a, t)
    flown = cfg.at_time(t)
    frozen = cfg.at_time(t, frozen=True)
    value = flown.value
    np.testing.assert_allclose(value("atmosphere.speed"), ref["speed"], rtol=1e-12)
    np.testing.assert_allclose(value("flight.flight_path_angle"), ref["gamma"], rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(value("flight.orbit_rate"), -ref["nu_dot"], rtol=1e-11)
    np.testing.assert_allclose(value("flight.orbit_acceleration"), -ref["nu_ddot"], rtol=1e-8,
                               atol=1e-12 * np.abs(ref["nu_ddot"]).max())
    np.testing.assert_allclose(value("flight.gravity_gradient"), MU / ref["r"] ** 3, rtol=1e-11)
    density = rho_ref * np.exp(-(ref["altitude"] - 1e3 * h_ref) / (1e3 * scale))
    np.testing.assert_allclose(value("atmosphere.density"), density, rtol=1e-9)
    np.testing.assert_array_equal(value("atmosphere.thermal_speed"), c)
    # signs (docs/theory/pass.md §1, §3): the frame turns at ω_o = −ν̇ < 0 always; before perigee
    # the craft descends (γ < 0, ṙ < 0, ν̈ > 0, ω̇_o = −ν̈ < 0), after it climbs; apogee-side
    # times are folded back into one orbit by the sign of sin ν
    assert (value("flight.orbit_rate") < 0).all()
    sin_side = np.sign(np.sin(2 * math.pi * t / period))
    near = np.abs(t) < period / 2
    np.testing.assert_array_equal(np.sign(value("flight.flight_path_angle"))[near], np.sign(t[near]))
    np.testing.assert_array_equal(np.sign(value("flight.orbit_acceleration")), sin_side)
    # frozen: the same condition with the frame's angular acceleration held at zero
    np.testing.assert_array_equal(frozen.value("flight.orbit_acceleration"), 0.0)
    for key in ("atmosphere.density", "atmosphere.speed", "flight.orbit_rate", "flight.gravity_gradient"):
        np.testing.assert_array_equal(frozen.value(key), value(key))
    # gravity gradient off: μ/r³ = 0, the rest unchanged
    off = pass_config(h_p, h_a, rho_ref, h_ref, scale, c, gravity=False).at_time(t)
    np.testing.assert_array_equal(off.value("flight.gravity_gradient"), 0.0)
    np.testing.assert_array_equal(off.value("flight.orbit_rate"), value("flight.orbit_rate"))


def test_at_time_scalar_equals_the_batch():
    cfg = fx.load_config(PASS)
    t = np.array([-321.5, 0.0, 47.25])
    batch = cfg.at_time(t)
    for k, time in enumerate(t):
        one = cfg.at_time(float(time))
        assert one.batch_shape == ()
        for key in ("atmosphere.density", "atmosphere.speed", "flight.flight_path_angle",
                    "flight.orbit_rate", "flight.orbit_acceleration", "flight.gravity_gradient"):
            assert one.value(key) == batch.value(key)[k], key


# docs/theory/vectors.md, "Flying the pass": t, altitude (km), V, γ (deg), ν̇, ν̈, μ/r³, ρ
PASS_TABLE = [
    (0.0, 130.000000000, 8303.023499292, 0.0, 1.275791136e-03, 0.0, 1.445998080e-06, 6.700000000e-09),
    (150.0, 143.249951789, 8288.022795425, 1.216855829, 1.270612177e-03, -6.858637046e-08,
     1.437202173e-06, 2.116868355e-09),
]


@pytest.mark.parametrize("row", PASS_TABLE, ids=["perigee", "t+150"])
def test_at_time_equals_the_vectors_page(row):
    t, h_km, V, gamma_deg, nu_dot, nu_ddot, mu_r3, rho = row
    cfg = fx.load_config(PASS).at_time(t)
    ours = kepler(130.0, 2000.0, t)
    assert ours["altitude"][0] / 1e3 == pytest.approx(h_km, abs=1e-9)
    assert cfg.value("atmosphere.speed") == pytest.approx(V, abs=1e-9)
    assert math.degrees(cfg.value("flight.flight_path_angle")) == pytest.approx(gamma_deg, abs=1e-9)
    assert -cfg.value("flight.orbit_rate") == pytest.approx(nu_dot, rel=1e-9)
    # the page's ν̈ column: its sign at t = +150 s is that of −2 ṙ ν̇ / r with ṙ > 0
    assert -cfg.value("flight.orbit_acceleration") == pytest.approx(nu_ddot, rel=1e-9, abs=1e-20)
    assert cfg.value("flight.gravity_gradient") == pytest.approx(mu_r3, rel=1e-9)
    assert cfg.value("atmosphere.density") == pytest.approx(rho, rel=1e-9)


# ------------------------------------------------------------------ the perigee trim


def _gravity_gradient_energy(theta, p, mu_r3, inertia_difference=0.0):
    """U_gg of docs/theory/pass.md §3 for the planar craft (Kane parameter order), orbital frame.

    Second moments about the system centre of mass; the hub's own ``s_x − s_z`` term is
    ``inertia_difference`` (= I_zz − I_xx, zero for inertia_xx = inertia_zz)."""
    th_b = theta[0]
    m_b = p[3]
    hub = np.zeros(2)
    positions, masses, axes, inertias = [hub], [m_b], [], []
    for i in range(len(theta) - 1):
        m, J, L, _S, _k, _b, x_b, z_b, _eps, _xi, th_o = p[12 + 11 * i:23 + 11 * i]
        c, s = math.cos(th_b), math.sin(th_b)
        hinge = np.array([c * x_b - s * z_b, s * x_b + c * z_b])
        phi = th_b + th_o + theta[1 + i]
        axis = np.array([math.cos(phi), math.sin(phi)])
        positions.append(hinge + L / 2 * axis)
        masses.append(m)
        axes.append(axis)
        inertias.append(J)
    positions, masses = np.array(positions), np.array(masses)
    rel = positions - masses @ positions / masses.sum()
    # 3 e_Rᵀ S e_R − tr S with e_R = +z: 2 S_zz − S_xx for each body
    total = float(masses @ (2 * rel[:, 1] ** 2 - rel[:, 0] ** 2))
    total += sum(J * (2 * ax[1] ** 2 - ax[0] ** 2) for J, ax in zip(inertias, axes))
    # hub: rot(θ_b) diag(s_x, s_z) rot(θ_b)ᵀ, only s_x − s_z = I_zz − I_xx matters
    total += inertia_difference * (math.cos(th_b) ** 2 - 2 * math.sin(th_b) ** 2)
    return -0.5 * mu_r3 * total


def _perigee_trim_by_hand(kane, gravity):
    """The frozen trim at perigee from the Kane reference: f(θ, θ̇_abs = ω_o e_b) + Q_gg = 0."""
    from kane_reference import nominal_parameters

    ref = kepler(130.0, 2000.0, 0.0)
    p = nominal_parameters(2)
    p[0], p[1] = 6.7e-9, ref["speed"][0]
    omega = -ref["nu_dot"][0]
    mu_r3 = MU / ref["r"][0] ** 3 if gravity else 0.0

    def residual(theta):
        _, f = kane.reduced(theta, np.array([omega, 0.0, 0.0]), 0.0, p)
        step = 1e-6
        q_gg = np.array([-(_gravity_gradient_energy(theta + step * e, p, mu_r3)
                           - _gravity_gradient_energy(theta - step * e, p, mu_r3)) / (2 * step)
                         for e in np.eye(3)])
        return np.asarray(f, float) + q_gg

    sol = scipy.optimize.root(residual, np.radians([0.0, 4.2, -4.2]), tol=1e-13)
    # residual against the size of the terms it balances (spring torque k θ ~ 0.3 N m)
    assert np.abs(residual(sol.x)).max() < 1e-13, sol
    return np.degrees(sol.x)


@pytest.fixture(scope="module")
def kane2():
    from kane_reference import build_kane

    return build_kane(2)


def test_perigee_deflection_tells_gravity_gradient_on_from_off(kane2):
    """The frozen perigee trim with and without gravity gradient (they differ by ~1e-3 deg).

    The independent trim is solved to 1e-12 in the residual; the two kernels agree with the
    Kane reference to ~1e-10 relative, so 1e-6 deg is far below the ~1e-3 deg that gravity
    gradient moves the booms and far above what either route leaves."""
    tolerance_deg = 1e-6
    on = _perigee_trim_by_hand(kane2, gravity=True)
    off = _perigee_trim_by_hand(kane2, gravity=False)
    assert abs(on[1] - off[1]) > 100 * tolerance_deg
    for gravity, expected in ((True, on), (False, off)):
        cfg = pass_config(gravity=gravity).with_values({"orbit.window": [-10.0, 10.0]})
        ds = fx.flight_pass(cfg, times=[0.0])
        got = ds["static_deflection"].sel(t=0.0).values
        np.testing.assert_allclose(got, expected, rtol=0, atol=tolerance_deg)
        # the other case is excluded by the same tolerance
        other = off if gravity else on
        assert np.abs(got - other).max() > 10 * tolerance_deg
