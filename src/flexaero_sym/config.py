"""Configuration: schema, loading, validation, defaults and packing.

A configuration describes one spacecraft (hub + N hinged booms), its atmosphere and the
gas-surface interaction model, in the TOML layout of ``MODEL.md`` section 7 (SI units,
angles in degrees).  :func:`load_config` reads a TOML file, the name of a shipped
configuration, or a nested mapping with the same structure, validates it and returns
a frozen :class:`Config`.  :meth:`Config.parameter_array` packs it into the flat parameter
vector of ``docs/CONTRACT.md`` in the order a generated model's manifest asks for.

Values given through a mapping (or :meth:`Config.with_values`) may be NumPy arrays of any
mutually broadcastable shapes; the configuration then describes a whole batch of
spacecraft and :attr:`Config.batch_shape` is their broadcast shape.

Examples
--------
>>> cfg = load_config("paper_2boom")
>>> cfg.n_booms, cfg.batch_shape
(2, ())
>>> cfg.value("booms[1].neutral_angle")
-135.0
>>> import numpy as np
>>> cfg.with_values({"body.area": np.array([1.0, 3.0, 5.0])}).batch_shape
(3,)
"""

from __future__ import annotations

import datetime
import math
import numbers
import re
import tomllib
import types
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError, ConfigFileNotFoundError, InvalidInputError
from .gas_surface import GAS_SURFACE_MODELS

__all__ = [
    "Config",
    "ConfigError",
    "ConfigFileNotFoundError",
    "default_config",
    "json_ready",
    "load_config",
    "shipped_configs",
]

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
DEFAULT_CONFIG_NAME = "paper_2boom"


# --------------------------------------------------------------------------- schema


@dataclass(frozen=True)
class _Field:
    name: str
    kind: str = "scalar"  # "scalar" | "vector" (exactly `size` entries)
    rule: str | None = None  # None (finite only) | "positive" | "nonnegative" | "unit"
    unit: str | None = None  # where no generated parameter carries it (the hardware tables)
    size: int = 2  # entries of a vector: 2 in the planar model ([x, z]), 3 in the spatial one


_RULES = {
    "positive": ("must be > 0", lambda a: a > 0),
    "nonnegative": ("must be >= 0", lambda a: a >= 0),
    "unit": ("must be in [0, 1]", lambda a: (a >= 0) & (a <= 1)),
}

ATMOSPHERE_FIELDS = (
    _Field("density", rule="nonnegative"),  # 0 = free space
    _Field("speed", rule="positive"),
    _Field("thermal_speed", rule="nonnegative"),
)
# [atmosphere] model -> its inputs (PASS.md §2); "constant" is MODEL.md's fixed condition.
# Kinds "text" (a string) and "date" (ISO 8601, or a TOML date/datetime) are not numbers.
ATMOSPHERE_MODELS: dict[str, tuple[_Field, ...]] = {
    "constant": ATMOSPHERE_FIELDS,
    "exponential": (
        _Field("ref_altitude", rule="nonnegative"),  # km
        _Field("ref_density", rule="positive"),
        _Field("scale_height", rule="positive"),  # km
        _Field("thermal_speed", rule="nonnegative"),
    ),
    "table": (_Field("file", kind="text"),),
    # a measured density profile along time from perigee (CSV: time_s, density)
    "time_table": (_Field("file", kind="text"), _Field("thermal_speed", rule="nonnegative")),
    "msis": (
        _Field("date", kind="date"),
        _Field("latitude"),
        _Field("longitude"),
        _Field("f107", rule="positive"),
        _Field("f107a", rule="positive"),
        _Field("ap", rule="nonnegative"),
    ),
}
ORBIT_FIELDS = (
    _Field("perigee_altitude", rule="positive"),  # km
    _Field("apogee_altitude", rule="positive"),  # km
    _Field("window", kind="vector"),  # s around perigee
    _Field("gravity_gradient", kind="bool"),
)
ORBIT_DEFAULTS = {"window": (-600.0, 600.0), "gravity_gradient": True}
# The frozen flight condition of PASS.md §3 in the parameter vector; all 0 = MODEL.md.
FLIGHT_FIELDS = (
    _Field("flight_path_angle"),  # rad
    _Field("orbit_rate"),  # rad/s, = -(true-anomaly rate)
    _Field("orbit_acceleration"),  # rad/s^2
    _Field("gravity_gradient", rule="nonnegative"),  # mu/r^3, 1/s^2
)
BODY_FIELDS = (
    _Field("mass", rule="positive"),
    _Field("inertia", rule="positive"),
    _Field("area", rule="positive"),
    _Field("cd0"),
    _Field("cl0"),
    _Field("cd_alpha"),
    _Field("cl_alpha"),
    _Field("aero_center", kind="vector"),
    # Second-moment inertias for gravity gradient; absent = inertia / 2 each (see Config.value).
    _Field("inertia_xx", rule="positive"),
    _Field("inertia_zz", rule="positive"),
)
OPTIONAL_BODY_FIELDS = ("inertia_xx", "inertia_zz")
BOOM_DEFAULT_FIELDS = (
    _Field("mass", rule="positive"),
    _Field("inertia", rule="positive"),
    _Field("length", rule="positive"),
    _Field("area", rule="positive"),
    _Field("stiffness", rule="nonnegative"),
    _Field("damping", rule="nonnegative"),
    _Field("hinge", kind="vector"),
    _Field("rebound", rule="unit"),
    _Field("specular_fraction", rule="unit"),
)
NEUTRAL_ANGLE_FIELD = _Field("neutral_angle")
BOOM_FIELDS = BOOM_DEFAULT_FIELDS + (NEUTRAL_ANGLE_FIELD,)

# [model] kind: MODEL.md's planar model or SPATIAL.md's 3-D one.
MODEL_KINDS = ("planar", "spatial")
MODEL_FIELDS = (_Field("kind", kind="text"),)
# The spatial model (SPATIAL.md): hinges and aero centre as [x, y, z], the hub inertia tensor's
# products and side-force slope, the out-of-plane hinge axis and the boom's 3-D orientation.
# Each new key may be absent; its default is in _DERIVED_DEFAULTS.
SPATIAL_BODY_EXTRA = (
    _Field("inertia_xy"),  # inertia tensor entries (I_xy = -integral of x y dm)
    _Field("inertia_xz"),
    _Field("inertia_yz"),
    _Field("cy_beta"),
)
SPATIAL_BOOM_EXTRA = (
    _Field("axial_inertia", rule="nonnegative"),
    _Field("out_of_plane_stiffness", rule="nonnegative"),
    _Field("out_of_plane_damping", rule="nonnegative"),
    _Field("elevation"),  # deg, out of the x-z plane toward +y
    _Field("plate_roll"),  # deg, plate normal turned about the neutral boom axis
    _Field("shape", kind="text"),  # one of BOOM_SHAPES
    _Field("diameter", rule="nonnegative"),  # m, of a cylinder boom
)
# booms[i].shape, packed as its index (manifest config_unit "shape"): a flat plate or a
# circular cylinder (STEM tube), the latter in the paper gas-surface model only.
BOOM_SHAPES = ("plate", "cylinder")
SPATIAL_BODY_FIELDS = tuple(replace(f, size=3) if f.kind == "vector" else f for f in BODY_FIELDS) \
    + SPATIAL_BODY_EXTRA
SPATIAL_BOOM_DEFAULT_FIELDS = tuple(replace(f, size=3) if f.kind == "vector" else f
                                    for f in BOOM_DEFAULT_FIELDS) + SPATIAL_BOOM_EXTRA
SPATIAL_BOOM_FIELDS = SPATIAL_BOOM_DEFAULT_FIELDS + (NEUTRAL_ANGLE_FIELD,)
SPATIAL_ONLY_KEYS = frozenset(f.name for f in SPATIAL_BODY_EXTRA + SPATIAL_BOOM_EXTRA)
# Keys that may be absent, and their value then (SPATIAL.md §1-2, PASS.md for the hub moments).
_DERIVED_DEFAULTS = {
    ("body", "inertia_xx"): lambda t: t["inertia"] / 2,
    ("body", "inertia_zz"): lambda t: t["inertia"] / 2,
    ("body", "inertia_xy"): lambda t: 0.0,
    ("body", "inertia_xz"): lambda t: 0.0,
    ("body", "inertia_yz"): lambda t: 0.0,
    ("body", "cy_beta"): lambda t: 0.0,
    ("booms", "axial_inertia"): lambda t: 0.0,
    ("booms", "out_of_plane_stiffness"): lambda t: t["stiffness"],
    ("booms", "out_of_plane_damping"): lambda t: t["damping"],
    ("booms", "elevation"): lambda t: 0.0,
    ("booms", "plate_roll"): lambda t: 0.0,
    ("booms", "shape"): lambda t: "plate",
    ("booms", "diameter"): lambda t: 0.0,
}

GAS_SURFACE_FIELDS: dict[str, tuple[_Field, ...]] = {
    name: tuple(_Field(i.key, rule=i.rule) for i in model.inputs) for name, model in GAS_SURFACE_MODELS.items()
}

TOP_LEVEL_TABLES = ("model", "atmosphere", "body", "boom_defaults", "booms", "gas_surface", "actuator",
                    "sensors", "orbit", "flight", "thermal", "dispersions", "requirements")

