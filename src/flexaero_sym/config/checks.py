"""The per-table checks of a raw configuration: each value against its schema field (naming
the key and the boom in the error), the tables' normalization, batch shapes and JSON form.
"""

from __future__ import annotations

import datetime
import math
import numbers
import types
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from .schema import ATMOSPHERE_MODELS, BOOM_SHAPES, DERIVED_DEFAULTS, DISPERSION_DISTRIBUTIONS, DISPERSION_FIELDS, FLIGHT_FIELDS, Field, GAS_SURFACE_FIELDS, HARDWARE_FIELDS, MISSION_FIELDS, MODEL_FIELDS, MODEL_KINDS, NEUTRAL_ANGLE_FIELD, OPTIONAL_BODY_FIELDS, ORBIT_DEFAULTS, ORBIT_FIELDS, PERTURBATION_FIELDS, PERTURBATION_MODELS, RULES, SPATIAL_BODY_EXTRA, SPATIAL_BOOM_EXTRA, SPATIAL_ONLY_KEYS, TOP_LEVEL_TABLES, body_fields, boom_fields, vector_layout

# The names other layers use; the rest serve the configuration package itself.
__all__: list[str] = []  # the configuration package's own checks


# --------------------------------------------------------------------------- helpers


def label(key: str, boom: int | None) -> str:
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


def type_label(value: Any) -> str:
    """Value plus its type, for type errors."""
    if isinstance(value, np.ndarray):
        return _fmt(value)
    return f"{_fmt(value)} ({type(value).__name__})"


def _fail(key: str, boom: int | None, what: str, value: Any = None, *, got: bool = True,
          typed: bool = False):
    text = f"{label(key, boom)}: {what}"
    if got:
        text += f", got {type_label(value) if typed else _fmt(value)}"
    raise ConfigError(text, key)


def is_table(value: Any) -> bool:
    return isinstance(value, Mapping)


def is_list(value: Any) -> bool:
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes, bytearray))


def _first_offender(arr: np.ndarray, good: np.ndarray, key: str, boom: int | None,
                    what: str) -> None:
    """Raise for the first (C order) element of ``arr`` where ``good`` is false."""
    if good.all():
        return
    idx = tuple(int(i) for i in np.unravel_index(int(np.flatnonzero(~good)[0]), arr.shape))
    raise ConfigError(
        f"{label(key, boom)}: {what}, got {_fmt(float(arr[idx]))} at index {idx}", key)


