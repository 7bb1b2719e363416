"""The ``flexaero onset``, ``boundary`` and ``optimize`` commands: exact JSON keys, values as the
library gives them, one-line errors.

They run in this process, through the function the installed ``flexaero`` command calls
(``flexaero_sym.cli:main``, the package's entry point), which saves a fresh interpreter per command;
tests/test_cli.py runs the installed command itself.
"""

from __future__ import annotations

import contextlib
import io
import json
from types import SimpleNamespace

import flexaero_sym as fx
from flexaero_sym import cli


def run(args, cwd):
    """``flexaero *args`` from the folder ``cwd``: its exit status and what it printed."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = cli.main(args)
        except SystemExit as exit_:  # argparse's own errors
            status = exit_.code
    return SimpleNamespace(returncode=status, stdout=out.getvalue(), stderr=err.getvalue())


def test_onset_json(tmp_path):
    result = run(["onset", "paper_2boom", "--param", "body.area", "--bracket", "0.1:300",
                  "--set", "pair.neutral_angle=165", "--resolution", "32", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report) == {"param", "measure", "onsets", "evaluations"}
    assert report["param"] == "body.area" and report["measure"] == "stability"
    assert all(set(o) == {"value", "kind", "eigenvalue"} for o in report["onsets"])
    cfg = fx.load_config("paper_2boom").with_values({"pair.neutral_angle": 165.0})
    library = fx.onset(cfg, "body.area", (0.1, 300.0), resolution=32).to_json()
    assert report == library


def test_onset_controllability_measure(tmp_path):
    result = run(["onset", "paper_2boom", "--param", "booms[1].stiffness", "--bracket", "2:6",
                  "--measure", "controllability", "--set", "booms[1].area=0.3", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    onsets = json.loads(result.stdout)["onsets"]
    assert len(onsets) == 1 and abs(onsets[0]["value"] - 3.7) < 0.05


def test_boundary_json_plot_and_csv(tmp_path):
    plot, out = tmp_path / "b.png", tmp_path / "b.csv"
    result = run(["boundary", "paper_4boom", "--x", "boom_defaults.hinge[0]=-3:-0.5",
                  "--y", "body.aero_center[0]=-0.2:0.8:linear", "--resolution", "5,5", "--json",
                  "--plot", str(plot), "--out", str(out)], tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report) == {"curves", "evaluations"}
    assert report["curves"] and all(set(c) == {"x", "y", "kind"} for c in report["curves"])
    assert plot.stat().st_size > 1000 and out.read_text().startswith("point")


def test_optimize_json(tmp_path):
    result = run(["optimize", "paper_2boom", "--vary", "pair.neutral_angle=100:170",
                  "--objective", "spectral_abscissa", "--starts", "2", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report) == {"values", "objective", "start_objective", "evaluations", "converged"}
    assert list(report["values"]) == ["pair.neutral_angle"]
    assert report["objective"] <= report["start_objective"]


def test_optimize_weighted_margin_with_weights(tmp_path):
    result = run(["optimize", "paper_2boom", "--vary", "pair.neutral_angle=100:170", "--objective", "weighted_margin",
                  "--weights", "4e5,1e4", "--starts", "2", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    library = fx.optimize_design(fx.load_config("paper_2boom"), {"pair.neutral_angle": (100.0, 170.0)},
                                 "weighted_margin", weights={"decay_rate": 4e5, "damping_ratio": 1e4}, starts=2)
    assert report == library.to_json()
    assert report["objective"] >= report["start_objective"]


def test_optimize_over_pass_times_with_a_constraint(tmp_path):
    result = run(["optimize", "paper_2boom_pass", "--vary", "pair.neutral_angle=100:170", "--times=-100:100:3",
                  "--constraint", "log10_doc>=-12", "--starts", "1", "--json"], tmp_path)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["evaluations"] > 0


def test_errors_are_one_line(tmp_path):
    for args, word in ((["onset", "paper_2boom", "--param", "body.area", "--bracket", "5"], "--bracket"),
                       (["boundary", "paper_2boom", "--x", "body.area", "--y", "pair.neutral_angle=1:179"], "--x"),
                       (["optimize", "paper_2boom", "--vary", "body.area=1:2", "--constraint", "x<=1"], "constraint"),
                       (["optimize", "paper_2boom", "--vary", "body.area=1:2", "--objective", "weighted_margin",
                         "--weights", "1,a"], "--weights"),
                       (["optimize", "paper_2boom", "--vary", "body.area=1:2", "--weights", "1,1"], "weights")):
        result = run(args, tmp_path)
        assert result.returncode == 2 and result.stdout == ""
        assert word in result.stderr and len(result.stderr.strip().splitlines()) == 1