# Hardware tables of CONTROL.md §1 (optional; scalars only, not part of the batch):
# name -> (field, default).  ``inf`` limits mean unlimited; ``None`` seed means unseeded.
HARDWARE_FIELDS: dict[str, tuple[tuple[_Field, Any], ...]] = {
    "actuator": (
        (_Field("max_torque", rule="positive", unit="N m"), math.inf),          # u_max
        (_Field("max_momentum", rule="positive", unit="N m s"), math.inf),      # h_max
        (_Field("initial_momentum", unit="N m s"), 0.0),                        # h_w(0)
    ),
    "sensors": (
        (_Field("attitude_noise", rule="nonnegative", unit="deg"), 0.0),        # std of theta_b
        (_Field("rate_noise", rule="nonnegative", unit="deg/s"), 0.0),          # std of its rate
        (_Field("deflection_noise", rule="nonnegative", unit="deg"), 0.0),      # std of theta_n
        (_Field("seed", unit="1"), None),                                       # integer >= 0
    ),
}

# [atmosphere.perturbation] (a pass only): the log-density process of docs/theory/pass.md §2.
PERTURBATION_MODELS = ("ou",)
PERTURBATION_FIELDS: tuple[tuple[_Field, Any], ...] = (
    (_Field("model", kind="text"), "ou"),
    (_Field("sigma", rule="nonnegative", unit="1"), None),               # std of ln rho, required
    (_Field("correlation_time", rule="positive", unit="s"), None),       # tau, required
    (_Field("time_step", rule="positive", unit="s"), 1.0),               # grid of the exact draws
    (_Field("seed", unit="1"), 0),                                       # integer >= 0
)
# Free-molecular heating (Schaaf–Chambre) and the limits that make a pass fail (optional tables,
# scalars only): name -> (field, default); ``inf`` limits mean none.
MISSION_FIELDS: dict[str, tuple[tuple[_Field, Any], ...]] = {
    "thermal": (
        (_Field("accommodation", rule="unit", unit="1"), 1.0),                  # thermal alpha
        (_Field("wall_temperature_ratio", rule="positive", unit="1"), 0.6),     # T_w / T_inf
        (_Field("heat_capacity_ratio", rule="positive", unit="1"), 1.4),        # gamma > 1
    ),
    "requirements": (
        (_Field("max_pointing_error_deg", rule="positive", unit="deg"), math.inf),
        (_Field("max_deflection_deg", rule="positive", unit="deg"), math.inf),
        (_Field("max_heat_load", rule="positive", unit="J/m^2"), math.inf),
    ),
}
# [dispersions.parameters."<path>"] / [dispersions.initial_state.<state>]: one distribution each.
DISPERSION_DISTRIBUTIONS = ("normal", "uniform", "lognormal")
DISPERSION_FIELDS: tuple[tuple[_Field, Any], ...] = (
    (_Field("distribution", kind="text"), None),       # required
    (_Field("std", rule="nonnegative"), None),          # normal, lognormal (std of ln)
    (_Field("half_width", rule="nonnegative"), None),   # uniform
    (_Field("relative", kind="bool"), False),           # spread as a fraction of the nominal
    (_Field("min"), None),                              # further bounds of the clip
    (_Field("max"), None),
)

_VECTOR_NAMES = {"aero_center": "[x, z]", "hinge": "[x, z]", "window": "[start, end] (s)"}
_VECTOR_NAMES_3D = {"aero_center": "[x, y, z]", "hinge": "[x, y, z]"}


def _vector_layout(spec: _Field) -> str:
    return _VECTOR_NAMES_3D[spec.name] if spec.size == 3 else _VECTOR_NAMES[spec.name]


def body_fields(kind: str = "planar") -> tuple:
    """The ``[body]`` schema of a model kind (``"planar"`` or ``"spatial"``).

    Examples
    --------
    >>> [f.name for f in body_fields("spatial")][-4:]
    ['inertia_xy', 'inertia_xz', 'inertia_yz', 'cy_beta']
    """
    return SPATIAL_BODY_FIELDS if kind == "spatial" else BODY_FIELDS


def boom_fields(kind: str = "planar", defaults: bool = False) -> tuple:
    """The ``[[booms]]`` schema of a model kind (``defaults=True``: ``[boom_defaults]``, no ``neutral_angle``).

    Examples
    --------
    >>> [f.size for f in boom_fields("spatial") if f.name == "hinge"]
    [3]
    """
    if kind == "spatial":
        return SPATIAL_BOOM_DEFAULT_FIELDS if defaults else SPATIAL_BOOM_FIELDS
    return BOOM_DEFAULT_FIELDS if defaults else BOOM_FIELDS


# --------------------------------------------------------------------------- helpers


def _label(key: str, boom: int | None) -> str:
    return key if boom is None else f"{key} (boom {boom + 1})"


def _fmt(value: Any) -> str:
    """Short text for a value in an error message."""
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape} and dtype {value.dtype}"
    if isinstance(value, (bool, np.bool_)):
        return repr(bool(value))
    if isinstance(value, float):
        return repr(float(value))
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _typed(value: Any) -> str:
    """Value plus its type, for type errors."""
    if isinstance(value, np.ndarray):
        return _fmt(value)
    return f"{_fmt(value)} ({type(value).__name__})"


def _fail(key: str, boom: int | None, what: str, value: Any = None, *, got: bool = True,
          typed: bool = False):
    text = f"{_label(key, boom)}: {what}"
    if got:
        text += f", got {_typed(value) if typed else _fmt(value)}"
    raise ConfigError(text, key)


def _is_table(value: Any) -> bool:
    return isinstance(value, Mapping)


def _is_list(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes, bytearray))


def _first_offender(arr: np.ndarray, good: np.ndarray, key: str, boom: int | None,
                    what: str) -> None:
    """Raise for the first (C order) element of ``arr`` where ``good`` is false."""
    if good.all():
        return
    idx = tuple(int(i) for i in np.unravel_index(int(np.flatnonzero(~good)[0]), arr.shape))
    raise ConfigError(
        f"{_label(key, boom)}: {what}, got {_fmt(float(arr[idx]))} at index {idx}", key)


def _number(value: Any, key: str, boom: int | None, rule: str | None,
            hint: str = "a number") -> float | np.ndarray:
    """Validate one scalar-valued entry (Python/NumPy number or numeric NumPy array)."""
    if isinstance(value, (bool, np.bool_)):
        _fail(key, boom, f"must be {hint} (not a boolean)", value, typed=True)
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "b":
            _fail(key, boom, f"must be {hint}, not a boolean array", value)
        if value.dtype.kind not in "iuf":
            _fail(key, boom, f"must be {hint} (a real numeric array)", value)
        arr = np.array(value, dtype=np.float64)  # copy: the Config owns its data
        if arr.ndim == 0:
            return _number(float(arr), key, boom, rule, hint)
        _first_offender(arr, np.isfinite(arr), key, boom, "must be finite")
        if rule is not None:
            what, ok = _RULES[rule]
            _first_offender(arr, ok(arr), key, boom, what)
        arr.setflags(write=False)
        return arr
    if isinstance(value, numbers.Real):
        try:
            x = float(value)
        except OverflowError:
            _fail(key, boom, "must be finite", value)
        if not math.isfinite(x):
            _fail(key, boom, "must be finite", x)
        if rule is not None:
            what, ok = _RULES[rule]
            if not ok(x):
                _fail(key, boom, what, x)
        return x
    if _is_list(value):
        _fail(key, boom, f"must be {hint} (a scalar, not a list)", value, typed=True)
    _fail(key, boom, f"must be {hint}", value, typed=True)


def _check_field(spec: _Field, value: Any, key: str, boom: int | None):
    """Validate and normalize the value of one schema field."""
    if spec.kind == "scalar":
        return _number(value, key, boom, spec.rule)
    if spec.kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            _fail(key, boom, "must be true or false", value, typed=True)
        return bool(value)
    if spec.kind == "text":
        if not isinstance(value, str) or not value:
            _fail(key, boom, "must be a non-empty string", value, typed=True)
        return value
    if spec.kind == "date":
        if isinstance(value, (datetime.date, datetime.datetime)):
            value = value.isoformat()
        if not isinstance(value, str):
            _fail(key, boom, "must be an ISO 8601 date/time", value, typed=True)
        try:
            np.datetime64(value.removesuffix("Z"))
        except ValueError:
            _fail(key, boom, "must be an ISO 8601 date/time such as 2002-08-01T12:00", value)
        return value
    # vector: a sequence (or array along its first axis) of exactly `size` entries
    layout = _vector_layout(spec)
    if isinstance(value, np.ndarray) and value.ndim >= 1:
        entries = list(value)
    elif _is_list(value):
        entries = list(value)
    else:
        _fail(key, boom, f"must be a list of exactly {spec.size} numbers {layout}",
              value, typed=True)
    if len(entries) != spec.size:
        # The planar [x, z] is the one mistake worth naming: its [1] is z, the 3-D [1] is y.
        hint = (" (the spatial model takes 3-D vectors in hub body axes; the planar [x, z] "
                "becomes [x, 0, z])") if spec.size == 3 and len(entries) == 2 else ""
        raise ConfigError(
            f"{_label(key, boom)}: must be a list of exactly {spec.size} numbers "
            f"{layout}{hint}, got {_fmt(value)} ({len(entries)} "
            f"{'entry' if len(entries) == 1 else 'entries'})", key)
    return tuple(_number(v, f"{key}[{k}]", boom, spec.rule) for k, v in enumerate(entries))


