"""Prove generated/ is in sync with derive/: regenerate every committed model in memory and
compare byte for byte (``make check-generated`` / ``python -m derive.check``).

Each model has two parts (``emit.PARTS``): the model itself, and its ∂/∂p sensitivity
kernels, which take about ten times longer to derive; both are rendered together (the model
and its Jacobians derived once) and every file of the folder is compared. ``--part model``
checks only the first (the test suite does this); the models are spread over ``--jobs``
processes, the slowest first. The emitted bytes depend on the SymPy version, so the check refuses
to run (exit status 2) under another SymPy than the manifests name.

``python -m derive.check --update`` rewrites generated/ instead (the golden-file switch).
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import sympy as sp

from . import eigen, emit

GENERATED = Path(__file__).resolve().parents[1] / "generated"
# The model folders: planar booms_N[_model]/ and spatial_booms_N[_model]/.
MANIFEST_PATTERNS = ("booms_*/manifest.json", "spatial_booms_*/manifest.json")


def _manifests(root: Path) -> list[Path]:
    return [m for pattern in MANIFEST_PATTERNS for m in root.glob(pattern)]


def committed_models(root: Path = GENERATED) -> list[tuple[int, str, bool, str]]:
    """(boom count, gas-surface model, sensitivities, kind) of every committed model folder."""
    found = []
    for manifest in _manifests(root):
        data = json.loads(manifest.read_text())
        found.append((int(data["n_booms"]), data.get("gas_surface", "paper"), bool(data.get("sensitivities")),
                      data.get("kind", "planar")))
    return sorted(found)


def sympy_mismatch(root: Path = GENERATED) -> str | None:
    """Why this SymPy cannot reproduce generated/ byte for byte (``None`` when it can)."""
    wanted = sorted({json.loads(m.read_text())["provenance"]["sympy_version"]
                     for m in _manifests(root)})
    if wanted and wanted != [sp.__version__]:
        return (f"generated/ was emitted with SymPy {', '.join(wanted)} but SymPy {sp.__version__} is "
                f"installed; the emitted bytes depend on the SymPy version: "
                f"pip install sympy=={wanted[-1]} to check (or regenerate with --update)")
    return None


def differences(n_booms: int, gas_surface: str = "paper", sensitivities=None, root: Path = GENERATED,
                parts: tuple[str, ...] = emit.PARTS, kind: str = "planar") -> list[str]:
    """Unified diffs between the committed files of one model's ``parts`` and a fresh rendering."""
    folder = root / emit.folder_name(n_booms, gas_surface, kind)
    fresh, _ = emit.render(n_booms, gas_surface, sensitivities, parts=parts, kind=kind)
    problems = []
    if set(parts) == set(emit.PARTS):
        expected = {name for names in emit.file_names(n_booms, gas_surface, sensitivities, kind).values()
                    for name in names}
        on_disk = {p.name for p in folder.iterdir() if p.is_file()}
        problems += [f"{folder / extra}: not produced by the generator" for extra in sorted(on_disk - expected)]
    for name, text in sorted(fresh.items()):
        path = folder / name
        old = path.read_text(encoding="utf-8") if path.is_file() else ""
        if old != text:
            diff = difflib.unified_diff(old.splitlines(), text.splitlines(), str(path), "regenerated", lineterm="", n=1)
            problems.append("\n".join(list(diff)[:12]))
    return problems


def _check_task(task) -> list[str]:
    n_booms, gas_surface, sensitivities, kind, parts, root = task
    return differences(n_booms, gas_surface, sensitivities, root=root, parts=parts, kind=kind)


def _update_task(model) -> None:
    n_booms, gas_surface, sensitivities, kind = model
    emit.generate(n_booms, GENERATED, gas_surface, sensitivities, kind)


def _cost(n_booms: int, kind: str, sensitivity: bool = False) -> int:
    """Rough CPU cost of one model's rendering, for packing the slowest first: per boom, about
    2 units for a planar model part, 7 more with its ∂/∂p part, 10 for a spatial model."""
    return (10 if kind == "spatial" else 9 if sensitivity else 2) * n_booms


def tasks(models, parts) -> list[tuple]:
    """One task per model: its ``parts`` in one rendering (the model and its Jacobians are
    derived once for both), the slowest first so that no process idles at the end."""
    todo = [(n, gas, sens, kind, tuple(p for p in parts if p == "model" or sens)) for n, gas, sens, kind in models]
    todo = [task for task in todo if task[4]]
    return sorted(todo, key=lambda t: (-_cost(t[0], t[3], "sensitivity" in t[4]), t[1], t[3]))


def check(parts=emit.PARTS, jobs: int | None = None, root: Path = GENERATED) -> list[str]:
    """Every difference between ``root`` and a fresh rendering of its models' ``parts``, and
    of its batched eigen-solvers (``root/eigensolvers``, milliseconds: always checked)."""
    todo = [task + (root,) for task in tasks(committed_models(root), parts)]
    jobs = min(jobs or os.cpu_count() or 1, max(len(todo), 1))
    solvers = eigen.differences(root / eigen.FOLDER)
    if jobs == 1:
        return solvers + [p for task in todo for p in _check_task(task)]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return solvers + [p for problems in pool.map(_check_task, todo) for p in problems]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--update", action="store_true", help="regenerate generated/ instead of checking")
    parser.add_argument("--part", choices=("all",) + emit.PARTS, default="all",
                        help="check only the model files or only the sensitivity kernels (default: all)")
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: one per CPU)")
    args = parser.parse_args(argv)
    models = committed_models()
    names = ", ".join(emit.folder_name(n, gas, kind) for n, gas, _, kind in models)
    if args.update:
        with ProcessPoolExecutor(max_workers=args.jobs or os.cpu_count()) as pool:
            list(pool.map(_update_task, sorted(models, key=lambda m: -_cost(m[0], m[3], m[2]))))
        eigen.update(GENERATED / eigen.FOLDER)
        print(f"regenerated {names} and {eigen.FOLDER}/")
        return 0
    mismatch = sympy_mismatch()
    if mismatch:
        print(mismatch, file=sys.stderr)
        return 2
    parts = emit.PARTS if args.part == "all" else (args.part,)
    failures = check(parts, args.jobs)
    for p in failures:
        print(p)
    what = "" if args.part == "all" else f" ({args.part} part)"
    print(f"generated/{what} {'OUT OF SYNC' if failures else 'in sync'} with derive/ for {names}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
