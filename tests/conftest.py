"""Shared fixtures and helpers: random valid configurations (docs/theory/model.md §7) and paths.

The suite tests the *installed* package (``make test`` builds the wheel, installs it and runs
pytest from a temporary folder); nothing here puts ``src/`` on ``sys.path``. The repository
is used only where the test is about the repository: the byte-for-byte check of
``generated/`` against ``derive/``.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
import sys
from pathlib import Path

import pytest

from flexaero_sym.model.generation import NO_GENERATE_VARIABLE
from flexaero_sym.model.models import shipped_models_dir

# A test that asks for a model nobody shipped must not derive one behind its back (minutes for
# a large N); the tests of generating on first use turn this off for themselves.
os.environ[NO_GENERATE_VARIABLE] = "1"
# SymPy reads its cache size when it is first imported, which is after this (and in every
# subprocess): 10^5 entries instead of 10^3 keep what the derivations here recompute
# (tests/test_spatial.py: 35 -> 29 s of CPU), as `make check-generated` does.
os.environ.setdefault("SYMPY_CACHE_SIZE", "100000")

ROOT = Path(__file__).resolve().parents[1]
#: The models as installed (the wheel's copy of the repository's generated/).
GENERATED = shipped_models_dir()
#: The repository's committed models and generator.
REPO_GENERATED = ROOT / "generated"
BOOM_COUNTS = (1, 2, 3, 4)
#: The installed command-line entry point (``flexaero``) beside this interpreter.
FLEXAERO = [str(Path(sys.executable).with_name("flexaero"))]


#: The marker of the tests whose every rendering ``make check-generated`` repeats.
GENERATION_MARK = "generation"

#: Set (to anything but "", "0", "false", "no") by CI: a missing optional dependency of the
#: ``test`` extra then fails the run instead of skipping, so a green CI run has run every check.
CI_VARIABLE = "CI"


def running_in_ci() -> bool:
    """Whether the environment variable ``CI`` is set to a true value."""
    return os.environ.get(CI_VARIABLE, "").strip().lower() not in ("", "0", "false", "no")


def require(module: str, extra: str):
    """Import an optional dependency of the ``test`` extra, or skip (locally) / fail (under CI).

    The one way a test asks for an optional package: at module level it skips or fails the
    whole module, inside a test only that test, and ``@pytest.mark.requires(module, extra)``
    calls it before the test runs. ``extra`` names the pyproject extra that installs it.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        message = f"{module} is not importable (install the [{extra}] extra): {exc}"
        if running_in_ci():
            pytest.fail(f"{CI_VARIABLE} is set and {message}", pytrace=False)
        pytest.skip(message, allow_module_level=True)


def package_module_names(package) -> list[str]:
    """Every module and subpackage of ``package`` by dotted name, as ``pkgutil.walk_packages``
    lists them, without importing the subpackages: walk_packages would import each of
    generated/'s at collection (MBs of NumPy kernels in the spatial ones), in every xdist worker."""
    def walk(path, prefix):
        for info in pkgutil.iter_modules(path, prefix):
            yield info.name
            if info.ispkg:
                yield from walk([str(Path(info.module_finder.path) / info.name.rpartition(".")[2])], info.name + ".")

    return list(walk(package.__path__, package.__name__ + "."))


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "requires(module, extra): the test needs an optional package (see require)")
    config.addinivalue_line(
        "markers", f"{GENERATION_MARK}: renders committed models from derive/ and compares them byte for byte, "
        "a subset of `make check-generated` (.ci/run, which runs that too, deselects these)")


#: The test files that take longest (their tests' seconds in ``make test PYTEST_ARGS=--durations=0``,
#: summed per file), slowest first.
#: ``make test`` hands whole files to the xdist workers in collection order
#: (``--dist loadfile --no-loadscope-reorder``): these go first, so that the last files to
#: finish, while the other core may already be idle, are short ones.
SLOWEST_FILES = ("test_spatial.py", "test_dask.py", "test_examples.py", "test_cli.py", "test_design_cli.py",
                 "test_spatial_orbit.py", "test_reproduce.py", "test_models.py", "test_spatial_quaternion.py",
                 "test_proof_spatial.py", "test_mission_monte_carlo.py", "test_explore_browser.py",
                 "test_controllers.py", "test_kane.py", "test_doctests.py", "test_pass.py")


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(SLOWEST_FILES)}
    items.sort(key=lambda item: rank.get(item.path.name, len(SLOWEST_FILES)))  # stable: file order kept


def pytest_runtest_setup(item):
    for mark in item.iter_markers(name="requires"):
        require(*mark.args, **mark.kwargs)


def _signed(rng, low, high):
    """A value with magnitude in [low, high] and a random sign (never zero)."""
    return float(rng.uniform(low, high) * rng.choice([-1.0, 1.0]))


