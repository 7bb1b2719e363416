"""The benchmark's own arithmetic (``bench/flexaero_bench.py``; its figures come from ``make bench``).

No timing is asserted anywhere in the suite.
"""

from __future__ import annotations

import importlib.util

import pytest
from conftest import ROOT


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("flexaero_bench", ROOT / "bench" / "flexaero_bench.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_baseline_extrapolation(bench):
    assert bench._extrapolate_build([], 2, 1.0e6) is None
    one = [{"n_booms": 2, "ops": 1.0e6, "build_s": 50.0}]
    assert bench._extrapolate_build(one, 4, 3.0e6) == pytest.approx(150.0)  # linear in ops
    assert bench._extrapolate_ops(one, 4) == pytest.approx(1.0e6 * 2 ** 1.5)
    two = one + [{"n_booms": 4, "ops": 4.0e6, "build_s": 400.0}]  # build ~ ops^1.5, ops ~ N^2
    assert bench._extrapolate_ops(two, 8) == pytest.approx(16.0e6)
    assert bench._extrapolate_build(two, 8, bench._extrapolate_ops(two, 8)) == pytest.approx(3200.0)


def test_bench_is_outside_the_package():
    assert importlib.util.find_spec("flexaero_sym.bench") is None


def test_steal_is_the_eighth_cpu_field_of_proc_stat(bench, monkeypatch, tmp_path):
    """The host's steal: /proc/stat's first line, after ``cpu``, user nice system idle iowait irq
    softirq steal (proc(5)), in clock ticks; None where that file cannot be read."""
    import io
    import os

    stat = "cpu  5534588 44265 470243 1339185 18125 0 10356 188954 0 0\ncpu0 1 2 3 4 5 6 7 8 0 0\n"
    monkeypatch.setattr(bench, "open", lambda path: io.StringIO(stat), raising=False)
    assert bench._steal_s() == pytest.approx(188954 / os.sysconf("SC_CLK_TCK"))
    monkeypatch.setattr(bench, "open", lambda path: open(tmp_path / "missing"), raising=False)
    assert bench._steal_s() is None
