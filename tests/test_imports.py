"""The package's import graph, function-level imports included, has no cycle.

An import inside a function still makes two modules depend on each other; it only hides
the cycle from Python's import machinery.  This test parses every module of
``flexaero_sym`` with :mod:`ast`, follows every ``import flexaero_sym.x`` and
``from . import x`` / ``from .x import y`` (at any depth of the module) to the package
module it names, and fails on any cycle of that graph.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import flexaero_sym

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


GRAPH = import_graph()


def test_graph_sees_module_function_level_and_relative_imports():
    assert {"sweep", "executors", "chunks", ""} <= set(GRAPH)  # "" is the package __init__
    assert {"chunks", "executors", "config"} <= GRAPH["sweep"]  # module level, relative
    assert "sweep" in GRAPH["cli"]  # only inside cmd_sweep
    assert "sweep" in GRAPH[""]  # from .sweep import load_dataset, ...


def test_cycles_finds_strongly_connected_modules():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("module", sorted(GRAPH), ids=lambda m: m or "__init__")
def test_no_import_cycle_through(module):
    for cycle in cycles(GRAPH):
        assert module not in cycle, f"import cycle: {' <-> '.join(cycle)}"


def test_runtime_never_imports_the_generator_or_sympy_at_module_level():
    for name in GRAPH:
        if name.startswith("derive") or name == "generation":
            continue
        assert not any(m.startswith("derive") for m in GRAPH[name]), name

