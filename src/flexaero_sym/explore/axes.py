"""The stability map's axes: a configuration path, its range and spacing, and the defaults.

Examples
--------
>>> import flexaero_sym as fx
>>> x, y = default_axes(fx.load_config("paper_2boom"), points=3)
>>> y.values().round(3).tolist()
[0.1, 5.477, 300.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError

__all__ = ["DEFAULT_POINTS", "MAX_POINTS", "MapAxis", "default_axes", "default_axis"]

#: Points per axis of the map unless the user picks otherwise.
DEFAULT_POINTS = 100
#: At most this many per axis: a map is computed while the page waits (10^6 points take seconds).
MAX_POINTS = 1000


@dataclass(frozen=True)
class MapAxis:
    """One axis of the stability map.

    Attributes
    ----------
    path : str
        A configuration path of :meth:`flexaero_sym.Config.with_values` (``pair.neutral_angle``
        and ``boom_defaults.<key>`` included).
    start, stop : float
        Range in configuration units.
    points : int
    log : bool
        Logarithmic spacing (needs ``start, stop > 0``).
    """

    path: str
    start: float
    stop: float
    points: int = DEFAULT_POINTS
    log: bool = False

    def values(self) -> np.ndarray:
        """The grid values along this axis.

        Raises
        ------
        InvalidInputError
            For fewer than 2 points, equal ends or a logarithmic axis that does not stay above 0.

        Examples
        --------
        >>> MapAxis("body.area", 1.0, 100.0, 3, log=True).values().tolist()
        [1.0, 10.0, 100.0]
        """
        if not (isinstance(self.points, int) and 2 <= self.points <= MAX_POINTS):
            raise InvalidInputError(f"{self.path}: the map takes 2 to {MAX_POINTS} points per axis, "
                                    f"got {self.points!r}")
        if not (math.isfinite(self.start) and math.isfinite(self.stop)) or self.start == self.stop:
            raise InvalidInputError(f"{self.path}: the range needs two different finite ends, "
                                    f"got {self.start!r}..{self.stop!r}")
        if self.log:
            if self.start <= 0 or self.stop <= 0:
                raise InvalidInputError(f"{self.path}: a logarithmic axis needs ends > 0, "
                                        f"got {self.start!r}..{self.stop!r}")
            return np.geomspace(self.start, self.stop, self.points)
        return np.linspace(self.start, self.stop, self.points)


def default_axes(cfg, points: int = DEFAULT_POINTS) -> tuple[MapAxis, MapAxis]:
    """The paper's Fig 7 axes where they apply: symmetric pair angle ±θ_o, hub area S_b (log).

    A configuration with an odd number of booms gets boom 1's neutral angle instead of the pair.

    Parameters
    ----------
    cfg : flexaero_sym.Config
    points : int, optional
        Points per axis.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> x, y = default_axes(fx.load_config("paper_2boom"))
    >>> x.path, x.start, x.stop, y.path, y.log
    ('pair.neutral_angle', 1.0, 179.0, 'body.area', True)
    """
    angle = "pair.neutral_angle" if cfg.n_booms % 2 == 0 else "booms[0].neutral_angle"
    return MapAxis(angle, 1.0, 179.0, points), MapAxis("body.area", 0.1, 300.0, points, log=True)


def default_axis(cfg, path: str, points: int = DEFAULT_POINTS) -> MapAxis:
    """A range about the configuration's value of ``path``: a decade each way for a positive
    value, the angles' range for an angle, ±(``|value|`` or 1) otherwise.

    Parameters
    ----------
    cfg : flexaero_sym.Config
    path : str
    points : int, optional

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> default_axis(fx.load_config("paper_2boom"), "booms[0].stiffness")
    MapAxis(path='booms[0].stiffness', start=0.4, stop=40.0, points=100, log=True)
    """
    if path.endswith("neutral_angle"):
        return MapAxis(path, 1.0, 179.0, points) if path.startswith("pair.") else MapAxis(path, -179.0, 179.0, points)
    probe = "booms[0]." + path.split(".", 1)[1] if path.startswith("boom_defaults.") else path
    value = float(cfg.value(probe))
    if value > 0:
        return MapAxis(path, value / 10, value * 10, points, log=True)
    half = abs(value) or 1.0
    return MapAxis(path, value - half, value + half, points)
