"""Cross-check of the generated attitude models against an independent Kane formulation.

``kane_reference.build_kane(N)`` builds the full model on ``q = [X, Z, theta_b,
theta_1..theta_N]`` with ``sympy.physics.mechanics``; the translations are eliminated
numerically (Schur complement) and the result must equal ``generated/booms_N``'s
``mass_matrix`` and ``forcing`` to 1e-10 (relative to the largest entry), at random
states with non-negligible rates and random parameters with aerodynamics comparable to
the inertial and spring terms.  The reference itself is checked first (springs, symmetry,
momentum balances, conservation in a free simulation, hand-computed boom aero).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from kane_reference import build_kane, nominal_parameters, paper_coefficients  # noqa: E402

N_VALUES = (1, 2, 3)
N_STATES = 25
RTOL = 1e-10
EDGE_ON_MIN_SIN = 1e-3   # states with a boom (almost) edge-on to the flow are redrawn


# ---------------------------------------------------------------------------------------
# fixtures and random draws
# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module", params=N_VALUES, ids=lambda n: f"N{n}")
def kane(request):
    return build_kane(request.param)


# The generated parameter vector has, after the 12 docs/theory/model.md globals, the hub's second moments
# I_xxb, I_zzb and the flight condition gamma, omega_o, omega_o_dot, mu_r3 of a pass (docs/theory/pass.md §3).
# The reference is docs/theory/model.md's inertial model: those enter as zero orbit terms (the second moments
# only matter through gravity gradient, mu_r3 = 0), which must give exactly docs/theory/model.md's equations.
N_ORBIT_INPUTS = 6


def with_zero_orbit(p):
    """The reference's parameter vector (first axis) in the generated layout, orbit terms zero."""
    p = np.asarray(p, dtype=float)
    extra = np.zeros((N_ORBIT_INPUTS,) + p.shape[1:])
    extra[:2] = p[4] / 2  # I_xxb = I_zzb = J_b / 2, the configuration default
    return np.concatenate([p[:12], extra, p[12:]])


class _ZeroOrbitModule:
    """A generated module whose kernels take the reference's parameter vector (last argument)."""

    def __init__(self, module):
        self._module = module

    def __getattr__(self, name):
        attr = getattr(self._module, name)
        if not callable(attr):
            return attr
        return lambda *args: attr(*args[:-1], with_zero_orbit(args[-1]))


def load_generated(n_booms: int):
    path = ROOT / "generated" / f"booms_{n_booms}" / "__init__.py"
    if not path.is_file():
        pytest.skip(f"{path.relative_to(ROOT)} not present (run `make generate`)")
    name = f"_kane_check_generated_booms_{n_booms}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return _ZeroOrbitModule(mod)


def random_parameters(rng: np.random.Generator, n_booms: int) -> np.ndarray:
    """Random, physically valid parameters with aero loads of the order of the inertial,
    spring and velocity-quadratic terms (dynamic pressure 0.5..5 Pa)."""
    V_o = float(np.exp(rng.uniform(np.log(300.0), np.log(8300.0))))
    qdyn = rng.uniform(0.5, 5.0)
    rho = 2.0 * qdyn / V_o**2                      # 1.5e-8 .. 1.5e-7 at 8300 m/s
    c = rng.uniform(300.0, 1000.0)

    def nz(lo, hi):   # magnitude in [lo, hi], random sign
        return rng.choice([-1.0, 1.0]) * rng.uniform(lo, hi)

    hub = [rho, V_o, c,
           rng.uniform(20.0, 500.0),               # m_b
           rng.uniform(50.0, 2000.0),              # J_b
           rng.uniform(0.5, 5.0),                  # S_b
           rng.uniform(1.0, 3.0),                  # C_Dob
           nz(0.1, 0.5),                           # C_Lob
           nz(0.1, 1.0),                           # C_Dab
           nz(0.5, 3.0),                           # C_Lab
           nz(0.2, 1.0), nz(0.2, 1.0)]             # x_acb, z_acb
    p = list(hub)
    for _ in range(n_booms):
        m = rng.uniform(0.5, 3.0)
        L = rng.uniform(3.0, 15.0)
        J = m * L**2 / 12.0 * rng.uniform(0.5, 1.5)
        theta_o = np.deg2rad(rng.choice([-1.0, 1.0]) * rng.uniform(10.0, 170.0))
        p += [m, J, L,
              rng.uniform(0.05, 0.5),              # S_n
              rng.uniform(0.5, 10.0),              # k_n
              rng.uniform(0.1, 3.0),               # b_n
              rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0),   # hinge
              rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0),     # epsilon, xi
              theta_o]
    return np.array(p, dtype=float)


