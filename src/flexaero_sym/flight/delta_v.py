"""What a pass buys: the drag Δv, the orbit after it, and a campaign of passes.

The drag is the aerodynamic force on hub and booms (the generated ``hub_force`` and
``boom_force`` kernels, with the configuration's gas-surface model) against the craft's
velocity relative to the atmosphere, which in the orbital frame points along
``(cos γ, sin γ)`` (``docs/theory/pass.md §3``): ``D = −F · (cos γ, sin γ)``. The loss of
speed over the window is ``Δv = ∫ D / m_total dt`` (trapezoids on the time grid), with the
hub and boom masses. The pass does not perturb the orbit it flies (``docs/theory/pass.md §1``);
the orbit *after* it is the ellipse through the perigee with the speed there lowered by
``Δv`` (vis-viva: ``1/a' = 2/r_p − (v_p − Δv)²/μ``, ``r_a' = 2a' − r_p``).

Examples
--------
>>> perigee, apogee = orbit_after(130.0, 2000.0, 1.0)
>>> perigee, round(apogee, 1)
(130.0, 1995.4)
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidInputError
from ..environment.orbit import EARTH_RADIUS, MU_EARTH, Orbit

__all__ = ["drag", "orbit_after", "pass_delta_v", "total_mass"]


def total_mass(model, p) -> np.ndarray:
    """Hub plus boom masses, kg, from parameter vector(s) (..., n_params).

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    p : array_like, shape (..., n_params)

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> float(total_mass(model, model.parameter_array(fx.default_config())))    # hub 500 kg, booms 1 kg
    502.0
    """
    p = np.asarray(p, dtype=float)
    names = model.parameter_names
    columns = [names.index("m_b")] + [names.index(f"m_{i + 1}") for i in range(model.n_booms)]
    return p[..., columns].sum(axis=-1)


def drag(model, q, qd, p) -> np.ndarray:
    """Aerodynamic drag of hub and booms along the craft's air-relative velocity, N (...).

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    q, qd : array_like, shape (..., N+1)
        Angles (rad) and rates (rad/s).
    p : array_like, shape (..., n_params)
        Parameter vector(s) with the flight condition (``gamma`` the flight-path angle).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config())
    >>> bool(drag(model, np.zeros(3), np.zeros(3), p) > 0)
    True
    """
    p = np.asarray(p, dtype=float)
    force = np.asarray(model.hub_force(q, p)) + np.asarray(model.boom_force(q, qd, p)).sum(axis=-2)
    gamma = p[..., model.parameter_names.index("gamma")]
    # x along the local horizontal and z to the zenith: the last entry ((x, z) planar, (x, y, z) spatial)
    return -(force[..., 0] * np.cos(gamma) + force[..., -1] * np.sin(gamma))


def pass_delta_v(model, t, q, qd, p) -> float | np.ndarray:
    """``Δv = ∫ D / m_total dt`` over the times ``t`` (trapezoids), m/s.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    t : array_like, shape (T,)
        Times, s.
    q, qd : array_like, shape (..., T, N+1)
        Angles and rates at those times.
    p : array_like, shape (..., T, n_params)
        Parameter vectors at those times.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> p = np.repeat(model.parameter_array(fx.default_config())[None], 2, axis=0)
    >>> dv = pass_delta_v(model, [0.0, 10.0], np.zeros((2, 3)), np.zeros((2, 3)), p)
    >>> bool(np.isclose(dv, 10.0 * drag(model, np.zeros(3), np.zeros(3), p[0]) / total_mass(model, p[0])))
    True
    """
    import scipy.integrate
    deceleration = drag(model, q, qd, p) / total_mass(model, p)
    value = scipy.integrate.trapezoid(deceleration, np.asarray(t, dtype=float), axis=-1)
    return float(value) if np.ndim(value) == 0 else value


def orbit_after(perigee_altitude, apogee_altitude, delta_v, mu=MU_EARTH) -> tuple[float, float]:
    """Perigee and apogee altitudes (km) after lowering the perigee speed by ``delta_v`` (m/s).

    Parameters
    ----------
    perigee_altitude, apogee_altitude : float
        Before the pass, km.
    delta_v : float
        Speed lost at perigee, m/s (negative: gained).
    mu : float, optional
        Gravitational parameter, m³/s².

    Returns
    -------
    perigee_after_km, apogee_after_km : float
        When the new ellipse's far point falls below the old perigee (the craft enters), the
        two swap: the old perigee becomes the apogee.

    Raises
    ------
    InvalidInputError
        For a ``delta_v`` that leaves no bound orbit through the perigee, or a non-finite one.

    Examples
    --------
    >>> orbit_after(400.0, 400.0, 0.0)
    (400.0, 400.0)
    """
    if not math.isfinite(delta_v):
        raise InvalidInputError(f"delta_v must be finite, got {delta_v!r}")
    orbit = Orbit.from_altitudes(perigee_altitude, apogee_altitude)
    r_p = orbit.perigee_radius
    v_p = math.sqrt(mu * (2 / r_p - 1 / orbit.semi_major_axis)) - delta_v
    inverse_a = 2 / r_p - v_p**2 / mu
    if v_p <= 0 or inverse_a <= 0:
        raise InvalidInputError(f"delta_v = {delta_v!r} m/s leaves no bound orbit through the perigee")
    far = 2 / inverse_a - r_p
    if delta_v == 0:
        far = orbit.apogee_radius  # exactly: the round trip through vis-viva loses the last digits
    low, high = sorted((r_p, far))
    return (low - EARTH_RADIUS) / 1e3, (high - EARTH_RADIUS) / 1e3
