"""The checks of plain function arguments (configuration keys have their own, in config.checks).

Examples
--------
>>> integer(3, "workers")
3
>>> positive_number(0.0, "t_end")
Traceback (most recent call last):
...
flexaero_sym.errors.InvalidInputError: t_end must be a finite number > 0, got 0.0
"""

from __future__ import annotations

import numbers

import numpy as np

from .errors import InvalidInputError

__all__ = ["integer", "positive_number"]


def integer(value, name: str, minimum: int = 1, error: type[Exception] = InvalidInputError) -> int:
    """``value`` as an int, or ``error`` naming ``name`` unless it is an integer >= ``minimum``.

    Parameters
    ----------
    value : object
    name : str
        The argument's name in the message (``"--booms"``, ``"workers"``, ...).
    minimum : int, optional
    error : type, optional
        The exception class raised (one message argument).

    Returns
    -------
    int

    Examples
    --------
    >>> integer(True, "draws")
    Traceback (most recent call last):
    ...
    flexaero_sym.errors.InvalidInputError: draws must be an integer >= 1, got True
    """
    if isinstance(value, bool) or not isinstance(value, (numbers.Integral, np.integer)) or value < minimum:
        raise error(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def positive_number(value, name: str, error: type[Exception] = InvalidInputError) -> float:
    """``value`` as a float, or ``error`` naming ``name`` unless it is a finite number > 0.

    Parameters
    ----------
    value : object
    name : str
    error : type, optional

    Returns
    -------
    float

    Examples
    --------
    >>> positive_number(1e-10, "rtol")
    1e-10
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value) or value <= 0:
        raise error(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)
