"""fx.onset: exact onsets against a bisection on the plain linearize route, the paper's values,
and an analytic two-state system."""

from __future__ import annotations

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym.design.evaluation import Critical
from flexaero_sym.design.roots import golden_minimum, refine_crossing
from flexaero_sym.studies.common import base_config


def plain_alpha(cfg, path, value):
    """max Re λ by the plain route: with_values + Model.linearize + LinearModel.max_real_eigenvalue."""
    c = cfg.with_values({path: value})
    return float(fx.model_for(c).linearize(c).max_real_eigenvalue())


def bisect(fun, lo, hi, rtol=1e-13):
    """Plain bisection of a sign change (the test's own route, no derivative)."""
    f_lo = fun(lo)
    while hi - lo > rtol * abs(hi):
        mid = 0.5 * (lo + hi)
        if np.sign(fun(mid)) == np.sign(f_lo):
            lo, f_lo = mid, fun(mid)
        else:
            hi = mid
    return 0.5 * (lo + hi)


def dense_sign_changes(cfg, path, values):
    """Sign changes of max Re λ on a dense fx.sweep (its own chunked route), as brackets."""
    alpha = fx.sweep(cfg, {path: values}, measures=("stability",), progress=False)["max_real_eigenvalue"].values
    s = np.sign(alpha)
    return [(values[i], values[i + 1]) for i in range(len(values) - 1) if s[i] * s[i + 1] < 0]


def test_buckling_onset_at_165_deg_matches_a_bisection_of_the_plain_route():
    cfg = base_config("paper_2boom").with_values({"pair.neutral_angle": 165.0})
    result = fx.onset(cfg, "body.area", (0.1, 300.0), resolution=40)
    brackets = dense_sign_changes(cfg, "body.area", np.geomspace(0.1, 300.0, 300))
    assert len(result.onsets) == len(brackets) == 1
    reference = bisect(lambda s: plain_alpha(cfg, "body.area", s), *brackets[0])
    onset = result.onsets[0]
    assert abs(onset.value - reference) <= 1e-10 * reference
    assert onset.kind == "divergence" and onset.eigenvalue.imag == 0.0
    assert result.derivative == "exact"
    # far fewer than the bisection's evaluations beyond the scan
    assert result.evaluations <= 40 + 15


def plain_matrix(cfg, path, value):
    """A of the plain route: with_values + Model.linearize (one point)."""
    c = cfg.with_values({path: value})
    return np.asarray(fx.model_for(c).linearize(c).A).reshape(2 * [fx.model_for(c).n_q * 2])


def test_several_crossings_in_one_bracket_are_all_found():
    cfg = base_config("paper_2boom").with_values({"body.area": 100.0})
    path = "pair.neutral_angle"
    values = np.linspace(1.0, 179.0, 400)
    brackets = dense_sign_changes(cfg, path, values)
    result = fx.onset(cfg, path, (1.0, 179.0), resolution=90)
    assert len(brackets) >= 2
    assert len(result.onsets) == len(brackets)
    for onset, (lo, hi) in zip(result.onsets, brackets):
        # the reference: bisection to 1e-13 of max Re of numpy's eigenvalues of the plain route's A
        reference = bisect(lambda a: np.linalg.eigvals(plain_matrix(cfg, path, a)).real.max(), lo, hi)
        if onset.kind == "divergence":
            # a second reference, free of eigenvalues: a real eigenvalue through zero is a sign
            # change of det A (LU), smooth where two real eigenvalues meet near zero, as at
            # 12.34 deg here, where eigenvalues are least accurate; the two references agree
            determinant = bisect(lambda a: np.linalg.det(plain_matrix(cfg, path, a)), lo, hi)
            assert abs(determinant - reference) <= 1e-11 * abs(reference)
        else:
            assert onset.kind == "flutter"
        assert abs(onset.value - reference) <= 1e-10 * abs(reference)
        assert onset.step <= 1e-10 * abs(onset.value)


