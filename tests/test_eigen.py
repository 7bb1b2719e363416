"""The generated batched eigen-solver against an independent LAPACK route (``scipy.linalg.eigvals``).

Tolerances (docs/theory/eigensolver.md):

* a backward-stable eigenvalue of A is exact for some A + E with ||E|| <= p(n) eps ||B||
  (B the balanced matrix), so it is within p(n) eps ||B|| kappa_i of the true one, kappa_i
  the eigenvalue's condition number (1 / |y^H x| for unit left/right eigenvectors of B);
  two such solvers agree to twice that. The bound here takes p(n) = 4n, with kappa_i from
  ``scipy.linalg.eig`` of the balanced matrix (``scipy.linalg.matrix_balance``);
* well-conditioned draws (every kappa_i <= 1e3) must agree to 1e-12 of the spectral radius;
* a defective eigenvalue of a k x k Jordan block moves by ~(eps ||A||)^(1/k) under round-off:
  the solver either flags it (LAPACK's answer is returned) or agrees to 10 (eps)^(1/k) ||A||.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from conftest import REPO_GENERATED, ROOT, random_config

import flexaero_sym as fx
from flexaero_sym.model import eigen as es
from flexaero_sym.model.generation import NO_GENERATE_VARIABLE
from flexaero_sym.model.models import shipped_models_dir

EPS = np.finfo(float).eps
SHIPPED_SIZES = (4, 6, 8, 10, 14, 18, 22, 30)


def reference(A):
    """Sorted eigenvalues by scipy's LAPACK route, one matrix at a time."""
    return np.sort(np.array([sla.eigvals(a) for a in A.reshape((-1,) + A.shape[-2:])]), axis=-1)


