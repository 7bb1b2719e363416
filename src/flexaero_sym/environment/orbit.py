"""The Keplerian ellipse of the system centre of mass through a perigee pass (docs/theory/pass.md §1).

The orbit is a given function of time: the attitude motion does not perturb it (the drag
ΔV of one shallow pass is ~1 m/s of ~8 km/s). Time ``t`` is measured from perigee passage.
Kepler's equation ``M = E − e sin E`` is solved by Newton's method, vectorized over time,
to machine precision.

Examples
--------
>>> orbit = Orbit.from_altitudes(130.0, 2000.0)
>>> state = orbit.at(0.0)
>>> round(float(state.altitude) / 1e3, 6), float(state.flight_path_angle)
(130.0, 0.0)
>>> round(float(state.speed), 3)
8303.023
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import FlexaeroError

__all__ = ["EARTH_RADIUS", "MU_EARTH", "Orbit", "OrbitState"]

MU_EARTH = 3.986004418e14  # m^3/s^2
EARTH_RADIUS = 6378137.0  # m (spherical Earth, equatorial radius)

# Newton on Kepler's equation converges quadratically from E0 = M + e sin M (e < 1);
# this many steps is far more than the ~5 needed for e < 0.9.
_KEPLER_MAX_ITER = 50


@dataclass(frozen=True)
class OrbitState:
    """The orbit at one time or an array of times (every field has the shape of ``t``).

    Attributes
    ----------
    t : ndarray
        Time from perigee, s.
    radius, altitude : ndarray
        ``r`` and ``h = r − R_E``, m.
    speed : ndarray
        ``V = sqrt(μ (2/r − 1/a))``, m/s.
    flight_path_angle : ndarray
        ``γ``, rad, positive climbing (after perigee).
    true_anomaly, true_anomaly_rate, true_anomaly_acceleration : ndarray
        ``ν`` (rad), ``ν̇ = sqrt(μ p)/r²`` (rad/s), ``ν̈ = −2 ṙ ν̇ / r`` (rad/s²).
    radial_rate : ndarray
        ``ṙ``, m/s.
    gravity_gradient : ndarray
        ``μ/r³``, 1/s².
    """

    t: np.ndarray
    radius: np.ndarray
    altitude: np.ndarray
    speed: np.ndarray
    flight_path_angle: np.ndarray
    true_anomaly: np.ndarray
    true_anomaly_rate: np.ndarray
    true_anomaly_acceleration: np.ndarray
    radial_rate: np.ndarray
    gravity_gradient: np.ndarray


@dataclass(frozen=True)
class Orbit:
    """A Keplerian ellipse about a spherical Earth, given by its perigee and apogee radii.

    Parameters
    ----------
    perigee_radius, apogee_radius : float
        ``r_p <= r_a``, m.
    mu : float, optional
        Gravitational parameter, m³/s².

    Examples
    --------
    >>> orbit = Orbit.from_altitudes(400.0, 400.0)
    >>> orbit.eccentricity, round(orbit.period / 60, 3)
    (0.0, 92.56)
    """

    perigee_radius: float
    apogee_radius: float
    mu: float = MU_EARTH

    def __post_init__(self):
        if not (0 < self.perigee_radius <= self.apogee_radius and np.isfinite(self.apogee_radius)):
            raise FlexaeroError(
                f"orbit needs 0 < perigee radius <= apogee radius, got {self.perigee_radius!r}, "
                f"{self.apogee_radius!r} m")

    @classmethod
    def from_altitudes(cls, perigee_altitude_km: float, apogee_altitude_km: float) -> Orbit:
        """The orbit with perigee and apogee altitudes in km above ``EARTH_RADIUS``."""
        return cls(EARTH_RADIUS + 1e3 * perigee_altitude_km, EARTH_RADIUS + 1e3 * apogee_altitude_km)

    @property
    def semi_major_axis(self) -> float:
        return (self.perigee_radius + self.apogee_radius) / 2

    @property
    def eccentricity(self) -> float:
        return (self.apogee_radius - self.perigee_radius) / (self.apogee_radius + self.perigee_radius)

    @property
    def semi_latus_rectum(self) -> float:
        return self.semi_major_axis * (1 - self.eccentricity**2)

    @property
    def mean_motion(self) -> float:
        """``n = sqrt(μ/a³)``, rad/s."""
        return float(np.sqrt(self.mu / self.semi_major_axis**3))

    @property
    def period(self) -> float:
        """``2π/n``, s."""
        return 2 * np.pi / self.mean_motion

    def eccentric_anomaly(self, t) -> np.ndarray:
        """Solve ``n t = E − e sin E`` for E (rad), to machine precision, elementwise.

        Parameters
        ----------
        t : float or array_like
            Time from perigee, s.

        Examples
        --------
        >>> orbit = Orbit.from_altitudes(130.0, 2000.0)
        >>> E = orbit.eccentric_anomaly([-600.0, 0.0, 600.0])
        >>> bool(np.allclose(E - orbit.eccentricity * np.sin(E), orbit.mean_motion * np.array([-600.0, 0.0, 600.0]),
        ...                  rtol=0, atol=1e-15))
        True
        """
        e = self.eccentricity
        mean = self.mean_motion * np.asarray(t, dtype=float)
        E = mean + e * np.sin(mean)
        for _ in range(_KEPLER_MAX_ITER):
            step = (E - e * np.sin(E) - mean) / (1 - e * np.cos(E))
            E = E - step
            if np.all(np.abs(step) <= 4 * np.finfo(float).eps * np.maximum(1.0, np.abs(E))):
                break
        return E

    def at(self, t) -> OrbitState:
        """The orbit at times ``t`` (s from perigee; scalar or array).

        Parameters
        ----------
        t : float or array_like
            Time from perigee, s.

        Returns
        -------
        OrbitState

        Examples
        --------
        >>> orbit = Orbit.from_altitudes(130.0, 2000.0)
        >>> s = orbit.at(np.array([-150.0, 150.0]))
        >>> bool(np.allclose(s.flight_path_angle[0], -s.flight_path_angle[1], rtol=1e-13))
        True
        """
        t = np.asarray(t, dtype=float)
        a, e, mu, p = self.semi_major_axis, self.eccentricity, self.mu, self.semi_latus_rectum
        E = self.eccentric_anomaly(t)
        r = a * (1 - e * np.cos(E))
        nu = 2 * np.arctan2(np.sqrt(1 + e) * np.sin(E / 2), np.sqrt(1 - e) * np.cos(E / 2))
        nu_dot = np.sqrt(mu * p) / r**2
        r_dot = np.sqrt(mu / p) * e * np.sin(nu)
        return OrbitState(
            t=t, radius=r, altitude=r - EARTH_RADIUS, speed=np.sqrt(mu * (2 / r - 1 / a)),
            flight_path_angle=np.arctan2(e * np.sin(nu), 1 + e * np.cos(nu)),
            true_anomaly=nu, true_anomaly_rate=nu_dot, true_anomaly_acceleration=-2 * r_dot * nu_dot / r,
            radial_rate=r_dot, gravity_gradient=mu / r**3,
        )

    def condition(self, t: float) -> tuple[float, ...]:
        """``(h, V, γ, ν̇, ν̈, μ/r³)`` at one time, in plain floats.

        Parameters
        ----------
        t : float
            Time from perigee, s.

        The same formulas as :meth:`at` with the :mod:`math` module: a simulation evaluates
        the orbit at every right-hand side, where NumPy's per-call overhead on scalars would
        cost more than the dynamics.

        Examples
        --------
        >>> orbit = Orbit.from_altitudes(130.0, 2000.0)
        >>> s = orbit.at(150.0)
        >>> fast = orbit.condition(150.0)
        >>> bool(np.allclose(fast, [s.altitude, s.speed, s.flight_path_angle, s.true_anomaly_rate,
        ...                         s.true_anomaly_acceleration, s.gravity_gradient], rtol=1e-14, atol=0))
        True
        """
        a, e, mu, p = self.semi_major_axis, self.eccentricity, self.mu, self.semi_latus_rectum
        mean = self.mean_motion * t
        E = mean + e * math.sin(mean)
        for _ in range(_KEPLER_MAX_ITER):
            step = (E - e * math.sin(E) - mean) / (1 - e * math.cos(E))
            E -= step
            if abs(step) <= 4 * 2.220446049250313e-16 * max(1.0, abs(E)):
                break
        r = a * (1 - e * math.cos(E))
        nu = 2 * math.atan2(math.sqrt(1 + e) * math.sin(E / 2), math.sqrt(1 - e) * math.cos(E / 2))
        nu_dot = math.sqrt(mu * p) / r**2
        r_dot = math.sqrt(mu / p) * e * math.sin(nu)
        return (r - EARTH_RADIUS, math.sqrt(mu * (2 / r - 1 / a)), math.atan2(e * math.sin(nu), 1 + e * math.cos(nu)),
                nu_dot, -2 * r_dot * nu_dot / r, mu / r**3)