def random_cases(kane, seed: int, n_cases: int = N_STATES):
    """(theta, theta_d, u, p, X, Z, Xd, Zd) tuples, none with a boom edge-on."""
    rng = np.random.default_rng(seed)
    N = kane.n_booms
    cases = []
    while len(cases) < n_cases:
        p = random_parameters(rng, N)
        theta = np.deg2rad(rng.uniform(-60.0, 60.0, N + 1))
        theta_d = rng.uniform(-0.5, 0.5, N + 1)
        u = rng.uniform(-5.0, 5.0)
        X, Z, Xd, Zd = rng.uniform(-100.0, 100.0, 4)
        q = np.r_[X, Z, theta]
        qd = np.r_[Xd, Zd, theta_d]
        sin_a = np.asarray(kane.boom_aero(q, qd, u, p), float)[:, 0]
        if np.any(np.abs(sin_a) < EDGE_ON_MIN_SIN):
            continue
        cases.append((theta, theta_d, u, p, X, Z, Xd, Zd))
    return cases


def rel_err(a, b):
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    scale = np.max(np.abs(b))
    return np.max(np.abs(a - b)) / (scale if scale > 0 else 1.0)


# ---------------------------------------------------------------------------------------
# self-checks of the reference
# ---------------------------------------------------------------------------------------

def test_reference_springs_only(kane):
    """rho = 0, rates 0, u = 0: f_full is the hinge springs only, M symmetric PD."""
    rng = np.random.default_rng(11)
    N = kane.n_booms
    p = random_parameters(rng, N)
    p[0] = 0.0
    q = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-1.0, 1.0, N + 1)]
    M, f = kane.full(q, np.zeros(N + 3), 0.0, p)
    k = p[12 + 4::11]
    expected = np.r_[0.0, 0.0, 0.0, -k * q[3:]]
    assert np.max(np.abs(f - expected)) < 1e-12 * np.max(np.abs(expected))
    assert np.allclose(M, M.T, rtol=0, atol=1e-14 * np.max(np.abs(M)))
    assert np.linalg.eigvalsh(M).min() > 0


def test_reference_momentum_balance(kane):
    """dH_cm/dt = u + sum (r_i - r_cm) x F_i and dP/dt = sum F_i along M_full^-1 f_full,
    with aerodynamics, dampers and the wheel active (checks the load set-up)."""
    N = kane.n_booms
    for (theta, theta_d, u, p, X, Z, Xd, Zd) in random_cases(kane, 23, 5):
        q = np.r_[X, Z, theta]
        qd = np.r_[Xd, Zd, theta_d]
        qdd = kane.accelerations(q, qd, u, p)

        dH, dPx, dPz = np.ravel(kane.momentum_rates(q, qd, qdd, u, p))
        dP = np.array([dPx, dPz])

        aero = np.asarray(kane.boom_aero(q, qd, u, p), float)
        Fb = np.ravel(kane.hub_force(q, qd, u, p))
        R = lambda a: np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])  # noqa
        th_b = theta[0]
        pos, mass = [q[:2]], [p[3]]
        for i in range(N):
            b = p[12 + 11 * i: 23 + 11 * i]
            phi = th_b + b[10] + theta[1 + i]
            pos.append(q[:2] + R(th_b) @ b[6:8] + b[2] / 2 * np.array([np.cos(phi), np.sin(phi)]))
            mass.append(b[0])
        pos, mass = np.array(pos), np.array(mass)
        r_cm = mass @ pos / mass.sum()
        r_ac = q[:2] + R(th_b) @ p[10:12]
        cross = lambda r, F: r[0] * F[1] - r[1] * F[0]  # noqa
        torque = u + cross(r_ac - r_cm, Fb) + sum(cross(pos[1 + i] - r_cm, aero[i, 2:])
                                                  for i in range(N))
        F_tot = Fb + aero[:, 2:].sum(axis=0)
        assert abs(dH - torque) < 1e-10 * max(1.0, abs(torque))
        assert np.max(np.abs(dP - F_tot)) < 1e-10 * max(1.0, np.max(np.abs(F_tot)))


