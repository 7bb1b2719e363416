"""The paper's findings (docs/theory/model.md §6) asserted on the physics, and `flexaero reproduce` end to end."""

import json

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym import controllability
from flexaero_sym.studies import reproduce
from flexaero_sym.cli import main


@pytest.fixture(scope="module")
def pair_map():
    """max Re λ and deflection over neutral angle × hub area for the ± pair (2 booms)."""
    grid = {"body.area": np.array([0.1, 300.0]), "pair.neutral_angle": np.arange(5.0, 176.0, 5.0)}
    return fx.sweep("paper_2boom", grid, progress=False, measures=("stability", "deflection"))


def _growth(ds, area):
    return ds["max_real_eigenvalue"].sel({"body.area": area}).values


def test_small_hub_area_backward_stable_forward_unstable(pair_map):
    angle = pair_map["pair.neutral_angle"].values
    growth = _growth(pair_map, 0.1)
    assert np.all(growth[(angle > 90) & (angle < 180)] < 0)
    assert np.all(growth[angle <= 70] > 0)


def test_large_hub_area_far_back_unstable_far_forward_stable(pair_map):
    angle = pair_map["pair.neutral_angle"].values
    growth = _growth(pair_map, 300.0)
    assert np.all(growth[angle >= 165] > 0)
    assert np.all(growth[angle <= 20] < 0)


def test_booms_bend_forward_at_large_hub_area(pair_map):
    """Hub deceleration larger than the booms' makes the +θ_o boom rotate toward +x (θ_1 < 0)."""
    angle = pair_map["pair.neutral_angle"].values
    back = (angle > 95) & (angle < 175)
    small = pair_map["static_deflection_deg"].sel({"body.area": 0.1, "angle": "theta_1"}).values
    large = pair_map["static_deflection_deg"].sel({"body.area": 300.0, "angle": "theta_1"}).values
    assert np.all(small[back] > 0)  # light hub: booms blown back
    assert np.all(large[back] < 0)  # draggy hub: booms thrown forward


def test_doc_vanishes_at_k2_equal_4_for_identical_booms_and_moves_with_area():
    base = fx.load_config("paper_2boom")
    k_02 = reproduce.k2_uncontrollable(base, 0.2)
    k_03 = reproduce.k2_uncontrollable(base, 0.3)
    assert abs(k_02 - 4.0) < 1e-6  # mirror symmetry: identical booms at k_2 = k_1 = 4
    assert 3.0 < k_03 < 4.5 and abs(k_03 - 4.0) > 0.1
    # A deep minimum, not a shallow dip: PBH finds a nearly uncontrollable mode there.
    model = fx.load_model(2, "c")
    for k in (k_03,):
        at = model.linearize(base.with_values({"booms[1].area": 0.3, "booms[1].stiffness": k}))
        off = model.linearize(base.with_values({"booms[1].area": 0.3, "booms[1].stiffness": 3.0}))
        assert controllability.pbh(at.A, at.B).sigma_min.min() < 1e-2 * controllability.pbh(off.A, off.B).sigma_min.min()


def test_free_space_uncontrollable_only_at_identical_springs():
    """In vacuum the plate areas do not enter, so only k_2 = k_1 makes the booms twins."""
    vacuum = fx.load_config("paper_2boom").with_values({"atmosphere.density": 0.0, "booms[1].area": 0.3})
    model = fx.load_model(2, "c")
    ks = np.array([3.7, 4.0])
    lin = model.linearize(vacuum.with_values({"booms[1].stiffness": ks}))
    doc = controllability.log10_degree_of_controllability(lin.A, lin.B)
    assert doc[1] < -15 and doc[0] > -6


@pytest.fixture(scope="module")
def summary_values():
    return reproduce.summary()


def test_summary_values_are_roots(summary_values):
    """Each root-found value sits where its function changes sign (checked independently)."""
    model2, model4 = fx.load_model(2, "c"), fx.load_model(4, "c")
    two, four = fx.load_config("paper_2boom"), fx.load_config("paper_4boom")
    h = 1e-6

    def around(value, make, quantity):
        lo, hi = quantity(make(value * (1 - h))), quantity(make(value * (1 + h)))
        return lo, hi

    lo, hi = around(summary_values["deflection_sign_change_hub_area_at_135deg"],
                    lambda s: model2.linearize(two.with_values({"body.area": s})),
                    lambda lin: lin.static_deflection()[1])
    assert lo > 0 > hi
    lo, hi = around(summary_values["buckling_onset_hub_area_at_165deg"],
                    lambda s: model2.linearize(two.with_values({"pair.neutral_angle": 165.0, "body.area": s})),
                    lambda lin: lin.max_real_eigenvalue())
    assert lo < 0 < hi
    lo, hi = around(summary_values["max_aero_center_ahead_with_hinge_at_nominal"],
                    lambda x: model4.linearize(four.with_values({"body.aero_center[0]": x})),
                    lambda lin: lin.max_real_eigenvalue())
    assert lo < 0 < hi
    d = summary_values["min_hinge_offset_behind_cm_for_xac_0"]
    farther = model4.linearize(four.with_values({"boom_defaults.hinge[0]": -d * (1 + h)})).max_real_eigenvalue()
    nearer = model4.linearize(four.with_values({"boom_defaults.hinge[0]": -d * (1 - h)})).max_real_eigenvalue()
    assert farther < 0 < nearer