def random_neutral_angle(rng):
    """Degrees, at least 15 deg away from 0 and +-180 (edge-on to the free stream)."""
    return _signed(rng, 15.0, 165.0)


def random_config_dict(rng, n_booms: int) -> dict:
    """A random but valid configuration mapping in the TOML layout of docs/theory/model.md §7.

    Loads are not negligible (density 1e-9..1e-8 at 7-9 km/s); every hub aero
    coefficient and the aero centre are nonzero, and every boom has its own values.
    """
    booms = []
    for _ in range(n_booms):
        length = float(rng.uniform(2.0, 15.0))
        mass = float(rng.uniform(0.5, 3.0))
        booms.append({
            "mass": mass,
            "inertia": float(mass * length**2 / 12 * rng.uniform(0.5, 1.5)),
            "length": length,
            "area": float(rng.uniform(0.05, 0.6)),
            "stiffness": float(rng.uniform(0.5, 10.0)),
            "damping": float(rng.uniform(0.0, 2.0)),
            "hinge": [float(rng.uniform(-3.0, 3.0)), float(rng.uniform(-3.0, 3.0))],
            "rebound": float(rng.uniform(0.0, 1.0)),
            "specular_fraction": float(rng.uniform(0.0, 1.0)),
            "neutral_angle": random_neutral_angle(rng),
        })
    return {
        "atmosphere": {
            "density": float(10 ** rng.uniform(-9.0, -8.0)),
            "speed": float(rng.uniform(7000.0, 9000.0)),
            "thermal_speed": float(rng.uniform(500.0, 800.0)),
        },
        "body": {
            "mass": float(rng.uniform(100.0, 1000.0)),
            "inertia": float(rng.uniform(2000.0, 20000.0)),
            "area": float(rng.uniform(0.5, 6.0)),
            "cd0": float(rng.uniform(1.0, 3.0)),
            "cl0": _signed(rng, 0.05, 0.5),
            "cd_alpha": _signed(rng, 0.1, 1.0),
            "cl_alpha": _signed(rng, 0.1, 2.0),
            "aero_center": [_signed(rng, 0.05, 1.0), _signed(rng, 0.05, 1.0)],
        },
        "booms": booms,
    }


def random_config(rng, n_booms: int):
    """``fx.load_config`` of :func:`random_config_dict`."""
    import flexaero_sym as fx

    return fx.load_config(random_config_dict(rng, n_booms))


def unoptimized_compiler(folder: Path) -> Path:
    """An executable in ``folder`` that runs the C compiler (``CC``, else ``cc``) with ``-O3``
    turned into ``-O0``, to set as ``CC`` where a test needs a library to run, not to run fast:
    an -O3 compile of a model takes 2-8 s, at -O0 under 1 s. (The product's own flags are what
    every other test builds with.) Its ``--version`` says so, which keeps its libraries apart
    from the real flags' in a compile cache (the key holds the compiler's ``--version``)."""
    import shlex

    from flexaero_sym.model.kernels import c_compiler

    real = shlex.quote(c_compiler())
    path = Path(folder) / "cc-O0"
    path.write_text("#!/bin/sh\n"
                    f'if [ "$1" = --version ]; then {real} --version; echo "(-O3 compiled at -O0: tests)"; exit; fi\n'
                    'for a do shift; [ "$a" = -O3 ] && a=-O0; set -- "$@" "$a"; done\n'
                    f'exec {real} "$@"\n')
    path.chmod(0o755)
    return path


def subprocess_env(**extra) -> dict:
    """Environment for running the installed package in a subprocess (``extra`` added)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(extra)
    return env


@pytest.fixture(scope="session", autouse=True)
def c_cache(tmp_path_factory):
    """The run's XDG cache (compiled C libraries): one for the whole run, so each compiles once.

    It is ``XDG_CACHE_HOME`` for every test and the processes they start, so that nothing
    compiles into the user's own cache (a run on a fresh machine and a run here do the same
    work). Under pytest-xdist every worker has its own session; the folder beside the
    workers' base folders is common to all of them (a library is written by an atomic
    rename, so two workers compiling the same one at once is only wasted work).
    """
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = tmp_path_factory.getbasetemp().parent / "xdg_cache"
        shared.mkdir(exist_ok=True)
    else:
        shared = tmp_path_factory.mktemp("xdg_cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(shared))
        yield shared


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(float(value))
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def write_toml(path: Path, data: dict) -> Path:
    """Write a configuration mapping (tables + ``booms`` array of tables) as TOML."""
    lines = []
    for table, content in data.items():
        if table == "booms":
            continue
        lines.append(f"[{table}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in content.items()]
        lines.append("")
    for boom in data.get("booms", []):
        lines.append("[[booms]]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in boom.items()]
        lines.append("")
    path = Path(path)
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