def test_reference_boom_euler_about_hinge(kane):
    """Each boom on its own (Newton-Euler, paper eqs 1-4): with the hinge reaction
    R = m a_G - F_n, J alpha_n = tau_n + (r_H - r_G) x R, along M_full^-1 f_full."""
    N = kane.n_booms
    for (theta, theta_d, u, p, X, Z, Xd, Zd) in random_cases(kane, 29, 5):
        q = np.r_[X, Z, theta]
        qd = np.r_[Xd, Zd, theta_d]
        qdd = kane.accelerations(q, qd, u, p)
        kin = np.asarray(kane.boom_kinematics(q, qd, qdd, u, p), float)
        aero = np.asarray(kane.boom_aero(q, qd, u, p), float)
        for i in range(N):
            b = p[12 + 11 * i: 23 + 11 * i]
            m, J, k, damp = b[0], b[1], b[4], b[5]
            tau = -k * theta[1 + i] - damp * theta_d[1 + i]
            R = m * kin[i, :2] - aero[i, 2:]
            r_hg = -kin[i, 3:5]                       # hinge relative to the boom CM
            moment = tau + r_hg[0] * R[1] - r_hg[1] * R[0]
            scale = max(abs(J * kin[i, 2]), abs(tau), abs(moment), 1.0)
            assert abs(J * kin[i, 2] - moment) < 1e-10 * scale


def test_reference_boom_aero_by_hand(kane):
    """Kane's v_rot and the lambdified aero against a hand-written numpy evaluation."""
    N = kane.n_booms
    for (theta, theta_d, u, p, X, Z, Xd, Zd) in random_cases(kane, 31, 5):
        q = np.r_[X, Z, theta]
        qd = np.r_[Xd, Zd, theta_d]
        aero = np.asarray(kane.boom_aero(q, qd, u, p), float)
        perp = lambda a: np.array([-a[1], a[0]])  # noqa
        th_b, om_b = theta[0], theta_d[0]
        R = np.array([[np.cos(th_b), -np.sin(th_b)], [np.sin(th_b), np.cos(th_b)]])
        for i in range(N):
            b = p[12 + 11 * i: 23 + 11 * i]
            phi = th_b + b[10] + theta[1 + i]
            t = np.array([np.cos(phi), np.sin(phi)])
            v_rot = om_b * perp(R @ b[6:8]) + (om_b + theta_d[1 + i]) * b[2] / 2 * perp(t)
            v_air = -np.array([p[1], 0.0]) - v_rot
            V = np.hypot(*v_air)
            w = v_air / V
            sa, ca = t[0] * w[1] - t[1] * w[0], t @ w
            cd, cl = paper_coefficients(sa, ca, V, p[2], b[8], b[9])
            F = 0.5 * p[0] * V**2 * b[3] * (cd * w + cl * perp(w))
            assert np.allclose(aero[i], [sa, ca, F[0], F[1]], rtol=1e-12, atol=0)


