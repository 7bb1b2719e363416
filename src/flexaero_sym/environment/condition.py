"""The flight condition of a pass at time t: the one place where the orbit and the atmosphere
become the model's flight parameters (docs/theory/pass.md §1-4).

:func:`flight_condition` reads the plain ``[orbit]`` and ``[atmosphere]`` tables of a
configuration; :meth:`Config.at_time <flexaero_sym.config.configuration.Config.at_time>`,
both simulations (through :class:`~flexaero_sym.simulation.pass_parameters.PassParameters`),
the frozen-time pass and the gain schedules all take their condition from it, so a sign
error here shows in every one of them at once.  :func:`dynamic_pressure` is ``q̄ = ½ ρ V²``.

Examples
--------
>>> orbit = {"perigee_altitude": 130.0, "apogee_altitude": 2000.0, "gravity_gradient": True}
>>> atmosphere = {"model": "exponential", "ref_altitude": 130.0, "ref_density": 6.7e-9,
...               "scale_height": 11.5, "thermal_speed": 640.0}
>>> c = flight_condition(orbit, atmosphere, 0.0)
>>> round(c.flight_path_angle, 12), float(c.density)
(0.0, 6.7e-09)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .atmosphere import evaluate
from .orbit import Orbit
from .perturbation import density_factor, time_table

__all__ = ["FlightCondition", "dynamic_pressure", "flight_condition", "pass_atmosphere"]


@dataclass(frozen=True)
class FlightCondition:
    """The flight condition at time(s) ``t`` (floats for one time, else arrays of its shape).

    Attributes
    ----------
    t : float or numpy.ndarray
        Seconds from perigee passage.
    altitude : float or numpy.ndarray
        m.
    density, speed, thermal_speed : float or numpy.ndarray
        ρ (kg/m³), the free-stream speed V_o = the orbital speed (m/s), c (m/s).
    flight_path_angle : float or numpy.ndarray
        γ, rad.
    orbit_rate, orbit_acceleration : float or numpy.ndarray
        The frame's angular rate ω_o = −ν̇ (rad/s) and acceleration −ν̈ (rad/s²).
    gravity_gradient : float or numpy.ndarray
        μ/r³ (1/s²), or 0 where the configuration turns the gravity gradient off.
    """

    t: float | np.ndarray
    altitude: float | np.ndarray
    density: float | np.ndarray
    speed: float | np.ndarray
    thermal_speed: float | np.ndarray
    flight_path_angle: float | np.ndarray
    orbit_rate: float | np.ndarray
    orbit_acceleration: float | np.ndarray
    gravity_gradient: float | np.ndarray

    @property
    def dynamic_pressure(self) -> float | np.ndarray:
        """q̄ = ½ ρ V² (Pa)."""
        return 0.5 * self.density * self.speed**2


def flight_condition(orbit: dict, atmosphere: dict, t, perturbation: dict | None = None) -> FlightCondition:
    """The flight condition of a pass at time(s) ``t`` from its ``[orbit]`` and ``[atmosphere]``.

    Parameters
    ----------
    orbit : Mapping
        A validated ``[orbit]`` table (``perigee_altitude``, ``apogee_altitude`` in km,
        ``gravity_gradient``).
    atmosphere : Mapping
        A validated ``[atmosphere]`` table with a ``model`` (see
        :func:`flexaero_sym.environment.atmosphere.evaluate`).
    t : float or array_like
        Seconds from perigee passage.  A Python or NumPy scalar takes the scalar path of
        :meth:`~flexaero_sym.environment.orbit.Orbit.condition` (plain floats: a simulation
        asks at every right-hand side).
    perturbation : Mapping or None, optional
        A validated ``[atmosphere.perturbation]`` table (``Config.perturbation``): the density
        is multiplied by its realization over ``orbit["window"]``
        (:func:`pass_atmosphere`); ``None``: the model's.

    Returns
    -------
    FlightCondition

    Examples
    --------
    >>> orbit = {"perigee_altitude": 130.0, "apogee_altitude": 2000.0, "gravity_gradient": False}
    >>> atmosphere = {"model": "exponential", "ref_altitude": 130.0, "ref_density": 6.7e-9,
    ...               "scale_height": 11.5, "thermal_speed": 640.0}
    >>> c = flight_condition(orbit, atmosphere, [0.0, 150.0])
    >>> c.gravity_gradient.tolist(), bool(c.orbit_rate[0] < 0)
    ([0.0, 0.0], True)
    """
    path = Orbit.from_altitudes(orbit["perigee_altitude"], orbit["apogee_altitude"])
    gravity = 1.0 if orbit["gravity_gradient"] else 0.0
    if np.ndim(t) == 0:
        altitude, speed, gamma, nu_dot, nu_ddot, mu_r3 = path.condition(float(t))
        density, thermal = pass_atmosphere(atmosphere, perturbation, orbit.get("window"), float(t), altitude)
        return FlightCondition(float(t), altitude, float(density), speed, float(thermal), gamma,
                               -nu_dot, -nu_ddot, gravity * mu_r3)
    s = path.at(t)
    density, thermal = pass_atmosphere(atmosphere, perturbation, orbit.get("window"), s.t, s.altitude)
    return FlightCondition(s.t, s.altitude, density, s.speed, thermal, s.flight_path_angle,
                           -s.true_anomaly_rate, -s.true_anomaly_acceleration, gravity * s.gravity_gradient)


def pass_atmosphere(atmosphere, perturbation, window, t, altitude):
    """``(ρ, c)`` of a pass at times ``t`` and altitudes ``altitude``: the model, then the perturbation.

    Parameters
    ----------
    atmosphere : Mapping
        ``Config.atmosphere`` of a pass (its ``model`` and that model's inputs).
    perturbation : Mapping or None
        ``Config.perturbation``.
    window : (float, float)
        ``orbit.window``, s.
    t, altitude : float or array_like
        Times from perigee (s) and the altitudes there (m), of one shape.

    Returns
    -------
    density, thermal_speed : ndarray
        kg/m³ and m/s.

    Examples
    --------
    >>> table = {"model": "exponential", "ref_altitude": 130.0, "ref_density": 6.7e-9,
    ...          "scale_height": 11.5, "thermal_speed": 640.0}
    >>> [float(x) for x in pass_atmosphere(table, None, (-600.0, 600.0), 0.0, 130e3)]
    [6.7e-09, 640.0]
    """
    if atmosphere["model"] == "time_table":
        density = time_table(atmosphere["file"])(t)
        thermal = np.full(np.shape(density), float(atmosphere["thermal_speed"]))
    else:
        density, thermal = evaluate(atmosphere, altitude)
    factor = density_factor(perturbation, window)
    if factor is not None:
        density = density * factor(t)
    return density, thermal


def dynamic_pressure(cfg) -> np.ndarray | float:
    """Free-stream dynamic pressure ``q̄ = ½ ρ V_o²`` (Pa) of a configuration (or batch).

    Parameters
    ----------
    cfg : Config
        A configuration (or batch): anything with ``value("atmosphere.density")`` and
        ``value("atmosphere.speed")``; a pass's condition at time t is ``cfg.at_time(t)``.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> round(float(fx.dynamic_pressure(fx.default_config())), 6)
    0.230781
    """
    rho = np.asarray(cfg.value("atmosphere.density"), dtype=float)
    speed = np.asarray(cfg.value("atmosphere.speed"), dtype=float)
    value = 0.5 * rho * speed**2
    return float(value) if value.ndim == 0 else value