def perturbation_bound(a):
    """Per-eigenvalue bound 4 n eps ||B||_F kappa_i on the distance between two backward-stable
    solvers' answers, kappa_i from the balanced matrix B; with the eigenvalues (unsorted)."""
    b, _ = sla.matrix_balance(a, permute=False)
    w, vl, vr = sla.eig(b, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(np.sum(vl.conj() * vr, axis=0))
    return w, 2 * 4 * a.shape[0] * EPS * np.linalg.norm(b) * kappa


def match(ours, theirs):
    """``theirs`` reordered to the nearest of ``ours`` (greedy; eigenvalues of one matrix)."""
    left, out = list(range(len(theirs))), []
    for value in ours:
        j = min(left, key=lambda k: abs(theirs[k] - value))
        left.remove(j)
        out.append(j)
    return np.array(out)


def test_every_shipped_size_is_installed_and_in_sync():
    # byte for byte: the repository's generator renders what is committed, and the wheel ships it
    import sys

    sys.path.insert(0, str(ROOT))
    try:
        from derive import eigen
    finally:
        sys.path.remove(str(ROOT))
    assert tuple(eigen.SHIPPED_SIZES) == SHIPPED_SIZES
    assert eigen.differences(REPO_GENERATED / "eigensolvers") == []
    for n in SHIPPED_SIZES:
        for suffix in (".c", ".h", ".json"):
            name = f"eigen_n{n}{suffix}"
            assert (shipped_models_dir() / "eigensolvers" / name).read_bytes() == \
                (REPO_GENERATED / "eigensolvers" / name).read_bytes()
        manifest = json.loads((REPO_GENERATED / "eigensolvers" / f"eigen_n{n}.json").read_text())
        assert manifest["flags"] == es.FLAGS and manifest["n"] == n
        assert set(manifest["provenance"]) == {"generator_version", "input_hash"}


@pytest.mark.parametrize("n", SHIPPED_SIZES)
def test_random_matrices_agree_with_scipy(n):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((60, n, n))
    eig, flags = es.generated_eigvals(A)
    assert (flags != 0).sum() <= 3  # random matrices rarely need LAPACK
    ref = reference(A)
    radius = np.abs(ref).max(axis=-1)
    for k in np.flatnonzero(flags == 0):
        w, bound = perturbation_bound(A[k])
        order = match(eig[k], w)
        assert np.all(np.abs(eig[k] - w[order]) <= bound[order] + 4 * EPS * radius[k])
        if bound.max() <= 1e3 * 8 * n * EPS * np.linalg.norm(A[k]):  # well-conditioned draw
            assert np.abs(eig[k] - ref[k]).max() <= 1e-12 * radius[k]  # sorted, entry by entry
    # with the fallback every point is answered and agrees
    full, n_fallback = es.batched_eigvals(A, backend="c")
    assert n_fallback == (flags != 0).sum()
    np.testing.assert_allclose(full, ref, rtol=0, atol=1e-12 * radius.max())


def sorted_agreement(A, rtol):
    """batched_eigvals (C) against scipy, sorted, relative to each matrix's spectral radius."""
    eig, n_fallback = es.batched_eigvals(A, backend="c")
    ref = reference(A)
    radius = np.abs(ref).max(axis=-1, keepdims=True)
    assert np.all(np.abs(eig - ref) <= rtol * radius)
    return n_fallback


def orthogonal(rng, n):
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return q


def real_block_diagonal(values):
    """A real block-diagonal matrix with eigenvalues ``values`` (complex ones as 2 x 2 rotations)."""
    blocks = []
    for v in values:
        blocks.append(np.array([[v.real, v.imag], [-v.imag, v.real]]) if np.iscomplex(v) else np.array([[v.real]]))
    return sla.block_diag(*blocks)


@pytest.mark.parametrize("spectrum", [
    [1, 1, 2, 2, 3 + 1j, -4],                   # repeated (semisimple)
    [1, 1 + 1e-8, 1 + 2e-8, 5 + 2j, -3],        # clustered
    [0, 0, -1 + 3j, 2, 0.5],                    # zero eigenvalues, semisimple
    [1 + 2j, 1 + 2j, 1 + 2j, -2],               # a repeated complex pair
])
def test_repeated_clustered_and_zero_eigenvalues_of_normal_matrices(spectrum):
    rng = np.random.default_rng(len(spectrum))
    D = real_block_diagonal(np.array(spectrum, dtype=complex))
    A = np.stack([(q := orthogonal(rng, D.shape[0])) @ D @ q.T for _ in range(20)])
    # normal matrices: every eigenvalue has kappa = 1, repeated or not
    sorted_agreement(A, 1e-12)


def free_hub(rng, n_q):
    """A = [[0, I], [K, D]] with the hub's columns of K and D zero: the free hub's double zero
    (a 2 x 2 Jordan block)."""
    K, D = rng.standard_normal((n_q, n_q)), 0.1 * rng.standard_normal((n_q, n_q))
    K[:, 0] = D[:, 0] = 0.0
    return np.block([[np.zeros((n_q, n_q)), np.eye(n_q)], [K, D]])


@pytest.mark.parametrize("n_q", [2, 3, 5])
def test_free_hub_double_zero(n_q):
    rng = np.random.default_rng(n_q)
    A = np.stack([free_hub(rng, n_q) for _ in range(20)])
    eig, flags = es.generated_eigvals(A)
    # the Jordan block's eigenvalues are ~sqrt(eps) uncertain: the solver flags every point
    assert np.all(flags & es.FLAGS["CONDITIONING"])
    full, n_fallback = es.batched_eigvals(A, backend="c")
    assert n_fallback == len(A)
    ref = reference(A)
    radius = np.abs(ref).max(axis=-1, keepdims=True)
    assert np.all(np.abs(full - ref) <= 10 * np.sqrt(EPS) * radius)
    assert np.all(np.sort(np.abs(full), axis=-1)[:, :2] <= 10 * np.sqrt(EPS) * radius)


@pytest.mark.parametrize("k", [2, 3, 4])
def test_defective_jordan_blocks(k):
    rng = np.random.default_rng(k)
    J = np.diag(np.full(k, 2.0)) + np.diag(np.ones(k - 1), 1)
    others = [-1 + 1j, 5.0, -3.0] + [0.5] * (k % 2)  # an even size: a shipped solver
    D = sla.block_diag(J, real_block_diagonal(np.array(others)))
    A = np.stack([(q := orthogonal(rng, D.shape[0])) @ D @ q.T for _ in range(20)])
    eig, flags = es.generated_eigvals(A)
    tol = 10 * EPS ** (1.0 / k) * np.linalg.norm(D)
    ref = reference(A)
    for a, ours, theirs, flag in zip(A, eig, ref, flags):
        if flag:
            continue
        order = match(ours, theirs)
        assert np.abs(ours - theirs[order]).max() <= tol
    assert np.all(flags & es.FLAGS["CONDITIONING"])  # the cluster estimate sees every one
    sorted_agreement_defective = np.abs(es.batched_eigvals(A, "c")[0] - ref).max()
    assert sorted_agreement_defective <= tol


@pytest.mark.parametrize("scale", [1e150, 1e-150, 2.0 ** 300, 2.0 ** -300])
def test_huge_and_tiny_scales(scale):
    rng = np.random.default_rng(7)
    A = rng.standard_normal((30, 6, 6))
    eig, flags = es.generated_eigvals(A * scale)
    base, base_flags = es.generated_eigvals(A)
    np.testing.assert_array_equal(flags, base_flags)
    ok = flags == 0
    # against scipy on the unscaled matrices, scaled (scipy 1.17's eigvals itself is wrong at
    # these scales: it returns ~1e-12 x the eigenvalues at 1e150, numpy's dgeev does not)
    ref = reference(A) * scale
    radius = np.abs(ref).max(axis=-1, keepdims=True)
    assert np.all(np.abs(eig - ref)[ok] <= 1e-12 * radius[ok])
    if np.log2(scale).is_integer():  # a power of two: the prescaling makes the answer exactly scaled
        np.testing.assert_array_equal(eig[ok], base[ok] * scale)


def companion(coefficients):
    n = len(coefficients)
    C = np.zeros((n, n))
    C[0, :] = -np.asarray(coefficients)
    C[1:, :-1] = np.eye(n - 1)
    return C


@pytest.mark.filterwarnings("ignore:invalid value encountered in cast:RuntimeWarning")  # matrix_balance
@pytest.mark.parametrize("n", [6, 10])
def test_badly_balanced_companion_matrices(n):
    rng = np.random.default_rng(n)
    answered = 0
    for _ in range(10):
        roots = -np.logspace(-1, 1, n) * rng.uniform(0.8, 1.25, n)
        S = np.diag(2.0 ** np.linspace(-40, 40, n))  # a similarity that unbalances by 2^80
        A = S @ companion(np.poly(roots)[1:]) @ np.diag(1 / np.diag(S))
        assert np.abs(A).max() / np.abs(A[A != 0]).min() > 1e8
        eig, flags = es.generated_eigvals(A[None])
        w, bound = perturbation_bound(A)
        if flags[0]:
            continue
        answered += 1
        order = match(eig[0], w)
        assert np.all(np.abs(eig[0] - w[order]) <= bound[order] + 4 * EPS * np.abs(w).max())
        np.testing.assert_allclose(np.sort(eig[0].real), np.sort(roots), rtol=1e-6)  # kappa <= 1e6 here
    assert answered >= 8  # balanced, these are routine (unbalanced, the bound would be ~2^80 wider)


def test_nan_and_inf_are_flagged_never_a_hang():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 8, 8))
    A[1, 2, 3] = np.nan
    A[3, 0, 0] = np.inf
    A[4, 7, 1] = -np.inf
    eig, flags = es.generated_eigvals(A)
    assert flags.tolist() == [0, es.FLAGS["NOT_FINITE"], 0, es.FLAGS["NOT_FINITE"], es.FLAGS["NOT_FINITE"], 0]
    assert np.isnan(eig[[1, 3, 4]]).all() and np.isfinite(eig[[0, 2, 5]]).all()
    full, n_fallback = es.batched_eigvals(A, backend="c")
    assert n_fallback == 3
    assert np.isnan(full[[1, 3, 4]]).all()  # LAPACK cannot answer either: NaN, not an exception
    good = [0, 2, 5]
    np.testing.assert_allclose(full[good], reference(A[good]), rtol=0, atol=1e-12 * np.abs(full[good]).max())
    # overflow inside the solver: finite entries whose eigenvalues are near the largest double
    huge = np.diag([1.7e308, -1.7e308, 1.0, 2.0])[None] + 1e300 * np.ones((1, 4, 4))
    eig, flags = es.generated_eigvals(huge)
    assert flags[0] or np.isfinite(eig).all()