def test_reference_paper_model_nominal():
    """docs/theory/model.md §3: theta_o = 135 deg in the free stream has alpha = 45 deg, lift along -z."""
    kane = build_kane(1)
    p = nominal_parameters(1)
    aero = np.asarray(kane.boom_aero(np.zeros(4), np.zeros(4), 0.0, p), float)[0]
    assert np.isclose(np.arctan2(aero[0], aero[1]), np.pi / 4)
    assert aero[2] < 0 and aero[3] < 0


def test_reference_free_motion_conserves(kane):
    """rho = 0, u = 0, no dampers: a short free simulation of the full model conserves
    angular momentum about the CM, linear momentum and energy."""
    from scipy.integrate import solve_ivp

    N = kane.n_booms
    n = N + 3
    rng = np.random.default_rng(5)
    p = random_parameters(rng, N)
    p[0] = 0.0
    p[12 + 5::11] = 0.0
    y0 = np.r_[rng.uniform(-1, 1, 2), np.deg2rad(rng.uniform(-60, 60, N + 1)),
               rng.uniform(-0.5, 0.5, n)]

    def rhs(_t, y):
        return np.r_[y[n:], kane.accelerations(y[:n], y[n:], 0.0, p)]

    sol = solve_ivp(rhs, (0.0, 5.0), y0, rtol=1e-11, atol=1e-12)
    assert sol.success
    H = np.array([float(kane.angular_momentum(y[:n], y[n:], 0.0, p)) for y in sol.y.T])
    E = np.array([float(kane.energy(y[:n], y[n:], 0.0, p)) for y in sol.y.T])
    P = np.array([np.ravel(kane.linear_momentum(y[:n], y[n:], 0.0, p)) for y in sol.y.T])
    assert np.ptp(H) < 1e-8 * np.max(np.abs(H))
    assert np.ptp(E) < 1e-8 * np.max(np.abs(E))
    assert np.max(np.ptp(P, axis=0)) < 1e-8 * max(1.0, np.max(np.abs(P)))


def test_reduction_consistent(kane):
    """The Schur-reduced attitude model gives the theta rows of M_full^-1 f_full and does
    not depend on X, Z or their rates."""
    for (theta, theta_d, u, p, X, Z, Xd, Zd) in random_cases(kane, 41, 5):
        M_red, f_red = kane.reduced(theta, theta_d, u, p, X, Z, Xd, Zd)
        M0, f0 = kane.reduced(theta, theta_d, u, p)
        assert rel_err(M_red, M0) < 1e-13 and rel_err(f_red, f0) < 1e-12
        full = kane.accelerations(np.r_[X, Z, theta], np.r_[Xd, Zd, theta_d], u, p)[2:]
        assert rel_err(np.linalg.solve(M_red, f_red), full) < 1e-11


# ---------------------------------------------------------------------------------------
# the comparison with generated/booms_N
# ---------------------------------------------------------------------------------------

def test_generated_matches_kane(kane):
    N = kane.n_booms
    gen = load_generated(N)
    assert gen.N_BOOMS == N and gen.N_Q == N + 1
    assert gen.N_PARAMS == 12 + N_ORBIT_INPUTS + 11 * N

    worst = {"M": 0.0, "f": 0.0, "acc": 0.0}
    failures = []
    for k, (theta, theta_d, u, p, X, Z, Xd, Zd) in enumerate(random_cases(kane, 1000 + N)):
        M_ref, f_ref = kane.reduced(theta, theta_d, u, p, X, Z, Xd, Zd)
        M_gen = np.asarray(gen.mass_matrix(theta, p), float)
        f_gen = np.asarray(gen.forcing(theta, theta_d, u, p), float)
        acc_ref = kane.accelerations(np.r_[X, Z, theta], np.r_[Xd, Zd, theta_d], u, p)[2:]
        acc_gen = np.linalg.solve(M_gen, f_gen)
        errs = {"M": rel_err(M_gen, M_ref), "f": rel_err(f_gen, f_ref),
                "acc": rel_err(acc_gen, acc_ref)}
        for key, e in errs.items():
            worst[key] = max(worst[key], e)
        if max(errs.values()) > RTOL:
            failures.append(
                f"case {k}: theta={np.round(theta, 4).tolist()} theta_d="
                f"{np.round(theta_d, 4).tolist()} u={u:.3f} rel.err M={errs['M']:.2e} "
                f"f={errs['f']:.2e} acc={errs['acc']:.2e}\n"
                f"  M_gen-M_ref=\n{np.array2string(M_gen - M_ref, precision=3)}\n"
                f"  f_gen={np.array2string(f_gen, precision=6)}\n"
                f"  f_ref={np.array2string(f_ref, precision=6)}\n  p={p.tolist()}")
    assert not failures, (f"N={N}: {len(failures)}/{N_STATES} cases off "
                          f"(worst {worst})\n" + "\n".join(failures[:3]))


