"""Smoke test of ``flexaero bench --quick`` (structure of the report only: no timings asserted)."""

from __future__ import annotations

import json

import pytest

from flexaero_sym import bench
from flexaero_sym.cli import main


@pytest.fixture
def private_cache(c_cache, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(c_cache))
    return c_cache


def test_bench_quick_writes_json_and_table(private_cache, tmp_path, capsys):
    out_file = tmp_path / "bench.json"
    status = main(["bench", "--quick", "--json", str(out_file)])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    report = json.loads(out_file.read_text())

    assert report["schema"] == bench.SCHEMA and report["quick"] is True
    assert report["command"] == f"flexaero bench --quick --json {out_file}"
    for key in ("machine", "sizes", "derive", "assembly", "stability", "parallel", "memory", "baseline",
                "targets", "wall_s"):
        assert key in report, key
    assert [r["n_booms"] for r in report["derive"]] == list(bench.QUICK["derive_booms"])
    assert all(r["total_ops"] > 0 and r["op_counts"]["mass_matrix"] > 0 for r in report["derive"])
    for row in report["assembly"]:
        assert row["numpy"]["points_per_s"] > 0 and row["c"]["points_per_s"] > 0
        assert row["baseline"]["status"] == "not run"
    assert all(r["status"] == "not run" and r["reason"] == "--quick" for r in report["baseline"])
    for row in report["stability"]:
        assert row["ratio_full_over_eig_only"] > 0 and isinstance(row["pass"], bool)
        assert row["assembly_profile"] and row["assembly_profile"][0]["fraction"] > 0
    for row in report["parallel"]:
        assert row["results_identical"] and row["speedup"] > 0
    memory = report["memory"]
    assert memory["n_points"] == bench.QUICK["memory_grid"][0] * bench.QUICK["memory_grid"][1]
    assert memory["peak_rss_mb"] > 0 and memory["n_edge_on"] == 0
    assert set(report["targets"]) == {"stability_ratio_N2", "parallel_speedup_N2", "memory_peak_mb"}

    # the table: every target with PASS/FAIL, and the command
    assert f"command: flexaero bench --quick --json {out_file}" in captured.out
    for name, target in report["targets"].items():
        line = next(line for line in captured.out.splitlines() if f" {name} " in line)
        assert ("PASS" if target["pass"] else "FAIL") in line
    assert "[bench" in captured.err  # progress on stderr


def test_baseline_extrapolation():
    assert bench._extrapolate_build([], 2, 1.0e6) is None
    one = [{"n_booms": 2, "ops": 1.0e6, "build_s": 50.0}]
    assert bench._extrapolate_build(one, 4, 3.0e6) == pytest.approx(150.0)  # linear in ops
    assert bench._extrapolate_ops(one, 4) == pytest.approx(1.0e6 * 2 ** 1.5)
    two = one + [{"n_booms": 4, "ops": 4.0e6, "build_s": 400.0}]  # build ~ ops^1.5, ops ~ N^2
    assert bench._extrapolate_ops(two, 8) == pytest.approx(16.0e6)
    assert bench._extrapolate_build(two, 8, bench._extrapolate_ops(two, 8)) == pytest.approx(3200.0)
