"""The package's layers, read from the source (function-level imports included).

An import inside a function still makes two modules depend on each other; it only hides
the dependency from Python's import machinery.  This test parses every module of
``flexaero_sym`` with :mod:`ast`, follows every ``import flexaero_sym.x`` and
``from . import x`` / ``from .x import y`` (at any depth of the module) to the package
module it names, and checks that graph: no cycle, at most :data:`MAX_DEPTH` modules deep,
every subpackage imports only the layers below it (:data:`MAY_IMPORT`), no private name
crosses a module (in the package, the tests and the benchmark), and no module is longer
than :data:`MAX_LINES` lines.  Last, what importing the package costs: a fresh interpreter that
imports it (or starts the ``flexaero`` command line) loads none of the heavy libraries, which
the modules import inside the functions that use them.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

import flexaero_sym
from conftest import subprocess_env

PACKAGE = "flexaero_sym"
# The installed package (runtime and generator); the emitted models import only NumPy.
SOURCE = Path(flexaero_sym.__file__).resolve().parent
SKIP = ("generated",)


def module_names() -> list[str]:
    """Modules of the package by dotted name relative to it (``sweep``, ``configs.x``)."""
    names = []
    for path in sorted(SOURCE.rglob("*.py")):
        parts = path.relative_to(SOURCE).with_suffix("").parts
        if parts[0] in SKIP:
            continue
        if parts[-1] == "__init__":
            parts = parts[:-1]
        names.append(".".join(parts))
    return names


def imported_modules(name: str, known: set[str]) -> set[str]:
    """Package modules imported anywhere in module `name` (relative imports resolved)."""
    path = SOURCE.joinpath(*name.split(".")) if name else SOURCE
    is_package = path.is_dir()
    path = path / "__init__.py" if is_package else path.with_suffix(".py")
    tree = ast.parse(path.read_text(), filename=str(path))
    parts = name.split(".") if name else []
    package = parts if is_package else parts[:-1]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names if alias.name.split(".")[0] == PACKAGE]
            found.update(t.split(".", 1)[1] if "." in t else "" for t in targets)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                module = ".".join(base + (node.module.split(".") if node.module else []))
            elif node.module and node.module.split(".")[0] == PACKAGE:
                module = node.module.partition(".")[2]
            else:
                continue
            # ``from . import sweep`` names a module; ``from .sweep import sweep`` a name in one
            for alias in node.names:
                sub = f"{module}.{alias.name}" if module else alias.name
                found.add(sub if sub in known else module)
    found.discard(name)
    return {m for m in found if m in known}


def import_graph() -> dict[str, set[str]]:
    known = set(module_names())
    return {name: imported_modules(name, known) for name in known}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, on_stack, stack, components = {}, {}, set(), [], []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                components.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return components


@cache
def package_graph() -> dict[str, set[str]]:
    """:func:`import_graph`, parsed once by the first test that needs it (at collection, every
    xdist worker would parse the package, whether it runs these tests or not)."""
    return import_graph()


#: The graph's nodes, for the parametrizations.
MODULES = sorted(module_names())


def test_graph_sees_module_function_level_and_relative_imports():
    assert {"sweeps.sweep", "sweeps.executors", "sweeps.chunks", ""} <= set(package_graph())  # "" is the package __init__
    assert {"sweeps.executors", "config.configuration"} <= package_graph()["sweeps.sweep"]  # module level, relative
    assert "sweeps.sweep" in package_graph()["cli"]  # only inside cmd_sweep
    assert "sweeps.sweep" in package_graph()[""]  # from .sweeps.sweep import load_dataset, ...


def test_cycles_finds_strongly_connected_modules():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m or "__init__")
def test_no_import_cycle_through(module):
    for cycle in cycles(package_graph()):
        assert module not in cycle, f"import cycle: {' <-> '.join(cycle)}"


def test_runtime_never_imports_the_generator_or_sympy_at_module_level():
    for name in package_graph():
        if name.startswith("derive") or name == "model.generation":
            continue
        assert not any(m.startswith("derive") for m in package_graph()[name]), name



# --------------------------------------------------------------------------- layers

#: Longest chain of imports (in modules, the importing one included) from any module.  The
#: flat layout was 13 deep.  Now 9: cli, the package and the explorer sit on
#: explore.explorer -> explore.analysis -> sweeps.sweep -> sweeps.executors ->
#: config.configuration -> environment.condition -> environment.orbit -> errors.
MAX_DEPTH = 9
#: Longest module of the runtime, in lines.
MAX_LINES = 800
#: The bottom layer: every module may import these.
BOTTOM = {"errors", "validation", "gas_surface", "_version", "parallel", "toml_text", "plain_data"}
#: Layer (top-level module or subpackage) -> the layers it may import, besides itself and
#: BOTTOM.  ``design``, ``explore`` and ``model.eigen`` are reserved for work landing next.
MAY_IMPORT = {
    "errors": set(), "validation": set(), "gas_surface": set(), "_version": set(), "parallel": set(),
    "toml_text": set(), "plain_data": set(),
    "environment": set(),
    "config": {"environment"},
    "model": {"config", "environment"},
    "analysis": {"model", "config", "environment"},
    "simulation": {"model", "config", "environment", "plots"},
    "control": {"model", "analysis", "config", "environment", "plots"},
    "sweeps": {"model", "analysis", "control", "config", "environment"},
    "flight": {"model", "analysis", "control", "simulation", "sweeps", "config", "environment", "plots"},
    "design": {"model", "analysis", "control", "sweeps", "flight", "simulation", "config", "environment"},
    "studies": {"model", "analysis", "control", "sweeps", "flight", "design", "simulation", "config",
                "environment", "plots"},
    "plots": set(),
    "explore": {"model", "analysis", "control", "sweeps", "flight", "design", "simulation",
                "config", "environment", "plots"},
    "cli": {"model", "analysis", "control", "sweeps", "flight", "design", "simulation", "studies",
            "explore", "config", "environment", "plots"},
    "derive": set(),
    "__main__": {"cli"},  # python -m flexaero_sym
}


def layer(module: str) -> str:
    return module.split(".")[0]


def test_layer_rules_name_every_layer():
    assert {layer(m) for m in package_graph() if m} <= set(MAY_IMPORT), "a new layer needs its rule in MAY_IMPORT"


@pytest.mark.parametrize("module", [m for m in MODULES if m], ids=str)
def test_imports_only_lower_layers(module):
    allowed = MAY_IMPORT[layer(module)] | BOTTOM | {layer(module)}
    if layer(module) == "model":  # generation runs the generator, on request only
        allowed = allowed | {"derive"}
    wrong = sorted(m for m in package_graph()[module] if m and layer(m) not in allowed)
    assert not wrong, f"{module} imports {wrong} (layer {layer(module)!r} may import {sorted(allowed)})"


def test_package_rules():
    """The rules a newcomer should be able to rely on, stated once more by name."""
    for name, imports in package_graph().items():
        targets = {layer(m) for m in imports}
        if layer(name) in ("environment", "config"):
            assert "model" not in targets, name
        if layer(name) == "control":
            assert "sweeps" not in targets, name
        assert "cli" not in targets or name == "__main__", name
        if name != "cli" and layer(name) not in ("studies", "explore"):
            assert "studies" not in targets, name


def depth(graph: dict[str, set[str]]) -> dict[str, int]:
    """Modules on the longest import chain starting at each module (itself included)."""
    memo: dict[str, int] = {}

    def visit(node):
        if node not in memo:
            memo[node] = 1 + max((visit(n) for n in graph[node]), default=0)
        return memo[node]

    for node in graph:
        visit(node)
    return memo


def test_depth_counts_the_longest_chain():
    assert depth({"a": {"b", "c"}, "b": {"c"}, "c": set()}) == {"a": 3, "b": 2, "c": 1}


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m or "__init__")
def test_import_graph_depth(module):
    if module == "__main__":
        return  # the entry point of python -m: cli's depth + 1
    graph = {m: {n for n in deps if n} for m, deps in package_graph().items()}  # the namespace re-exports only
    assert depth(graph)[module] <= MAX_DEPTH, module


@pytest.mark.parametrize("module", MODULES, ids=lambda m: m or "__init__")
def test_module_size(module):
    path = SOURCE.joinpath(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    assert len(path.read_text().splitlines()) <= MAX_LINES, module


# --------------------------------------------------------------------------- private names

REPOSITORY = Path(__file__).resolve().parents[1]


def private_imports(path: Path) -> list[str]:
    """``from <flexaero_sym module> import _name`` and ``<module alias>._name`` uses in a file.

    A private name may be used inside its own module only; the package's ``__init__`` and
    ``_version`` are not private modules (``from ._version import __version__``).
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    found, aliases = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            ours = node.level or (node.module or "").split(".")[0] == PACKAGE
            if not ours:
                continue
            for alias in node.names:
                if alias.name.startswith("_") and not alias.name.startswith("__"):
                    found.append(f"{node.module}.{alias.name}")
                else:
                    aliases.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    aliases.add(alias.asname or alias.name.split(".")[0])
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in aliases | {"fx", PACKAGE}:
                found.append(ast.unparse(node))
    return found


