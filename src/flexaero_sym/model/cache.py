"""Where model files live: those shipped with the package (``generated/``), and what
flexaero-sym makes at run time, models generated on first use and compiled C libraries
(``$XDG_CACHE_HOME/flexaero-sym``)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

__all__ = ["cache_dir", "shipped_models_dir"]


def cache_dir() -> Path:
    """Root of flexaero-sym's user cache (``$XDG_CACHE_HOME/flexaero-sym``)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "flexaero-sym"


def shipped_models_dir() -> Path:
    """The models shipped with the package (``generated/`` of the repository)."""
    spec = importlib.util.find_spec("flexaero_sym.generated")
    if spec is not None and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    # A bare source checkout on PYTHONPATH: generated/ beside src/.
    return Path(__file__).resolve().parents[3] / "generated"
