"""Prove generated/ is in sync with derive/: regenerate every committed boom count in
memory and compare byte for byte (``make check-generated`` / ``python -m derive.check``).

``python -m derive.check --update`` rewrites generated/ instead (the golden-file switch).
"""

from __future__ import annotations

import argparse
import difflib
import json
import sys
from pathlib import Path

from . import emit

GENERATED = Path(__file__).resolve().parents[1] / "generated"


def committed_models(root: Path = GENERATED) -> list[tuple[int, str]]:
    """(boom count, gas-surface model, sensitivities) of every committed model folder."""
    found = []
    for manifest in root.glob("booms_*/manifest.json"):
        data = json.loads(manifest.read_text())
        found.append((int(data["n_booms"]), data.get("gas_surface", "paper"), data.get("sensitivities")))
    return sorted(found)


def differences(n_booms: int, gas_surface: str = "paper", sensitivities=None, root: Path = GENERATED) -> list[str]:
    """Unified diffs between the committed files of one model and a fresh rendering."""
    folder = root / emit.folder_name(n_booms, gas_surface)
    fresh, _ = emit.render(n_booms, gas_surface, sensitivities)
    problems = []
    on_disk = {p.name for p in folder.iterdir() if p.is_file()}
    for extra in sorted(on_disk - fresh.keys()):
        problems.append(f"{folder / extra}: not produced by the generator")
    for name, text in sorted(fresh.items()):
        path = folder / name
        old = path.read_text(encoding="utf-8") if path.is_file() else ""
        if old != text:
            diff = difflib.unified_diff(old.splitlines(), text.splitlines(), str(path), "regenerated", lineterm="", n=1)
            problems.append("\n".join(list(diff)[:12]))
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--update", action="store_true", help="regenerate generated/ instead of checking")
    args = parser.parse_args(argv)
    models = committed_models()
    names = ", ".join(emit.folder_name(n, gas) for n, gas, _ in models)
    if args.update:
        for n, gas, sensitivities in models:
            emit.generate(n, GENERATED, gas, sensitivities)
        print(f"regenerated {names}")
        return 0
    failures = [p for n, gas, sensitivities in models for p in differences(n, gas, sensitivities)]
    for p in failures:
        print(p)
    print(f"generated/ {'OUT OF SYNC' if failures else 'in sync'} with derive/ for {names}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
