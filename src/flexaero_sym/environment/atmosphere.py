"""Density and mean molecular thermal speed along a pass (docs/theory/pass.md §2).

Each model maps the altitude ``h`` (m) to ``(ρ, c)``: density (kg/m³) and mean molecular
thermal speed ``c = sqrt(8 R T / (π M))`` (m/s), vectorized over ``h``. The free stream
itself is the orbital speed: an atmosphere co-rotating with the Earth, and winds, are not
modelled.

Examples
--------
>>> rho, c = exponential(np.array([130e3, 141.5e3]), ref_altitude=130e3, ref_density=6.7e-9,
...                      scale_height=11.5e3, thermal_speed=640.0)
>>> bool(np.allclose(rho, [6.7e-9, 6.7e-9 / np.e], rtol=1e-15)), c.tolist()
(True, [640.0, 640.0])
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from ..errors import ConfigError, FlexaeroError, OptionalDependencyError

__all__ = ["GAS_CONSTANT", "TableAtmosphere", "evaluate", "exponential", "msis", "thermal_speed"]

GAS_CONSTANT = 8.314462618  # J/(mol K)
# Molar masses (kg/mol) of the NRLMSIS species, in pymsis.Variable order N2 .. NO.
_MSIS_MOLAR_MASS = np.array([28.0134, 31.9988, 15.9994, 4.002602, 1.00794, 39.948, 14.0067, 15.9994, 30.0061]) * 1e-3


def thermal_speed(temperature, molar_mass):
    """Mean molecular speed of a Maxwellian gas, ``c = sqrt(8 R T / (π M))``, m/s.

    Parameters
    ----------
    temperature : float or array_like
        Temperature T, K.
    molar_mass : float or array_like
        Mean molar mass M, kg/mol.

    Examples
    --------
    >>> round(float(thermal_speed(288.15, 0.0289644)), 3)
    458.949
    """
    return np.sqrt(8 * GAS_CONSTANT * np.asarray(temperature) / (np.pi * np.asarray(molar_mass)))


def exponential(h, *, ref_altitude, ref_density, scale_height, thermal_speed):
    """``ρ = ρ_ref exp(−(h − h_ref)/H)`` with a constant thermal speed (all lengths in m).

    Parameters
    ----------
    h : float or array_like
        Altitude, m.
    ref_altitude, ref_density, scale_height : float
        ``h_ref`` (m), ``ρ_ref`` (kg/m³) and ``H`` (m).
    thermal_speed : float
        ``c``, m/s, the same at every altitude.

    Returns
    -------
    density, thermal_speed : ndarray
        Shape of ``h``.
    """
    h = np.asarray(h, dtype=float)
    return ref_density * np.exp(-(h - ref_altitude) / scale_height), np.full(h.shape, float(thermal_speed))


class TableAtmosphere:
    """A tabulated atmosphere: CSV columns altitude_km, density, temperature_K,
    mean_molar_mass_kg_per_mol (one header line allowed).

    ``log ρ``, ``T`` and ``M`` are interpolated by monotone piecewise-cubic Hermite
    polynomials (:class:`scipy.interpolate.PchipInterpolator`: no overshoot between
    samples, so a monotone table stays monotone). Altitudes outside the table are an error,
    not an extrapolation.

    Parameters
    ----------
    path : str or pathlib.Path
    key : str, optional
        Configuration key named in errors.
    """

    def __init__(self, path, key: str = "atmosphere.file"):
        import scipy.interpolate
        path = Path(path)
        try:
            data = np.genfromtxt(path, delimiter=",", comments="#", skip_header=0, dtype=float)
        except OSError as exc:
            raise ConfigError(f"{key}: cannot read the atmosphere table {path}: {exc}", key) from exc
        data = np.atleast_2d(data)
        if data.size and not np.isfinite(data[0]).all():
            data = data[1:]  # a header line
        if data.ndim != 2 or data.shape[1] != 4 or data.shape[0] < 2:
            raise ConfigError(
                f"{key}: {path} must have >= 2 rows of 4 columns (altitude_km, density, temperature_K, "
                f"mean_molar_mass_kg_per_mol), got shape {data.shape}", key)
        if not np.isfinite(data).all():
            raise ConfigError(f"{key}: {path} has a non-numeric or non-finite entry", key)
        altitude, density, temperature, molar = data.T
        if np.any(np.diff(altitude) <= 0):
            raise ConfigError(f"{key}: {path}: altitude_km must increase strictly down the table", key)
        for name, column in (("density", density), ("temperature_K", temperature),
                             ("mean_molar_mass_kg_per_mol", molar)):
            if np.any(column <= 0):
                raise ConfigError(f"{key}: {path}: {name} must be > 0 in every row", key)
        self.path = path
        self.altitude_range = (1e3 * altitude[0], 1e3 * altitude[-1])
        h = 1e3 * altitude
        self._log_density = scipy.interpolate.PchipInterpolator(h, np.log(density), extrapolate=False)
        self._temperature = scipy.interpolate.PchipInterpolator(h, temperature, extrapolate=False)
        self._molar_mass = scipy.interpolate.PchipInterpolator(h, molar, extrapolate=False)

    def __call__(self, h):
        h = np.asarray(h, dtype=float)
        low, high = self.altitude_range
        if np.any((h < low) | (h > high)):
            raise FlexaeroError(
                f"altitude {h[(h < low) | (h > high)].flat[0] / 1e3:.6g} km is outside the atmosphere table "
                f"{self.path} ({low / 1e3:g}..{high / 1e3:g} km); extend the table or shorten orbit.window")
        return np.exp(self._log_density(h)), thermal_speed(self._temperature(h), self._molar_mass(h))


def msis(h, *, date, latitude, longitude, f107, f107a, ap):
    """NRLMSIS 2.1 (``pymsis``) at one place and time for every altitude ``h`` (m).

    Total mass density, and ``c`` from the temperature and the mean molar mass of the
    species number densities.

    Parameters
    ----------
    h : float or array_like
        Altitudes, m.
    date : str
        ISO 8601 date/time (UTC).
    latitude, longitude : float
        Degrees.
    f107, f107a, ap : float
        Daily and 81-day F10.7 solar flux and the daily Ap index.

    Returns
    -------
    density, thermal_speed : ndarray
        kg/m³ and m/s, shape of ``h``.

    Raises
    ------
    OptionalDependencyError
        When ``pymsis`` is not installed (``pip install 'flexaero-sym[msis]'``).
    """
    try:
        import pymsis
    except ImportError as exc:
        raise OptionalDependencyError(
            "atmosphere.model = 'msis' needs the optional extra 'msis' (the pymsis package): "
            "pip install 'flexaero-sym[msis]'") from exc
    h = np.asarray(h, dtype=float)
    out = pymsis.calculate(np.datetime64(date.removesuffix("Z")), longitude, latitude, h.reshape(-1) / 1e3, f107, f107a,
                           [[ap] * 7]).reshape(h.shape + (11,))
    species = out[..., 1:10]
    molar = np.nansum(species * _MSIS_MOLAR_MASS, axis=-1) / np.nansum(species, axis=-1)
    return out[..., 0], thermal_speed(out[..., 10], molar)


def evaluate(table, h):
    """``(ρ, c)`` at altitudes ``h`` (m) for a validated ``[atmosphere]`` table with a ``model``.

    Configuration units (km for altitudes and scale heights) are converted here.

    Parameters
    ----------
    table : Mapping
        ``Config.atmosphere`` of a pass (its ``model`` and that model's inputs).
    h : float or array_like
        Altitudes, m.

    Returns
    -------
    density, thermal_speed : ndarray
        kg/m³ and m/s, shape of ``h``.

    Examples
    --------
    >>> table = {"model": "exponential", "ref_altitude": 130.0, "ref_density": 6.7e-9,
    ...          "scale_height": 11.5, "thermal_speed": 640.0}
    >>> [float(x) for x in evaluate(table, 130e3)]
    [6.7e-09, 640.0]
    """
    model = table["model"]
    if model == "exponential":
        return exponential(h, ref_altitude=1e3 * table["ref_altitude"], ref_density=table["ref_density"],
                           scale_height=1e3 * table["scale_height"], thermal_speed=table["thermal_speed"])
    if model == "table":
        return _table(table["file"])(h)
    if model == "msis":
        return msis(h, **{k: table[k] for k in ("date", "latitude", "longitude", "f107", "f107a", "ap")})
    raise ValueError(f"atmosphere model {model!r} has no altitude dependence")


@functools.lru_cache(maxsize=8)
def _table(path: str) -> TableAtmosphere:
    """One interpolant per file, not one per evaluation (a pass evaluates many times)."""
    return TableAtmosphere(path)
