"""Where flexaero-sym keeps what it makes at run time: models generated on first use and
compiled C libraries (``$XDG_CACHE_HOME/flexaero-sym``)."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_dir"]


def cache_dir() -> Path:
    """Root of flexaero-sym's user cache (``$XDG_CACHE_HOME/flexaero-sym``)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "flexaero-sym"
