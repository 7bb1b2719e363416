"""Every gallery script of ``examples/`` runs (small grids), so a broken example fails the suite.

Each runs as ``__main__`` in this process, from a temporary folder with the non-interactive Agg
backend, its figures closed afterwards. sphinx-gallery, too, runs them one after another in a
long-lived interpreter (the builder's, or a joblib worker's); a fresh interpreter for each cost
about a second of CPU per example, more than most of them take at the small size.
"""

from __future__ import annotations

import runpy
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("plot_*.py"))


def test_examples_found():
    assert SCRIPTS, f"no gallery scripts in {EXAMPLES}"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path, monkeypatch):
    matplotlib.use("Agg")
    monkeypatch.setenv("FLEXAERO_EXAMPLE_SMALL", "1")
    monkeypatch.chdir(tmp_path)
    try:
        runpy.run_path(str(script), run_name="__main__")
    finally:
        plt.close("all")
