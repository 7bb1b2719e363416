"""Every numeric parameter of a configuration, as the explorer's input fields.

The fields come from the configuration schema (:mod:`flexaero_sym.config`): the tables of
the configuration's model kind and atmosphere model, every boom with its own values, the
optional hardware tables and, for a pass, the orbit. Units are the generated model's
(its manifest's ``config_unit``), the hardware tables' own, and for the keys of a pass the
units of docs/theory/pass.md; the valid range is the schema's rule. A design is the base
configuration with the fields' texts applied (:func:`apply_fields`); what the configuration
rejects is reported per field with the configuration's own message.

Examples
--------
>>> import flexaero_sym as fx
>>> fields = parameter_fields(fx.load_config("paper_2boom"))
>>> [(f.path, f.unit, f.valid) for f in fields if f.path == "booms[1].stiffness"]
[('booms[1].stiffness', 'N m/rad', '>= 0')]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..config import schema as config_module
from ..errors import ConfigError

__all__ = ["ParameterField", "apply_fields", "config_name", "field_errors", "parameter_fields", "parse_text"]

# What a rule allows, as shown beside a field.
_VALID = {None: "any finite number", "positive": "> 0", "nonnegative": ">= 0", "unit": "in [0, 1]"}
# Keys of a pass and its atmosphere models that no generated parameter carries (docs/theory/pass.md).
_PASS_UNITS = {
    "atmosphere.ref_altitude": "km", "atmosphere.ref_density": "kg/m^3", "atmosphere.scale_height": "km",
    "atmosphere.thermal_speed": "m/s", "atmosphere.latitude": "deg", "atmosphere.longitude": "deg",
    "atmosphere.f107": "sfu", "atmosphere.f107a": "sfu", "atmosphere.ap": "1",
    "orbit.perigee_altitude": "km", "orbit.apogee_altitude": "km", "orbit.window": "s",
}
# The tables in the order the explorer shows them, with a title each.
TABLE_TITLES = {"atmosphere": "Atmosphere", "body": "Hub [body]", "booms": "Booms", "gas_surface": "Gas-surface model",
                "orbit": "Orbit (pass)", "flight": "Flight condition", "actuator": "Wheel [actuator]",
                "sensors": "Sensors"}


@dataclass(frozen=True)
class ParameterField:
    """One input of the explorer: a configuration path and what it takes.

    Attributes
    ----------
    path : str
        Configuration path (:meth:`flexaero_sym.Config.with_values`), e.g. ``"booms[0].hinge[1]"``.
    table : str
        Group it is shown in: a key of :data:`TABLE_TITLES`, or ``"booms[i]"``.
    label : str
        Key and vector entry, e.g. ``"hinge[1]"``.
    unit : str
    valid : str
        The schema's rule in words (``"> 0"``, ``"in [0, 1]"``, ...).
    value : float
        The configuration's value.
    description : str
        What the generated model says the parameter is (empty where it says nothing).
    """

    path: str
    table: str
    label: str
    unit: str
    valid: str
    value: float
    description: str = ""


def config_name(cfg) -> str:
    """The configuration's file name without ``.toml`` (``"design"`` for one given as a mapping).

    Parameters
    ----------
    cfg : flexaero_sym.Config

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> config_name(fx.load_config("paper_2boom")), config_name(fx.load_config(fx.default_config().to_dict()))
    ('paper_2boom', 'design')
    """
    return Path(str(cfg.source)).stem if cfg.source else "design"


def _manifest_entries(cfg) -> dict[str, dict]:
    from ..model.models import model_for

    return {entry["path"]: entry for entry in model_for(cfg).manifest["parameters"]}


def _entries(cfg):
    """``(table, key, field spec)`` of every schema entry this configuration has, in display order."""
    kind = cfg.kind
    model = cfg.atmosphere.get("model", "constant")
    yield from (("atmosphere", f.name, f) for f in config_module.ATMOSPHERE_MODELS[model])
    yield from (("body", f.name, f) for f in config_module.body_fields(kind))
    for i in range(cfg.n_booms):
        yield from ((f"booms[{i}]", f.name, f) for f in config_module.boom_fields(kind))
    gas = config_module.GAS_SURFACE_FIELDS[cfg.gas_surface["model"]]
    yield from (("gas_surface", f.name, f) for f in gas)
    if cfg.orbit is not None:
        yield from (("orbit", f.name, f) for f in config_module.ORBIT_FIELDS)
    else:
        yield from (("flight", f.name, f) for f in config_module.FLIGHT_FIELDS)
    for name, fields in config_module.HARDWARE_FIELDS.items():
        yield from ((name, spec.name, spec) for spec, _ in fields)


def parameter_fields(cfg) -> list[ParameterField]:
    """The numeric parameters of one configuration, each vector entry a field of its own.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration (no array values).

    Returns
    -------
    list of ParameterField
        In the order of the schema: atmosphere, hub, each boom, gas-surface model, orbit (a
        pass) or flight condition, hardware.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> fields = parameter_fields(fx.load_config("paper_2boom"))
    >>> [f.label for f in fields if f.table == "booms[0]"][-3:]
    ['rebound', 'specular_fraction', 'neutral_angle']
    """
    cfg = cfg.require_single("the explorer")
    manifest = _manifest_entries(cfg)
    out = []
    for table, key, spec in _entries(cfg):
        if spec.kind not in ("scalar", "vector"):
            continue  # text, dates and switches are not numbers
        value = _value(cfg, table, key)
        entries = [(f"{key}[{k}]", v) for k, v in enumerate(value)] if spec.kind == "vector" else [(key, value)]
        for label, v in entries:
            path = f"{table}.{label}"
            entry = manifest.get(path, {})
            unit = entry.get("config_unit") or spec.unit or _PASS_UNITS.get(f"{table}.{key}", "1")
            out.append(ParameterField(path=path, table=table, label=label, unit=unit, valid=_VALID[spec.rule],
                                      value=v, description=entry.get("description", "")))
    return out


def _value(cfg, table: str, key: str):
    if table in config_module.HARDWARE_FIELDS:
        value = getattr(cfg, table)[key]
        return math.nan if value is None else value  # an unseeded run (an empty field)
    if table in ("orbit", "flight"):
        return getattr(cfg, table)[key]
    return cfg.value(f"{table}.{key}")


def parse_text(text):
    """A field's text as a number where it reads as one, else unchanged (the configuration then
    says what is wrong with it).

    Parameters
    ----------
    text : str or float or None

    Examples
    --------
    >>> parse_text(" 2.5 "), parse_text("inf"), parse_text("abc")
    (2.5, inf, 'abc')
    """
    if isinstance(text, str):
        try:
            return float(text)
        except ValueError:
            return text
    return text


def _window_values(values: dict) -> dict:
    """``orbit.window[k]`` entries are one value for the orbit (a whole vector in the configuration)."""
    out = {k: v for k, v in values.items() if not k.startswith("orbit.window[")}
    window = [values[f"orbit.window[{k}]"] for k in (0, 1) if f"orbit.window[{k}]" in values]
    if len(window) == 2:
        out["orbit.window"] = window
    return out


def _with(cfg, values: dict):
    values = _window_values(values)
    seed = values.get("sensors.seed")
    if isinstance(seed, str) and seed.strip().lower() in ("", "none"):
        values["sensors.seed"] = None  # an empty field: the unseeded run
    elif isinstance(seed, float) and seed.is_integer():
        values["sensors.seed"] = int(seed)
    return cfg.with_values(values)


def apply_fields(cfg, texts: dict):
    """The configuration with the fields' texts applied.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        The base configuration.
    texts : dict
        Path -> text (or number) of the fields.

    Returns
    -------
    flexaero_sym.Config

    Raises
    ------
    ConfigError
        For a value the configuration rejects (``.key`` names it).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> apply_fields(fx.load_config("paper_2boom"), {"body.area": "12"}).value("body.area")
    12.0
    """
    return _with(cfg, {path: parse_text(text) for path, text in texts.items()})


def field_errors(cfg, texts: dict) -> dict[str, str]:
    """The configuration's message for every field it rejects (empty when the design is valid).

    Each field is first checked alone against ``cfg`` (so that every bad field shows its own
    message); a problem that only the fields together have (an apogee below the perigee) is
    shown beside the field the configuration names.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        The base configuration.
    texts : dict
        Path -> text of the fields.

    Returns
    -------
    dict
        Path -> message.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> field_errors(fx.load_config("paper_2boom"), {"body.mass": "-1", "body.area": "2"})
    {'body.mass': 'body.mass: must be > 0, got -1.0'}
    """
    errors = {}
    for path, text in texts.items():
        single = {path: text}
        if path.startswith("orbit.window["):
            single = {f"orbit.window[{k}]": texts.get(f"orbit.window[{k}]") for k in (0, 1)}
        try:
            apply_fields(cfg, single)
        except ConfigError as exc:
            errors[path] = str(exc)
    if errors:
        return errors
    try:
        apply_fields(cfg, texts)
    except ConfigError as exc:
        key = exc.key or ""
        named = [p for p in texts if p == key or p.startswith(key + "[")] or [next(iter(texts), "")]
        errors[named[0]] = str(exc)
    return errors