def _check_keys(table: Mapping, allowed: Sequence[str], prefix: str, boom: int | None,
                extra_hint: str = ""):
    for name in table:
        if not isinstance(name, str) or name not in allowed:
            key = f"{prefix}.{name}"
            hint = f"; expected one of: {', '.join(allowed)}" if allowed else ""
            if name in SPATIAL_ONLY_KEYS:
                hint = ('; it belongs to the spatial model: set [model] kind = "spatial"' + hint)
            raise ConfigError(f"{_label(key, boom)}: unknown key{hint}{extra_hint}", key)


def _table(raw: Mapping, name: str, required: bool = True) -> Mapping | None:
    if name not in raw:
        if required:
            raise ConfigError(f"{name}: missing table [{name}]", name)
        return None
    table = raw[name]
    if not _is_table(table):
        _fail(name, None, f"must be a table [{name}]", table, typed=True)
    return table


def _simple_table(raw: Mapping, name: str, fields: Sequence[_Field], optional: Sequence[str] = (),
                  defaults: Mapping | None = None, table: Mapping | None = None) -> dict:
    """Validate a flat table; ``optional`` keys may be absent, ``defaults`` fill others in."""
    table = _table(raw, name) if table is None else table
    _check_keys(table, [f.name for f in fields], name, None)
    out = {}
    for spec in fields:
        key = f"{name}.{spec.name}"
        if spec.name not in table:
            if spec.name in optional:
                continue
            if defaults is not None and spec.name in defaults:
                out[spec.name] = defaults[spec.name]
                continue
            raise ConfigError(f"{key}: missing", key)
        out[spec.name] = _check_field(spec, table[spec.name], key, None)
    return out


def _atmosphere(raw: Mapping) -> dict:
    """``[atmosphere]``: MODEL.md's constant condition, or a model of ρ(h), c(h) for a pass."""
    table = dict(_table(raw, "atmosphere"))
    table.pop("perturbation", None)  # its own table: _perturbation
    model = table.pop("model", "constant")
    if not isinstance(model, str) or model not in ATMOSPHERE_MODELS:
        known = ", ".join(repr(m) for m in ATMOSPHERE_MODELS)
        _fail("atmosphere.model", None, f"unknown atmosphere model; known models: {known}", model,
              typed=not isinstance(model, str))
    out = _simple_table(raw, "atmosphere", ATMOSPHERE_MODELS[model], table=table)
    if model == "table" and not Path(out["file"]).is_file():
        raise ConfigError(f"atmosphere.file: no such file {out['file']!r} (a CSV: altitude_km, density, "
                          "temperature_K, mean_molar_mass_kg_per_mol)", "atmosphere.file")
    if model == "time_table" and not Path(out["file"]).is_file():
        raise ConfigError(f"atmosphere.file: no such file {out['file']!r} (a CSV: time_s, density)",
                          "atmosphere.file")
    if model != "constant":
        out = {"model": model, **out}
    return out


def _seed(value: Any, key: str) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        _fail(key, None, "must be an integer >= 0", value, typed=True)
    if value < 0:
        _fail(key, None, "must be an integer >= 0", value)
    return int(value)


def _scalar(spec: _Field, value: Any, key: str, limitless: bool = False):
    """One value of an unbatched table (``limitless``: ``inf`` allowed, meaning no limit)."""
    if limitless and isinstance(value, (float, np.floating)) and value == math.inf:
        return math.inf
    if isinstance(value, np.ndarray) and value.ndim > 0:
        _fail(key, None, "must be a scalar (this table is not batched)", value)
    return _check_field(spec, value, key, None)


def _perturbation(raw: Mapping, atmosphere: Mapping) -> dict | None:
    """``[atmosphere.perturbation]``: the log-density process of a pass (docs/theory/pass.md §2)."""
    table = raw["atmosphere"].get("perturbation") if _is_table(raw.get("atmosphere")) else None
    if table is None:
        return None
    name = "atmosphere.perturbation"
    if not _is_table(table):
        _fail(name, None, f"must be a table [{name}]", table, typed=True)
    if atmosphere.get("model", "constant") == "constant":
        raise ConfigError(f"{name}: perturbs the density along a pass; it needs an [orbit] section and an "
                          "altitude- or time-dependent atmosphere.model", name)
    _check_keys(table, [f.name for f, _ in PERTURBATION_FIELDS], name, None)
    out: dict[str, Any] = {}
    for spec, default in PERTURBATION_FIELDS:
        key = f"{name}.{spec.name}"
        if spec.name not in table:
            if default is None:
                raise ConfigError(f"{key}: missing", key)
            out[spec.name] = default
        elif spec.name == "seed":
            out[spec.name] = _seed(table[spec.name], key)
        else:
            out[spec.name] = _scalar(spec, table[spec.name], key)
    if out["model"] not in PERTURBATION_MODELS:
        _fail(f"{name}.model", None, f"must be one of {', '.join(map(repr, PERTURBATION_MODELS))}", out["model"])
    return out


def _mission_table(raw: Mapping, name: str) -> dict:
    """The optional ``[thermal]`` / ``[requirements]`` table with its defaults (``inf``: no limit)."""
    fields = MISSION_FIELDS[name]
    table = _table(raw, name, required=False) or {}
    _check_keys(table, [f.name for f, _ in fields], name, None)
    out = {spec.name: _scalar(spec, table.get(spec.name, default), f"{name}.{spec.name}",
                              limitless=name == "requirements") for spec, default in fields}
    if name == "thermal" and not out["heat_capacity_ratio"] > 1:
        _fail("thermal.heat_capacity_ratio", None, "must be > 1", out["heat_capacity_ratio"])
    return out


def _distribution(spec_table: Any, key: str) -> dict:
    """One ``{distribution = ..., std | half_width, relative, min, max}`` of ``[dispersions]``."""
    if not _is_table(spec_table):
        _fail(key, None, "must be a table {distribution = 'normal' | 'uniform' | 'lognormal', ...}",
              spec_table, typed=True)
    _check_keys(spec_table, [f.name for f, _ in DISPERSION_FIELDS], key, None)
    out: dict[str, Any] = {}
    for spec, default in DISPERSION_FIELDS:
        if spec.name in spec_table:
            out[spec.name] = _scalar(spec, spec_table[spec.name], f"{key}.{spec.name}")
        elif default is not None:
            out[spec.name] = default
    kind = out.get("distribution")
    if kind not in DISPERSION_DISTRIBUTIONS:
        _fail(f"{key}.distribution", None, f"must be one of {', '.join(map(repr, DISPERSION_DISTRIBUTIONS))}",
              kind, got=kind is not None)
    spread, other = ("half_width", "std") if kind == "uniform" else ("std", "half_width")
    if spread not in out:
        raise ConfigError(f"{key}.{spread}: missing; required by a {kind} distribution", f"{key}.{spread}")
    if other in out:
        raise ConfigError(f"{key}.{other}: not used by a {kind} distribution (it takes {spread})", f"{key}.{other}")
    if kind == "lognormal" and out["relative"]:
        raise ConfigError(f"{key}.relative: a lognormal draw is multiplicative already (median = nominal, "
                          "std of the log)", f"{key}.relative")
    if "min" in out and "max" in out and not out["min"] < out["max"]:
        _fail(f"{key}.max", None, f"must be > min = {out['min']!r}", out["max"])
    return out


def _dispersions(raw: Mapping) -> dict | None:
    """``[dispersions]``: ``parameters`` by configuration path and ``initial_state`` by state name."""
    table = _table(raw, "dispersions", required=False)
    if table is None:
        return None
    _check_keys(table, ["parameters", "initial_state"], "dispersions", None)
    out = {}
    for part in ("parameters", "initial_state"):
        entries = table.get(part, {})
        if not _is_table(entries):
            _fail(f"dispersions.{part}", None, "must be a table of name = {distribution = ...}", entries, typed=True)
        out[part] = types.MappingProxyType({str(name): types.MappingProxyType(
            _distribution(spec, f"dispersions.{part}.{name}")) for name, spec in entries.items()})
    return out


def _orbit(raw: Mapping, atmosphere: Mapping) -> dict | None:
    """``[orbit]`` (PASS.md §1): scalars only; it needs an altitude-dependent atmosphere."""
    model = atmosphere.get("model", "constant")
    if "orbit" not in raw:
        if model != "constant":
            raise ConfigError(
                f"atmosphere.model: {model!r} gives the density along a pass and needs an [orbit] "
                "section (perigee_altitude, apogee_altitude)", "atmosphere.model")
        return None
    if model == "constant":
        raise ConfigError(
            "orbit: a pass needs an altitude-dependent atmosphere; set atmosphere.model to "
            "'exponential', 'table', 'time_table' or 'msis' (the 'constant' model fixes density and speed)", "orbit")
    out = _simple_table(raw, "orbit", ORBIT_FIELDS, defaults=ORBIT_DEFAULTS)
    for path, value in (("orbit.perigee_altitude", out["perigee_altitude"]),
                        ("orbit.apogee_altitude", out["apogee_altitude"]),
                        *((f"orbit.window[{k}]", v) for k, v in enumerate(out["window"]))):
        if np.ndim(value):
            raise ConfigError(f"{path}: must be a single number (one orbit per configuration), "
                              f"got {_fmt(value)}", path)
    out["window"] = tuple(float(v) for v in out["window"])
    if out["apogee_altitude"] < out["perigee_altitude"]:
        raise ConfigError(
            f"orbit.apogee_altitude: must be >= orbit.perigee_altitude ({out['perigee_altitude']!r} km), "
            f"got {out['apogee_altitude']!r}", "orbit.apogee_altitude")
    if not out["window"][0] < out["window"][1]:
        raise ConfigError(f"orbit.window: must be [start, end] with start < end (s from perigee), "
                          f"got {list(out['window'])}", "orbit.window")
    return out


