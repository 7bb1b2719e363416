"""Run the build-time generator (``derive/``) from the runtime, on request only.

The runtime never imports SymPy, except here, when a user asks for a boom count that was
not generated. ``derive/`` lives in the source tree beside ``src/``.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from .models import cache_dir, source_generated_dir


def _derive_package():
    root = source_generated_dir().parent
    if not (root / "derive" / "emit.py").is_file():
        raise RuntimeError(
            f"generating a model needs the flexaero-sym source tree (derive/ beside src/), "
            f"not found at {root}; install from a source checkout (pip install -e .)")
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    try:
        return importlib.import_module("derive.emit")
    except ImportError as exc:
        raise RuntimeError(f"generating a model needs SymPy and Jinja2: {exc}") from exc


def generate(n_booms: int, out_dir: str | Path | None = None, gas_surface: str = "paper",
             sensitivities: bool | None = None) -> dict:
    """Derive and emit the model for ``n_booms`` booms.

    Parameters
    ----------
    n_booms : int
        Number of booms, >= 1.
    out_dir : path, optional
        Folder that receives ``booms_N/``; default: the user cache, where
        :func:`flexaero_sym.load_model` finds it.
    gas_surface : {"paper", "sentman", "schaaf_chambre"}
        Gas-surface model of the boom plates.
    sensitivities : bool, optional
        Emit the ∂/∂p kernels behind :mod:`flexaero_sym.sensitivity` (default: N <= 4).

    Returns
    -------
    dict
        Seconds to derive and emit, op counts and the folder written.

    Examples
    --------
    >>> from flexaero_sym.generation import generate
    >>> report = generate(1, out_dir="/tmp/flexaero-doctest")  # doctest: +SKIP
    """
    if isinstance(n_booms, bool) or not isinstance(n_booms, int) or n_booms < 1:
        raise ValueError(f"--booms must be an integer >= 1, got {n_booms!r}")
    emit = _derive_package()
    target = Path(out_dir) if out_dir is not None else cache_dir() / "models"
    return emit.generate(n_booms, target, gas_surface, sensitivities)
