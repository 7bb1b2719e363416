"""The reaction wheel as an actuator: the commanded torque limited by the torque and the
momentum the wheel can still take (docs/theory/control.md §1).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["saturate"]


def saturate(u_cmd, h_w=0.0, max_torque=math.inf, max_momentum=math.inf, dt=None):
    """The wheel torque actually applied: docs/theory/control.md §1 limits on a commanded torque.

    ``|u| ≤ max_torque``; the wheel takes ``ḣ_w = −u``, so a torque that would push
    ``|h_w|`` past ``max_momentum`` is cut to zero in that direction (``u > 0`` is refused
    at ``h_w ≤ −h_max``, ``u < 0`` at ``h_w ≥ h_max``).

    Parameters
    ----------
    u_cmd, h_w : float or array_like
        Commanded torque (N m) and stored wheel momentum (N m s); broadcast together.
    max_torque, max_momentum : float, optional
        Limits (default unlimited).
    dt : float, optional
        For a sampled wheel (torque held for ``dt`` seconds): also limit ``u`` so that
        ``h_w − u dt`` stays within ``±max_momentum``.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> saturate(3.0, max_torque=1.0), saturate(-3.0, max_torque=1.0)
    (1.0, -1.0)
    >>> saturate(0.5, h_w=-2.0, max_momentum=2.0), saturate(-0.5, h_w=-2.0, max_momentum=2.0)
    (0.0, -0.5)
    """
    u = np.clip(np.asarray(u_cmd, dtype=float), -max_torque, max_torque)
    h = np.asarray(h_w, dtype=float)
    u = np.where(((h <= -max_momentum) & (u > 0)) | ((h >= max_momentum) & (u < 0)), 0.0, u)
    if dt is not None and math.isfinite(max_momentum):
        low = np.minimum((h - max_momentum) / dt, 0.0)   # u below this would push h_w past +h_max
        high = np.maximum((h + max_momentum) / dt, 0.0)  # u above this would push h_w past −h_max
        u = np.clip(u, low, high)
    return float(u) if u.ndim == 0 else u


def symmetric_clip(value, limit):
    return np.clip(value, -limit, limit)

