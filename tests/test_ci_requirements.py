"""Optional dependencies under CI: a missing package of the ``test`` extra fails the run.

Each case runs pytest in a subprocess on one test that needs an optional package, with that
package made unimportable by a shim placed first on ``PYTHONPATH`` (a package of the same
name whose import raises ``ImportError``): with ``CI`` set the run must fail and name the
package and its extra; without it the test is skipped with the same reason.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import running_in_ci, subprocess_env

TESTS = Path(__file__).resolve().parent

# (module blocked, extra named in the message, one test that needs it) — a module-level
# requirement (test_dask.py) and a marker (needs_control) as well as a call inside a test.
CASES = [
    ("pymsis", "msis", "test_atmosphere.py::test_msis_against_pymsis_directly"),
    ("control", "control", "test_controllability.py::test_kalman_matrix_matches_control_ctrb"),
    ("distributed", "dask", "test_dask.py"),
    ("control", "control", "test_controllers.py::test_lqr_solves_the_riccati_equation_and_equals_python_control[0]"),
]


def _run(tmp_path, module, target, ci):
    shim = tmp_path / "shim" / module
    shim.mkdir(parents=True)
    (shim / "__init__.py").write_text(f"raise ImportError('{module} blocked by the test shim')\n")
    env = subprocess_env(PYTHONPATH=str(tmp_path / "shim"))
    env.pop("CI", None)
    if ci:
        env["CI"] = "true"
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs",
         "--rootdir", str(TESTS), str(TESTS / target)],
        cwd=tmp_path, env=env, capture_output=True, text=True)


@pytest.mark.parametrize("module, extra, target", CASES, ids=[c[2].split("::")[-1].split("[")[0] for c in CASES])
def test_missing_optional_package_fails_under_ci(tmp_path, module, extra, target):
    run = _run(tmp_path, module, target, ci=True)
    out = run.stdout + run.stderr
    assert run.returncode != 0, out
    assert f"CI is set and {module} is not importable (install the [{extra}] extra)" in out, out
    assert " passed" not in out.splitlines()[-1], out


@pytest.mark.parametrize("module, extra, target", CASES[:2], ids=[c[2].split("::")[-1] for c in CASES[:2]])
def test_missing_optional_package_skips_locally_saying_why(tmp_path, module, extra, target):
    run = _run(tmp_path, module, target, ci=False)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out
    assert "skipped" in out.splitlines()[-1], out
    assert f"{module} is not importable (install the [{extra}] extra)" in out, out


def test_ci_flag_values(monkeypatch):
    for value, expected in [("true", True), ("1", True), ("yes", True), ("", False), ("0", False),
                            ("false", False), ("FALSE", False)]:
        monkeypatch.setenv("CI", value)
        assert running_in_ci() is expected, value
    monkeypatch.delenv("CI")
    assert running_in_ci() is False
