"""A campaign of passes: each pass flies the orbit the previous one left.

Every pass is the frozen-time analysis of :func:`flexaero_sym.flight.frozen` on the current orbit
(its drag Δv, heat loads and peak dynamic pressure at the frozen trim); the orbit is then
lowered by that Δv at perigee (:func:`flexaero_sym.flight.delta_v.orbit_after`), as an aerobraking
campaign walks the apogee down pass by pass.

Examples
--------
>>> import flexaero_sym as fx
>>> ds = fx.campaign(fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-100.0, 100.0]}),
...                  passes=2, points=21)
>>> ds.sizes["pass_number"]
2
"""

from __future__ import annotations

import numpy as np

from ..validation import integer

__all__ = ["campaign"]


def campaign(cfg, passes, *, points=241, seed=None, backend=None) -> xr.Dataset:
    """Fly ``passes`` passes in a row, each on the orbit the previous one left (frozen-time trim).

    Each pass is :func:`flexaero_sym.flight.frozen` of the current orbit (its Δv, heat load and
    peak dynamic pressure at the frozen trim); the orbit is then lowered by its Δv at perigee.
    With ``[atmosphere.perturbation]`` every pass draws its own density realization, seeded
    from ``(seed, pass index)``.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        One configuration with an ``[orbit]`` section.
    passes : int
        K >= 1.
    points : int, optional
        Times per pass (default 241 over ``orbit.window``).
    seed : int, optional
        Root seed of the per-pass perturbation seeds (default ``atmosphere.perturbation.seed``).
    backend : {"c", "numpy"}, optional

    Returns
    -------
    xarray.Dataset
        Over ``pass_number`` (1..K): ``perigee_altitude``, ``apogee_altitude`` (km, before the
        pass), ``delta_v`` (m/s), ``apogee_after`` and ``perigee_after`` (km),
        ``peak_dynamic_pressure`` (Pa) and ``heat_load`` (J/m², over ``surface``).

    Raises
    ------
    flexaero_sym.errors.ConfigError
        Without an ``[orbit]`` section.
    InvalidInputError
        For a bad ``passes`` or ``seed``.
    flexaero_sym.errors.TrimError
        When a pass has fewer than two times with a frozen trim.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-200.0, 200.0]})
    >>> ds = fx.campaign(cfg, passes=2, points=41)
    >>> bool(ds["apogee_altitude"][1] < ds["apogee_altitude"][0])
    True
    """
    import xarray as xr
    from ..config.configuration import load_config
    from ..environment.perturbation import with_perturbation_seed
    from ..errors import ConfigError, TrimError
    from .frozen import flight_pass

    cfg = load_config(cfg).require_single("a campaign")
    if cfg.orbit is None:
        raise ConfigError("orbit: a campaign needs a configuration with an [orbit] section", "orbit")
    passes = integer(passes, "passes", minimum=1)
    if seed is None and cfg.perturbation is not None:
        seed = cfg.perturbation["seed"]
    if seed is not None:
        seed = integer(seed, "seed", minimum=0)
    rows = []
    perigee, apogee = cfg.orbit["perigee_altitude"], cfg.orbit["apogee_altitude"]
    for k in range(passes):
        flown = cfg.with_values({"orbit.perigee_altitude": perigee, "orbit.apogee_altitude": apogee})
        if cfg.perturbation is not None:
            flown = with_perturbation_seed(flown, _pass_seed(seed, k))
        ds = flight_pass(flown, points=points, backend=backend)
        rows.append((perigee, apogee, ds))
        perigee, apogee = float(ds.attrs["perigee_after_km"]), float(ds.attrs["apogee_after_km"])
        if not np.isfinite(apogee):
            raise TrimError(f"pass {k + 1} of the campaign has fewer than two times with a frozen trim: "
                            "no drag to integrate (see flight_pass notes)")
    surfaces = rows[0][2]["surface"].values
    return xr.Dataset(
        {
            "perigee_altitude": ("pass_number", [r[0] for r in rows], {"units": "km", "description": "before"}),
            "apogee_altitude": ("pass_number", [r[1] for r in rows], {"units": "km", "description": "before"}),
            "delta_v": ("pass_number", [r[2].attrs["delta_v"] for r in rows], {"units": "m/s"}),
            "perigee_after": ("pass_number", [r[2].attrs["perigee_after_km"] for r in rows], {"units": "km"}),
            "apogee_after": ("pass_number", [r[2].attrs["apogee_after_km"] for r in rows], {"units": "km"}),
            "peak_dynamic_pressure": ("pass_number", [float(r[2]["dynamic_pressure"].max()) for r in rows],
                                      {"units": "Pa"}),
            "heat_load": (("pass_number", "surface"), np.stack([r[2]["heat_load"].values for r in rows]),
                          {"units": "J/m^2"}),
        },
        coords={"pass_number": np.arange(1, passes + 1), "surface": surfaces},
        attrs={"source": cfg.source or "", "window_s": list(cfg.orbit["window"]),
               "caveat": "Δv at the frozen trim, applied at perigee after each pass"},
    )


def _pass_seed(seed, index) -> int:
    """The perturbation seed of pass ``index``: a stream keyed by (seed, index)."""
    return int(np.random.SeedSequence(seed, spawn_key=(index,)).generate_state(1, np.uint32)[0])