def _flight(raw: Mapping, orbit: Mapping | None) -> dict:
    """The frozen flight condition; absent = 0 everywhere (MODEL.md's inertial frame)."""
    if "flight" in raw and orbit is not None:
        raise ConfigError("flight: set by the orbit along the pass; give either [orbit] or [flight] "
                          "(use cfg.at_time(t) for the condition at one time)", "flight")
    zeros = {f.name: 0.0 for f in FLIGHT_FIELDS}
    if "flight" not in raw:
        return zeros
    return _simple_table(raw, "flight", FLIGHT_FIELDS, defaults=zeros)


def _model(raw: Mapping) -> dict:
    """``[model]``: the kind of model (absent = MODEL.md's planar one)."""
    table = _table(raw, "model", required=False)
    if table is None:
        return {"kind": "planar"}
    _check_keys(table, [f.name for f in MODEL_FIELDS], "model", None)
    kind = table.get("kind", "planar")
    if not isinstance(kind, str) or kind not in MODEL_KINDS:
        _fail("model.kind", None, f"must be one of {', '.join(repr(k) for k in MODEL_KINDS)}", kind,
              typed=not isinstance(kind, str))
    return {"kind": kind}


def _inertia_tensor(body: Mapping) -> None:
    """The hub's inertia tensor (spatial model) must be a physical one: positive definite,
    principal moments obeying the triangle inequality (a flat hub is the limit, allowed)."""
    value = lambda key: body[key] if key in body else _DERIVED_DEFAULTS[("body", key)](body)
    entries = [value(k) for k in ("inertia_xx", "inertia", "inertia_zz", "inertia_xy", "inertia_xz",
                                  "inertia_yz")]
    xx, yy, zz, xy, xz, yz = np.broadcast_arrays(*[np.asarray(e, dtype=np.float64) for e in entries])
    tensor = np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1),
                       np.stack([xz, yz, zz], -1)], -2)
    moments = np.linalg.eigvalsh(tensor)
    scale = moments[..., -1]
    names = "body.inertia_xx, inertia, inertia_zz, inertia_xy, inertia_xz, inertia_yz"
    if np.any(moments[..., 0] <= 0):
        raise ConfigError(f"{names}: the hub inertia tensor must be positive definite, got principal "
                          f"moments {np.round(moments.reshape(-1, 3)[0], 12).tolist()} kg m^2", "body.inertia_xx")
    # Largest <= sum of the other two, to round-off.
    if np.any(moments[..., 2] > moments[..., 0] + moments[..., 1] + 1e-12 * scale):
        raise ConfigError(f"{names}: the hub's principal moments must obey the triangle inequality "
                          f"(largest <= sum of the others), got "
                          f"{np.round(moments.reshape(-1, 3)[0], 12).tolist()} kg m^2", "body.inertia_xx")


def _booms(raw: Mapping, kind: str = "planar") -> list[dict]:
    defaults_raw = _table(raw, "boom_defaults", required=False) or {}
    default_fields = boom_fields(kind, defaults=True)
    default_names = [f.name for f in default_fields]
    for name in defaults_raw:
        if name == NEUTRAL_ANGLE_FIELD.name:
            raise ConfigError(
                "boom_defaults.neutral_angle: not allowed in [boom_defaults]; every "
                "[[booms]] table gives its own neutral_angle", "boom_defaults.neutral_angle")
    _check_keys(defaults_raw, default_names, "boom_defaults", None)
    defaults = {}
    for spec in default_fields:
        if spec.name in defaults_raw:
            key = f"boom_defaults.{spec.name}"
            defaults[spec.name] = _check_field(spec, defaults_raw[spec.name], key, None)

    if "booms" not in raw:
        raise ConfigError("booms: missing; at least one [[booms]] table is required", "booms")
    booms_raw = raw["booms"]
    if not _is_list(booms_raw) or any(not _is_table(b) for b in booms_raw):
        if _is_list(booms_raw):
            i = next(i for i, b in enumerate(booms_raw) if not _is_table(b))
            _fail(f"booms[{i}]", i, "must be a table [[booms]]", booms_raw[i], typed=True)
        _fail("booms", None, "must be an array of tables [[booms]]", booms_raw, typed=True)
    if len(booms_raw) == 0:
        raise ConfigError("booms: at least one [[booms]] table is required, got 0", "booms")

    fields = boom_fields(kind)
    names = [f.name for f in fields]
    out = []
    for i, boom_raw in enumerate(booms_raw):
        prefix = f"booms[{i}]"
        _check_keys(boom_raw, names, prefix, i)
        boom = {}
        for spec in fields:
            key = f"{prefix}.{spec.name}"
            if spec.name in boom_raw:
                boom[spec.name] = _check_field(spec, boom_raw[spec.name], key, i)
            elif spec.name in defaults:
                boom[spec.name] = defaults[spec.name]
            elif spec in SPATIAL_BOOM_EXTRA:
                continue  # absent: its default follows the boom's other values (Config.value)
            elif spec is NEUTRAL_ANGLE_FIELD:
                raise ConfigError(
                    f"{_label(key, i)}: missing; every [[booms]] table needs its own "
                    "neutral_angle (degrees)", key)
            else:
                raise ConfigError(
                    f"{_label(key, i)}: missing; set {spec.name} in [boom_defaults] or in "
                    "this boom's [[booms]] table", key)
        out.append(boom)
    return out


def _boom_shapes(booms: Sequence[Mapping], gas_surface: Mapping) -> None:
    """``booms[i].shape`` is one of BOOM_SHAPES; a cylinder has a diameter > 0 and exists in the
    paper gas-surface model only (the others' cylinder integrals need modified Bessel functions,
    which C99 lacks)."""
    for i, boom in enumerate(booms):
        shape = boom.get("shape", "plate")
        if shape not in BOOM_SHAPES:
            _fail(f"booms[{i}].shape", i, f"must be one of {', '.join(repr(s) for s in BOOM_SHAPES)}", shape)
        if shape != "cylinder":
            continue
        if gas_surface["model"] != "paper":
            raise ConfigError(
                f"{_label(f'booms[{i}].shape', i)}: a cylinder boom exists in the paper gas-surface "
                f"model only, got gas_surface.model = {gas_surface['model']!r} (its free-molecular "
                "cylinder needs modified Bessel functions, which the generated C cannot call); use "
                "shape = \"plate\" or the paper model", f"booms[{i}].shape")
        diameter = np.asarray(boom.get("diameter", 0.0))
        if not np.all(diameter > 0):
            _fail(f"booms[{i}].diameter", i, "must be > 0 for a cylinder boom (shape = \"cylinder\")",
                  boom.get("diameter", 0.0))


def _gas_surface(raw: Mapping) -> dict:
    table = _table(raw, "gas_surface", required=False)
    if table is None:
        return {"model": "paper"}
    models = ", ".join(repr(m) for m in GAS_SURFACE_FIELDS)
    if "model" not in table:
        raise ConfigError(f"gas_surface.model: missing; one of {models}", "gas_surface.model")
    model = table["model"]
    if not isinstance(model, str) or model not in GAS_SURFACE_FIELDS:
        _fail("gas_surface.model", None, f"must be one of {models}", model,
              typed=not isinstance(model, str))
    fields = GAS_SURFACE_FIELDS[model]
    allowed = ["model"] + [f.name for f in fields]
    for name in table:
        if name not in allowed:
            key = f"gas_surface.{name}"
            takes = ", ".join(f.name for f in fields) or "no parameters"
            raise ConfigError(
                f"{key}: not used by gas-surface model {model!r} (it takes {takes}), "
                f"got {_fmt(table[name])}", key)
    out: dict[str, Any] = {"model": model}
    for spec in fields:
        key = f"gas_surface.{spec.name}"
        if spec.name not in table:
            raise ConfigError(f"{key}: missing; required by gas-surface model {model!r}", key)
        out[spec.name] = _check_field(spec, table[spec.name], key, None)
    return out


def _hardware(raw: Mapping, name: str) -> dict:
    """The optional ``[actuator]`` / ``[sensors]`` table, with the unlimited/zero defaults."""
    fields = HARDWARE_FIELDS[name]
    table = _table(raw, name, required=False) or {}
    _check_keys(table, [f.name for f, _ in fields], name, None)
    out: dict[str, Any] = {}
    for spec, default in fields:
        key = f"{name}.{spec.name}"
        value = table.get(spec.name, default)
        unlimited = spec.name in ("max_torque", "max_momentum") and \
            isinstance(value, (float, np.floating)) and value == math.inf
        if (value is None and spec.name == "seed") or unlimited:  # unseeded / unlimited
            out[spec.name] = None if value is None else math.inf
            continue
        if isinstance(value, np.ndarray) and value.ndim > 0:
            _fail(key, None, "must be a scalar (hardware values are not batched)", value)
        if spec.name == "seed":
            out[spec.name] = _seed(value, key)
            continue
        out[spec.name] = _number(value, key, None, spec.rule)
    if name == "actuator" and abs(out["initial_momentum"]) > out["max_momentum"]:
        _fail("actuator.initial_momentum", None,
              f"must be within +-max_momentum = {out['max_momentum']!r}", out["initial_momentum"])
    return out