def test_private_imports_finds_both_forms(tmp_path):
    path = tmp_path / "t.py"
    path.write_text("from flexaero_sym.model.models import _compiler, Model\n"
                    "from flexaero_sym.model import models\nmodels._LOADED\nModel._x\nobj._fine\n")
    assert private_imports(path) == ["flexaero_sym.model.models._compiler", "models._LOADED", "Model._x"]


def python_files():
    yield from (p for p in sorted(SOURCE.rglob("*.py")) if p.relative_to(SOURCE).parts[0] not in SKIP + ("derive",))
    for folder in ("tests", "bench", "examples"):
        if (REPOSITORY / folder).is_dir():
            yield from sorted((REPOSITORY / folder).rglob("*.py"))


@pytest.mark.parametrize("path", list(python_files()), ids=lambda p: p.name)
def test_no_private_name_crosses_a_module(path):
    if path.name == "test_imports.py":
        return  # its own example above
    assert private_imports(path) == [], path


# --------------------------------------------------------------------------- import cost

#: Libraries that ``import flexaero_sym`` and ``flexaero --help`` must not load: together they
#: took ~1.8 s of CPU per process (the CLI, every worker process, every test subprocess); the
#: modules that need one import it inside the function that uses it.
DEFERRED = ("scipy", "xarray", "pandas", "matplotlib", "plotly", "dash", "sympy", "jinja2", "dask")

