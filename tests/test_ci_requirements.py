"""Optional dependencies under CI: a missing package of the ``test`` extra fails the run.

pytest runs in a subprocess on tests that need optional packages, with those packages made
unimportable by a shim placed first on ``PYTHONPATH`` (packages of the same names whose import
raises ``ImportError``): with ``CI`` set the run must fail and name each package and its extra;
without it the tests are skipped with the same reasons.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import running_in_ci, subprocess_env

TESTS = Path(__file__).resolve().parent

# (module blocked, extra named in the message, one test that needs it): a module-level
# requirement (test_dask.py), a marker (needs_control) and a call inside a test.
CASES = [
    ("pymsis", "msis", "test_atmosphere.py::test_msis_against_pymsis_directly"),
    ("distributed", "dask", "test_dask.py"),
    ("control", "control", "test_controllers.py::test_lqr_solves_the_riccati_equation_and_equals_python_control[0]"),
]


def _run(tmp_path, ci):
    """pytest on the CASES' tests with every CASES module blocked by a shim; ``CI`` set or not."""
    for module, _, _ in CASES:
        shim = tmp_path / "shim" / module
        shim.mkdir(parents=True, exist_ok=True)
        (shim / "__init__.py").write_text(f"raise ImportError('{module} blocked by the test shim')\n")
    env = subprocess_env(PYTHONPATH=str(tmp_path / "shim"))
    env.pop("CI", None)
    if ci:
        env["CI"] = "true"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfEs", "--continue-on-collection-errors",
         "--rootdir", str(TESTS),
         *[str(TESTS / target) for _, _, target in CASES]],
        cwd=tmp_path, env=env, capture_output=True, text=True)


def test_missing_optional_packages_fail_under_ci(tmp_path):
    run = _run(tmp_path, ci=True)
    out = run.stdout + run.stderr
    assert run.returncode != 0, out
    for module, extra, _ in CASES:
        assert f"CI is set and {module} is not importable (install the [{extra}] extra)" in out, out
    summary = out.strip().splitlines()[-1]
    assert " passed" not in summary and "skipped" not in summary, summary


def test_missing_optional_packages_skip_locally_saying_why(tmp_path):
    run = _run(tmp_path, ci=False)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    summary = out.strip().splitlines()[-1]
    assert "skipped" in summary and "failed" not in summary and "error" not in summary, summary
    for module, extra, _ in CASES:
        assert f"{module} is not importable (install the [{extra}] extra)" in out, out


def test_ci_flag_values(monkeypatch):
    for value, expected in [("true", True), ("1", True), ("yes", True), ("", False), ("0", False),
                            ("false", False), ("FALSE", False)]:
        monkeypatch.setenv("CI", value)
        assert running_in_ci() is expected, value
    monkeypatch.delenv("CI")
    assert running_in_ci() is False