@pytest.mark.parametrize("seed", range(4))
def test_random_craft_and_brackets_against_a_bisection_of_numpy_eigenvalues(seed):
    """Random two-boom craft (pair angle, hub area, hinge, stiffness) and a random bracket of the
    pair angle or the hub area: every sign change of a dense plain scan is an onset, each within
    1e-10 (relative) of a bisection of max Re of numpy's eigenvalues."""
    rng = np.random.default_rng(seed)
    craft = {"pair.neutral_angle": rng.uniform(100.0, 175.0), "body.area": rng.uniform(10.0, 200.0),
             "boom_defaults.hinge[0]": rng.uniform(-3.0, -0.5), "boom_defaults.stiffness": rng.uniform(2.0, 6.0)}
    path = ("pair.neutral_angle", "body.area")[seed % 2]
    lo, hi = ((rng.uniform(1.0, 60.0), rng.uniform(120.0, 179.0)) if path == "pair.neutral_angle"
              else (rng.uniform(0.5, 20.0), rng.uniform(150.0, 300.0)))
    cfg = base_config("paper_2boom").with_values(craft)

    def alpha(value):
        return np.linalg.eigvals(plain_matrix(cfg, path, value)).real.max()

    values = np.linspace(lo, hi, 300)
    brackets = dense_sign_changes(cfg, path, values)
    result = fx.onset(cfg, path, (lo, hi), resolution=48)
    assert len(brackets) >= 1 and len(result.onsets) == len(brackets)
    for onset, bracket in zip(result.onsets, brackets):
        reference = bisect(alpha, *bracket)
        assert abs(onset.value - reference) <= 1e-10 * abs(reference)


def test_aero_centre_onset_is_the_papers_035_m():
    result = fx.onset(base_config("paper_4boom"), "body.aero_center[0]", (-1.0, 1.0))
    assert len(result.onsets) == 1
    assert abs(result.onsets[0].value - 0.35) < 0.05


def test_fig9_controllability_onsets():
    two = base_config("paper_2boom")
    symmetric = fx.onset(two.with_values({"booms[1].area": 0.2}), "booms[1].stiffness", (2.0, 6.0),
                         measure="controllability")
    # S_2 = 0.2: boom 2 is boom 1's mirror image at k_2 = 4 = k_1, the antisymmetric mode is exactly
    # uncontrollable there (the paper's k_2 = 4).
    assert [o.kind for o in symmetric.onsets] == ["uncontrollable"]
    assert abs(symmetric.onsets[0].value - 4.0) <= 1e-10 * 4.0
    assert symmetric.onsets[0].measure_value < -14
    asymmetric = fx.onset(two.with_values({"booms[1].area": 0.3}), "booms[1].stiffness", (2.0, 6.0),
                          measure="controllability")
    assert len(asymmetric.onsets) == 1
    k2 = asymmetric.onsets[0].value
    assert abs(k2 - 3.7) < 0.05  # the paper's k_2 ≈ 3.7
    # an independent dense scan of the plain route's measure: its minimum is next to ours, and not lower
    stiffness = np.linspace(3.5, 3.9, 401)
    cfg = two.with_values({"booms[1].area": 0.3, "booms[1].stiffness": stiffness})
    lin = fx.model_for(cfg).linearize(cfg)
    scan = fx.controllability.log10_degree_of_controllability(lin.A, lin.B)
    assert abs(stiffness[np.argmin(scan)] - k2) <= stiffness[1] - stiffness[0]
    assert asymmetric.onsets[0].measure_value <= scan.min() + 1e-9
    # the minimum is smooth (|det| stays above zero): the vertex of a least-squares parabola
    # through the plain route's log10 measure on k2 ± 1e-6 (residual ~1e-10 of it) is its location
    offsets = np.linspace(-1e-6, 1e-6, 21)
    near = two.with_values({"booms[1].area": 0.3, "booms[1].stiffness": k2 + offsets})
    lin = fx.model_for(near).linearize(near)
    c2, c1, _ = np.polyfit(offsets, fx.controllability.log10_degree_of_controllability(lin.A, lin.B), 2)
    assert c2 > 0 and abs(-c1 / (2 * c2)) <= 1e-10 * k2


def test_deflection_sign_change_matches_a_bisection_of_the_steady_state():
    cfg = base_config("paper_2boom")
    result = fx.onset(cfg, "body.area", (0.1, 300.0), measure="deflection")

    def deflection(area):
        c = cfg.with_values({"body.area": area})
        lin = fx.model_for(c).linearize(c)
        # x_ss = x_op − A⁻¹ F0, written out here
        return np.degrees(-np.linalg.solve(lin.A, lin.F0))[1]

    assert len(result.onsets) == 1
    area = result.onsets[0].value
    span = 1e-3 * area
    reference = bisect(deflection, area - span, area + span)
    assert abs(area - reference) <= 1e-9 * reference
    assert result.onsets[0].kind == "sign_change"


