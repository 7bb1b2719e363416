"""Prove generated/ is in sync with derive/: regenerate every committed boom count in
memory and compare byte for byte (``make check-generated`` / ``python -m derive.check``).

``python -m derive.check --update`` rewrites generated/ instead (the golden-file switch).
"""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

from . import emit

GENERATED = Path(__file__).resolve().parents[1] / "generated"


def committed_boom_counts(root: Path = GENERATED) -> list[int]:
    return sorted(int(p.name.split("_")[1]) for p in root.glob("booms_*") if (p / "manifest.json").is_file())


def differences(n_booms: int, root: Path = GENERATED) -> list[str]:
    """Unified diffs between the committed files of booms_N and a fresh rendering."""
    folder = root / f"booms_{n_booms}"
    fresh, _ = emit.render(n_booms)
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
    counts = committed_boom_counts()
    if args.update:
        for n in counts:
            emit.generate(n, GENERATED)
        print(f"regenerated booms {counts}")
        return 0
    failures = [p for n in counts for p in differences(n)]
    for p in failures:
        print(p)
    print(f"generated/ {'OUT OF SYNC' if failures else 'in sync'} with derive/ for booms {counts}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
