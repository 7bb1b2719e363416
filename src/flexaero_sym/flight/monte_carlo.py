"""Monte Carlo of the pass: many dispersed nonlinear passes at once, and the odds that one fails.

Each draw flies the pass of :func:`flexaero_sym.simulate_pass` (sampled data, Runge–Kutta 4 on
the fused right-hand side, sensor noise, the LQG estimator, wheel torque and momentum limits)
or open loop (no torque), with its own dispersed craft and initial state
(:mod:`flexaero_sym.flight.dispersions`) and its own density realization
(:mod:`flexaero_sym.environment.perturbation`). The flight computer does not know the draw:
its estimator, operating points and schedule come from the nominal pass
(:func:`flexaero_sym.flight.dispersions.nominal_config`), as ``simulate_pass(draw, controller,
design_config=nominal)``.

The draws are flown in bulk: one state array of all the draws of a chunk, every Runge–Kutta
stage one call of the fused kernel on all of them, the estimator, the law and the limits as
array operations over the draws. Chunks of draws go to the sweep executors (local, processes,
dask); draw ``i`` takes its random numbers from its own stream keyed by ``(seed, i)``, so the
same seed gives the same numbers on every executor and for every chunk size.

Per draw: peak pointing error ``max |θ_b − θ_ref|``, peak boom deflection ``max |θ_n|``,
``max |u|``, time saturated, the drag Δv and the heat load of every surface (at the simulated
states, trapezoids over the samples: :mod:`flexaero_sym.flight.delta_v`, :mod:`flexaero_sym.flight.heating`),
and the failure flag of ``[requirements]`` (a diverged draw fails). Probabilities come with
95 % Clopper–Pearson intervals.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-20.0, 20.0]})
>>> res = fx.monte_carlo(cfg, draws=4, seed=1)
>>> res.dataset.sizes["draw"], res.to_json()["failures"]["count"]
(4, 0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .closed_loop import DEFAULT_SAMPLE_TIME, measurement_noise_scales, sampled_loop
from ..config.configuration import load_config
from ..plain_data import json_ready
from ..control.actuator import saturate
from ..control.controllers import Controller, load_controller
from ..control.design import require_planar
from .delta_v import drag, total_mass
from .dispersions import draw, failed, nominal_config, warn_clipped
from ..environment.condition import pass_atmosphere
from ..environment.perturbation import DensityFactor
from ..errors import ConfigError, ControllerError, InvalidInputError, OptionalDependencyError
from ..parallel import check_executor, map_tasks
from .heating import pass_heat_flux, surface_names
from ..model.models import model_for
from ..environment.orbit import Orbit
from ..validation import integer, positive_number

__all__ = ["MonteCarloResult", "fly_draws", "monte_carlo"]

#: Draws per task of the executors.
DEFAULT_CHUNK_SIZE = 500
#: Times of the percentile bands over the pass.
DEFAULT_BAND_POINTS = 241
PERCENTILES = (5.0, 50.0, 95.0)
# Samples whose flight conditions are evaluated at once (bounds the per-draw density arrays).
_BLOCK = 128
_CONDITION = ("V_o", "gamma", "omega_o", "omega_o_dot", "mu_r3")
_TABLES_IN_P = ("body", "booms", "gas_surface")


def _sample_times(cfg, controller, sample_time):
    if sample_time is None:
        sample_time = DEFAULT_SAMPLE_TIME if controller is None else \
            controller.weights.get("sample_time", DEFAULT_SAMPLE_TIME)
    sample_time = positive_number(sample_time, "sample_time")
    t0, t1 = cfg.orbit["window"]
    samples = max(1, math.ceil((t1 - t0) / sample_time - 1e-9))
    dt = (t1 - t0) / samples
    t = t0 + dt * np.arange(samples + 1)
    t[-1] = t1
    return t, dt


def _split(values):
    """The drawn values by where they act: the parameter vector, the atmosphere, the heating."""
    def table(path):
        return path.split(".")[0].split("[")[0]

    in_p = {k: v for k, v in values.items() if table(k) in _TABLES_IN_P}
    atmosphere = {k: v for k, v in values.items() if table(k) == "atmosphere"}
    thermal = {k.split(".", 1)[1]: v for k, v in values.items() if table(k) == "thermal"}
    return in_p, atmosphere, thermal


class _Density:
    """``ρ, c`` (D, n) of every draw at blocks of stage times: its atmosphere model times its factor."""

    def __init__(self, cfg, atmosphere_values, draws, stage_t, altitude):
        self.window, self.size = cfg.orbit["window"], draws.index.size
        self.tables = None
        if atmosphere_values:  # dispersed model inputs: one table per draw, evaluated block by block
            keys = {path.split(".", 1)[1]: values for path, values in atmosphere_values.items()}
            self.tables = [{**cfg.atmosphere, **{k: float(v[d]) for k, v in keys.items()}} for d in range(self.size)]
        else:
            self.rho, self.c = pass_atmosphere(cfg.atmosphere, None, self.window, stage_t, altitude)
        self.factors = None
        if cfg.perturbation is not None:
            spec = {k: cfg.perturbation[k] for k in ("sigma", "correlation_time", "time_step")}
            grids = [DensityFactor(**spec, window=self.window, seed=int(s)) for s in draws.perturbation_seeds]
            self.grid = grids[0].times
            self.factors = np.stack([g.values for g in grids])

    def block(self, index, stage_t, altitude):
        t = stage_t[index]
        if self.tables is not None:
            rho, c = (np.stack(v) for v in zip(*(pass_atmosphere(table, None, self.window, t, altitude[index])
                                                 for table in self.tables)))
        else:
            rho, c = (np.broadcast_to(v[index], (self.size, index.size)) for v in (self.rho, self.c))
        if self.factors is not None:
            # np.interp's own arithmetic (fp[j] + slope (t − xp[j])), on every draw's grid values
            j = np.clip(np.searchsorted(self.grid, t, side="right") - 1, 0, self.grid.size - 2)
            f0, f1 = self.factors[:, j], self.factors[:, j + 1]
            rho = rho * (f0 + (f1 - f0) / (self.grid[j + 1] - self.grid[j]) * (t - self.grid[j]))
        return rho, c


def fly_draws(cfg, controller, draws, *, sample_time=None, substeps=2, band_points=DEFAULT_BAND_POINTS,
              backend=None) -> dict:
    """Fly the draws of one chunk together; per-draw results and the histories at the band times.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        The dispersed configuration (one, with ``[orbit]``).
    controller : Controller or None
        ``None``: open loop.
    draws : flexaero_sym.flight.dispersions.Draws
        The draws to fly.
    sample_time, substeps : optional
        As for :func:`flexaero_sym.simulate_pass`.
    band_points : int, optional
        Times kept for the percentile bands.
    backend : {"c", "numpy"}, optional

    Returns
    -------
    dict of ndarray
        ``peak_pointing_error_deg``, ``peak_deflection_deg`` (D,), ``max_abs_torque`` (N m),
        ``saturated_time`` (s), ``delta_v`` (m/s), ``heat_load`` (D, S; J/m²), ``diverged``,
        ``band_t`` (s), ``pointing_error_deg`` (D, B) and ``deflection_deg`` (D, B, N).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> from flexaero_sym.flight.dispersions import draw
    >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-10.0, 10.0]})
    >>> out = fly_draws(cfg, None, draw(cfg, 0, 2, seed=0), band_points=5)
    >>> out["deflection_deg"].shape, out["heat_load"].shape
    ((2, 5, 2), (2, 3))
    """
    t, dt = _sample_times(cfg, controller, sample_time)
    substeps = integer(substeps, "substeps", minimum=1)
    model = model_for(cfg, backend)
    n_q, n, size = model.n_q, 2 * model.n_q, draws.index.size
    names = model.parameter_names
    in_p, in_atmosphere, in_thermal = _split(draws.values)
    batch = nominal_config(cfg).with_values(in_p) if in_p else nominal_config(cfg)
    thermal = {**cfg.thermal, **{k: np.asarray(v)[:, None, None] for k, v in in_thermal.items()}}  # (D, T, S)

    h_step = dt / substeps
    stage_t = t[0] + (h_step / 2) * np.arange(2 * substeps * (t.size - 1) + 1)
    orbit = Orbit.from_altitudes(cfg.orbit["perigee_altitude"], cfg.orbit["apogee_altitude"])
    s = orbit.at(stage_t)
    gravity = 1.0 if cfg.orbit["gravity_gradient"] else 0.0
    common = np.stack([s.speed, s.flight_path_angle, -s.true_anomaly_rate, -s.true_anomaly_acceleration,
                       gravity * s.gravity_gradient], axis=-1)
    common_cols, rho_col, c_col = [names.index(k) for k in _CONDITION], names.index("rho"), names.index("c")
    density = _Density(cfg, in_atmosphere, draws, stage_t, s.altitude)

    # The start: every draw's frozen trim at the window start (its own density there), plus its offset.
    rho0, c0 = density.block(np.array([0]), stage_t, s.altitude)
    start = batch.at_time(t[0], frozen=True).with_values(
        {"atmosphere.density": rho0[:, 0].copy(), "atmosphere.thermal_speed": c0[:, 0].copy()})
    p_buf = np.array(np.broadcast_to(model.parameter_array(start), (size, len(names))), dtype=float, order="C")
    xs = model.linearize(start, point="trim").x_op + draws.initial_state

    loop = None
    if controller is not None:
        loop = sampled_loop(nominal_config(cfg), controller, model, t, dt)
        scales = measurement_noise_scales(cfg, controller.measurements)
        rngs = [np.random.default_rng(int(seed)) for seed in draws.noise_seeds] if scales.any() else None
        x_hat = np.zeros((size, n))
    u_max, h_max = cfg.actuator["max_torque"], cfg.actuator["max_momentum"]
    h = np.full(size, float(cfg.actuator["initial_momentum"]))
    u_buf = np.zeros(size)
    rhs = model.bind_rhs(u_buf, p_buf)
    k1, k2, k3, k4 = (np.empty((size, n)) for _ in range(4))

    tally = _Tally(model, thermal, t, band_points, 0.0 if loop is None else loop.theta_ref, size)
    max_u, saturated = np.zeros(size), np.zeros(size)
    stride = 2 * substeps

    def set_condition(j, rho, c, jj):
        p_buf[:, common_cols] = common[j]
        p_buf[:, rho_col] = rho[:, jj]
        p_buf[:, c_col] = c[:, jj]

    with np.errstate(invalid="ignore", over="ignore"):
        for k0 in range(0, t.size, _BLOCK):
            k1_ = min(k0 + _BLOCK, t.size)
            index = np.arange(stride * k0, min(stride * k1_, stage_t.size - 1) + 1)
            rho, c = density.block(index, stage_t, s.altitude)
            states = np.empty((size, k1_ - k0, n))
            noise = None
            if loop is not None and rngs is not None:
                noise = np.stack([r.standard_normal((k1_ - k0, scales.size)) for r in rngs]) * scales
            for k in range(k0, k1_):
                base = stride * k
                set_condition(base, rho, c, base - index[0])
                states[:, k - k0] = xs
                u = np.zeros(size)
                if loop is not None:
                    x_op = loop.linear.x_op[k]
                    y = (xs - x_op) @ loop.measurement_matrix.T
                    if noise is not None:
                        y = y + noise[:, k - k0]
                    if controller.method == "lqg":
                        u_cmd = -(x_hat @ loop.K[k, 0])
                    else:
                        u_cmd = (y - loop.reference) @ loop.D[k, 0]
                    u = np.asarray(saturate(u_cmd, h, u_max, h_max, dt=dt), dtype=float).reshape(size)
                    max_u = np.maximum(max_u, np.abs(u))
                    if k < t.size - 1:
                        saturated += dt * (u != u_cmd)
                if k == t.size - 1:
                    break
                if loop is not None and controller.method == "lqg":
                    inputs = np.concatenate([u[:, None], y, np.ones((size, 1))], axis=1)
                    x_hat = x_hat @ loop.Phi[k].T + inputs @ loop.Gamma[k].T
                u_buf[:] = u
                for sub in range(substeps):
                    j = base + 2 * sub
                    rhs(xs, k1)
                    set_condition(j + 1, rho, c, j + 1 - index[0])
                    rhs(xs + (h_step / 2) * k1, k2)
                    rhs(xs + (h_step / 2) * k2, k3)
                    set_condition(j + 2, rho, c, j + 2 - index[0])
                    rhs(xs + h_step * k3, k4)
                    xs = xs + (h_step / 6) * (k1 + 2 * k2 + 2 * k3 + k4)  # the next substep starts at j + 2
                h = h - u * dt
            # The block's samples at their own conditions: drag, heating, peaks, band times, at once.
            at_samples = np.repeat(p_buf[:, None, :], k1_ - k0, axis=1)
            samples = np.arange(k0, k1_) * stride - index[0]
            at_samples[..., common_cols] = common[index[samples]]
            at_samples[..., rho_col], at_samples[..., c_col] = rho[:, samples], c[:, samples]
            tally.add(np.arange(k0, k1_), states, at_samples)
    return {**tally.result(), "max_abs_torque": max_u, "saturated_time": saturated}


class _Tally:
    """Per-draw peaks, Δv and heat loads (trapezoids over the samples) and the band-time histories."""

    def __init__(self, model, thermal, t, band_points, theta_ref, size):
        self.model, self.thermal, self.t, self.theta_ref = model, thermal, t, theta_ref
        self.band = np.unique(np.linspace(0, t.size - 1, min(integer(band_points, "band_points", minimum=2), t.size))
                              .round().astype(int))
        n_q = model.n_q
        self.band_theta = np.empty((size, self.band.size, n_q))
        self.peak_error, self.peak_deflection = np.zeros(size), np.zeros(size)
        self.delta_v, self.heat = np.zeros(size), np.zeros((size, n_q))
        self.mass = None
        self.last = None  # (time, deceleration, flux) of the previous block's last sample

    def add(self, k, states, p):
        import scipy.integrate
        n_q = self.model.n_q
        q, qd = states[..., :n_q], states[..., n_q:]
        if self.mass is None:
            self.mass = total_mass(self.model, p[:, 0])
        deceleration = drag(self.model, q, qd, p) / self.mass[:, None]
        flux = pass_heat_flux(self.model, self.thermal, q, qd, p)
        t = self.t[k]
        if self.last is not None:
            t = np.concatenate([[self.last[0]], t])
            deceleration = np.concatenate([self.last[1][:, None], deceleration], axis=1)
            flux = np.concatenate([self.last[2][:, None], flux], axis=1)
        if t.size > 1:
            self.delta_v += scipy.integrate.trapezoid(deceleration, t, axis=1)
            self.heat += scipy.integrate.trapezoid(flux, t, axis=1)
        self.last = (t[-1], deceleration[:, -1], flux[:, -1])
        self.peak_error = np.maximum(self.peak_error, np.abs(q[..., 0] - self.theta_ref).max(axis=1))
        self.peak_deflection = np.maximum(self.peak_deflection, np.abs(q[..., 1:]).max(axis=(1, 2)))
        inside = np.isin(self.band, k)
        self.band_theta[:, inside] = q[:, self.band[inside] - k[0]]

    def result(self) -> dict:
        diverged = ~np.isfinite(self.band_theta).all(axis=(1, 2)) | ~np.isfinite(self.delta_v)
        def nan_where(values):
            return np.where(diverged.reshape((-1,) + (1,) * (values.ndim - 1)), np.nan, values)

        return {"peak_pointing_error_deg": nan_where(np.degrees(self.peak_error)),
                "peak_deflection_deg": nan_where(np.degrees(self.peak_deflection)),
                "delta_v": nan_where(self.delta_v), "heat_load": nan_where(self.heat), "diverged": diverged,
                "band_t": self.t[self.band], "pointing_error_deg": np.degrees(self.band_theta[..., 0] - self.theta_ref),
                "deflection_deg": np.degrees(self.band_theta[..., 1:])}


def _chunk(config, controller, seed, start, stop, options):
    """One task of the executors: draws ``start..stop−1`` drawn and flown together."""
    cfg = load_config(config)
    ctrl = None if controller is None else Controller.from_dict(controller)
    draws = draw(cfg, start, stop, seed)
    out = fly_draws(cfg, ctrl, draws, **options)
    out["drawn"] = draws.values
    out["clipped"] = draws.clipped
    out["initial_state"] = draws.initial_state
    return out


def _clopper_pearson(count, total):
    import scipy.stats
    interval = scipy.stats.binomtest(int(count), int(total)).proportion_ci(0.95, method="exact")
    return [float(interval.low), float(interval.high)]


@dataclass(frozen=True)
class MonteCarloResult:
    """The dispersed passes: per-draw results, percentile bands and failure odds.

    Attributes
    ----------
    dataset : xarray.Dataset
        Over ``draw``: ``drawn`` (``draw`` × ``parameter``, configuration units),
        ``initial_offset`` (``draw`` × ``state``, rad and rad/s), ``peak_pointing_error_deg``,
        ``peak_deflection_deg``, ``max_abs_torque`` (N m), ``saturated_time`` (s), ``delta_v``
        (m/s), ``heat_load`` (``draw`` × ``surface``, J/m²), ``diverged``, ``failed`` and
        ``failed_<requirement>``; over ``percentile`` × ``t``: ``pointing_error_band`` (deg) and
        ``deflection_band`` (× ``boom``, deg); over ``requirement``: ``failure_count``,
        ``failure_probability``, ``failure_ci_low``, ``failure_ci_high`` (95 % Clopper–Pearson).
    """

    dataset: xr.Dataset

    def to_json(self) -> dict:
        """The ``flexaero montecarlo --json`` object (exactly these keys).

        ``draws``, ``seed``, ``failures`` (``count``, ``probability``, ``ci95``) and, each with
        ``p50``, ``p95``, ``p99`` and ``max`` over the draws, ``peak_pointing_error_deg``,
        ``peak_deflection_deg``, ``delta_v`` (m/s) and ``heat_load`` (J/m², the largest surface);
        ``null`` where diverged draws reach the percentile.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-10.0, 10.0]})
        >>> sorted(fx.monte_carlo(cfg, draws=2).to_json())
        ['delta_v', 'draws', 'failures', 'heat_load', 'peak_deflection_deg', 'peak_pointing_error_deg', 'seed']
        """
        ds = self.dataset
        overall = ds["failure_count"].sel(requirement="any")

        def spread(values):
            # A diverged draw has no finite value: its percentiles above it are null (JSON has no inf).
            values = np.sort(np.where(np.isfinite(values), values, np.inf))
            q = [float(x) for x in np.percentile(values, [50, 95, 99, 100], method="linear")]
            return {k: (v if math.isfinite(v) else None) for k, v in zip(("p50", "p95", "p99", "max"), q)}

        return {"draws": int(ds.sizes["draw"]), "seed": int(ds.attrs["seed"]),
                "failures": {"count": int(overall), "probability": float(ds["failure_probability"].sel(requirement="any")),
                             "ci95": [float(ds["failure_ci_low"].sel(requirement="any")),
                                      float(ds["failure_ci_high"].sel(requirement="any"))]},
                "peak_pointing_error_deg": spread(ds["peak_pointing_error_deg"]),
                "peak_deflection_deg": spread(ds["peak_deflection_deg"]),
                "delta_v": spread(ds["delta_v"]), "heat_load": spread(ds["heat_load"].max("surface"))}

    def save(self, path) -> Path:
        """Write the dataset: NetCDF (``.nc``) or zarr (``.zarr``, the optional ``zarr`` package).

        Parameters
        ----------
        path : str or pathlib.Path

        Examples
        --------
        >>> import tempfile, pathlib
        >>> import flexaero_sym as fx
        >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-10.0, 10.0]})
        >>> out = fx.monte_carlo(cfg, draws=2).save(pathlib.Path(tempfile.mkdtemp()) / "mc.nc")
        >>> import xarray as xr; int(xr.open_dataset(out).sizes["draw"])
        2
        """
        path = Path(path)
        ds = self.dataset.drop_dims([d for d, n in self.dataset.sizes.items() if n == 0])  # nothing dispersed
        for name in ds.data_vars:  # NetCDF has no bool type
            if ds[name].dtype == bool:
                ds[name] = ds[name].astype("int8")
        if path.suffix == ".nc":
            ds.to_netcdf(path)
        elif path.suffix == ".zarr":
            try:
                import zarr  # noqa: F401 (only its presence is checked here)
            except ImportError as exc:
                raise OptionalDependencyError("a .zarr output needs the optional zarr package: "
                                              "pip install 'flexaero-sym[dask]'") from exc
            ds.to_zarr(path, mode="w")
        else:
            raise InvalidInputError(f"out must end in .nc or .zarr, got {str(path)!r}")
        return path

    def plot(self, path) -> None:
        """Save the figure: histograms with the limits, and p5/p50/p95 bands over the pass.

        Parameters
        ----------
        path : str or pathlib.Path
            Output file; the format follows the suffix.
        """
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        ds = self.dataset
        fig = Figure(figsize=(11, 8), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(2, 3)
        for ax, name, limit, label in (
                (axes[0, 0], "peak_pointing_error_deg", ds.attrs["max_pointing_error_deg"], "peak pointing error (deg)"),
                (axes[0, 1], "peak_deflection_deg", ds.attrs["max_deflection_deg"], "peak boom deflection (deg)"),
                (axes[0, 2], "heat_load", ds.attrs["max_heat_load"], "heat load, hottest surface (J/m²)")):
            values = ds[name].max("surface").values if name == "heat_load" else ds[name].values
            ax.hist(values[np.isfinite(values)], bins=30, color="C0", alpha=0.8)
            if math.isfinite(limit):
                ax.axvline(limit, color="C3", label=f"limit {limit:g}")
                ax.legend(fontsize="small")
            ax.set_xlabel(label)
            ax.set_ylabel("draws")
        axes[1, 2].hist(ds["delta_v"].values[np.isfinite(ds["delta_v"].values)], bins=30, color="C2", alpha=0.8)
        axes[1, 2].set_xlabel("Δv (m/s)")
        t = ds["t"].values
        for ax, band, label in ((axes[1, 0], ds["pointing_error_band"].values[..., None], "pointing error (deg)"),
                                (axes[1, 1], ds["deflection_band"].values, "boom deflection (deg)")):
            for i in range(band.shape[-1]):
                ax.fill_between(t, band[0, :, i], band[2, :, i], alpha=0.25, color=f"C{i}")
                ax.plot(t, band[1, :, i], color=f"C{i}", label="p50" if band.shape[-1] == 1 else f"boom {i + 1} p50")
            ax.set_xlabel("time from perigee (s)")
            ax.set_ylabel(label)
            ax.legend(fontsize="small")
        p = ds["failure_probability"].sel(requirement="any")
        fig.suptitle(f"{ds.sizes['draw']} dispersed passes, {ds.attrs['controller']}: P(fail) = {float(p):.3g} "
                     f"[{float(ds['failure_ci_low'].sel(requirement='any')):.3g}, "
                     f"{float(ds['failure_ci_high'].sel(requirement='any')):.3g}] (95 %); bands p5-p95")
        for ax in axes.flat:
            ax.grid(True, alpha=0.3)
        fig.savefig(path, dpi=110)


def monte_carlo(cfg, controller=None, draws=1000, seed=0, *, executor="local", workers=None, scheduler=None,
                chunk_size=DEFAULT_CHUNK_SIZE, sample_time=None, substeps=2, band_points=DEFAULT_BAND_POINTS,
                backend=None) -> MonteCarloResult:
    """Fly ``draws`` dispersed nonlinear passes (closed loop with ``controller``, else open loop).

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        One configuration with ``[orbit]``; its ``[dispersions]``, ``[atmosphere.perturbation]``
        (a new realization per draw), ``[sensors]``, ``[actuator]``, ``[thermal]`` and
        ``[requirements]`` apply.
    controller : Controller or path, optional
        A ``pd``, ``lqr`` or ``lqg`` design or schedule (:func:`flexaero_sym.simulate_pass`);
        ``None``: open loop (no torque).
    draws : int
        N >= 1.
    seed : int
        Root seed: draw ``i`` uses the stream keyed by ``(seed, i)``.
    executor : {"local", "processes", "dask"}
        Where the chunks run (:func:`flexaero_sym.parallel.map_tasks`).
    workers : int, optional
        Processes (or local threads) of the executor.
    scheduler : str or distributed.Client, optional
        For ``executor="dask"``.
    chunk_size : int, optional
        Draws flown together per task (default 500).
    sample_time, substeps : optional
        As for :func:`flexaero_sym.simulate_pass` (open loop: 0.1 s).
    band_points : int, optional
        Times of the percentile bands (default 241).
    backend : {"c", "numpy"}, optional

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    flexaero_sym.errors.ConfigError
        Without ``[orbit]``, or for dispersions the bulk pass cannot fly.
    InvalidInputError
        For a bad ``draws``, ``seed``, ``chunk_size`` or ``band_points``.
    flexaero_sym.ControllerError
        For a ``saturating`` design (its nested law is flown one pass at a time:
        :func:`flexaero_sym.simulate_pass`).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-20.0, 20.0]})
    >>> ctrl = fx.design_controller(cfg.at_time(0.0, frozen=True), "lqg")
    >>> ds = fx.monte_carlo(cfg, ctrl, draws=3, seed=2).dataset
    >>> ds["pointing_error_band"].sizes["percentile"], bool((ds["delta_v"] > 0).all())
    (3, True)
    """
    cfg = require_planar(load_config(cfg).require_single("a Monte Carlo of the pass"), "a Monte Carlo of the pass")
    if cfg.orbit is None:
        raise ConfigError("orbit: monte_carlo needs a configuration with an [orbit] section", "orbit")
    draws = integer(draws, "draws", minimum=1)
    seed = integer(seed, "seed", minimum=0)
    chunk_size = integer(chunk_size, "chunk_size", minimum=1)
    integer(band_points, "band_points", minimum=2)
    check_executor(executor, scheduler, workers)
    if controller is not None:
        controller = load_controller(controller)
        if controller.method == "saturating":
            raise ControllerError("controller: monte_carlo flies pd, lqr and lqg designs in bulk; fly a saturating "
                                  "design with simulate_pass", "controller")
    draw(cfg, 0, 0, seed)  # the dispersed paths, checked in the client
    backend = model_for(cfg, backend).backend
    options = {"sample_time": sample_time, "substeps": substeps, "band_points": band_points, "backend": backend}
    config = json_ready(cfg.to_dict())
    payload = None if controller is None else controller.to_dict()
    tasks = [(config, payload, seed, s, min(s + chunk_size, draws), options) for s in range(0, draws, chunk_size)]
    parts = map_tasks(_chunk, tasks, executor=executor, workers=workers, scheduler=scheduler)
    warn_clipped({path: sum(p["clipped"][path] for p in parts) for path in parts[0]["clipped"]})
    return MonteCarloResult(_dataset(cfg, controller, seed, parts))


def _dataset(cfg, controller, seed, parts) -> xr.Dataset:
    import xarray as xr
    def joined(name):
        return np.concatenate([p[name] for p in parts])

    paths = list(parts[0]["drawn"])
    drawn = np.stack([np.concatenate([p["drawn"][k] for p in parts]) for k in paths], axis=-1) if paths else \
        np.zeros((sum(p["delta_v"].size for p in parts), 0))
    heat = joined("heat_load")
    verdict = failed(cfg.requirements, joined("peak_pointing_error_deg"), joined("peak_deflection_deg"), heat)
    verdict = {k: v | joined("diverged") for k, v in verdict.items()}
    total = heat.shape[0]
    requirements = ["any", "pointing", "deflection", "heat_load"]
    counts = np.array([int(verdict[r].sum()) for r in requirements])
    ci = np.array([_clopper_pearson(c, total) for c in counts])
    pointing, deflection = joined("pointing_error_deg"), joined("deflection_deg")
    with np.errstate(invalid="ignore"):
        pointing_band = np.nanpercentile(pointing, PERCENTILES, axis=0)
        deflection_band = np.nanpercentile(deflection, PERCENTILES, axis=0)
    n_booms = cfg.n_booms
    per_draw = {name: ("draw", joined(name), {"units": unit}) for name, unit in (
        ("peak_pointing_error_deg", "deg"), ("peak_deflection_deg", "deg"), ("max_abs_torque", "N m"),
        ("saturated_time", "s"), ("delta_v", "m/s"))}
    limits = cfg.requirements
    return xr.Dataset(
        {
            "drawn": (("draw", "parameter"), drawn, {"description": "drawn values, configuration units"}),
            "initial_offset": (("draw", "state"), joined("initial_state"), {"units": "rad, rad/s"}),
            **per_draw,
            "heat_load": (("draw", "surface"), heat, {"units": "J/m^2"}),
            "diverged": ("draw", joined("diverged")),
            "failed": ("draw", verdict["any"]),
            **{f"failed_{r}": ("draw", verdict[r]) for r in requirements[1:]},
            "pointing_error_band": (("percentile", "t"), pointing_band, {"units": "deg"}),
            "deflection_band": (("percentile", "t", "boom"), deflection_band, {"units": "deg"}),
            "failure_count": ("requirement", counts),
            "failure_probability": ("requirement", counts / total),
            "failure_ci_low": ("requirement", ci[:, 0], {"description": "95 % Clopper-Pearson"}),
            "failure_ci_high": ("requirement", ci[:, 1], {"description": "95 % Clopper-Pearson"}),
        },
        coords={"draw": np.arange(total), "parameter": paths, "state": list(cfg.state_names),
                "surface": surface_names(n_booms), "t": ("t", parts[0]["band_t"], {"units": "s from perigee"}),
                "percentile": list(PERCENTILES), "boom": np.arange(1, n_booms + 1), "requirement": requirements},
        attrs={"seed": seed, "source": cfg.source or "", "controller": "open loop" if controller is None else
               f"{controller.method}{' schedule' if controller.scheduled else ''}",
               "max_pointing_error_deg": limits["max_pointing_error_deg"],
               "max_deflection_deg": limits["max_deflection_deg"], "max_heat_load": limits["max_heat_load"],
               "caveat": "the flight computer knows the nominal pass; free stream = orbital speed"},
    )
