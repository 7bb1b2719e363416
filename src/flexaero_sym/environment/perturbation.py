"""Density dispersions along a pass: a mean-reverting log-density process and replayed profiles.

Two ways the density of a pass departs from a smooth model of ``ρ̄(h)``
(``docs/theory/pass.md §2``):

* ``[atmosphere.perturbation] model = "ou"``: ``ρ(t) = ρ̄(h(t)) · exp(δ(t) − σ²/2)`` with ``δ``
  an Ornstein–Uhlenbeck process of stationary standard deviation ``σ`` and correlation time
  ``τ``, drawn exactly on the time grid ``t_k = t_0 + k Δt`` over the window
  (``δ_0 ~ N(0, σ²)``, ``δ_{k+1} = δ_k e^{−Δt/τ} + σ √(1 − e^{−2Δt/τ}) ξ_k``), so
  ``E[exp(δ − σ²/2)] = 1`` at every grid time: the mean density is kept. Between grid points
  the factor ``exp(δ − σ²/2)`` is interpolated linearly (a convex combination of factors of
  mean one: the mean is kept there too, and the density stays positive). The draws come from
  :func:`numpy.random.default_rng` of the ``seed``: the same seed, the same realization, in the
  frozen-time analysis and in every simulation.
* ``[atmosphere] model = "time_table"``: a measured density profile replayed along time from
  perigee (CSV: ``time_s, density``; ``log ρ`` interpolated by monotone cubics), with a constant
  ``thermal_speed``.

Examples
--------
>>> import numpy as np
>>> factor = DensityFactor(sigma=0.2, correlation_time=30.0, time_step=1.0, window=(-60.0, 60.0), seed=3)
>>> f = factor(np.array([-60.0, 0.0, 60.0]))
>>> f.shape, bool((f > 0).all())
((3,), True)
"""

from __future__ import annotations

import dataclasses
import functools
import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError, InvalidInputError

__all__ = ["DensityFactor", "TimeTableAtmosphere", "density_factor", "ou_log_density", "time_table",
           "with_perturbation_seed"]

#: Grid step of the log-density process when ``time_step`` is not given, s.
DEFAULT_TIME_STEP = 1.0


def ou_log_density(n, time_step, sigma, correlation_time, rng) -> np.ndarray:
    """``δ_0..δ_{n−1}``: the stationary Ornstein–Uhlenbeck process sampled exactly every ``time_step``.

    Parameters
    ----------
    n : int
        Number of grid times.
    time_step : float
        ``Δt``, s.
    sigma : float
        Stationary standard deviation ``σ`` of ``δ`` (of ``ln ρ``).
    correlation_time : float
        ``τ``, s: ``corr(δ(t), δ(t + s)) = e^{−|s|/τ}``.
    rng : numpy.random.Generator
        The source of the ``n`` standard normal draws (``δ_0`` first).

    Returns
    -------
    ndarray, shape (n,)

    Examples
    --------
    >>> import numpy as np
    >>> d = ou_log_density(4, 1.0, 0.0, 10.0, np.random.default_rng(0))
    >>> d.tolist()
    [0.0, 0.0, 0.0, 0.0]
    """
    import scipy.signal
    xi = rng.standard_normal(n)
    decay = math.exp(-time_step / correlation_time)
    kick = sigma * math.sqrt(-math.expm1(-2 * time_step / correlation_time))
    delta = np.empty(n)
    delta[0] = sigma * xi[0]
    # A first-order linear recursion: scipy's lfilter runs it in C, with the initial state δ_0.
    if n > 1:
        delta[1:] = scipy.signal.lfilter([1.0], [1.0, -decay], kick * xi[1:], zi=[decay * delta[0]])[0]
    return delta


class DensityFactor:
    """``exp(δ(t) − σ²/2)`` of one realization, linear between the grid times.

    Parameters
    ----------
    sigma, correlation_time : float
        ``σ`` and ``τ`` (s) of :func:`ou_log_density`.
    time_step : float
        Grid step, s (the last step ends exactly at the window end).
    window : (float, float)
        Start and end of the grid, s from perigee.
    seed : int
        Seed of :func:`numpy.random.default_rng`.

    Examples
    --------
    >>> factor = DensityFactor(sigma=0.5, correlation_time=20.0, time_step=2.0, window=(0.0, 10.0), seed=1)
    >>> factor.times.tolist()
    [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    >>> bool(np.isclose(factor(3.0), 0.5 * (factor.values[1] + factor.values[2])))
    True
    """

    def __init__(self, *, sigma, correlation_time, time_step, window, seed):
        start, end = (float(w) for w in window)
        steps = max(1, math.ceil((end - start) / time_step - 1e-9))
        dt = (end - start) / steps
        self.times = start + dt * np.arange(steps + 1)
        self.times[-1] = end
        self.sigma = float(sigma)
        delta = ou_log_density(steps + 1, dt, sigma, correlation_time, np.random.default_rng(seed))
        self.log_values = delta - 0.5 * sigma**2
        self.values = np.exp(self.log_values)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        low, high = self.times[0], self.times[-1]
        tolerance = 1e-9 * max(1.0, abs(low), abs(high))
        if np.any((t < low - tolerance) | (t > high + tolerance)):
            raise InvalidInputError(
                f"t = {t[(t < low - tolerance) | (t > high + tolerance)].flat[0]:g} s is outside orbit.window "
                f"[{low:g}, {high:g}] s, where the density perturbation is drawn")
        return np.interp(t, self.times, self.values)


