"""Tests for flexaero_sym.analysis.controllability; every check goes through an independent route."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import require
import scipy.integrate
import scipy.linalg

from flexaero_sym import controllability as ctr

# ----------------------------------------------------------------------------- helpers


def random_system(rng, n, m=1, shift=0.0):
    A = rng.normal(size=(n, n)) / np.sqrt(n) + shift * np.eye(n)
    B = rng.normal(size=(n, m))
    return A, B


def oscillator(k, d=0.1):
    """Unit mass on a spring k with damper d; state (q, q'), force input on q'."""
    return np.array([[0.0, 1.0], [-k, -d]])


def force_input(count):
    return np.array([[0.0], [1.0]] * count)


def vandermonde_log_det(lam, b):
    """log|det C| for A = diag(lam), B = b: prod b_i * prod_{i<j} (lam_j - lam_i)."""
    lam = np.asarray(lam, dtype=float)
    total = np.sum(np.log(np.abs(b)))
    for i, j in itertools.combinations(range(lam.size), 2):
        total += np.log(abs(lam[j] - lam[i]))
    return total


def naive_log_det(A, b):
    n = A.shape[-1]
    C = np.hstack([np.linalg.matrix_power(A, k) @ b for k in range(n)])
    return np.log(abs(np.linalg.det(C)))


def quad_gramian(A, B, T):
    def integrand(t):
        E = scipy.linalg.expm(A * t)
        return E @ B @ B.T @ E.T

    W, _ = scipy.integrate.quad_vec(integrand, 0.0, T, epsabs=0.0, epsrel=1e-12, limit=2000)
    return W


def rel_err(X, Y):
    return np.linalg.norm(X - Y) / np.linalg.norm(Y)


# ---------------------------------------------------------------------- Kalman matrix


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
@pytest.mark.parametrize("m", [1, 2])
def test_kalman_matrix_matches_control_ctrb(n, m):
    control = require("control", "control")
    rng = np.random.default_rng(100 + 10 * n + m)
    A, B = random_system(rng, n, m)
    K = ctr.kalman_matrix(A, B)
    assert K.shape == (n, n * m)
    np.testing.assert_allclose(K, np.asarray(control.ctrb(A, B)), rtol=1e-13, atol=1e-13)


# ---------------------------------------------------------------------- Kalman log det


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_kalman_log_det_matches_control_ctrb(n):
    control = require("control", "control")
    rng = np.random.default_rng(n)
    checked = 0
    for _ in range(20):
        A, b = random_system(rng, n)
        C = np.asarray(control.ctrb(A, b))
        if np.linalg.cond(C) > 1e6:  # keep to well-conditioned systems
            continue
        expected = np.log(abs(np.linalg.det(C)))
        got = ctr.kalman_log_det(A, b)
        assert np.shape(got) == ()
        assert got == pytest.approx(expected, rel=1e-10, abs=1e-10)
        checked += 1
    assert checked >= 5


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_kalman_log_det_vandermonde(n):
    rng = np.random.default_rng(7 * n)
    lam = rng.uniform(-3.0, 3.0, n)
    b = rng.uniform(0.5, 2.0, n) * rng.choice([-1.0, 1.0], n)
    got = ctr.kalman_log_det(np.diag(lam), b[:, None])
    assert got == pytest.approx(vandermonde_log_det(lam, b), rel=1e-12, abs=1e-12)


def test_kalman_log_det_vandermonde_badly_scaled():
    """lambda over 1e-3..1e1 (alternating signs), b ~ 1e-4: Krylov columns span ~1e-4..1e3."""
    n = 8
    rng = np.random.default_rng(42)
    lam = np.logspace(-3, 1, n) * np.where(np.arange(n) % 2, 1.0, -1.0)
    b = 1e-4 * rng.uniform(0.5, 2.0, n)
    exact = vandermonde_log_det(lam, b)

    A = np.diag(lam)
    got = ctr.kalman_log_det(A, b[:, None])
    assert abs(got / exact - 1) < 1e-9

    # the same system in rotated coordinates (|det Q| = 1 leaves |det C| unchanged)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    Ar, br = Q @ A @ Q.T, Q @ b
    got_r = ctr.kalman_log_det(Ar, br[:, None])
    assert abs(got_r / exact - 1) < 1e-9

    # forming C and calling det is markedly worse here (documents why we do not)
    naive_err = abs(naive_log_det(Ar, br[:, None]) / exact - 1)
    assert abs(got_r / exact - 1) <= naive_err
    assert naive_err > 1e-10


@pytest.mark.parametrize("n", [2, 4, 8, 12])
def test_kalman_log_det_matches_scipy_hessenberg_route(n):
    """QR of b (numpy), then scipy.linalg.hessenberg: |det C| = beta^n prod h_{k+1,k}^(n-k)."""
    rng = np.random.default_rng(50 + n)
    A, b = random_system(rng, n)
    Q0, R0 = np.linalg.qr(b, mode="complete")  # Q0^T b = R0[0, 0] e1
    H = scipy.linalg.hessenberg(Q0.T @ A @ Q0)
    sub = np.abs(np.diag(H, -1))
    expected = n * np.log(abs(R0[0, 0])) + np.sum((n - np.arange(1, n)) * np.log(sub))
    assert ctr.kalman_log_det(A, b) == pytest.approx(expected, rel=1e-11, abs=1e-11)


def test_kalman_log_det_extreme_magnitudes_do_not_overflow():
    """det C(cA, d b) = c^(n(n-1)/2) d^n det C(A, b), with c, d far outside sqrt(float range)."""
    rng = np.random.default_rng(3)
    n = 5
    A, b = random_system(rng, n)
    ref = ctr.kalman_log_det(A, b)
    for c, d in [(1e150, 1e-200), (1e-150, 1e200), (3.0, 1e-300)]:
        got = ctr.kalman_log_det(c * A, d * b)
        expected = ref + n * (n - 1) / 2 * np.log(c) + n * np.log(d)
        assert np.isfinite(got)
        assert got == pytest.approx(expected, rel=1e-12)


def test_kalman_log_det_similarity():
    """C' = T C under A' = T A T^-1, b' = T b, so log|det C'| = log|det C| + log|det T|."""
    rng = np.random.default_rng(11)
    for n in [2, 4, 6]:
        A, b = random_system(rng, n)
        base = ctr.kalman_log_det(A, b)
        for T in [
            rng.normal(size=(n, n)) + 2 * np.eye(n),
            np.diag(np.logspace(-3, 3, n)),  # a change of units
        ]:
            _, logdetT = np.linalg.slogdet(T)
            A2 = T @ A @ np.linalg.inv(T)
            got = ctr.kalman_log_det(A2, T @ b)
            assert got == pytest.approx(base + logdetT, rel=1e-10, abs=1e-10)


def test_kalman_log_det_exact_zero_is_minus_inf():
    # b is an eigenvector: A b = 2 b, h21 = 0 exactly
    assert ctr.kalman_log_det(np.diag([2.0, 3.0]), [[1.0], [0.0]]) == -np.inf
    # b = 0
    assert ctr.kalman_log_det(np.eye(3), np.zeros((3, 1))) == -np.inf
    # A = 0 (n >= 2)
    assert ctr.kalman_log_det(np.zeros((3, 3)), np.ones((3, 1))) == -np.inf
    assert ctr.degree_of_controllability(np.zeros((3, 3)), np.ones((3, 1))) == 0.0
    assert ctr.degree_of_controllability(np.eye(2), np.zeros((2, 1))) == 0.0
    assert ctr.log10_degree_of_controllability(np.eye(2), np.zeros((2, 1))) == -np.inf


def test_kalman_log_det_rejects_multi_input():
    with pytest.raises(ValueError, match="single input"):
        ctr.kalman_log_det(np.eye(3), np.ones((3, 2)))
    with pytest.raises(ValueError):
        ctr.kalman_log_det(np.ones((3, 2)), np.ones((3, 1)))
    with pytest.raises(ValueError):
        ctr.kalman_log_det(np.eye(3), np.ones(3))
    with pytest.raises(ValueError):
        ctr.degree_of_controllability(np.eye(3), np.ones((3, 1)), normalize="paper")


# ---------------------------------------------------------- degree of controllability


def test_degree_of_controllability_hadamard_properties():
    rng = np.random.default_rng(5)
    for n in [2, 3, 4, 6]:
        A, b = random_system(rng, n)
        C = np.hstack([np.linalg.matrix_power(A, k) @ b for k in range(n)])
        direct = abs(np.linalg.det(C)) / np.prod(np.linalg.norm(C, axis=0))
        doc = ctr.degree_of_controllability(A, b)
        assert 0.0 <= doc <= 1.0
        assert doc == pytest.approx(direct, rel=1e-9)
        # invariant to input scaling, time scaling (any sign) and orthogonal coordinates
        Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
        for A2, b2 in [(A, 1e-6 * b), (-250.0 * A, b), (1e-3 * A, 1e4 * b), (Q @ A @ Q.T, Q @ b)]:
            assert ctr.degree_of_controllability(A2, b2) == pytest.approx(doc, rel=1e-9)
        # "none" is |det C| and the log10 variants agree
        assert ctr.degree_of_controllability(A, b, "none") == pytest.approx(
            abs(np.linalg.det(C)), rel=1e-9
        )
        assert ctr.log10_degree_of_controllability(A, b) == pytest.approx(np.log10(doc), rel=1e-12)
        assert ctr.log10_degree_of_controllability(A, b, "none") == pytest.approx(
            ctr.kalman_log_det(A, b) / np.log(10), rel=1e-12
        )


def test_degree_of_controllability_orthogonal_krylov_is_one():
    # cyclic shift: the Krylov vectors e1, e2, ... are orthonormal
    n = 5
    A = np.roll(np.eye(n), 1, axis=0)
    b = np.eye(n)[:, :1]
    assert ctr.degree_of_controllability(A, b) == pytest.approx(1.0, rel=1e-14)


def test_degree_of_controllability_no_overflow_in_log_domain():
    """A = 1e100 A0: ||A^4 b|| ~ 1e400, |det C| ~ 1e1000; the log domain is exact in c."""
    rng = np.random.default_rng(6)
    n = 5
    A0, b = random_system(rng, n)
    c = 1e100
    with np.errstate(over="ignore", invalid="ignore"):
        naive_norms = np.prod([np.linalg.norm(np.linalg.matrix_power(c * A0, k) @ b) for k in range(n)])
    assert not np.isfinite(naive_norms)  # what the log-domain accumulation avoids
    doc = ctr.degree_of_controllability(c * A0, b)
    assert np.isfinite(doc) and 0 < doc <= 1
    assert doc == pytest.approx(ctr.degree_of_controllability(A0, b), rel=1e-10)
    raw = ctr.log10_degree_of_controllability(c * A0, b, "none")
    expected = ctr.log10_degree_of_controllability(A0, b, "none") + n * (n - 1) / 2 * 100
    assert raw == pytest.approx(expected, rel=1e-13)
    assert ctr.degree_of_controllability(c * A0, b, "none") == np.inf  # documented overflow


# -------------------------------------------------------- uncontrollable oscillators


K, D, K3 = 4.0, 0.1, 9.0


def twin_oscillators(detune=0.0):
    """Two identical oscillators (the second detuned by `detune`) and a distinct third."""
    A = scipy.linalg.block_diag(oscillator(K, D), oscillator(K * (1 + detune), D), oscillator(K3, D))
    return A, force_input(3)


def test_identical_oscillators_are_uncontrollable():
    A, b = twin_oscillators()
    assert ctr.degree_of_controllability(A, b) <= 1e-14
    assert ctr.log10_degree_of_controllability(A, b) <= -14

    res = ctr.pbh(A, b)
    scale = np.linalg.norm(np.hstack([A, b]), 2)
    lam_twin = complex(-D / 2, np.sqrt(K - D**2 / 4))  # analytic, repeated eigenvalue
    lam_third = complex(-D / 2, np.sqrt(K3 - D**2 / 4))
    twin = np.isclose(np.abs(res.eigenvalues.imag), lam_twin.imag, rtol=1e-9)
    third = np.isclose(np.abs(res.eigenvalues.imag), lam_third.imag, rtol=1e-9)
    assert twin.sum() == 4 and third.sum() == 2
    assert np.all(res.sigma_min[twin] <= 1e-12 * scale)
    assert np.all(res.sigma_min[third] >= 1e-2)
    # least controllable names the repeated mode
    assert twin[res.least_controllable]
    ev = res.least_controllable_eigenvalue
    assert min(abs(ev - lam_twin), abs(ev - np.conj(lam_twin))) < 1e-9
    assert res.least_sigma_min == res.sigma_min[res.least_controllable]


def test_detuned_oscillators_become_controllable():
    A, b = twin_oscillators(detune=0.05)
    doc = ctr.degree_of_controllability(A, b)
    assert doc > 1e-7
    assert np.isfinite(ctr.kalman_log_det(A, b))
    res = ctr.pbh(A, b)
    assert np.all(res.sigma_min > 1e-3)
    assert np.all(res.left_projection > 1e-2)  # distinct eigenvalues: meaningful
    # the measure falls smoothly to 0 as the detuning vanishes (paper Fig. 9 behaviour)
    detunes = [1e-1, 1e-2, 1e-3, 1e-4]
    docs = [ctr.degree_of_controllability(*twin_oscillators(d)) for d in detunes]
    assert all(x > y for x, y in zip(docs, docs[1:]))
    # near the coincidence det C is proportional to the frequency split, so DoC ~ detune^2
    ratios = [docs[i] / docs[i + 1] for i in range(1, len(docs) - 1)]
    assert all(r == pytest.approx(100.0, rel=0.05) for r in ratios)


# ---------------------------------------------------------------------------- PBH


def test_pbh_simple_uncontrollable_mode():
    """A decoupled subsystem the input does not reach: PBH and |w^H B| both vanish there."""
    A1 = oscillator(2.0, 0.3)
    A2 = np.array([[-0.5, 1.0], [0.0, 1.5]])  # distinct real eigenvalues -0.5, 1.5
    A = scipy.linalg.block_diag(A1, A2)
    B = np.array([[0.0], [1.0], [0.0], [0.0]])
    res = ctr.pbh(A, B)
    unreached = np.isclose(res.eigenvalues, -0.5) | np.isclose(res.eigenvalues, 1.5)
    assert unreached.sum() == 2
    assert np.all(res.sigma_min[unreached] < 1e-14)
    assert np.all(res.left_projection[unreached] < 1e-14)
    assert np.all(res.sigma_min[~unreached] > 1e-2)
    assert np.all(res.left_projection[~unreached] > 1e-2)
    assert unreached[res.least_controllable]


@pytest.mark.parametrize("m", [1, 2])
def test_pbh_matches_independent_routes(m):
    rng = np.random.default_rng(20 + m)
    n = 5
    A, B = random_system(rng, n, m)
    res = ctr.pbh(A, B)
    # eigenvalues from numpy
    np.testing.assert_allclose(np.sort_complex(res.eigenvalues), np.sort_complex(np.linalg.eigvals(A)), atol=1e-12)
    # sigma_min one eigenvalue at a time with scipy.linalg.svdvals
    for lam, s in zip(res.eigenvalues, res.sigma_min):
        expected = scipy.linalg.svdvals(np.hstack([A - lam * np.eye(n), B]))[-1]
        assert s == pytest.approx(expected, rel=1e-10, abs=1e-14)
    # left eigenvectors as the rows of V^-1 (V from numpy's right eigenvectors)
    lam_r, V = np.linalg.eig(A)
    Wl = np.linalg.inv(V)
    for lam, p in zip(res.eigenvalues, res.left_projection):
        i = np.argmin(abs(lam_r - lam))
        w = Wl[i] / np.linalg.norm(Wl[i])  # row: w^H
        assert p == pytest.approx(np.linalg.norm(w @ B), rel=1e-9)
    assert res.least_controllable == np.argmin(res.sigma_min)
    assert res.eigenvalues.dtype.kind == "c"


# ---------------------------------------------------------------------------- Gramian


def test_gramian_double_integrator_analytic():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    for T in [0.0, 0.5, 3.0, 40.0]:
        W = ctr.finite_horizon_gramian(A, B, T)
        expected = np.array([[T**3 / 3, T**2 / 2], [T**2 / 2, T]])
        np.testing.assert_allclose(W, expected, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("shift, T", [(-1.6, 2.0), (-1.6, 12.0), (0.3, 3.0), (0.3, 8.0)])
def test_gramian_matches_quadrature(shift, T):
    """Stable (shift < 0) and unstable (shift > 0) A, short and long horizons."""
    rng = np.random.default_rng(31)
    n = 4
    A, B = random_system(rng, n, 1, shift=shift)
    eig = np.linalg.eigvals(A).real
    assert (eig.max() < 0) if shift < 0 else (eig.max() > 0)
    W = ctr.finite_horizon_gramian(A, B, T)
    np.testing.assert_allclose(W, W.T, rtol=0, atol=0)
    assert rel_err(W, quad_gramian(A, B, T)) < 1e-9


def test_gramian_marginal_matches_quadrature():
    # rigid-body pitch + undamped boom mode + a damped one, two inputs
    A = scipy.linalg.block_diag(np.array([[0.0, 1.0], [0.0, 0.0]]), oscillator(0.12, 0.0), oscillator(2.0, 0.5))
    rng = np.random.default_rng(8)
    B = rng.normal(size=(6, 2))
    T = 25.0
    W = ctr.finite_horizon_gramian(A, B, T)
    assert rel_err(W, quad_gramian(A, B, T)) < 1e-9


def test_gramian_long_horizon_matches_lyapunov():
    """Stable A with a fast mode: long T reaches the Lyapunov solution (no overflow)."""
    rng = np.random.default_rng(9)
    n = 5
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = Q @ (np.diag([-0.4, -1.0, -3.0, -20.0, -50.0]) + np.triu(rng.normal(size=(n, n)), 1)) @ Q.T
    B = rng.normal(size=(n, 1))
    W_inf = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    W = ctr.finite_horizon_gramian(A, B, 200.0)  # e^{-0.8 * 200} ~ 1e-70
    assert np.all(np.isfinite(W))
    assert rel_err(W, W_inf) < 1e-10


def test_gramian_matches_control_gram():
    control = require("control", "control")
    require("slycot", "test")  # control.gram needs it
    rng = np.random.default_rng(12)
    n = 4
    A, B = random_system(rng, n, 1, shift=-1.5)
    sys = control.ss(A, B, np.eye(n), np.zeros((n, 1)))
    W_ref = np.asarray(control.gram(sys, "c"))
    W = ctr.finite_horizon_gramian(A, B, 80.0)
    assert rel_err(W, W_ref) < 1e-10


def test_gramian_measures_match_direct_formulas():
    rng = np.random.default_rng(13)
    n = 4
    A, B = random_system(rng, n, 1, shift=0.1)
    T = 6.0
    gm = ctr.gramian_measures(A, B, T)
    W = quad_gramian(A, B, T)  # independent Gramian
    np.testing.assert_allclose(gm.gramian, W, rtol=1e-8, atol=1e-12 * np.linalg.norm(W))
    assert gm.lambda_min == pytest.approx(scipy.linalg.eigh(W, eigvals_only=True)[0], rel=1e-6)
    assert gm.n_over_trace_inv == pytest.approx(n / np.trace(np.linalg.inv(W)), rel=1e-6)
    assert gm.det_root == pytest.approx(np.linalg.det(W) ** (1 / n), rel=1e-7)
    assert gm.horizon == T
    assert set(gm.as_dict()) == {"lambda_min", "n_over_trace_inv", "det_root"}
    # ordering of the means: min <= harmonic <= geometric
    assert gm.lambda_min <= gm.n_over_trace_inv <= gm.det_root


def test_gramian_measures_uncontrollable_are_zero():
    A, b = twin_oscillators()
    gm = ctr.gramian_measures(A, b, 30.0)
    scale = np.linalg.norm(gm.gramian, 2)
    assert abs(gm.lambda_min) < 1e-12 * scale
    # the other two are 0 by convention when W is numerically singular, or tiny
    assert gm.n_over_trace_inv < 1e-10 * scale
    assert gm.det_root < 1e-2 * scale ** 1.0
    A2, b2 = twin_oscillators(detune=0.2)
    gm2 = ctr.gramian_measures(A2, b2, 30.0)
    assert gm2.lambda_min > 1e-8 and gm2.n_over_trace_inv > 1e-8 and gm2.det_root > 1e-4


def test_gramian_rejects_bad_horizon():
    with pytest.raises(ValueError):
        ctr.finite_horizon_gramian(np.eye(2), np.ones((2, 1)), -1.0)
    with pytest.raises(ValueError):
        ctr.finite_horizon_gramian(np.eye(2), np.ones((2, 1)), np.inf)


# -------------------------------------------------------------------- default horizon


def test_default_horizon():
    w = 2.0
    osc = oscillator(w**2, 0.2)
    assert ctr.default_horizon(osc) == pytest.approx(3 * 2 * np.pi / w, rel=1e-12)
    assert ctr.default_horizon(osc, periods=5) == pytest.approx(5 * 2 * np.pi / w, rel=1e-12)
    # rigid-body (double zero, a Jordan block) modes are ignored; the slowest oscillation wins
    rigid = np.array([[0.0, 1.0], [0.0, 0.0]])
    A = scipy.linalg.block_diag(rigid, oscillator(9.0, 0.1), osc)
    assert ctr.default_horizon(A) == pytest.approx(3 * 2 * np.pi / w, rel=1e-12)
    # only real modes: use the slowest nonzero |lambda| (time constant)
    assert ctr.default_horizon(np.diag([0.0, -0.5, -4.0])) == pytest.approx(3 * 2 * np.pi / 0.5)
    # an unstable mode caps the horizon at ln(max_growth) / sigma
    A_u = scipy.linalg.block_diag(osc, np.array([[1.0]]))
    assert ctr.default_horizon(A_u) == pytest.approx(np.log(1e3) / 1.0)
    assert ctr.default_horizon(A_u, max_growth=None) == pytest.approx(3 * 2 * np.pi / w)
    # nilpotent A: fallback
    assert ctr.default_horizon(rigid) == 1.0
    assert ctr.default_horizon(rigid, fallback=7.0) == 7.0
    # batched
    stack = np.stack([oscillator(1.0, 0.1), oscillator(4.0, 0.1), oscillator(16.0, 0.1)])
    np.testing.assert_allclose(ctr.default_horizon(stack), [ctr.default_horizon(a) for a in stack])


# ---------------------------------------------------------------------------- batches


def test_batched_inputs_match_loop():
    rng = np.random.default_rng(77)
    P, n = 6, 5
    A = rng.normal(size=(P, n, n)) / np.sqrt(n)
    B = rng.normal(size=(P, n, 1))
    T = np.linspace(1.0, 6.0, P)

    K = ctr.kalman_matrix(A, B)
    ld = ctr.kalman_log_det(A, B)
    doc = ctr.degree_of_controllability(A, B)
    l10 = ctr.log10_degree_of_controllability(A, B, "none")
    res = ctr.pbh(A, B)
    W = ctr.finite_horizon_gramian(A, B, T)
    gm = ctr.gramian_measures(A, B, T)
    dh = ctr.default_horizon(A)
    assert K.shape == (P, n, n) and ld.shape == doc.shape == l10.shape == (P,)
    assert res.eigenvalues.shape == res.sigma_min.shape == res.left_projection.shape == (P, n)
    assert res.least_controllable.shape == res.least_controllable_eigenvalue.shape == (P,)
    assert W.shape == (P, n, n) and gm.lambda_min.shape == dh.shape == (P,)

    for i in range(P):
        np.testing.assert_allclose(K[i], ctr.kalman_matrix(A[i], B[i]), rtol=1e-14)
        assert ld[i] == pytest.approx(ctr.kalman_log_det(A[i], B[i]), rel=1e-13)
        assert doc[i] == pytest.approx(ctr.degree_of_controllability(A[i], B[i]), rel=1e-12)
        assert l10[i] == pytest.approx(ctr.log10_degree_of_controllability(A[i], B[i], "none"), rel=1e-12)
        r = ctr.pbh(A[i], B[i])
        np.testing.assert_allclose(res.eigenvalues[i], r.eigenvalues, rtol=1e-12)
        np.testing.assert_allclose(res.sigma_min[i], r.sigma_min, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(res.left_projection[i], r.left_projection, rtol=1e-10)
        assert res.least_controllable[i] == r.least_controllable
        # the Gramian's doubling count is shared over the batch, so allow rounding-level drift
        Wi = ctr.finite_horizon_gramian(A[i], B[i], T[i])
        assert rel_err(W[i], Wi) < 1e-12
        g = ctr.gramian_measures(A[i], B[i], T[i])
        assert gm.det_root[i] == pytest.approx(g.det_root, rel=1e-10)
        assert gm.n_over_trace_inv[i] == pytest.approx(g.n_over_trace_inv, rel=1e-9)
        assert gm.lambda_min[i] == pytest.approx(g.lambda_min, rel=1e-8, abs=1e-14 * np.linalg.norm(Wi))
        assert dh[i] == pytest.approx(ctr.default_horizon(A[i]), rel=1e-12)


def test_batch_broadcasting():
    rng = np.random.default_rng(78)
    n, P = 4, 3
    A = rng.normal(size=(n, n))
    B = rng.normal(size=(P, n, 1))
    ld = ctr.kalman_log_det(A, B)  # one A, many inputs
    assert ld.shape == (P,)
    for i in range(P):
        assert ld[i] == pytest.approx(ctr.kalman_log_det(A, B[i]), rel=1e-13)
    # 2-D batch grid and horizon broadcast over it
    A2 = rng.normal(size=(2, P, n, n)) - 2 * np.eye(n)
    W = ctr.finite_horizon_gramian(A2, B, np.array([1.0, 2.0, 4.0]))
    assert W.shape == (2, P, n, n)
    assert rel_err(W[1, 2], ctr.finite_horizon_gramian(A2[1, 2], B[2], 4.0)) < 1e-12
    res = ctr.pbh(A2, B)
    assert res.sigma_min.shape == (2, P, n)
    assert res.least_controllable_eigenvalue.shape == (2, P)


# ------------------------------------------------- several inputs (the spatial model's wheels)


def unit_krylov_measure(A, B):
    """sqrt(det(C_hat C_hat^T / m)) from python-control's ctrb, columns scaled to unit length."""
    control = require("control", "control")
    C = np.asarray(control.ctrb(A, B))
    C_hat = C / np.linalg.norm(C, axis=0)
    return np.sqrt(np.linalg.det(C_hat @ C_hat.T / B.shape[1]))


@pytest.mark.parametrize("n, m", [(2, 2), (4, 3), (6, 3), (5, 2)])
def test_multi_input_doc_matches_ctrb_route(n, m):
    rng = np.random.default_rng(100 + n * m)
    A, B = random_system(rng, n, m)
    assert ctr.degree_of_controllability(A, B) == pytest.approx(unit_krylov_measure(A, B), rel=1e-9)
    # batched and broadcast like the single-input measure
    stack = np.stack([A, 2.0 * A])
    values = ctr.degree_of_controllability(stack, B)
    assert values.shape == (2,)
    assert values[1] == pytest.approx(unit_krylov_measure(2.0 * A, B), rel=1e-9)


def test_multi_input_doc_reduces_to_single_input_and_is_bounded():
    rng = np.random.default_rng(5)
    A, b = random_system(rng, 5, 1)
    # the m-input formula with m = 1 is |det C_hat|, the single-input Hadamard measure
    assert float(ctr.degree_of_controllability(A, b)) == pytest.approx(unit_krylov_measure(A, b), rel=1e-9)
    A, B = random_system(rng, 6, 3)
    value = float(ctr.degree_of_controllability(A, B))
    assert 0.0 < value <= 1.0
    # invariant to scaling each input and to time scaling
    assert float(ctr.degree_of_controllability(3.0 * A, B * [1.0, 1e-3, 50.0])) == pytest.approx(value, rel=1e-9)


def test_multi_input_doc_analytic_cases():
    # A = J (rotation generator), B = I: unit Krylov vectors e1, e2, J e1, J e2 give C C^T = 2 I
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    assert float(ctr.degree_of_controllability(3.0 * J, np.eye(2))) == pytest.approx(1.0, rel=1e-14)
    # two wheels with the same column on two identical oscillators: still uncontrollable
    A = scipy.linalg.block_diag(oscillator(4.0), oscillator(4.0))
    same = np.hstack([force_input(2), 2.0 * force_input(2)])
    assert float(ctr.degree_of_controllability(A, same)) < 1e-12
    assert int(ctr.controllable_dimension(A, same)) == 2
    with pytest.raises(ValueError, match="normalize='none'.*single input"):
        ctr.degree_of_controllability(A, same, normalize="none")


@pytest.mark.parametrize("n, m, hidden", [(4, 1, 0), (6, 3, 0), (6, 2, 2), (8, 3, 3), (5, 1, 2)])
def test_controllable_dimension_matches_ctrb_rank(n, m, hidden):
    """Systems with a known uncontrollable part (block triangular, then a random similarity)."""
    control = require("control", "control")
    rng = np.random.default_rng(n * 10 + m + hidden)
    r = n - hidden
    A_c, B_c = random_system(rng, r, m)
    A = np.zeros((n, n))
    A[:r, :r] = A_c
    A[:r, r:] = rng.normal(size=(r, hidden))
    A[r:, r:] = rng.normal(size=(hidden, hidden))
    B = np.vstack([B_c, np.zeros((hidden, m))])
    T = rng.normal(size=(n, n)) + 3.0 * np.eye(n)
    A, B = T @ A @ np.linalg.inv(T), T @ B
    assert int(ctr.controllable_dimension(A, B)) == r
    assert np.linalg.matrix_rank(np.asarray(control.ctrb(A, B))) == r
    assert ctr.controllable_dimension(np.stack([A, A]), B).tolist() == [r, r]


def test_multi_input_gramian_matches_control_gram():
    control = require("control", "control")
    require("slycot", "test")
    rng = np.random.default_rng(21)
    n, m = 6, 3
    A, B = random_system(rng, n, m, shift=-1.5)
    W_ref = np.asarray(control.gram(control.ss(A, B, np.eye(n), np.zeros((n, m))), "c"))
    assert rel_err(ctr.finite_horizon_gramian(A, B, 80.0), W_ref) < 1e-10
    # the three inputs together: W = sum of the single-input Gramians
    single = sum(ctr.finite_horizon_gramian(A, B[:, [j]], 80.0) for j in range(m))
    assert rel_err(ctr.finite_horizon_gramian(A, B, 80.0), single) < 1e-12
