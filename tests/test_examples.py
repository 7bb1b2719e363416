"""Every gallery script of ``examples/`` runs (small grids), so a broken example fails the suite.

Each runs in a fresh interpreter from a temporary folder with the non-interactive Agg
backend, as the documentation build runs it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("plot_*.py"))


def test_examples_found():
    assert SCRIPTS, f"no gallery scripts in {EXAMPLES}"


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "FLEXAERO_EXAMPLE_SMALL": "1"}
    result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                            capture_output=True, text=True)
    assert result.returncode == 0, f"{script.name} failed:\n{result.stderr}"