def test_summary_close_to_the_papers_statements(summary_values):
    """The paper quotes 3.7 N m/rad, about 1.1 m and about 0.35 m (read off its figures)."""
    assert abs(summary_values["k2_uncontrollable_S2_0p3"] - 3.7) < 0.05
    assert abs(summary_values["min_hinge_offset_behind_cm_for_xac_0"] - 1.1) < 0.1
    assert abs(summary_values["max_aero_center_ahead_with_hinge_at_nominal"] - 0.35) < 0.03


def test_reproduce_writes_figures_data_report_summary_and_closed_loop(tmp_path, summary_values):
    """One run of ``flexaero reproduce --control``: the paper's outputs and the closed-loop
    section it adds (the paper's part is computed before, and independently of, the control)."""
    assert main(["reproduce", "--out", str(tmp_path), "--scale", "0.1", "--control"]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    for figure in ("fig6_static_deflection", "fig7_stability", "fig8_stability_zoom", "fig9_controllability",
                   "fig10_hinge_aero_center", "fig11_hinge_aero_center_zoom"):
        assert f"{figure}.png" in names
        assert (tmp_path / f"{figure}.png").stat().st_size > 10_000
    assert {"report.md", "summary.json"} <= names
    assert sum(n.endswith(".nc") for n in names) == len(reproduce_studies())
    summary = json.loads((tmp_path / "summary.json").read_text())
    paper_keys = {
        "k2_uncontrollable_S2_0p3", "k2_uncontrollable_S2_0p2", "deflection_sign_change_hub_area_at_135deg",
        "min_hinge_offset_behind_cm_for_xac_0", "max_aero_center_ahead_with_hinge_at_nominal",
        "buckling_onset_hub_area_at_165deg"}
    assert set(summary) == paper_keys | {"closed_loop"}
    # the paper's values, unchanged by the control: those of reproduce.summary() on its own
    assert {k: summary[k] for k in paper_keys} == summary_values
    loaded = fx.load_dataset(tmp_path / "fig6_7_deflection_stability.nc")
    assert "max_real_eigenvalue" in loaded and "static_deflection_deg" in loaded
    report = (tmp_path / "report.md").read_text()
    assert "| the paper | ours |" in report
    # the exact boundaries drawn on Figs 7, 8, 10, 11, written beside them, counted in the report
    from flexaero_sym.studies.paper import BOUNDARY_BOXES

    for name in BOUNDARY_BOXES:
        assert len((tmp_path / f"{name}_boundary.csv").read_text().splitlines()) > 2
    assert "## Exact stability boundaries" in report
    closed = summary["closed_loop"]
    # the Fig 9 mode the wheel cannot move is among the closed-loop eigenvalues
    assert closed["fig9_pbh_sigma_min"] < 1e-5
    assert closed["fig9_distance_to_nearest_closed_loop_eigenvalue"] < 1e-6
    assert closed["fig7_closed_loop_stable_fraction"] > closed["fig7_open_loop_stable_fraction"]
    assert closed["pass_closed_loop_pointing_error_max_deg"] < closed["pass_open_loop_pointing_error_max_deg"]
    assert closed["pass_max_abs_torque"] <= 0.05 and closed["pass_max_abs_momentum"] <= 5.0
    for name in ("control_fig7_closed_loop.png", "control_pass.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    assert "## Closed loop (reproduce --control)" in report and "control_pass.png" in report


def test_reproduce_without_control_leaves_out_the_closed_loop(tmp_path, monkeypatch):
    """``flexaero reproduce`` without ``--control`` never computes the closed-loop section, and
    report.md and summary.json carry none of it. The run above computes the paper's studies;
    here they are stand-ins (the choice of sections is all that is tested), so this costs nothing."""
    from flexaero_sym import plots
    from flexaero_sym.studies import control, paper

    def never(*args, **kwargs):
        raise AssertionError("the closed-loop section was computed without --control")

    monkeypatch.setattr(control, "closed_loop_section", never)
    # any dataset will do: the paper's steps below, which would read it, are stand-ins too
    monkeypatch.setattr(paper, "STUDIES", {name: (lambda *args: stand_in_dataset()) for name in paper.STUDIES})
    monkeypatch.setattr(reproduce, "summary", lambda *args: {"a_paper_value": 1.0})
    monkeypatch.setattr(reproduce, "buckling_onset", lambda *args: 1.0)
    monkeypatch.setattr(paper, "exact_boundaries", lambda *args: {})
    monkeypatch.setattr(paper, "findings", lambda *args: [])
    monkeypatch.setattr(paper, "gas_surface_paragraph", lambda *args: "gas-surface paragraph")
    monkeypatch.setattr(paper, "boundary_paragraph", lambda *args: "boundary paragraph")
    monkeypatch.setattr(plots, "paper_figures", lambda *args: [])
    sections = []
    monkeypatch.setattr(paper, "report", lambda *args: sections.extend(args[6]) or "report")
    assert main(["reproduce", "--out", str(tmp_path), "--scale", "0.1"]) == 0
    assert [title for title, _ in sections] == ["Gas-surface models", "Exact stability boundaries"]
    assert json.loads((tmp_path / "summary.json").read_text()) == {"a_paper_value": 1.0}
    assert not list(tmp_path.glob("control_*"))


def stand_in_dataset():
    import xarray as xr

    return xr.Dataset({"x": ("i", np.zeros(2))}, attrs={"title": "stand-in"})


def reproduce_studies():
    from flexaero_sym.studies import paper as studies

    return studies.STUDIES


def test_reproduce_rejects_bad_scale(tmp_path):
    assert main(["reproduce", "--out", str(tmp_path), "--scale", "0"]) == 2