def test_backends_shapes_and_errors():
    rng = np.random.default_rng(5)
    A = rng.standard_normal((2, 3, 4, 4))
    eig, n_fallback = es.batched_eigvals(A, backend="c")
    assert eig.shape == (2, 3, 4) and eig.dtype == np.complex128
    lapack, zero = es.batched_eigvals(A, backend="numpy")
    assert zero == 0
    np.testing.assert_allclose(eig, lapack, rtol=0, atol=1e-12 * np.abs(lapack).max())
    single, _ = es.batched_eigvals(A[0, 0], backend="c")
    np.testing.assert_array_equal(single, eig[0, 0])
    with pytest.raises(fx.InvalidInputError, match="A must be"):
        es.batched_eigvals(np.ones((3, 4)))
    with pytest.raises(fx.InvalidInputError, match="A must be real"):
        es.batched_eigvals(np.ones((2, 2), dtype=complex))
    with pytest.raises(fx.InvalidInputError, match="backend"):
        es.batched_eigvals(A, backend="fortran")


@pytest.mark.parametrize("backend", es.EIGEN_BACKENDS)
def test_eigenvalues_written_into_a_given_array(backend):
    """``out``: the same answer, written where it is asked for (the flagged points included)."""
    rng = np.random.default_rng(8)
    A = rng.standard_normal((7, 6, 6))
    A[3] = np.nan  # flagged: answered by LAPACK (NaN) into out as well
    expected, n_expected = es.batched_eigvals(A, backend)
    rows = np.full((9, 6), 99.0 + 0j)  # a larger array: its rows 1..7 are the target
    eig, n_fallback = es.batched_eigvals(A, backend, out=rows[1:8])
    assert eig.base is rows and n_fallback == n_expected
    np.testing.assert_array_equal(rows[1:8], expected)
    assert (rows[[0, 8]] == 99.0).all()  # nothing outside the rows asked for
    finite = ~np.isnan(A).any(axis=(1, 2))
    lapack = reference(A[finite])
    np.testing.assert_allclose(expected[finite], lapack, rtol=0, atol=1e-12 * np.abs(lapack).max())
    assert np.isnan(expected[~finite]).all()
    for bad in (np.empty((7, 6)), np.empty((7, 5), complex), np.empty((6, 7), complex).T, [[0j] * 6] * 7):
        with pytest.raises(fx.InvalidInputError, match="out must be"):
            es.batched_eigvals(A, backend, out=bad)


