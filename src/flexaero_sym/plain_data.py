"""Plain data from NumPy values: what JSON and TOML files (saved designs, sweep plans, reports)
can hold."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["json_ready"]


def json_ready(value: Any) -> Any:
    """A JSON/TOML-able copy of ``value``: mappings to dicts, tuples and arrays to lists,
    NumPy scalars to Python numbers (what saved designs and sweep plans store).

    Parameters
    ----------
    value : Any
        Mappings, sequences, arrays and scalars, nested.

    Examples
    --------
    >>> json_ready({"a": (1, np.float64(2.5)), "b": np.array([[1, 2]])})
    {'a': [1, 2.5], 'b': [[1, 2]]}
    """
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value