def _hardware_plain(table: Mapping, name: str) -> dict:
    """The entries of a hardware table that differ from their defaults (for to_dict)."""
    return {spec.name: table[spec.name] for spec, default in HARDWARE_FIELDS[name]
            if table[spec.name] != default}


def _iter_values(atmosphere, body, booms, gas_surface, orbit=None, flight=None):
    """Yield ``(path, boom, value)`` for every numeric value, in a fixed order."""
    for table, name in ((atmosphere, "atmosphere"), (body, "body"),
                        *((b, f"booms[{i}]") for i, b in enumerate(booms)),
                        (gas_surface, "gas_surface"), (orbit or {}, "orbit"), (flight or {}, "flight")):
        boom = int(name[6:-1]) if name.startswith("booms[") else None
        for key, value in table.items():
            if isinstance(value, tuple):
                for k, v in enumerate(value):
                    yield f"{name}.{key}[{k}]", boom, v
            elif not isinstance(value, str):
                yield f"{name}.{key}", boom, value


def _batch_shape(atmosphere, body, booms, gas_surface, orbit=None, flight=None) -> tuple[int, ...]:
    shape: tuple[int, ...] = ()
    for path, boom, value in _iter_values(atmosphere, body, booms, gas_surface, orbit, flight):
        vshape = np.shape(value)
        try:
            shape = np.broadcast_shapes(shape, vshape)
        except ValueError:
            raise ConfigError(
                f"{_label(path, boom)}: shape {vshape} does not broadcast with the shape "
                f"{shape} of the other values, got {_fmt(value)}", path) from None
    return shape


def _normalize(raw: Any) -> dict:
    """Validate a raw nested configuration; return the resolved, normalized parts."""
    if not _is_table(raw):
        raise ConfigError(
            f"configuration must be a table (mapping), got {_typed(raw)}", None)
    for name in raw:
        if not isinstance(name, str) or name not in TOP_LEVEL_TABLES:
            raise ConfigError(
                f"{name}: unknown top-level table; expected: {', '.join(TOP_LEVEL_TABLES)}",
                str(name))
    model = _model(raw)
    kind = model["kind"]
    atmosphere = _atmosphere(raw)
    body = _simple_table(raw, "body", body_fields(kind),
                         optional=OPTIONAL_BODY_FIELDS + tuple(f.name for f in SPATIAL_BODY_EXTRA))
    booms = _booms(raw, kind)
    gas_surface = _gas_surface(raw)
    orbit = _orbit(raw, atmosphere)
    flight = _flight(raw, orbit)
    _batch_shape(atmosphere, body, booms, gas_surface, orbit, flight)
    if kind == "spatial":
        _inertia_tensor(body)
        _boom_shapes(booms, gas_surface)
    proxy = types.MappingProxyType
    return {
        "model": proxy(model),
        "atmosphere": proxy(atmosphere),
        "body": proxy(body),
        "booms": tuple(proxy(b) for b in booms),
        "gas_surface": proxy(gas_surface),
        "orbit": None if orbit is None else proxy(orbit),
        "flight": proxy(flight),
        "actuator": proxy(_hardware(raw, "actuator")),
        "sensors": proxy(_hardware(raw, "sensors")),
        "perturbation": None if (perturbation := _perturbation(raw, atmosphere)) is None else proxy(perturbation),
        "thermal": proxy(_mission_table(raw, "thermal")),
        "requirements": proxy(_mission_table(raw, "requirements")),
        "dispersions": None if (dispersions := _dispersions(raw)) is None else proxy(dispersions),
    }


def _plain(value: Any) -> Any:
    """Copy a stored value into the plain to_dict() form."""
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.copy()
    return value


def _nested_plain(value: Any) -> Any:
    """Nested read-only mappings as plain dicts (``None`` stays)."""
    if isinstance(value, Mapping):
        return {k: _nested_plain(v) for k, v in value.items()}
    return value


def json_ready(value: Any) -> Any:
    """A JSON/TOML-able copy of ``value``: mappings to dicts, tuples and arrays to lists,
    NumPy scalars to Python numbers (what saved designs and sweep plans store).

    Parameters
    ----------
    value : Any
        Mappings, sequences, arrays and scalars, nested.

    Examples
    --------
    >>> json_ready({"a": (1, np.float64(2.5)), "b": np.array([[1, 2]])})
    {'a': [1, 2.5], 'b': [[1, 2]]}
    """
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


_PATH_RE = re.compile(
    r"^(?P<table>model|atmosphere|body|gas_surface|actuator|sensors|orbit|flight|thermal|requirements|boom_defaults|pair|"
    r"booms\[(?P<boom>\d+)\])"
    r"\.(?P<key>[A-Za-z_][A-Za-z0-9_]*)(?:\[(?P<index>\d+)\])?$")

_PATH_HELP = ("expected 'atmosphere.<key>', 'body.<key>', 'body.aero_center[k]', "
              "'booms[i].<key>', 'booms[i].hinge[k]', 'gas_surface.<key>', 'actuator.<key>', "
              "'sensors.<key>', 'orbit.<key>', 'flight.<key>'")


def _parse_path(path: Any) -> tuple[str, int | None, str, int | None]:
    if not isinstance(path, str):
        raise ConfigError(f"{path!r}: a configuration path must be a string", str(path))
    m = _PATH_RE.match(path.strip())
    if m is None:
        raise ConfigError(f"{path}: unrecognized configuration path; {_PATH_HELP}", path)
    table = m["table"]
    boom = None
    if m["boom"] is not None:
        table, boom = "booms", int(m["boom"])
    index = None if m["index"] is None else int(m["index"])
    return table, boom, m["key"], index


def _fields_of(table: str, kind: str = "planar") -> dict[str, _Field]:
    return {f.name: f for f in {
        "atmosphere": ATMOSPHERE_FIELDS, "body": body_fields(kind), "booms": boom_fields(kind),
        "boom_defaults": boom_fields(kind, defaults=True), "orbit": ORBIT_FIELDS,
        "flight": FLIGHT_FIELDS}.get(table, ())}


# --------------------------------------------------------------------------- Config


