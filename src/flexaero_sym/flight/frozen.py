"""Frozen-time analysis of a perigee pass (docs/theory/pass.md §4): the condition, trim and modes over time.

At every time of a grid over ``orbit.window`` the flight condition is frozen
(:meth:`Config.at_time` with ``frozen=True``: ω_o held at its value, ω̇_o = 0), the craft is
trimmed there (static equilibrium relative to the orbital frame) and linearized about the
trim, all times in one batched evaluation. The result is an :class:`xarray.Dataset` over
``t``.

Frozen-time eigenvalues describe the motion only where the condition changes slowly
compared with the modes; :func:`flight_pass` says how fast it changes in ``notes``. The
free stream is the orbital speed: an atmosphere co-rotating with the Earth, and winds, are
not modelled.

Examples
--------
>>> import flexaero_sym as fx
>>> ds = fx.flight_pass(fx.load_config("paper_2boom_pass"), times=[-300.0, 0.0, 300.0])
>>> ds.sizes["t"], bool((ds["max_real_eigenvalue"] < 0).all())
(3, True)
>>> float(ds["altitude"].sel(t=0.0))
130.0
"""

from __future__ import annotations

import math

import numpy as np

from ..environment.condition import flight_condition
from ..errors import ConfigError, InvalidInputError
from ..model.models import model_for
from ..validation import integer

__all__ = ["flight_pass", "pass_to_json", "plot_pass"]

DEFAULT_POINTS = 241
# Where |d ln q̄/dt| / |λ|_min exceeds this, q̄ changes by more than 10 % within the slowest
# mode's own time 1/|λ|: that mode never sees a frozen condition (a conventional
# slowly-varying threshold; the ratio itself is in the dataset).
FROZEN_LIMIT = 0.1


