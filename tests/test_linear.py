"""Linear models (A, B, F0) and the generated Jacobians, checked by independent routes.

* A, B, F0 against central differences (with Richardson extrapolation) of the nonlinear
  accelerations θ̈ = M⁻¹ f at the neutral point, on random configurations, N = 1..4;
* the generated ``jacobian_q`` / ``jacobian_qd`` / ``jacobian_u`` against central
  differences of ``f − M q̈`` / ``f`` at random nonzero states;
* M symmetric positive definite, and ½ θ̇ᵀ M θ̇ equal to the kinetic energy (relative to
  the system centre of mass) of the bodies moving along θ + t θ̇ (König);
* body positions against the geometry of docs/theory/model.md §1;
* free space (F0 = 0, zero eigenvalue, no static deflection), the uncontrollable
  symmetric mode of identical booms (PBH computed directly with an SVD);
* the values of docs docs/theory/vectors.md (an independent implementation);
* batching, edge-on handling, operating-point names.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import BOOM_COUNTS, random_config, random_config_dict, write_toml

import flexaero_sym as fx
from flexaero_sym import controllability

SEEDS = (11, 22, 33)
# Finite-difference steps: angles and rates are O(0.1..1) rad, rad/s; the wheel torque is
# O(1) N m and enters linearly.  Richardson extrapolation of the central difference
# (steps h and h/2) leaves an O(h^4) truncation error, so the rounding error
# eps * |θ̈| / h dominates and stays far below the 1e-7 relative tolerance.
H_ANGLE = 1e-4
H_RATE = 1e-4
H_TORQUE = 1e-2
FD_RTOL = 1e-8  # observed errors are ~1e-11; the brief asks for ~1e-7


# --------------------------------------------------------------------------- helpers


def richardson_jacobian(fun, x, h):
    """d fun / d x (shape out + (len(x),)) by Richardson-extrapolated central differences."""
    x = np.asarray(x, dtype=float)
    columns = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = 1.0

        def central(step):
            return (np.asarray(fun(x + step * e)) - np.asarray(fun(x - step * e))) / (2 * step)

        columns.append((4 * central(h / 2) - central(h)) / 3)
    return np.stack(columns, axis=-1)


def richardson_derivative(fun, h):
    """d fun(t) / dt at t = 0, Richardson-extrapolated central difference."""
    def central(step):
        return (np.asarray(fun(step)) - np.asarray(fun(-step))) / (2 * step)

    return (4 * central(h / 2) - central(h)) / 3


def assert_block_close(actual, expected, rtol, what):
    """|actual − expected| <= rtol * max |expected| entrywise."""
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = np.max(np.abs(expected))
    assert scale > 0, f"{what}: reference block is identically zero, the check would be empty"
    err = np.max(np.abs(actual - expected))
    assert err <= rtol * scale, f"{what}: max error {err:.3e} > {rtol:g} * {scale:.3e}"


def random_state(rng, n, scale):
    return rng.uniform(-scale, scale, n)


def masses_and_inertias(cfg):
    masses = np.array([cfg.body["mass"]] + [b["mass"] for b in cfg.booms])
    inertias = np.array([cfg.body["inertia"]] + [b["inertia"] for b in cfg.booms])
    return masses, inertias


def assert_not_near_edge_on(model, q, qd, p):
    alpha = model.boom_flow_angle(q, qd, p)
    assert np.all(np.abs(np.sin(alpha)) > 0.05), "random state too close to edge-on"


# --------------------------------------------------------------------------- A, B, F0 vs FD


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_linearization_matches_central_differences(n_booms, seed):
    rng = np.random.default_rng(1000 * n_booms + seed)
    cfg = random_config(rng, n_booms)
    model = fx.load_model(n_booms)
    p = model.parameter_array(cfg)
    n = n_booms + 1
    zero = np.zeros(n)
    lin = model.linearize(cfg)
    assert lin.A.shape == (2 * n, 2 * n) and lin.B.shape == (2 * n, 1) and lin.F0.shape == (2 * n,)

    def acc(q=zero, qd=zero, u=0.0):
        return model.accelerations(q, qd, np.asarray(u), p)

    d_theta = richardson_jacobian(lambda q: acc(q=q), zero, H_ANGLE)
    d_rate = richardson_jacobian(lambda qd: acc(qd=qd), zero, H_RATE)
    d_u = richardson_jacobian(lambda u: acc(u=u[0]), np.zeros(1), H_TORQUE)[:, 0]

    assert_block_close(lin.A[n:, :n], d_theta, FD_RTOL, "dθ̈/dθ")
    assert_block_close(lin.A[n:, n:], d_rate, FD_RTOL, "dθ̈/dθ̇")
    assert_block_close(lin.B[n:, 0], d_u, FD_RTOL, "dθ̈/du")
    # kinematic rows: θ' = θ̇ exactly
    np.testing.assert_array_equal(lin.A[:n, :n], np.zeros((n, n)))
    np.testing.assert_array_equal(lin.A[:n, n:], np.eye(n))
    np.testing.assert_array_equal(lin.B[:n, 0], np.zeros(n))
    # F0 = [0; θ̈(0, 0, 0)], and the loads make it non-trivial
    np.testing.assert_array_equal(lin.F0[:n], np.zeros(n))
    qdd0 = acc()
    assert np.max(np.abs(qdd0)) > 0
    np.testing.assert_allclose(lin.F0[n:], qdd0, rtol=0, atol=1e-12 * np.max(np.abs(qdd0)))
    np.testing.assert_array_equal(lin.x_op, np.zeros(2 * n))


# --------------------------------------------------------------------------- generated Jacobians


@pytest.mark.parametrize("seed", SEEDS[:2])
@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_generated_jacobians_at_nonzero_state(n_booms, seed):
    rng = np.random.default_rng(2000 * n_booms + seed)
    cfg = random_config(rng, n_booms)
    model = fx.load_model(n_booms)
    p = model.parameter_array(cfg)
    n = n_booms + 1
    q = random_state(rng, n, 0.1)
    qd = random_state(rng, n, 0.3)
    qdd = random_state(rng, n, 0.5)
    u = np.asarray(rng.uniform(-2.0, 2.0))
    assert np.all(q != 0) and np.all(qd != 0) and np.all(qdd != 0)
    assert_not_near_edge_on(model, q, qd, p)

    def residual(qq):
        return model.forcing(qq, qd, u, p) - model.mass_matrix(qq, p) @ qdd

    fd_q = richardson_jacobian(residual, q, H_ANGLE)
    assert_block_close(model.jacobian_q(q, qd, qdd, u, p), fd_q, FD_RTOL, "jacobian_q")

    fd_qd = richardson_jacobian(lambda r: model.forcing(q, r, u, p), qd, H_RATE)
    assert_block_close(model.jacobian_qd(q, qd, p), fd_qd, FD_RTOL, "jacobian_qd")

    fd_u = richardson_jacobian(lambda v: model.forcing(q, qd, np.asarray(v[0]), p),
                               np.array([float(u)]), H_TORQUE)[:, 0]
    assert_block_close(model.jacobian_u(q, p), fd_u, FD_RTOL, "jacobian_u")

    # q̈ enters jacobian_q: it must differ from the q̈ = 0 value by −(∂M/∂θ) q̈
    fd_M = richardson_jacobian(lambda qq: model.mass_matrix(qq, p) @ qdd, q, H_ANGLE)
    assert_block_close(model.jacobian_q(q, qd, np.zeros(n), u, p) - model.jacobian_q(q, qd, qdd, u, p),
                       fd_M, FD_RTOL, "(dM/dθ) q̈ part of jacobian_q")


# --------------------------------------------------------------------------- mass matrix, energy


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_mass_matrix_symmetric_positive_definite(n_booms):
    rng = np.random.default_rng(3000 + n_booms)
    model = fx.load_model(n_booms)
    for _ in range(5):
        cfg = random_config(rng, n_booms)
        p = model.parameter_array(cfg)
        q = random_state(rng, n_booms + 1, np.pi)
        M = model.mass_matrix(q, p)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14 * np.max(np.abs(M)))
        assert np.all(np.linalg.eigvalsh(M) > 0)
        np.linalg.cholesky(M)


def test_body_positions_match_model_geometry():
    """r_n − r_b = rot(θ_b) x_bn + (L_n/2)(cos φ_n, sin φ_n), φ_n = θ_b + θ_on + θ_n."""
    rng = np.random.default_rng(3100)
    for n_booms in BOOM_COUNTS:
        cfg = random_config(rng, n_booms)
        model = fx.load_model(n_booms)
        p = model.parameter_array(cfg)
        q = random_state(rng, n_booms + 1, np.pi)
        c, s = np.cos(q[0]), np.sin(q[0])
        rot = np.array([[c, -s], [s, c]])
        expected = [np.zeros(2)]
        for i, boom in enumerate(cfg.booms):
            phi = q[0] + np.radians(boom["neutral_angle"]) + q[i + 1]
            expected.append(rot @ np.array(boom["hinge"])
                            + boom["length"] / 2 * np.array([np.cos(phi), np.sin(phi)]))
        np.testing.assert_allclose(model.body_positions(q, p), np.array(expected), rtol=0, atol=1e-13)


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_kinetic_energy_from_body_motion(n_booms):
    rng = np.random.default_rng(3200 + n_booms)
    model = fx.load_model(n_booms)
    for _ in range(3):
        cfg = random_config(rng, n_booms)
        p = model.parameter_array(cfg)
        masses, inertias = masses_and_inertias(cfg)
        q = random_state(rng, n_booms + 1, np.pi)
        qd = random_state(rng, n_booms + 1, 0.5)
        M = model.mass_matrix(q, p)
        t_matrix = 0.5 * qd @ M @ qd

        velocities = richardson_derivative(lambda t: model.body_positions(q + t * qd, p), 1e-3)
        assert np.all(velocities[0] == 0)  # the hub centre is the origin
        v_cm = masses @ velocities / masses.sum()
        relative = velocities - v_cm
        translational = 0.5 * np.sum(masses * np.sum(relative**2, axis=1))
        rates = np.concatenate([[qd[0]], qd[0] + qd[1:]])
        rotational = 0.5 * np.sum(inertias * rates**2)
        t_bodies = translational + rotational
        np.testing.assert_allclose(t_matrix, t_bodies, rtol=1e-9)
        # the translational (König) part on its own, so that a heavy hub cannot hide it
        assert translational > 0
        np.testing.assert_allclose(t_matrix - rotational, translational, rtol=1e-8)


# --------------------------------------------------------------------------- special cases


def free_space_config(rng, n_booms):
    data = random_config_dict(rng, n_booms)
    data["atmosphere"]["density"] = 0.0
    return data


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_free_space(n_booms):
    rng = np.random.default_rng(4000 + n_booms)
    cfg = fx.load_config(free_space_config(rng, n_booms))
    lin = fx.load_model(n_booms).linearize(cfg)
    assert np.max(np.abs(lin.F0)) <= 1e-15
    eig = np.linalg.eigvals(lin.A)
    assert np.min(np.abs(eig)) < 1e-12
    deflection = lin.static_deflection()
    assert deflection.shape == (n_booms + 1,) and np.all(np.isnan(deflection))
    # the free hub angle is a cyclic coordinate: A maps it to nothing
    assert np.max(np.abs(lin.A[:, 0])) <= 1e-12 * np.max(np.abs(lin.A))


def test_free_space_cli_has_no_static_deflection(tmp_path, capsys):
    from flexaero_sym import cli

    path = write_toml(tmp_path / "free.toml", free_space_config(np.random.default_rng(4100), 2))
    assert cli.main(["linearize", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["static_deflection_deg"] is None
    assert max(abs(v) for v in report["F0"]) <= 1e-15


def direct_pbh(A, B):
    """(min_λ σ_min([A − λI, B]) / ||[A, B]||_2, that minimum, the λ attaining it)."""
    n = A.shape[0]
    lams = np.linalg.eigvals(A)
    sigma = np.array([np.linalg.svd(np.hstack([A - lam * np.eye(n), B]), compute_uv=False)[-1]
                      for lam in lams])
    k = int(np.argmin(sigma))
    return sigma[k] / np.linalg.norm(np.hstack([A, B]), 2), sigma[k], lams[k]


def test_identical_booms_have_an_uncontrollable_mode():
    cfg = fx.load_config("paper_2boom")
    model = fx.load_model(2)
    lin = model.linearize(cfg)
    relative, sigma, lam = direct_pbh(lin.A, lin.B)
    assert relative < 1e-10
    # the uncontrollable mode is the antisymmetric boom oscillation: an eigenvector with
    # equal and opposite boom angles and no hub motion
    w, v = np.linalg.eig(lin.A)
    mode = v[:, np.argmin(np.abs(w - lam))]
    mode = mode / mode[1]
    assert abs(mode[0]) < 1e-8 and abs(mode[2] + 1) < 1e-8

    detuned = model.linearize(cfg.with_values({"booms[1].stiffness": 4.5}))
    relative_detuned, sigma_detuned, _ = direct_pbh(detuned.A, detuned.B)
    assert relative_detuned > 1e-6

    result = controllability.pbh(lin.A, lin.B)
    norm = np.linalg.norm(np.hstack([lin.A, lin.B]), 2)
    assert result.least_sigma_min / norm < 1e-10
    found = result.least_controllable_eigenvalue
    assert abs(found.real - lam.real) < 1e-10 and abs(abs(found.imag) - abs(lam.imag)) < 1e-10
    result = controllability.pbh(detuned.A, detuned.B)
    np.testing.assert_allclose(result.least_sigma_min, sigma_detuned, rtol=1e-8)
    np.testing.assert_allclose(np.sort_complex(result.eigenvalues), np.sort_complex(np.linalg.eigvals(detuned.A)),
                               rtol=0, atol=1e-12)


# --------------------------------------------------------------------------- docs/theory/vectors.md

VECTORS = {
    "paper_2boom": {
        "eigenvalues": [(-1.5173130618e-02, -3.7248460650e-01), (-1.5173130618e-02, 3.7248460650e-01),
                        (-1.5030694540e-02, -3.7106703712e-01), (-1.5030694540e-02, 3.7106703712e-01),
                        (-1.7862648405e-06, -1.1259259545e-02), (-1.7862648405e-06, 1.1259259545e-02)],
        "deflection_deg": [-0.00000000, 4.23520930, -4.23520930],
        "B": [9.0189273774e-05, -1.1404467792e-04, -1.1404467792e-04],
    },
    "paper_4boom": {
        "eigenvalues": [(-1.5174600651e-02, -3.7246838925e-01), (-1.5174600651e-02, 3.7246838925e-01),
                        (-1.5075469106e-02, -3.2047494358e-01), (-1.5075469106e-02, 3.2047494358e-01),
                        (-1.5030864065e-02, -3.7104440985e-01), (-1.5030864065e-02, 3.7104440985e-01),
                        (-1.5030413400e-02, -3.1973803757e-01), (-1.5030413400e-02, 3.1973803757e-01),
                        (-4.0331695286e-06, -6.5226296672e-03), (-4.0331695286e-06, 6.5226296672e-03)],
        "deflection_deg": [0.00000000, 4.22114025, -4.22114025, 5.68395720, -5.68395720],
        "B": [9.0126244000e-05, -1.1390567620e-04, -1.1390567620e-04, -6.6346811800e-05, -6.6346811800e-05],
    },
}


@pytest.mark.parametrize("name", sorted(VECTORS))
def test_vectors_nominal(name):
    expected = VECTORS[name]
    cfg = fx.load_config(name)
    n = cfg.n_booms + 1
    lin = fx.load_model(cfg.n_booms).linearize(cfg)
    eig = lin.eigenvalues()
    want = np.array([complex(re, im) for re, im in expected["eigenvalues"]])
    # sort both the same independent way (real part, then imaginary part)
    got = np.array(sorted(np.linalg.eigvals(lin.A), key=lambda z: (round(z.real, 12), z.imag)))
    np.testing.assert_allclose(got.real, want.real, rtol=0, atol=1e-10)
    np.testing.assert_allclose(got.imag, want.imag, rtol=0, atol=1e-10)
    np.testing.assert_allclose(eig, got, rtol=0, atol=1e-12)  # the library's own sorting
    # deflection printed with 8 decimals: rounding 5e-9 plus 1e-9 relative agreement
    deflection = lin.static_deflection(degrees=True)
    tol = 5e-9 + 1e-9 * np.abs(expected["deflection_deg"])
    assert np.all(np.abs(deflection - expected["deflection_deg"]) <= tol), deflection
    np.testing.assert_allclose(lin.B[n:, 0], expected["B"], rtol=1e-9, atol=0)


FLAT_PLATE = [  # alpha (deg), C_D, C_L: paper model, epsilon 0.5, xi 0.2, c/V = 640/8300
    (0, 0.034698795181, 0.000000000000),
    (10, 0.367459744983, 0.114527169469),
    (30, 1.125100401606, 0.329785256172),
    (45, 1.726704298758, 0.419213297441),
    (60, 2.268038990653, 0.389419563048),
    (90, 2.786024096386, 0.000000000000),
    (135, 1.726704298758, -0.419213297441),
    (-45, 1.726704298758, -0.419213297441),
]


def flat_plate_config(neutral_angle):
    cfg = random_config(np.random.default_rng(5000), 1)
    return cfg.with_values({
        "booms[0].rebound": 0.5, "booms[0].specular_fraction": 0.2,
        "atmosphere.speed": 8300.0, "atmosphere.thermal_speed": 640.0,
        "booms[0].neutral_angle": neutral_angle})


def test_flat_plate_coefficient_table():
    alpha = np.array([row[0] for row in FLAT_PLATE], dtype=float)
    table = np.array([row[1:] for row in FLAT_PLATE])
    # at θ = 0, θ̇ = 0 the wind is −x: sin α = sin φ, cos α = −cos φ, so α = 180° − φ
    cfg = flat_plate_config(180.0 - alpha)
    model = fx.load_model(1)
    p = model.parameter_array(cfg)
    zero = np.zeros((alpha.size, 2))
    np.testing.assert_allclose(np.degrees(model.boom_flow_angle(zero, zero, p)[:, 0]), alpha,
                               rtol=0, atol=1e-9)
    coefficients = model.boom_coefficients(zero, zero, p)[:, 0, :]
    # α = 0 is edge-on: φ = 180° is not exact in floating point (sin α ≈ 1.2e-16 > 0) and
    # C_L jumps there, so only C_D is compared for that row here (C_L below).
    edge = alpha == 0
    np.testing.assert_allclose(coefficients[~edge], table[~edge], rtol=0, atol=1e-11)
    np.testing.assert_allclose(coefficients[edge, 0], table[edge, 0], rtol=0, atol=1e-11)
    # exactly edge-on (θ_on = 0: sin α = 0 exactly, α = 180°): C_D(180°) = C_D(0°) and
    # C_L = 0 with sgn(0) = 0, which is the table's α = 0 row
    p_edge = p[0].copy()
    p_edge[model.parameter_names.index("theta_o1")] = 0.0
    exact = model.boom_coefficients(np.zeros(2), np.zeros(2), p_edge)[0]
    np.testing.assert_allclose(exact, table[edge][0], rtol=0, atol=1e-11)


# --------------------------------------------------------------------------- batching


def test_batched_configuration_equals_loop():
    cfg = random_config(np.random.default_rng(6000), 3)
    areas = np.array([0.5, 2.0, 4.5])[:, None]
    stiffness = np.array([0.5, 2.0, 4.0, 9.0])
    batched = cfg.with_values({"body.area": areas, "booms[0].stiffness": stiffness})
    assert batched.batch_shape == (3, 4)
    model = fx.load_model(3)
    lin = model.linearize(batched)
    assert lin.A.shape == (3, 4, 8, 8) and lin.B.shape == (3, 4, 8, 1) and lin.F0.shape == (3, 4, 8)
    deflection = lin.static_deflection()
    for i in range(3):
        for j in range(4):
            single = model.linearize(cfg.with_values({"body.area": float(areas[i, 0]),
                                                      "booms[0].stiffness": float(stiffness[j])}))
            for name in ("A", "B", "F0"):
                ref = getattr(single, name)
                np.testing.assert_allclose(getattr(lin, name)[i, j], ref, rtol=0,
                                           atol=1e-13 * np.max(np.abs(ref)), err_msg=name)
            np.testing.assert_allclose(deflection[i, j], single.static_deflection(), rtol=1e-10, atol=1e-14)
    # the batch really varies
    assert not np.allclose(lin.A[0, 0], lin.A[2, 3])


# --------------------------------------------------------------------------- edge-on, point


@pytest.mark.parametrize("angle", [180.0, 0.0, -180.0])
def test_edge_on_boom_raises_with_density(angle):
    data = random_config_dict(np.random.default_rng(7000), 3)
    data["booms"][1]["neutral_angle"] = angle
    model = fx.load_model(3)
    with pytest.raises(fx.EdgeOnError, match=r"booms\[1\]\.neutral_angle"):
        model.linearize(fx.load_config(data))
    data["atmosphere"]["density"] = 0.0
    lin = model.linearize(fx.load_config(data))
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B))


def test_unknown_operating_point_raises_value_error():
    cfg = fx.load_config("paper_2boom")
    with pytest.raises(ValueError, match="point"):
        fx.load_model(2).linearize(cfg, point="equilibrium")