@dataclass(frozen=True, eq=False, repr=False)
class Config:
    """A validated, fully resolved, immutable configuration.

    Build one with :func:`load_config`, :func:`default_config` or
    :meth:`Config.with_values`; constructing it directly validates the (already
    resolved, i.e. without ``boom_defaults``) parts the same way.

    Parameters
    ----------
    atmosphere : Mapping
        ``density`` (kg/m^3), ``speed`` (m/s), ``thermal_speed`` (m/s).
    body : Mapping
        ``mass``, ``inertia``, ``area``, ``cd0``, ``cl0``, ``cd_alpha``, ``cl_alpha``,
        ``aero_center`` (2 entries, m).
    booms : tuple of Mapping
        One fully resolved table per boom: ``mass``, ``inertia``, ``length``, ``area``,
        ``stiffness``, ``damping``, ``hinge`` (2 entries, m), ``rebound``,
        ``specular_fraction``, ``neutral_angle`` (degrees).
    gas_surface : Mapping, optional
        ``model`` (``"paper"``, ``"sentman"`` or ``"schaaf_chambre"``) and that model's
        parameters.  Default ``{"model": "paper"}``.
    source : str or None, optional
        Where the configuration came from (file path), ``None`` for a mapping.
    actuator : Mapping, optional
        ``max_torque`` (N m), ``max_momentum`` (N m s), ``initial_momentum`` (N m s) of the
        reaction wheel (CONTROL.md §1); limits default to ``inf`` (unlimited), the initial
        momentum to 0.
    sensors : Mapping, optional
        Measurement noise standard deviations ``attitude_noise`` (deg), ``rate_noise``
        (deg/s), ``deflection_noise`` (deg), default 0, and ``seed`` (int or ``None``).
    orbit : Mapping or None, optional
        ``perigee_altitude``, ``apogee_altitude`` (km), ``window`` (s around perigee, default
        ``(-600, 600)``), ``gravity_gradient`` (default true): a perigee pass (PASS.md); then
        ``atmosphere`` has a ``model`` (``exponential``, ``table`` or ``msis``) instead of
        fixed values and :meth:`at_time` gives the flight condition.
    flight : Mapping or None, optional
        The frozen flight condition of PASS.md §3 (``flight_path_angle`` rad,
        ``orbit_rate`` rad/s, ``orbit_acceleration`` rad/s², ``gravity_gradient`` μ/r³ 1/s²);
        absent = all 0, MODEL.md's inertial frame. Not allowed together with ``orbit``.
    perturbation : Mapping or None, optional
        ``[atmosphere.perturbation]`` of a pass: ``model`` (``"ou"``), ``sigma`` (std of ln ρ),
        ``correlation_time`` (s), ``time_step`` (s, default 1), ``seed`` (default 0); the density
        of the pass is ``ρ̄(h) exp(δ − σ²/2)``
        (:mod:`flexaero_sym.environment_perturbation`). Given inside ``atmosphere`` in a file.
    thermal : Mapping, optional
        Free-molecular heating: ``accommodation`` (default 1), ``wall_temperature_ratio``
        (T_w/T∞, default 0.6), ``heat_capacity_ratio`` (γ, default 1.4).
    requirements : Mapping, optional
        Limits of a successful pass: ``max_pointing_error_deg``, ``max_deflection_deg``,
        ``max_heat_load`` (J/m²), default ``inf`` (none).
    dispersions : Mapping or None, optional
        ``parameters`` (configuration path → distribution) and ``initial_state`` (state name →
        distribution, deg and deg/s): :mod:`flexaero_sym.dispersions`.
    model : Mapping, optional
        ``kind``: ``"planar"`` (default, MODEL.md) or ``"spatial"`` (SPATIAL.md: vectors are
        ``[x, y, z]``, and the keys ``body.inertia_xy|inertia_xz|inertia_yz|cy_beta`` and
        ``booms[i].axial_inertia|out_of_plane_stiffness|out_of_plane_damping|elevation|plate_roll|shape|diameter``
        exist, each optional: :meth:`value` gives its default when absent; ``shape`` is
        ``"plate"`` (default) or ``"cylinder"``, the latter with ``diameter`` > 0 m and the
        paper gas-surface model only).

    Attributes
    ----------
    n_booms : int
    batch_shape : tuple of int
    kind : str

    Notes
    -----
    Scalar values are stored as ``float``, array values as read-only ``float64`` arrays,
    vectors as 2-tuples of those, tables as read-only mappings.  Configurations compare
    equal when all their values (and the gas-surface model) are equal; they are not
    hashable.

    Examples
    --------
    >>> cfg = default_config()
    >>> cfg.n_booms
    2
    >>> cfg.booms[0]["stiffness"], cfg.body["aero_center"]
    (4.0, (0.0, 0.0))
    >>> cfg.gas_surface["model"]
    'paper'
    """

    atmosphere: Mapping
    body: Mapping
    booms: tuple
    gas_surface: Mapping = field(default_factory=lambda: {"model": "paper"})
    source: str | None = None
    actuator: Mapping = field(default_factory=dict)
    sensors: Mapping = field(default_factory=dict)
    orbit: Mapping | None = None
    flight: Mapping | None = None
    model: Mapping = field(default_factory=lambda: {"kind": "planar"})
    perturbation: Mapping | None = None
    thermal: Mapping = field(default_factory=dict)
    requirements: Mapping = field(default_factory=dict)
    dispersions: Mapping | None = None

    def __post_init__(self):
        atmosphere = self.atmosphere if self.perturbation is None else \
            {**self.atmosphere, "perturbation": self.perturbation}
        raw = {
            "model": self.model,
            "atmosphere": atmosphere,
            "body": self.body,
            "booms": list(self.booms) if _is_list(self.booms) else self.booms,
            "gas_surface": self.gas_surface,
            "actuator": self.actuator,
            "sensors": self.sensors,
        }
        if self.orbit is not None:
            raw["orbit"] = self.orbit
        if self.flight is not None and self.orbit is None:
            raw["flight"] = self.flight
        for name in ("thermal", "requirements", "dispersions"):
            if getattr(self, name):
                raw[name] = getattr(self, name)
        parts = _normalize(raw)
        for name, value in parts.items():
            object.__setattr__(self, name, value)
        if self.source is not None:
            object.__setattr__(self, "source", str(self.source))
        self._check_dispersed_names()

    def _check_dispersed_names(self) -> None:
        """Every dispersed path names one number of this configuration, every state one state."""
        if self.dispersions is None:
            return
        for path in self.dispersions["parameters"]:
            key = f"dispersions.parameters.{path}"
            try:
                value = self.value(path)
            except ConfigError as exc:
                raise ConfigError(f"{key}: not a value of this configuration ({exc})", key) from None
            if isinstance(value, (tuple, str)):
                raise ConfigError(f"{key}: must name one number (give a vector entry such as '{path}[0]')", key)
        states = self.state_names
        for name in self.dispersions["initial_state"]:
            if name not in states:
                key = f"dispersions.initial_state.{name}"
                raise ConfigError(f"{key}: unknown state; expected one of: {', '.join(states)}", key)

    @property
    def state_names(self) -> tuple[str, ...]:
        """The planar state ``θ_b, θ_1..θ_N, θ̇_b, θ̇_1..θ̇_N`` by name (as the models name it).

        Examples
        --------
        >>> default_config().state_names[:3]
        ('theta_b', 'theta_1', 'theta_2')
        """
        angles = ("theta_b",) + tuple(f"theta_{i + 1}" for i in range(self.n_booms))
        return angles + tuple(name.replace("theta", "theta_dot", 1) for name in angles)

    # ----------------------------------------------------------------- properties

    @property
    def kind(self) -> str:
        """``"planar"`` (MODEL.md, the default) or ``"spatial"`` (SPATIAL.md), from ``[model] kind``.

        Examples
        --------
        >>> default_config().kind, load_config("six_boom_example").kind
        ('planar', 'spatial')
        """
        return self.model["kind"]

    @property
    def n_booms(self) -> int:
        """Number of booms N.

        Examples
        --------
        >>> load_config("paper_4boom").n_booms
        4
        """
        return len(self.booms)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Broadcast shape of all values; ``()`` when every value is a scalar.

        Examples
        --------
        >>> import numpy as np
        >>> cfg = default_config().with_values({
        ...     "body.area": np.linspace(1, 5, 3)[:, None],
        ...     "pair.neutral_angle": np.array([45.0, 90.0, 135.0, 180.0])})
        >>> cfg.batch_shape
        (3, 4)
        """
        return _batch_shape(self.atmosphere, self.body, self.booms, self.gas_surface, self.orbit, self.flight)

    def require_single(self, what: str) -> Config:
        """``self``, or an :class:`InvalidInputError` saying that ``what`` takes one configuration.

        Parameters
        ----------
        what : str
            The operation that needs one configuration (named in the error).

        Examples
        --------
        >>> import numpy as np
        >>> default_config().with_values({"body.area": np.ones(2)}).require_single("margins")
        Traceback (most recent call last):
        ...
        flexaero_sym.errors.InvalidInputError: margins takes one configuration; this one is batched (2,) (array values)
        """
        if self.batch_shape:
            raise InvalidInputError(f"{what} takes one configuration; this one is batched {self.batch_shape} "
                                    "(array values)")
        return self

    # ----------------------------------------------------------------- access

    def value(self, path: str):
        """The value at a configuration path, in configuration units (degrees for angles).

        Parameters
        ----------
        path : str
            ``"atmosphere.<key>"``, ``"body.<key>"``, ``"body.aero_center[k]"``,
            ``"booms[i].<key>"``, ``"booms[i].hinge[k]"`` or ``"gas_surface.<key>"``
            (``i`` 0-based).  A vector key without index returns the 2-tuple.

        Returns
        -------
        float, numpy.ndarray, tuple or str

        Raises
        ------
        ConfigError
            If the path does not name a value of this configuration (``.key`` = path).

        Examples
        --------
        >>> cfg = default_config()
        >>> cfg.value("atmosphere.density")
        6.7e-09
        >>> cfg.value("booms[1].hinge[0]"), cfg.value("booms[0].neutral_angle")
        (-2.5, 135.0)
        """
        table, boom, key, index = _parse_path(path)
        if table in ("boom_defaults", "pair"):
            raise ConfigError(
                f"{path}: a resolved configuration has no {table} values; ask for "
                "'booms[i].<key>' instead", path)
        if table == "booms":
            if boom >= self.n_booms:
                raise ConfigError(
                    f"{_label(path, boom)}: boom index {boom} out of range (this configuration has "
                    f"{self.n_booms} booms, indices 0..{self.n_booms - 1})", path)
            container = self.booms[boom]
        else:
            container = getattr(self, table)
            if container is None:
                raise ConfigError(f"{path}: this configuration has no [{table}] section", path)
        derived = _DERIVED_DEFAULTS.get((table, key))
        if derived is not None and key not in container and (
                self.kind == "spatial" or key in OPTIONAL_BODY_FIELDS):
            # An absent optional key (SPATIAL.md's defaults; the hub second moments of PASS.md:
            # an axisymmetric hub, no gravity-gradient torque).
            return derived(container)
        if key not in container:
            raise ConfigError(
                f"{path}: no such key in {table if boom is None else f'booms[{boom}]'}; "
                f"available: {', '.join(container)}", path)
        value = container[key]
        if index is None:
            return value
        if not isinstance(value, tuple):
            raise ConfigError(f"{path}: {key} is a scalar, it takes no index", path)
        if index >= len(value):
            raise ConfigError(f"{path}: index {index} out of range, {key} has {len(value)} entries",
                              path)
        return value[index]

    def value_range(self, path: str) -> tuple[float, float, bool]:
        """``(low, high, low_open)``: the values the schema allows at ``path`` (a number's path).

        Parameters
        ----------
        path : str
            As for :meth:`value`.

        Examples
        --------
        >>> cfg = default_config()
        >>> cfg.value_range("body.mass"), cfg.value_range("booms[0].rebound")
        ((0.0, inf, True), (0.0, 1.0, False))
        """
        table, _, key, _ = _parse_path(path)
        fields = {"atmosphere": ATMOSPHERE_MODELS[self.atmosphere.get("model", "constant")],
                  "gas_surface": GAS_SURFACE_FIELDS[self.gas_surface["model"]],
                  "thermal": tuple(f for f, _ in MISSION_FIELDS["thermal"]),
                  **{name: tuple(f for f, _ in fields) for name, fields in HARDWARE_FIELDS.items()}}.get(table)
        spec = {f.name: f for f in fields}.get(key) if fields is not None else _fields_of(table, self.kind).get(key)
        if spec is None:
            raise ConfigError(f"{path}: no such number in the schema", path)
        if key == "heat_capacity_ratio":
            return 1.0, math.inf, True
        return {"positive": (0.0, math.inf, True), "nonnegative": (0.0, math.inf, False),
                "unit": (0.0, 1.0, False), None: (-math.inf, math.inf, False)}[spec.rule]

    def parameter_array(self, parameters: Sequence[Mapping]) -> np.ndarray:
        """Pack the configuration into a parameter array in manifest order.

        Parameters
        ----------
        parameters : sequence of Mapping
            The manifest's ``"parameters"`` list: each entry has ``path`` and ``unit``
            and optionally ``config_unit`` (default: same as ``unit``).  Where
            ``config_unit == "deg"`` and ``unit == "rad"`` the value is converted to
            radians; any other unit mismatch is an error.

        Returns
        -------
        numpy.ndarray
            ``float64``, shape ``batch_shape + (len(parameters),)``; every value is
            broadcast to ``batch_shape``.

        Raises
        ------
        ConfigError
            For an unknown path or an unsupported unit conversion.

        Examples
        --------
        >>> params = [
        ...     {"path": "atmosphere.density", "unit": "kg/m^3", "config_unit": "kg/m^3"},
        ...     {"path": "booms[0].neutral_angle", "unit": "rad", "config_unit": "deg"},
        ... ]
        >>> p = default_config().parameter_array(params)
        >>> p.shape, bool(np.isclose(p[1], 0.75 * np.pi))
        ((2,), True)
        """
        if self.orbit is not None:
            raise ConfigError(
                "orbit: this configuration flies a pass, its flight condition changes with time; "
                "take the frozen condition at one time with cfg.at_time(t)", "orbit")
        shape = self.batch_shape
        entries = list(parameters)
        out = np.empty(shape + (len(entries),), dtype=np.float64)
        for j, entry in enumerate(entries):
            if not _is_table(entry) or "path" not in entry:
                raise ConfigError(
                    f"parameters[{j}]: must be a mapping with 'path' and 'unit', got "
                    f"{_typed(entry)}", None)
            path = entry["path"]
            value = self.value(path)
            if entry.get("config_unit") == "shape" and isinstance(value, str):
                value = float(BOOM_SHAPES.index(value))  # validated: one of BOOM_SHAPES
            elif isinstance(value, (tuple, str)):
                raise ConfigError(
                    f"{path}: not a single numeric value (give a vector entry such as "
                    f"'{path}[0]')", path)
            unit = entry.get("unit")
            config_unit = entry.get("config_unit", unit)
            if config_unit != unit and config_unit != "shape":
                if config_unit == "deg" and unit == "rad":
                    value = np.deg2rad(value)
                else:
                    raise ConfigError(
                        f"{path}: cannot convert from config_unit {config_unit!r} to unit "
                        f"{unit!r} (only 'deg' -> 'rad' is supported)", path)
            out[..., j] = value
        return out

    # ----------------------------------------------------------------- derive

    def with_values(self, values: Mapping[str, Any]) -> Config:
        """A new, validated configuration with some values replaced.

        Parameters
        ----------
        values : Mapping
            Path -> new value (scalar, NumPy array, or a 2-sequence for a whole vector).
            Paths are those of :meth:`value`, plus

            - ``"boom_defaults.<key>"`` / ``"boom_defaults.hinge[k]"``: set the key on
              every boom;
            - ``"pair.neutral_angle"``: booms ``2k`` get ``+theta`` and booms ``2k+1``
              get ``-theta`` (degrees); an error when N is odd.

            ``boom_defaults`` and ``pair`` entries are applied first, so a
            ``booms[i].<key>`` in the same mapping overrides them (as in the TOML file).
            Setting ``gas_surface.model`` switches the model; give its parameters in the
            same mapping.

        Returns
        -------
        Config
            ``self`` is unchanged; the new configuration keeps ``self.source``.

        Raises
        ------
        ConfigError
            For an unknown path or an invalid value (``.key`` names it).

        Examples
        --------
        >>> cfg = default_config().with_values({"pair.neutral_angle": 60.0,
        ...                                     "boom_defaults.hinge[0]": -1.0})
        >>> [b["neutral_angle"] for b in cfg.booms], [b["hinge"] for b in cfg.booms]
        ([60.0, -60.0], [(-1.0, 0.0), (-1.0, 0.0)])
        """
        if not _is_table(values):
            raise ConfigError(f"with_values needs a mapping path -> value, got "
                              f"{_typed(values)}", None)
        data = self.to_dict()
        n = self.n_booms
        parsed = [(path, _parse_path(path), value) for path, value in values.items()]
        broad = [item for item in parsed if item[1][0] in ("boom_defaults", "pair")]
        specific = [item for item in parsed if item[1][0] not in ("boom_defaults", "pair")]

        def assign(target: dict, key: str, index: int | None, value: Any, path: str,
                   table: str):
            if index is None:
                target[key] = value
                return
            spec = _fields_of(table, self.kind).get(key)
            if spec is None or spec.kind != "vector":
                raise ConfigError(f"{path}: {key} is not a vector, it takes no index", path)
            if index >= spec.size:
                raise ConfigError(f"{path}: index {index} out of range, {key} has {spec.size} entries",
                                  path)
            target[key] = list(target[key])
            target[key][index] = value

        for path, (table, _, key, index), value in broad:
            if table == "pair":
                if key != "neutral_angle" or index is not None:
                    raise ConfigError(f"{path}: unknown pair path; only 'pair.neutral_angle' "
                                      "exists", path)
                if n % 2:
                    raise ConfigError(
                        f"{path}: needs an even number of booms (pairs 2k, 2k+1), this "
                        f"configuration has {n}", path)
                theta = _number(value, path, None, None)
                for i in range(n):
                    data["booms"][i]["neutral_angle"] = theta if i % 2 == 0 else -theta
                continue
            # boom_defaults
            if key == NEUTRAL_ANGLE_FIELD.name:
                raise ConfigError(
                    f"{path}: neutral_angle is per boom; use 'booms[i].neutral_angle' or "
                    "'pair.neutral_angle'", path)
            spec = _fields_of("boom_defaults", self.kind).get(key)
            if spec is None:
                raise ConfigError(
                    f"{path}: unknown key; expected one of: "
                    f"{', '.join(f.name for f in boom_fields(self.kind, defaults=True))}", path)
            if index is None:
                _check_field(spec, value, path, None)
            else:
                _number(value, path, None, spec.rule)
            for i in range(n):
                assign(data["booms"][i], key, index, value, path, "booms")

        if "gas_surface.model" in values:
            # A new model starts from an empty table: the old model's inputs do not apply.
            data["gas_surface"] = {}
        for path, (table, boom, key, index), value in specific:
            if table == "booms":
                if boom >= n:
                    raise ConfigError(
                        f"{_label(path, boom)}: boom index {boom} out of range (this "
                        f"configuration has {n} booms, indices 0..{n - 1})", path)
                target = data["booms"][boom]
            elif table == "orbit" and "orbit" not in data:
                raise ConfigError(f"{path}: this configuration has no [orbit] section", path)
            else:
                # flight.* and the hardware tables are omitted from to_dict() at their defaults
                target = data.setdefault(table, {})
            if index is not None and key not in target:
                raise ConfigError(f"{path}: no such vector in {table}", path)
            if table == "model":
                raise ConfigError(f"{path}: the model kind is structural (it sets the state and the vectors' "
                                  "layout); load a configuration of the other kind instead", path)
            assign(target, key, index, value, path, table)

        parts = _normalize(data)
        return Config(**parts, source=self.source)

    def to_dict(self) -> dict:
        """The resolved configuration as a plain nested dict in the TOML layout.

        ``booms`` is the list of fully resolved boom tables (no ``boom_defaults``),
        vectors are 2-element lists, arrays are kept as (copied) NumPy arrays, and
        ``gas_surface`` is always present; ``actuator`` and ``sensors`` only when some
        entry differs from its default (then with just those entries).
        ``load_config(cfg.to_dict())`` gives an equal configuration.

        Returns
        -------
        dict

        Examples
        --------
        >>> d = default_config().to_dict()
        >>> sorted(d)
        ['atmosphere', 'body', 'booms', 'gas_surface']
        >>> d["booms"][1]["neutral_angle"], d["body"]["aero_center"]
        (-135.0, [0.0, 0.0])
        >>> load_config(d) == default_config()
        True
        """
        out = {
            # [model] only for the spatial kind: a planar configuration's dict is MODEL.md's layout.
            **({} if self.kind == "planar" else {"model": dict(self.model)}),
            "atmosphere": {k: _plain(v) for k, v in self.atmosphere.items()},
            "body": {k: _plain(v) for k, v in self.body.items()},
            "booms": [{k: _plain(v) for k, v in b.items()} for b in self.booms],
            "gas_surface": {k: _plain(v) for k, v in self.gas_surface.items()},
            **({} if self.orbit is None else {"orbit": {k: _plain(v) for k, v in self.orbit.items()}}),
            # The flight condition only when it differs from MODEL.md's (all zero).
            **({"flight": {k: _plain(v) for k, v in self.flight.items()}}
               if any(np.ndim(v) or v != 0.0 for v in self.flight.values()) else {}),
        }
        for name in HARDWARE_FIELDS:
            table = _hardware_plain(getattr(self, name), name)
            if table:
                out[name] = table
        if self.perturbation is not None:
            out["atmosphere"]["perturbation"] = dict(self.perturbation)
        for name, fields in MISSION_FIELDS.items():
            table = {spec.name: getattr(self, name)[spec.name] for spec, default in fields
                     if getattr(self, name)[spec.name] != default}
            if table:
                out[name] = table
        if self.dispersions is not None:
            out["dispersions"] = _nested_plain(self.dispersions)
        return out

    def at_time(self, t, *, frozen: bool = False) -> Config:
        """The flight condition of the pass at time(s) ``t``, as a configuration without orbit.

        Parameters
        ----------
        t : float or array_like
            Seconds from perigee passage.
        frozen : bool, optional
            ``True``: the condition held constant at ``t`` (``flight.orbit_acceleration = 0``),
            as the frozen-time analysis and its trim need (PASS.md §4); ``False``: the
            instantaneous condition, with the frame's angular acceleration.

        Returns
        -------
        Config
            ``atmosphere`` = the constant model with the density, the orbital speed and the
            thermal speed at ``t``; ``flight`` = ``flight_path_angle`` (γ, rad), ``orbit_rate``
            (ω_o = −ν̇), ``orbit_acceleration`` (−ν̈, or 0 when frozen) and
            ``gravity_gradient`` (μ/r³, or 0 when ``orbit.gravity_gradient = false``); batch
            shape ``np.shape(t)``.

        Raises
        ------
        ConfigError
            Without an ``[orbit]`` section.

        Examples
        --------
        >>> cfg = load_config("paper_2boom_pass").at_time([0.0, 150.0])
        >>> cfg.batch_shape, cfg.value("atmosphere.density").round(12).tolist()
        ((2,), [6.7e-09, 2.117e-09])
        >>> float(cfg.value("flight.flight_path_angle")[0])
        0.0
        """
        if self.orbit is None:
            raise ConfigError("orbit: at_time needs a configuration with an [orbit] section", "orbit")
        from .environment_perturbation import pass_atmosphere
        from .orbit import Orbit

        state = Orbit.from_altitudes(self.orbit["perigee_altitude"], self.orbit["apogee_altitude"]).at(t)
        density, thermal = pass_atmosphere(self.atmosphere, self.perturbation, self.orbit["window"], state.t,
                                           state.altitude)
        data = self.to_dict()
        data.pop("orbit")
        data.pop("dispersions", None)  # the dispersed paths may be the pass's (orbit, atmosphere model)
        data["atmosphere"] = {"density": density, "speed": state.speed, "thermal_speed": thermal}
        data["flight"] = {
            "flight_path_angle": state.flight_path_angle,
            "orbit_rate": -state.true_anomaly_rate,
            "orbit_acceleration": np.zeros_like(state.t) if frozen else -state.true_anomaly_acceleration,
            "gravity_gradient": state.gravity_gradient if self.orbit["gravity_gradient"]
            else np.zeros_like(state.t),
        }
        if np.ndim(t) == 0:
            data["atmosphere"] = {k: float(v) for k, v in data["atmosphere"].items()}
            data["flight"] = {k: float(v) for k, v in data["flight"].items()}
        return Config(**_normalize(data), source=self.source)

    # ----------------------------------------------------------------- dunder

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Config):
            return NotImplemented
        if self.n_booms != other.n_booms or self.kind != other.kind or dict(self.gas_surface).keys() != \
                dict(other.gas_surface).keys():
            return False
        if self.gas_surface["model"] != other.gas_surface["model"]:
            return False
        if dict(self.actuator) != dict(other.actuator) or dict(self.sensors) != dict(other.sensors):
            return False
        if any(_nested_plain(getattr(self, name)) != _nested_plain(getattr(other, name))
               for name in ("perturbation", "thermal", "requirements", "dispersions")):
            return False
        if (self.orbit is None) != (other.orbit is None) or \
                self.atmosphere.get("model") != other.atmosphere.get("model"):
            return False
        mine = list(_iter_values(self.atmosphere, self.body, self.booms, self.gas_surface,
                                 self.orbit, self.flight))
        theirs = list(_iter_values(other.atmosphere, other.body, other.booms,
                                   other.gas_surface, other.orbit, other.flight))
        return len(mine) == len(theirs) and all(
            a[0] == b[0] and np.shape(a[2]) == np.shape(b[2]) and np.array_equal(a[2], b[2])
            for a, b in zip(mine, theirs))

    __hash__ = None  # holds arrays

    def __repr__(self) -> str:
        kind = "" if self.kind == "planar" else f", kind={self.kind!r}"
        return (f"Config(source={self.source!r}, n_booms={self.n_booms}{kind}, "
                f"batch_shape={self.batch_shape}, gas_surface={self.gas_surface['model']!r})")


# --------------------------------------------------------------------------- loading


def shipped_configs() -> dict[str, Path]:
    """The configurations shipped with the package.

    Returns
    -------
    dict of str to pathlib.Path
        Name (file stem, e.g. ``"paper_2boom"``) -> path of the TOML file, sorted by name.

    Examples
    --------
    >>> sorted(shipped_configs())[:3]
    ['paper_2boom', 'paper_2boom_mission', 'paper_2boom_pass']
    >>> shipped_configs()["paper_2boom"].name
    'paper_2boom.toml'
    """
    if not CONFIG_DIR.is_dir():
        return {}
    return {p.stem: p for p in sorted(CONFIG_DIR.glob("*.toml"))}


def _resolve_file(source: str | Path) -> Path:
    path = Path(source).expanduser()
    if path.is_file():
        return path
    shipped = shipped_configs()
    bare = Path(source)
    if bare.parent == Path(".") and str(bare) not in ("", "."):
        stem = bare.name[:-5] if bare.name.endswith(".toml") else bare.name
        if stem in shipped:
            return shipped[stem]
    names = ", ".join(f"{n} ({n}.toml)" for n in shipped) or "none"
    raise ConfigFileNotFoundError(
        f"{source}: configuration file not found, and not the name of a shipped "
        f"configuration; shipped configurations: {names}", None)


def load_config(source: str | Path | Mapping | Config) -> Config:
    """Load and validate a configuration.

    Parameters
    ----------
    source : str, pathlib.Path, Mapping or Config
        A :class:`Config` (returned as it is); a path to a TOML file; or, when no such file exists, the name of a shipped
        configuration with or without ``.toml`` (see :func:`shipped_configs`); or a
        nested mapping with the TOML structure (``atmosphere``, ``body``,
        optional ``boom_defaults``, ``booms`` = list of tables, optional
        ``gas_surface``), whose values may be NumPy arrays.

    Returns
    -------
    Config

    Raises
    ------
    ConfigFileNotFoundError
        When the file does not exist and is not a shipped name (lists the shipped
        names); also a ``FileNotFoundError``.
    ConfigError
        For a TOML syntax error (message has the file name and tomllib's message,
        ``.key`` is ``None``) or any invalid content (``.key`` names the key).

    Examples
    --------
    >>> load_config("paper_4boom.toml").n_booms
    4
    >>> cfg = load_config({
    ...     "atmosphere": {"density": 0.0, "speed": 8300.0, "thermal_speed": 640.0},
    ...     "body": {"mass": 500.0, "inertia": 11080.0, "area": 3.0, "cd0": 2.0,
    ...              "cl0": 0.0, "cd_alpha": 0.0, "cl_alpha": 0.0,
    ...              "aero_center": [0.0, 0.0]},
    ...     "boom_defaults": {"mass": 1.0, "inertia": 8.333333333333334, "length": 10.0,
    ...                       "area": 0.2, "stiffness": 4.0, "damping": 1.0,
    ...                       "hinge": [-2.5, 0.0], "rebound": 0.5,
    ...                       "specular_fraction": 0.2},
    ...     "booms": [{"neutral_angle": 135.0}, {"neutral_angle": -135.0, "area": 0.3}],
    ... })
    >>> cfg.booms[1]["area"], cfg.source is None
    (0.3, True)
    """
    if isinstance(source, Config):
        return source
    if isinstance(source, Mapping):
        return Config(**_normalize(source), source=None)
    if not isinstance(source, (str, Path)):
        raise ConfigError(
            f"load_config needs a path, a shipped configuration name or a mapping, got "
            f"{_typed(source)}", None)
    path = _resolve_file(source)
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: invalid TOML: {err}", None) from err
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: invalid TOML: not UTF-8 text ({err})", None) from err
    atmosphere = raw.get("atmosphere")
    if _is_table(atmosphere) and isinstance(atmosphere.get("file"), str):
        # A table file named relative to the configuration file, not to the working directory.
        atmosphere["file"] = str((path.parent / atmosphere["file"]).resolve())
    return Config(**_normalize(raw), source=str(path))


def default_config() -> Config:
    """The nominal two-boom configuration of the paper (``paper_2boom``).

    Returns
    -------
    Config

    Examples
    --------
    >>> cfg = default_config()
    >>> cfg.n_booms, cfg.value("body.area")
    (2, 3.0)
    """
    return load_config(DEFAULT_CONFIG_NAME)