def test_generated_loads_match_kane(kane):
    """Diagnostics: boom flow angles/forces, hub force and body positions."""
    N = kane.n_booms
    gen = load_generated(N)
    for (theta, theta_d, u, p, X, Z, Xd, Zd) in random_cases(kane, 2000 + N, 10):
        q = np.r_[X, Z, theta]
        qd = np.r_[Xd, Zd, theta_d]
        aero = np.asarray(kane.boom_aero(q, qd, u, p), float)
        alpha_ref = np.arctan2(aero[:, 0], aero[:, 1])
        alpha_gen = np.asarray(gen.boom_flow_angle(theta, theta_d, p), float)
        d_alpha = np.angle(np.exp(1j * (alpha_gen - alpha_ref)))   # modulo 2 pi
        assert np.max(np.abs(d_alpha)) < 1e-10, (alpha_gen, alpha_ref)
        F_gen = np.asarray(gen.boom_force(theta, theta_d, p), float)
        assert rel_err(F_gen, aero[:, 2:]) < RTOL, (F_gen, aero[:, 2:])
        Fb_gen = np.asarray(gen.hub_force(theta, p), float)
        Fb_ref = np.ravel(kane.hub_force(q, qd, u, p))
        assert rel_err(Fb_gen, Fb_ref) < RTOL, (Fb_gen, Fb_ref)
        pos_gen = np.asarray(gen.body_positions(theta, p), float)
        th_b = theta[0]
        R = np.array([[np.cos(th_b), -np.sin(th_b)], [np.sin(th_b), np.cos(th_b)]])
        pos_ref = [np.zeros(2)]
        for i in range(N):
            b = p[12 + 11 * i: 23 + 11 * i]
            phi = th_b + b[10] + theta[1 + i]
            pos_ref.append(R @ b[6:8] + b[2] / 2 * np.array([np.cos(phi), np.sin(phi)]))
        assert rel_err(pos_gen, np.array(pos_ref)) < RTOL


def test_generated_batched_matches_kane(kane):
    """Batched evaluation (q of shape (N+1, P), p of shape (N_PARAMS, P)) as in CONTRACT.md."""
    N = kane.n_booms
    gen = load_generated(N)
    cases = random_cases(kane, 3000 + N, 8)
    th = np.array([c[0] for c in cases]).T
    thd = np.array([c[1] for c in cases]).T
    uu = np.array([c[2] for c in cases])
    pp = np.array([c[3] for c in cases]).T
    M_gen = np.asarray(gen.mass_matrix(th, pp), float)
    f_gen = np.asarray(gen.forcing(th, thd, uu, pp), float)
    assert M_gen.shape == (len(cases), N + 1, N + 1)
    assert f_gen.shape == (len(cases), N + 1)
    for j, (theta, theta_d, u, p, *_rest) in enumerate(cases):
        M_ref, f_ref = kane.reduced(theta, theta_d, u, p)
        assert rel_err(M_gen[j], M_ref) < RTOL
        assert rel_err(f_gen[j], f_ref) < RTOL