def number(value: Any, key: str, boom: int | None, rule: str | None,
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
            return number(float(arr), key, boom, rule, hint)
        _first_offender(arr, np.isfinite(arr), key, boom, "must be finite")
        if rule is not None:
            what, ok = RULES[rule]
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
            what, ok = RULES[rule]
            if not ok(x):
                _fail(key, boom, what, x)
        return x
    if is_list(value):
        _fail(key, boom, f"must be {hint} (a scalar, not a list)", value, typed=True)
    _fail(key, boom, f"must be {hint}", value, typed=True)


def check_field(spec: Field, value: Any, key: str, boom: int | None):
    """Validate and normalize the value of one schema field."""
    if spec.kind == "scalar":
        return number(value, key, boom, spec.rule)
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
    layout = vector_layout(spec)
    if isinstance(value, np.ndarray) and value.ndim >= 1:
        entries = list(value)
    elif is_list(value):
        entries = list(value)
    else:
        _fail(key, boom, f"must be a list of exactly {spec.size} numbers {layout}",
              value, typed=True)
    if len(entries) != spec.size:
        # The planar [x, z] is the one mistake worth naming: its [1] is z, the 3-D [1] is y.
        hint = (" (the spatial model takes 3-D vectors in hub body axes; the planar [x, z] "
                "becomes [x, 0, z])") if spec.size == 3 and len(entries) == 2 else ""
        raise ConfigError(
            f"{label(key, boom)}: must be a list of exactly {spec.size} numbers "
            f"{layout}{hint}, got {_fmt(value)} ({len(entries)} "
            f"{'entry' if len(entries) == 1 else 'entries'})", key)
    return tuple(number(v, f"{key}[{k}]", boom, spec.rule) for k, v in enumerate(entries))


def _check_keys(table: Mapping, allowed: Sequence[str], prefix: str, boom: int | None,
                extra_hint: str = ""):
    for name in table:
        if not isinstance(name, str) or name not in allowed:
            key = f"{prefix}.{name}"
            hint = f"; expected one of: {', '.join(allowed)}" if allowed else ""
            if name in SPATIAL_ONLY_KEYS:
                hint = ('; it belongs to the spatial model: set [model] kind = "spatial"' + hint)
            raise ConfigError(f"{label(key, boom)}: unknown key{hint}{extra_hint}", key)


def _table(raw: Mapping, name: str, required: bool = True) -> Mapping | None:
    if name not in raw:
        if required:
            raise ConfigError(f"{name}: missing table [{name}]", name)
        return None
    table = raw[name]
    if not is_table(table):
        _fail(name, None, f"must be a table [{name}]", table, typed=True)
    return table


def _simple_table(raw: Mapping, name: str, fields: Sequence[Field], optional: Sequence[str] = (),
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
        out[spec.name] = check_field(spec, table[spec.name], key, None)
    return out


def _atmosphere(raw: Mapping) -> dict:
    """``[atmosphere]``: docs/theory/model.md's constant condition, or a model of ρ(h), c(h) for a pass."""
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


def _scalar(spec: Field, value: Any, key: str, limitless: bool = False):
    """One value of an unbatched table (``limitless``: ``inf`` allowed, meaning no limit)."""
    if limitless and isinstance(value, (float, np.floating)) and value == math.inf:
        return math.inf
    if isinstance(value, np.ndarray) and value.ndim > 0:
        _fail(key, None, "must be a scalar (this table is not batched)", value)
    return check_field(spec, value, key, None)


def _perturbation(raw: Mapping, atmosphere: Mapping) -> dict | None:
    """``[atmosphere.perturbation]``: the log-density process of a pass (docs/theory/pass.md §2)."""
    table = raw["atmosphere"].get("perturbation") if is_table(raw.get("atmosphere")) else None
    if table is None:
        return None
    name = "atmosphere.perturbation"
    if not is_table(table):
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
    if not is_table(spec_table):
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
        if not is_table(entries):
            _fail(f"dispersions.{part}", None, "must be a table of name = {distribution = ...}", entries, typed=True)
        out[part] = types.MappingProxyType({str(name): types.MappingProxyType(
            _distribution(spec, f"dispersions.{part}.{name}")) for name, spec in entries.items()})
    return out


def _orbit(raw: Mapping, atmosphere: Mapping) -> dict | None:
    """``[orbit]`` (docs/theory/pass.md §1): scalars only; it needs an altitude-dependent atmosphere."""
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
    """The frozen flight condition; absent = 0 everywhere (docs/theory/model.md's inertial frame)."""
    if "flight" in raw and orbit is not None:
        raise ConfigError("flight: set by the orbit along the pass; give either [orbit] or [flight] "
                          "(use cfg.at_time(t) for the condition at one time)", "flight")
    zeros = {f.name: 0.0 for f in FLIGHT_FIELDS}
    if "flight" not in raw:
        return zeros
    return _simple_table(raw, "flight", FLIGHT_FIELDS, defaults=zeros)


def _model(raw: Mapping) -> dict:
    """``[model]``: the kind of model (absent = docs/theory/model.md's planar one)."""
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
    value = lambda key: body[key] if key in body else DERIVED_DEFAULTS[("body", key)](body)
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
            defaults[spec.name] = check_field(spec, defaults_raw[spec.name], key, None)

    if "booms" not in raw:
        raise ConfigError("booms: missing; at least one [[booms]] table is required", "booms")
    booms_raw = raw["booms"]
    if not is_list(booms_raw) or any(not is_table(b) for b in booms_raw):
        if is_list(booms_raw):
            i = next(i for i, b in enumerate(booms_raw) if not is_table(b))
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
                boom[spec.name] = check_field(spec, boom_raw[spec.name], key, i)
            elif spec.name in defaults:
                boom[spec.name] = defaults[spec.name]
            elif spec in SPATIAL_BOOM_EXTRA:
                continue  # absent: its default follows the boom's other values (Config.value)
            elif spec is NEUTRAL_ANGLE_FIELD:
                raise ConfigError(
                    f"{label(key, i)}: missing; every [[booms]] table needs its own "
                    "neutral_angle (degrees)", key)
            else:
                raise ConfigError(
                    f"{label(key, i)}: missing; set {spec.name} in [boom_defaults] or in "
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
                f"{label(f'booms[{i}].shape', i)}: a cylinder boom exists in the paper gas-surface "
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
        out[spec.name] = check_field(spec, table[spec.name], key, None)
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
        out[spec.name] = number(value, key, None, spec.rule)
    if name == "actuator" and abs(out["initial_momentum"]) > out["max_momentum"]:
        _fail("actuator.initial_momentum", None,
              f"must be within +-max_momentum = {out['max_momentum']!r}", out["initial_momentum"])
    return out


def hardware_plain(table: Mapping, name: str) -> dict:
    """The entries of a hardware table that differ from their defaults (for to_dict)."""
    return {spec.name: table[spec.name] for spec, default in HARDWARE_FIELDS[name]
            if table[spec.name] != default}


def iter_values(atmosphere, body, booms, gas_surface, orbit=None, flight=None):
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


def batch_shape(atmosphere, body, booms, gas_surface, orbit=None, flight=None) -> tuple[int, ...]:
    values = list(iter_values(atmosphere, body, booms, gas_surface, orbit, flight))
    try:  # one broadcast for all (a sweep packs a configuration per chunk); the loop names a misfit
        return np.broadcast_shapes(*[np.shape(value) for _, _, value in values])
    except ValueError:
        pass
    shape: tuple[int, ...] = ()
    for path, boom, value in values:
        vshape = np.shape(value)
        try:
            shape = np.broadcast_shapes(shape, vshape)
        except ValueError:
            raise ConfigError(
                f"{label(path, boom)}: shape {vshape} does not broadcast with the shape "
                f"{shape} of the other values, got {_fmt(value)}", path) from None
    return shape


def normalize(raw: Any) -> dict:
    """Validate a raw nested configuration; return the resolved, normalized parts."""
    if not is_table(raw):
        raise ConfigError(
            f"configuration must be a table (mapping), got {type_label(raw)}", None)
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
    batch_shape(atmosphere, body, booms, gas_surface, orbit, flight)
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


def plain(value: Any) -> Any:
    """Copy a stored value into the plain to_dict() form."""
    if isinstance(value, tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.copy()
    return value


def nested_plain(value: Any) -> Any:
    """Nested read-only mappings as plain dicts (``None`` stays)."""
    if isinstance(value, Mapping):
        return {k: nested_plain(v) for k, v in value.items()}
    return value