def density_factor(perturbation, window) -> DensityFactor | None:
    """The realization of a validated ``[atmosphere.perturbation]`` table (``None``: no perturbation).

    Parameters
    ----------
    perturbation : Mapping or None
        ``Config.perturbation``: ``model``, ``sigma``, ``correlation_time``, ``time_step``, ``seed``.
    window : (float, float)
        ``orbit.window``, s.

    Examples
    --------
    >>> f = density_factor({"model": "ou", "sigma": 0.1, "correlation_time": 10.0, "time_step": 1.0,
    ...                     "seed": 0}, (-5.0, 5.0))
    >>> f.times.size
    11
    """
    if perturbation is None:
        return None
    return _cached_factor(float(perturbation["sigma"]), float(perturbation["correlation_time"]),
                          float(perturbation["time_step"]), tuple(float(w) for w in window),
                          int(perturbation["seed"]))


@functools.lru_cache(maxsize=64)
def _cached_factor(sigma, correlation_time, time_step, window, seed):
    # One realization per (process, window, seed): at_time, the pass condition and the
    # frozen-time analysis of one configuration all read the same draws.
    return DensityFactor(sigma=sigma, correlation_time=correlation_time, time_step=time_step, window=window,
                         seed=seed)


class TimeTableAtmosphere:
    """A density profile along time from perigee: CSV columns ``time_s, density`` (a header line allowed).

    ``log ρ`` is interpolated by :class:`scipy.interpolate.PchipInterpolator` (monotone between
    samples); times outside the table are an error.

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
            data = np.atleast_2d(np.genfromtxt(path, delimiter=",", comments="#", dtype=float))
        except OSError as exc:
            raise ConfigError(f"{key}: cannot read the density profile {path}: {exc}", key) from exc
        if data.size and not np.isfinite(data[0]).all():
            data = data[1:]  # a header line
        if data.ndim != 2 or data.shape[1] != 2 or data.shape[0] < 2:
            raise ConfigError(f"{key}: {path} must have >= 2 rows of 2 columns (time_s, density), "
                              f"got shape {data.shape}", key)
        if not np.isfinite(data).all():
            raise ConfigError(f"{key}: {path} has a non-numeric or non-finite entry", key)
        time, density = data.T
        if np.any(np.diff(time) <= 0):
            raise ConfigError(f"{key}: {path}: time_s must increase strictly down the table", key)
        if np.any(density <= 0):
            raise ConfigError(f"{key}: {path}: density must be > 0 in every row", key)
        self.path = path
        self.time_range = (float(time[0]), float(time[-1]))
        self._log_density = scipy.interpolate.PchipInterpolator(time, np.log(density), extrapolate=False)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        low, high = self.time_range
        if np.any((t < low) | (t > high)):
            raise InvalidInputError(
                f"t = {t[(t < low) | (t > high)].flat[0]:g} s is outside the density profile {self.path} "
                f"({low:g}..{high:g} s from perigee); extend the profile or shorten orbit.window")
        return np.exp(self._log_density(t))


@functools.lru_cache(maxsize=8)
def time_table(path: str) -> TimeTableAtmosphere:
    """The density profile of ``atmosphere.file`` (``model = "time_table"``), read once per path.

    Parameters
    ----------
    path : str
        The CSV file (``time_s, density``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rho.csv"
    >>> _ = path.write_text("time_s,density\\n-10,1e-9\\n10,4e-9\\n")
    >>> round(float(time_table(str(path))(-10.0)), 15), time_table(str(path)).time_range
    (1e-09, (-10.0, 10.0))
    """
    return TimeTableAtmosphere(path)


def with_perturbation_seed(cfg, seed):
    """``cfg`` with ``atmosphere.perturbation.seed`` replaced (unchanged without a perturbation).

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        A configuration.
    seed : int
        The new seed (>= 0).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass")
    >>> with_perturbation_seed(cfg, 4) == cfg      # no perturbation: nothing to reseed
    True
    """
    if cfg.perturbation is None:
        return cfg
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(f"seed must be an integer >= 0, got {seed!r}")
    return dataclasses.replace(cfg, perturbation={**cfg.perturbation, "seed": int(seed)})