LOADED_PROBE = """
import json, sys
def loaded():
    return sorted({name.split(".")[0] for name in sys.modules} & set(json.loads(sys.argv[1])))
"""


def loaded_after(code: str) -> list[str]:
    """The :data:`DEFERRED` top-level packages loaded once ``code`` ran in a fresh interpreter
    (``code`` ends by printing ``json.dumps(loaded())`` on its last line)."""
    result = subprocess.run([sys.executable, "-c", LOADED_PROBE + code, json.dumps(DEFERRED)],
                            capture_output=True, text=True, env=subprocess_env())
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.splitlines()[-1])


def test_importing_the_package_loads_no_heavy_library():
    assert loaded_after("import flexaero_sym\nprint(json.dumps(loaded()))") == []


def test_the_command_line_help_loads_no_heavy_library():
    code = ("from flexaero_sym.cli import main\n"
            "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(json.dumps(loaded()))")
    assert loaded_after(code) == []


def test_the_probe_sees_a_library_loaded_on_first_use():
    """The check above can fail: a function that needs SciPy loads it when called."""
    code = ("import numpy as np, flexaero_sym as fx\n"
            "fx.controllability.pbh(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]))\n"
            "print(json.dumps(loaded()))")
    assert loaded_after(code) == ["scipy"]