def _times(cfg, times, points):
    if times is None:
        return np.linspace(*cfg.orbit["window"], integer(points, "points", minimum=2))
    t = np.array(times, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
        raise InvalidInputError("times must be a non-empty, strictly increasing 1-D sequence of finite times (s from perigee)")
    return t


def flight_pass(cfg, times=None, *, points: int = DEFAULT_POINTS, backend: str | None = None,
                controllability: bool = False, horizon: float | None = None, controller=None) -> xr.Dataset:
    """Frozen-time analysis of the pass of ``cfg`` over time.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        One configuration with an ``[orbit]`` section (no array values).
    times : array_like, optional
        Times from perigee, s, strictly increasing; default ``points`` evenly spaced times
        over ``orbit.window``.
    points : int, optional
        Number of default times (241).
    backend : {"c", "numpy"}, optional
        Default: C where a compiler exists (:func:`flexaero_sym.model.kernels.default_backend`).
    controllability : bool, optional
        Also the single-input controllability measures at every time: ``log10_doc``
        (Kalman, scaled log-domain), ``pbh_min`` (smallest PBH σ_min over the modes) and
        the finite-horizon Gramian measures ``gramian_lambda_min``,
        ``gramian_n_over_trace_inv``, ``gramian_det_root``.
    horizon : float, optional
        Gramian horizon, s (default: :func:`flexaero_sym.analysis.controllability.default_horizon`
        of the first time).
    controller : Controller or path, optional
        A design (one, or a schedule, :func:`flexaero_sym.design_schedule` with ``times``):
        adds its loop margins at every frozen time (:func:`flexaero_sym.control.margins.batch_margins`
        on the frozen linear model at the design's operating point; a schedule at that
        time's ``q̄``): ``gain_margin_db``, ``phase_margin_deg``, ``disk_margin`` and
        ``closed_loop_max_real_eigenvalue``.

    Returns
    -------
    xarray.Dataset
        Coordinates ``t`` (s from perigee), ``state`` (angles), ``mode``. Variables:
        ``altitude`` (km), ``density`` (kg/m³), ``speed`` (m/s), ``flight_path_angle``
        (deg), ``orbit_rate`` (ν̇, rad/s; the frame turns at ω_o = −ν̇),
        ``orbit_acceleration`` (ν̈, rad/s²), ``gravity_gradient`` (μ/r³ used, 1/s²),
        ``dynamic_pressure`` (Pa), ``thermal_speed`` (m/s), ``trim`` (rad, angles relative
        to the orbital frame), ``eigenvalues`` (complex, sorted), ``max_real_eigenvalue``
        (1/s), ``static_deflection`` (deg: the trim angles, the exact static deflection),
        ``condition_rate`` (``|d ln q̄/dt|``, 1/s), ``slowest_mode_rate`` (smallest nonzero
        ``|λ|``, 1/s), ``frozen_ratio`` (their quotient) and the controllability measures on
        request, the margins with ``controller``; ``heat_flux`` (``t`` × ``surface``: hub, boom_1..N;
        W/m², :mod:`flexaero_sym.flight.heating` at the frozen trim) and ``heat_load`` (per surface, J/m²,
        over the times with a frozen trim). ``attrs["notes"]`` is the report of how fast the condition changes
        relative to the slowest mode; ``attrs["delta_v"]`` (m/s, :mod:`flexaero_sym.flight.delta_v` at the
        frozen trim over the times that have one), ``attrs["perigee_after_km"]`` and ``attrs["apogee_after_km"]``
        the orbit after the pass. With ``[atmosphere.perturbation]`` the density (and everything
        that follows from it) is the perturbed one of the configuration's seed.

    Raises
    ------
    ConfigError
        Without an ``[orbit]`` section, or for a batched configuration.
    flexaero_sym.errors.TrimError
        Where no frozen trim exists.

    Notes
    -----
    The static deflection here is the frozen trim itself (``x_op − A⁻¹ F0`` with F0 = 0 at
    the trim), i.e. the nonlinear static deflection, not the neutral-point linear estimate
    of paper Fig 6. ``condition_rate`` is a finite-difference derivative of ``ln q̄`` on the
    time grid (second order, :func:`numpy.gradient`).
    """
    import xarray as xr
    if cfg.orbit is None:
        raise ConfigError("orbit: flight_pass needs a configuration with an [orbit] section", "orbit")
    if cfg.batch_shape:
        raise ConfigError(f"flight_pass takes one configuration; this one is batched {cfg.batch_shape}", None)
    t = _times(cfg, times, points)
    frozen = cfg.at_time(t, frozen=True)
    model = model_for(frozen, backend)
    lin, trimmed = _frozen_models(model, cfg, frozen, t)
    n_q = model.n_q
    eig = np.full(t.shape + (2 * n_q,), np.nan + 1j * np.nan)
    eig[trimmed] = lin.select(trimmed).eigenvalues()
    deflection = np.full(t.shape + (n_q,), np.nan)
    deflection[trimmed] = lin.select(trimmed).static_deflection(degrees=True)

    state = flight_condition(cfg.orbit, cfg.atmosphere, t, cfg.perturbation)
    density, thermal, pressure = state.density, state.thermal_speed, state.dynamic_pressure
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.abs(np.gradient(np.log(pressure), t)) if t.size > 1 else np.zeros_like(t)
        magnitude = np.abs(eig)
        slowest = np.where(magnitude > 1e-12, magnitude, np.inf).min(axis=-1)
        slowest[~trimmed] = np.nan
        ratio = rate / slowest

    ds = xr.Dataset(
        {
            "altitude": ("t", state.altitude / 1e3, {"units": "km"}),
            "density": ("t", density, {"units": "kg/m^3"}),
            "speed": ("t", state.speed, {"units": "m/s", "description": "orbital speed = free-stream speed"}),
            "flight_path_angle": ("t", np.degrees(state.flight_path_angle), {"units": "deg"}),
            "orbit_rate": ("t", -state.orbit_rate,
                           {"units": "rad/s", "description": "true-anomaly rate; the frame turns at -this"}),
            "orbit_acceleration": ("t", -state.orbit_acceleration, {"units": "rad/s^2"}),
            "gravity_gradient": ("t", frozen.value("flight.gravity_gradient"), {"units": "1/s^2"}),
            "dynamic_pressure": ("t", pressure, {"units": "Pa"}),
            "thermal_speed": ("t", thermal, {"units": "m/s"}),
            "trim": (("t", "state"), lin.x_op[:, :n_q], {"units": "rad"}),
            "eigenvalues": (("t", "mode"), eig, {"units": "1/s"}),
            "max_real_eigenvalue": ("t", eig.real.max(axis=-1), {"units": "1/s"}),
            "static_deflection": (("t", "state"), deflection, {"units": "deg"}),
            "trimmed": ("t", trimmed, {"description": "a frozen trim was found (else NaN results)"}),
            "condition_rate": ("t", rate, {"units": "1/s", "description": "|d ln(dynamic pressure)/dt|"}),
            "slowest_mode_rate": ("t", slowest, {"units": "1/s", "description": "smallest nonzero |lambda|"}),
            "frozen_ratio": ("t", ratio, {"units": "1"}),
        },
        coords={"t": ("t", t, {"units": "s", "description": "time from perigee passage"}),
                "state": list(model.state_names[:n_q]), "mode": np.arange(eig.shape[-1])},
        attrs={"source": cfg.source or "", "atmosphere_model": cfg.atmosphere["model"],
               # a string, not a list: NetCDF attributes hold no list of strings
               "state_names": ",".join(model.state_names), "backend": model.backend,
               "perigee_altitude_km": cfg.orbit["perigee_altitude"],
               "apogee_altitude_km": cfg.orbit["apogee_altitude"],
               "caveat": "free stream = orbital speed; Earth-co-rotating atmosphere and winds not modelled"},
    )
    _add_heating_and_delta_v(ds, model, cfg, frozen, lin.x_op)
    if controllability:
        _add_controllability(ds, lin.select(trimmed), trimmed, horizon)
    if controller is not None:
        _add_margins(ds, model, frozen, lin, controller)
    ds.attrs["notes"] = frozen_time_notes(ds)
    return ds


def _frozen_models(model, cfg, frozen, t):
    """Linear models about the frozen trim at every time, and where a trim exists.

    One batched trim first. Where the pitch stiffness of the frozen condition passes
    through zero (aerodynamic weathercock stiffness falling below a destabilizing gravity
    gradient on the climb-out) the equilibrium runs off to large angles and may not exist
    or sit on a boom edge-on to the flow. Then the times are bisected into batches until
    the failing times are isolated; those are reported as not trimmed (NaN results), not
    hidden.
    """
    from ..errors import EdgeOnError, TrimError
    from ..model.linear import LinearModel, held_angles

    try:
        return model.linearize(frozen, point="trim"), np.ones(t.shape, dtype=bool)
    except (TrimError, EdgeOnError):
        pass
    n, m = 2 * model.n_q, len(model.input_names)
    A, B, x_op = np.full(t.shape + (n, n), np.nan), np.full(t.shape + (n, m), np.nan), np.full(t.shape + (n,), np.nan)
    trimmed = np.zeros(t.shape, dtype=bool)
    pending = [np.arange(t.size)]
    while pending:
        index = pending.pop()
        try:
            lin = model.linearize(cfg.at_time(t[index], frozen=True), point="trim")
        except (TrimError, EdgeOnError):
            if index.size > 1:
                pending += [index[: index.size // 2], index[index.size // 2:]]
            continue
        A[index], B[index], x_op[index], trimmed[index] = lin.A, lin.B, lin.x_op, True
    return LinearModel(A, B, np.zeros(t.shape + (n,)), x_op, model.state_names, input_names=model.input_names,
                       held=held_angles(model)), trimmed


def _add_heating_and_delta_v(ds, model, cfg, frozen, x_op):
    """Heat flux and load of every surface, the drag Δv and the orbit after, at the frozen trim."""
    from .delta_v import orbit_after, pass_delta_v
    from .heating import heat_load, pass_heat_flux, surface_names

    t, n_q = ds["t"].values, model.n_q
    q, qd, p = x_op[:, :n_q], np.zeros_like(x_op[:, :n_q]), model.parameter_array(frozen)
    flux = pass_heat_flux(model, cfg.thermal, q, qd, p)
    ds.coords["surface"] = surface_names(model.n_booms)
    ds["heat_flux"] = (("t", "surface"), flux, {"units": "W/m^2", "description": "Schaaf-Chambre, at the trim"})
    # Times without a frozen trim (where the pitch stiffness crosses zero, at low q̄) are left out
    # of the integrals: the trapezoids bridge them.
    trimmed = ds["trimmed"].values
    load = np.full(flux.shape[1], np.nan)
    delta_v = math.nan
    if trimmed.sum() >= 2:
        load = heat_load(t[trimmed], flux[trimmed])
        delta_v = pass_delta_v(model, t[trimmed], q[trimmed], qd[trimmed], p[trimmed])
    ds["heat_load"] = ("surface", load, {"units": "J/m^2", "description": "over the trimmed times"})
    ds.attrs["delta_v"] = delta_v
    if np.isfinite(delta_v):
        ds.attrs["perigee_after_km"], ds.attrs["apogee_after_km"] = orbit_after(
            cfg.orbit["perigee_altitude"], cfg.orbit["apogee_altitude"], delta_v)
    else:  # fewer than two trimmed times: no drag to integrate
        ds.attrs["perigee_after_km"] = ds.attrs["apogee_after_km"] = math.nan


def _add_controllability(ds, lin, trimmed, horizon):
    from ..analysis import controllability as ctrb

    A, B = lin.A, lin.B
    if horizon is None:
        horizon = float(ctrb.default_horizon(A[0]))

    def over_time(values):
        out = np.full(trimmed.shape, np.nan)
        out[trimmed] = values
        return ("t", out)

    ds["log10_doc"] = over_time(ctrb.log10_degree_of_controllability(A, B))
    ds["log10_doc"].attrs["description"] = "log10 |det[B, AB, ...]|, Hadamard-normalized"
    ds["pbh_min"] = over_time(ctrb.pbh(A, B).least_sigma_min)
    ds["pbh_min"].attrs["description"] = "smallest PBH sigma_min over the modes"
    for name, values in ctrb.gramian_measures(A, B, horizon).as_dict().items():
        ds[f"gramian_{name}"] = over_time(values)
    ds.attrs["gramian_horizon_s"] = horizon


def _add_margins(ds, model, frozen, lin, controller):
    """The design's margins at every frozen time, on the model at its own operating point."""
    from ..environment.condition import dynamic_pressure
    from ..control.controllers import load_controller
    from ..control.margins import MARGIN_FIELDS, batch_margins

    controller = load_controller(controller)
    point = controller.design_point.get("operating_point", "neutral")
    if point != "trim":  # the trim models are the dataset's; other points are linearized here
        lin = model.linearize(frozen, point=point)
    values = batch_margins(lin, controller, dynamic_pressure(frozen))
    units = {"gain_margin_db": "dB", "phase_margin_deg": "deg", "disk_margin": "1",
             "closed_loop_max_real_eigenvalue": "1/s"}
    for name in MARGIN_FIELDS:
        ds[name] = ("t", values[name], {"units": units[name], "description": "loop broken at the wheel torque"
                                        if name != "closed_loop_max_real_eigenvalue" else "with the design"})
    ds.attrs["controller_method"] = controller.method
    ds.attrs["controller_operating_point"] = point
    ds.attrs["controller_scheduled"] = int(controller.scheduled)


def frozen_time_notes(ds) -> str:
    """Text: how fast the condition changes relative to the slowest mode over the pass."""
    t = ds["t"].values
    ratio = ds["frozen_ratio"].values
    rate = ds["condition_rate"].values
    slowest = ds["slowest_mode_rate"].values
    peak = float(ds["dynamic_pressure"].max())
    lines = [
        ("Frozen-time validity (docs/theory/pass.md §4): the flight condition changes with the time constant "
         "1/|d ln q̄/dt|; a frozen-time eigenvalue describes the motion only where that is long "
         "compared with the mode's own time 1/|λ|."),
        (f"Dynamic pressure peaks at {peak:.4g} Pa; its shortest time constant on the grid is "
         f"{1 / rate.max():.4g} s (at t = {t[int(np.argmax(rate))]:+.0f} s)." if rate.max() > 0 else
         f"Dynamic pressure {peak:.4g} Pa; one time only, no rate of change."),
    ]
    finite = np.isfinite(ratio)
    if finite.any():
        k = int(np.flatnonzero(finite)[np.argmax(ratio[finite])])
        lines.append(f"Slowest mode: |λ| = {slowest[k]:.4g} 1/s (time {1 / slowest[k]:.4g} s) at t = {t[k]:+.0f} s, "
                     f"where |d ln q̄/dt| / |λ|_min = {ratio[k]:.3g}.")
    untrimmed = ~ds["trimmed"].values
    if untrimmed.any():
        where = ", ".join(f"{x:+.0f}" for x in t[untrimmed]) if untrimmed.sum() <= 6 else \
            f"{t[untrimmed].min():+.0f} .. {t[untrimmed].max():+.0f}"
        lines.append(
            f"No frozen trim at {int(untrimmed.sum())} of {t.size} times (t = {where} s): the hub's pitch "
            "stiffness (aerodynamic weathercock against gravity gradient) passes through zero there "
            "(NaN results).")
    bad = ratio > FROZEN_LIMIT
    if bad.any():
        lines.append(
            f"The ratio exceeds {FROZEN_LIMIT:g} at {int(bad.sum())} of {t.size} times "
            f"({t[bad].min():+.0f} s .. {t[bad].max():+.0f} s): there the slowest mode's frozen "
            "eigenvalues (max Re λ included) do not predict the motion; simulate the pass instead.")
    else:
        lines.append(f"The ratio stays below {FROZEN_LIMIT:g}: the frozen-time eigenvalues are meaningful "
                     "throughout the window.")
    lines.append("Free stream = orbital speed; an Earth-co-rotating atmosphere and winds are not modelled.")
    return "\n".join(lines)


def pass_to_json(ds) -> dict:
    """The ``flexaero pass --json`` object (exactly these keys; lists over time).

    ``heat_flux`` (one list per time: hub, boom 1..N, W/m²), ``heat_load`` (J/m² per surface),
    ``delta_v`` (m/s), ``apogee_after_km`` and ``perigee_after_km`` (the integrals over the times
    with a frozen trim; ``null`` with fewer than two). With a controller (:func:`flight_pass` with ``controller=``) it has one more key,
    ``margins``: ``gain_margin_db``, ``phase_margin_deg``, ``disk_margin`` and
    ``closed_loop_max_real_eigenvalue``, each a list over time (``null`` for an infinite
    margin or a time without frozen trim).

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`flight_pass`.

    Returns
    -------
    dict

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> ds = fx.flight_pass(fx.load_config("paper_2boom_pass"), times=[0.0, 100.0])
    >>> sorted(pass_to_json(ds))[:5]
    ['altitude_km', 'apogee_after_km', 'delta_v', 'density', 'dynamic_pressure']
    """
    out = {
        "t": ds["t"].values.tolist(),
        "altitude_km": ds["altitude"].values.tolist(),
        "density": ds["density"].values.tolist(),
        "speed": ds["speed"].values.tolist(),
        "flight_path_angle_deg": ds["flight_path_angle"].values.tolist(),
        "orbit_rate": ds["orbit_rate"].values.tolist(),
        "dynamic_pressure": ds["dynamic_pressure"].values.tolist(),
        "max_real_eigenvalue": ds["max_real_eigenvalue"].values.tolist(),
        "static_deflection_deg": ds["static_deflection"].values.tolist(),
        "state_names": ds.attrs["state_names"].split(","),
        "heat_flux": ds["heat_flux"].values.tolist(),
        "heat_load": ds["heat_load"].values.tolist(),
        **{key: (None if math.isnan(ds.attrs[key]) else ds.attrs[key])
           for key in ("delta_v", "apogee_after_km", "perigee_after_km")},
    }
    if "disk_margin" in ds:  # flight_pass(controller=...): lists over time, null = infinite / no trim
        from ..control.margins import MARGIN_FIELDS

        out["margins"] = {name: [v if np.isfinite(v) else None for v in ds[name].values.tolist()]
                          for name in MARGIN_FIELDS}
    return out


def plot_pass(ds, path) -> None:
    """Save the pass figure: condition, eigenvalue real parts and frequencies, deflection vs time.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`flight_pass`.
    path : str or pathlib.Path
        Output file; the format follows the suffix.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    t = ds["t"].values
    fig = Figure(figsize=(9, 12), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(5, 1, sharex=True)
    ax = axes[0]
    ax.semilogy(t, ds["dynamic_pressure"], color="C0")
    ax.set_ylabel("dynamic pressure (Pa)", color="C0")
    twin = ax.twinx()
    twin.plot(t, ds["altitude"], color="C1")
    twin.set_ylabel("altitude (km)", color="C1")
    ax.set_title(f"pass {ds.attrs['perigee_altitude_km']:g} x {ds.attrs['apogee_altitude_km']:g} km, "
                 f"{ds.attrs['atmosphere_model']} atmosphere: frozen-time analysis")
    eig = ds["eigenvalues"].values
    upper = eig.imag >= 0
    for m in range(eig.shape[1]):
        keep = upper[:, m]
        if keep.any():
            axes[1].plot(t[keep], eig[keep, m].real, ".", ms=2)
            axes[2].plot(t[keep], eig[keep, m].imag / (2 * np.pi), ".", ms=2)
    axes[1].axhline(0, color="k", lw=0.5)
    axes[1].set_ylabel("Re λ (1/s)")
    axes[1].set_yscale("symlog", linthresh=1e-6)
    axes[2].set_ylabel("frequency (Hz)")
    axes[2].set_yscale("log")
    for i, name in enumerate(ds["state"].values):
        axes[3].plot(t, ds["static_deflection"][:, i], label=str(name))
    axes[3].set_ylabel("static deflection (deg)")
    axes[3].legend(fontsize="small")
    for name, flux, load in zip(ds["surface"].values, ds["heat_flux"].values.T, ds["heat_load"].values):
        axes[4].plot(t, flux, label=f"{name}: {load:.3g} J/m²")
    axes[4].set_ylabel("heat flux (W/m²)")
    axes[4].set_title(f"free-molecular heating; drag Δv = {ds.attrs['delta_v']:.3g} m/s, apogee after "
                      f"{ds.attrs['apogee_after_km']:.6g} km", fontsize="small")
    axes[4].set_xlabel("time from perigee (s)")
    axes[4].legend(fontsize="small")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110)