def test_spatial_onset_by_finite_differences_matches_the_plain_route():
    data = base_config("paper_2boom").with_values({"pair.neutral_angle": 165.0}).to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [data["body"]["aero_center"][0], 0.0, data["body"]["aero_center"][1]]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
    cfg = fx.load_config(data)
    result = fx.onset(cfg, "body.area", (10.0, 300.0), resolution=16)
    assert result.derivative == "finite_difference"
    assert len(result.onsets) >= 1
    onset = result.onsets[0]
    reference = bisect(lambda s: plain_alpha(cfg, "body.area", s), onset.value * 0.999, onset.value * 1.001)
    assert abs(onset.value - reference) <= 1e-9 * reference


def test_refine_crossing_on_the_analytic_two_state_system():
    """ẍ + c ẋ − p x = 0: α(p) = −c/2 + √(c²/4 + p) for p ≥ −c²/4 (else −c/2): zero at p = 0 exactly,
    with a square-root branch on the stable side where the pair turns complex."""
    c = 0.3

    def alpha(p):
        lam = np.linalg.eigvals(np.array([[0.0, 1.0], [p, -c]]))
        return lam.real.max()

    def fun(p):
        disc = c * c / 4 + p
        slope = 0.5 / np.sqrt(disc) if disc > 0 else 0.0
        return alpha(p), slope, None

    root, _, step, calls = refine_crossing(fun, -0.5, 2.0, alpha(-0.5), alpha(2.0), 1e-14)
    assert abs(root) <= 1e-13 and step <= 1e-14
    assert calls < 60
    # the divergence crossing function is smooth there: λ_a λ_b = −p, so −Re(λ_a λ_b)/|λ_b| = p/|λ_b|
    for p in (-0.05, -0.001, 0.002, 0.5):
        lam = np.linalg.eigvals(np.array([[0.0, 1.0], [p, -c]]))
        grads = np.array([[1.0 / (2 * lam[0] + c)], [1.0 / (2 * lam[1] + c)]])  # dλ/dp of λ² + cλ − p
        i = int(np.argmax(lam.real))
        crit = Critical(complex(lam[i]), grads[i], float(np.abs(lam).max()), lam, grads)
        value, gradient = crit.crossing_function("divergence")
        small = lam[np.argsort(np.abs(lam))[1]]
        assert value == pytest.approx(p / abs(small), rel=1e-12)


def test_refine_crossing_error_bound_holds_and_a_closing_bracket_returns_its_end_nearer_zero():
    """The returned step bounds the error, for smooth roots (Newton) and for a root where the
    function jumps (a flat −1e-12 stable side, √ on the other: the spatial twins' divergences)."""
    rng = np.random.default_rng(1)
    for root in rng.uniform(0.1, 0.9, 20):
        def smooth(x, root=root):
            return np.tanh(3 * (x - root)) + 0.1 * (x - root) ** 2, 3 / np.cosh(3 * (x - root)) ** 2 + 0.2 * (x - root), x

        x, payload, step, _ = refine_crossing(smooth, 0.0, 1.0, smooth(0.0)[0], smooth(1.0)[0], 1e-12)
        assert abs(x - root) <= max(step, 1e-15) and step <= 1e-12 and payload == x

        def jump(x, root=root):
            value = np.sqrt(x - root) if x > root else -1e-12
            return value, 1e-13 * np.sin(1e6 * x), x  # a derivative of no use

        x, payload, step, _ = refine_crossing(jump, 0.0, 1.0, jump(0.0)[0], jump(1.0)[0], 1e-12)
        assert abs(x - root) <= step <= 1e-12 and payload == x
        assert abs(jump(x)[0]) <= 1e-12  # the end nearer zero (here the flat side), not the last evaluated


def test_golden_minimum_finds_a_cusp_to_the_tolerance():
    x, value, calls = golden_minimum(lambda x: np.log(abs(x - 0.123456789) + 1e-300), 0.0, 1.0, 1e-12)
    assert abs(x - 0.123456789) <= 1e-12
    assert calls < 100


def test_bad_input_names_the_argument():
    cfg = base_config("paper_2boom")
    with pytest.raises(fx.InvalidInputError, match="measure"):
        fx.onset(cfg, "body.area", (1.0, 2.0), measure="bogus")
    with pytest.raises(fx.InvalidInputError, match="bracket"):
        fx.onset(cfg, "body.area", (2.0, 1.0))
    with pytest.raises(fx.ConfigError):
        fx.onset(cfg, "body.nonsense", (1.0, 2.0))
