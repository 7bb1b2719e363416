"""The run's store of expensive test-side derivations, shared by the test files of one run.

Under ``make test`` each test file runs in one worker process, so a module-level cache does
not reach the next file that needs the same SymPy model or reference. :func:`stored` keeps a
picklable result under the run's cache (``XDG_CACHE_HOME``, which tests/conftest.py points
at a folder of the run, never the user's), keyed by the text of the sources that produce it
and the SymPy version: a changed source or SymPy derives afresh.
"""

from __future__ import annotations

import hashlib
import os
import pickle
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TypeVar

import sympy as sp

T = TypeVar("T")


def source_files(folder: Path) -> list[Path]:
    """Every file under ``folder`` (sorted; ``__pycache__`` left out): what a derivation reads."""
    return sorted(p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts)


def stored(name: str, sources: Iterable[Path], make: Callable[[], T]) -> T:
    """``make()``, read from the run's cache if a file of this run already derived it."""
    root = os.environ.get("XDG_CACHE_HOME")
    if not root:
        return make()
    digest = hashlib.sha256(sp.__version__.encode())
    for path in sources:
        digest.update(str(path.name).encode() + b"\0" + path.read_bytes())
    path = Path(root) / "flexaero-sym-tests" / f"{name}-{digest.hexdigest()[:16]}.pickle"
    if path.is_file():
        return pickle.loads(path.read_bytes())
    value = make()
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.tmp")
    partial.write_bytes(pickle.dumps(value))
    os.replace(partial, path)  # atomic: a worker reading beside this one gets all or nothing
    return value