def test_a_size_not_shipped_is_generated_on_first_use(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv(NO_GENERATE_VARIABLE, raising=False)
    A = np.random.default_rng(9).standard_normal((20, 5, 5))
    eig, n_fallback = es.batched_eigvals(A, backend="c")
    assert (tmp_path / "flexaero-sym" / "eigensolvers" / "eigen_n5.c").is_file()
    assert "generating it" in capsys.readouterr().err
    assert n_fallback <= 1
    np.testing.assert_allclose(eig, reference(A), rtol=0, atol=1e-12 * np.abs(eig).max())


def test_without_generation_a_missing_size_falls_back_to_lapack(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv(NO_GENERATE_VARIABLE, "1")
    A = np.random.default_rng(11).standard_normal((7, 7, 7))
    assert es.generated_eigvals(A) is None and not es.solver_available(7)
    eig, n_fallback = es.batched_eigvals(A, backend="c")
    assert n_fallback == 7
    np.testing.assert_allclose(eig, reference(A), rtol=0, atol=1e-12 * np.abs(eig).max())


@pytest.mark.parametrize("n_booms", [1, 2, 4])
def test_sweep_of_random_craft_equals_lapack(n_booms):
    rng = np.random.default_rng(100 + n_booms)
    cfg = random_config(rng, n_booms)
    grid = {"body.area": np.geomspace(0.2, 50.0, 40), "atmosphere.density": np.geomspace(1e-9, 1e-6, 5)}
    ds = fx.sweep(cfg, grid, backend="c", measures=("stability",), progress=False, chunk_size=64)
    assert ds.attrs["eigen_solver"].startswith("generated") and ds.attrs["n_eigen_fallback"] >= 0
    model = fx.model_for(cfg, backend="c")
    area, density = np.meshgrid(*grid.values(), indexing="ij")
    A = model.linearize(cfg.with_values({"body.area": area.ravel(), "atmosphere.density": density.ravel()})).A
    ref = reference(A).reshape(ds.eigenvalues.shape)
    eig = ds.eigenvalues.values
    radius = np.abs(ref).max(axis=-1, keepdims=True)
    assert np.all(np.abs(eig - ref) <= 1e-10 * np.maximum(np.abs(ref), 1e-6 * radius))
    assert ds.attrs["n_eigen_fallback"] == int((es.generated_eigvals(A)[1] != 0).sum())
    lapack = fx.sweep(cfg, grid, backend="numpy", measures=("stability",), progress=False)
    assert lapack.attrs["eigen_solver"] == "LAPACK" and lapack.attrs["n_eigen_fallback"] == 0
    # the NumPy backend's kernels and LAPACK: the same answer to round-off
    assert np.all(np.abs(ds.max_real_eigenvalue.values - lapack.max_real_eigenvalue.values) <= 1e-10 * radius[..., 0])


def test_sweep_threads_share_the_solver():
    cfg = fx.load_config("paper_2boom")
    grid = {"body.area": np.geomspace(0.1, 300.0, 400)}
    one = fx.sweep(cfg, grid, backend="c", measures=("stability",), progress=False, chunk_size=50, workers=1)
    two = fx.sweep(cfg, grid, backend="c", measures=("stability",), progress=False, chunk_size=50, workers=2)
    np.testing.assert_array_equal(one.eigenvalues, two.eigenvalues)
    assert one.attrs["n_eigen_fallback"] == two.attrs["n_eigen_fallback"]


def test_points_solved_in_pairs_and_alone_agree():
    # The solver takes two or four points at a time (one SIMD vector), each lane in its own
    # QR window; where fewer are left, the last point fills the group. Whatever its partners,
    # a point's answer agrees with scipy, and is bit for bit the one it gets solved on its own
    # (so a sweep's results do not depend on its chunks).
    rng = np.random.default_rng(21)
    sweep_like = rng.standard_normal((6, 6)) + 1e-3 * rng.standard_normal((9, 6, 6))  # neighbours
    triangular = np.triu(rng.standard_normal((6, 6)))  # deflates at once: its partner sweeps on
    A = np.concatenate([sweep_like, [triangular, rng.standard_normal((6, 6)), triangular]])  # P = 12
    for P in (1, 2, 3, 11, 12):
        eig, flags = es.generated_eigvals(A[:P])
        ref = reference(A[:P])
        radius = np.abs(ref).max(axis=-1, keepdims=True)
        ok = flags == 0
        assert ok.sum() >= P - 1
        assert np.all(np.abs(eig - ref)[ok] <= 1e-12 * radius[ok])
        alone = [es.generated_eigvals(a[None]) for a in A[:P]]
        np.testing.assert_array_equal(eig, np.concatenate([e for e, _ in alone]))
        np.testing.assert_array_equal(flags, np.concatenate([f for _, f in alone]))
    # the triangular matrix's eigenvalues are its diagonal (an independent route)
    np.testing.assert_allclose(es.generated_eigvals(A[9:11])[0][0].real, np.sort(np.diag(triangular)),
                               rtol=0, atol=1e-14 * np.abs(triangular).max())


def test_partners_with_different_windows_answer_as_alone():
    # Each lane has its own QR window: block upper-triangular matrices split at different rows
    # (an exact zero on the subdiagonal after the Hessenberg reduction), and matrices that
    # deflate at different sweeps, give partners whose windows start and end on different
    # rows, so the masked chase steps (a lane outside its window at a step) run. Three
    # pairings of the same points: every point's answer is bit for bit its answer alone.
    rng = np.random.default_rng(23)
    n = 10
    A = rng.standard_normal((60, n, n))
    for a, split in zip(A[:40], rng.choice([2, 3, 5, 7], size=40)):
        a[split:, :split] = 0.0
    A[40:50] *= np.geomspace(1e-3, 1e3, n)[:, None]  # badly scaled rows: slow and uneven deflation
    alone = [es.generated_eigvals(a[None]) for a in A]
    alone_eig = np.concatenate([e for e, _ in alone])
    alone_flags = np.concatenate([f for _, f in alone])
    for order in (np.arange(len(A)), rng.permutation(len(A)), rng.permutation(len(A))):
        eig, flags = es.generated_eigvals(A[order])
        np.testing.assert_array_equal(eig, alone_eig[order])
        np.testing.assert_array_equal(flags, alone_flags[order])
    ok = alone_flags == 0
    assert ok.sum() >= 50
    ref = reference(A)
    radius = np.abs(ref).max(axis=-1, keepdims=True)
    assert np.all(np.abs(alone_eig - ref)[ok] <= 1e-12 * radius[ok])


def four_lanes_here() -> bool:
    """Whether this CPU runs the four-lane solver, from /proc/cpuinfo (independent of the
    solver's own CPU check, which solver_lanes reports)."""
    try:
        flags = Path("/proc/cpuinfo").read_text()
    except OSError:
        pytest.skip("no /proc/cpuinfo to tell the CPU's instruction sets")
    return platform.machine() in ("x86_64", "AMD64") and " avx2" in flags


def test_the_solver_uses_the_widest_lanes_the_cpu_has():
    assert es.solver_lanes(10) == (4 if four_lanes_here() else 2)


@pytest.mark.parametrize("n", SHIPPED_SIZES)
def test_two_and_four_lanes_give_the_same_bits(n):
    # The AVX2 build takes four points at once, the SSE2 build two: the same operations in
    # every lane, so the same bits, on draws where the lanes' windows part (triangular blocks,
    # badly scaled rows) and a point count that leaves a group short.
    if not four_lanes_here():
        pytest.skip("this CPU has no AVX2: the solver runs two lanes only")
    rng = np.random.default_rng(24 + n)
    A = rng.standard_normal((203, n, n))
    A[::4] = np.triu(A[::4])
    A[1::4] *= np.geomspace(1e-3, 1e3, n)[:, None]
    for a, split in zip(A[2::4], rng.integers(2, n - 1, size=len(A[2::4]))):
        a[split:, :split] = 0.0
    A[7, 3, 3] = np.nan
    two, flags_two = es.generated_eigvals(A, lanes=2)
    four, flags_four = es.generated_eigvals(A, lanes=4)
    np.testing.assert_array_equal(flags_two, flags_four)
    np.testing.assert_array_equal(two, four)
    np.testing.assert_array_equal(es.generated_eigvals(A)[0], four)  # the default: the widest
    ok = flags_two == 0
    ref = reference(A[ok])
    assert np.all(np.abs(two[ok] - ref) <= 1e-11 * np.abs(ref).max(axis=-1, keepdims=True))


def test_lanes_must_be_two_or_four():
    for lanes in (0, 3, 8, True, 2.0, "2"):
        with pytest.raises(fx.InvalidInputError, match="lanes"):
            es.generated_eigvals(np.eye(4)[None], lanes=lanes)


def test_a_non_finite_point_leaves_its_partner_answered():
    rng = np.random.default_rng(22)
    A = rng.standard_normal((5, 10, 10))
    A[2, 4, 4] = np.nan  # paired with point 3
    A[4, 0, 9] = np.inf  # the odd last point
    eig, flags = es.generated_eigvals(A)
    assert flags[[2, 4]].tolist() == [es.FLAGS["NOT_FINITE"]] * 2
    good = [0, 1, 3]
    ref = reference(A[good])
    assert np.all(np.abs(eig[good] - ref)[flags[good] == 0] <= 1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("n", SHIPPED_SIZES)
def test_stability_only_agrees_with_the_full_solver_and_scipy(n):
    rng = np.random.default_rng(200 + n)
    A = rng.standard_normal((15, n, n))  # odd: the last point is paired with itself
    A[3, 1, 1] = np.nan
    res = es.batched_spectral_abscissa(A, backend="c")
    full, n_fallback = es.batched_eigvals(A, backend="c")
    assert res.n_fallback == n_fallback  # the same checks flag the same points
    np.testing.assert_array_equal(res.eigenvalue, full[:, -1])
    np.testing.assert_array_equal(res.max_real, full[:, -1].real)
    good = np.isfinite(A).all(axis=(1, 2))
    assert np.isnan(res.max_real[~good]).all()
    # scipy: the largest real part by max() over the unsorted eigenvalues, a separate route
    theirs = np.array([sla.eigvals(a) for a in A[good]])
    radius = np.abs(theirs).max(axis=-1)
    assert np.all(np.abs(res.max_real[good] - theirs.real.max(axis=-1)) <= 1e-12 * radius)
    # the eigenvalue returned has the largest real part and, of a pair, the positive imaginary part
    assert np.all(np.abs(res.eigenvalue[good].imag - np.abs(res.eigenvalue[good].imag)) == 0)
    lapack = es.batched_spectral_abscissa(A, backend="numpy")
    assert lapack.n_fallback == 0
    assert np.all(np.abs(lapack.max_real[good] - res.max_real[good]) <= 1e-12 * radius)


def test_stability_only_of_a_craft_sweep():
    cfg = fx.load_config("paper_4boom")
    A = fx.model_for(cfg, backend="c").linearize(cfg.with_values({"body.area": np.geomspace(0.1, 300.0, 301)})).A
    res = es.batched_spectral_abscissa(A, backend="c")
    ref = reference(A)
    theirs = ref.real.max(axis=-1)
    assert np.all(np.abs(res.max_real - theirs) <= 1e-10 * np.abs(theirs))
    assert res.n_fallback == int((es.generated_eigvals(A)[1] != 0).sum())
    with pytest.raises(fx.InvalidInputError, match="backend"):
        es.batched_spectral_abscissa(A, backend="fortran")
