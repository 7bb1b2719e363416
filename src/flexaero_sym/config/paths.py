"""Configuration paths (``body.area``, ``booms[1].hinge[0]``, ``boom_defaults.length``):
their grammar and :func:`parse_path`, the public resolver every module uses.
"""

from __future__ import annotations

import math
import re
from typing import Any


from ..errors import ConfigError
from .schema import (ATMOSPHERE_FIELDS, ATMOSPHERE_MODELS, FLIGHT_FIELDS, GAS_SURFACE_FIELDS, HARDWARE_FIELDS,
                     MISSION_FIELDS, ORBIT_FIELDS, Field, body_fields, boom_fields)

# The names other layers use; the rest serve the configuration package itself.
__all__ = ["parse_path", "value_range"]


_PATH_RE = re.compile(
    r"^(?P<table>model|atmosphere|body|gas_surface|actuator|sensors|orbit|flight|thermal|requirements|boom_defaults|pair|"
    r"booms\[(?P<boom>\d+)\])"
    r"\.(?P<key>[A-Za-z_][A-Za-z0-9_]*)(?:\[(?P<index>\d+)\])?$")

_PATH_HELP = ("expected 'atmosphere.<key>', 'body.<key>', 'body.aero_center[k]', "
              "'booms[i].<key>', 'booms[i].hinge[k]', 'gas_surface.<key>', 'actuator.<key>', "
              "'sensors.<key>', 'orbit.<key>', 'flight.<key>'")


def parse_path(path: Any) -> tuple[str, int | None, str, int | None]:
    """Split a configuration path into its table, boom, key and vector index.

    Parameters
    ----------
    path : str
        A path of :meth:`~flexaero_sym.config.configuration.Config.with_values`:
        ``<table>.<key>``, ``booms[i].<key>``, a vector entry ``<...>.<key>[k]``,
        ``boom_defaults.<key>`` or ``pair.neutral_angle``.

    Returns
    -------
    table : str
        ``"booms"`` for ``booms[i]``, else the table named.
    boom : int or None
        The boom index of ``booms[i]``.
    key : str
    index : int or None
        The vector entry ``[k]``.

    Raises
    ------
    ConfigError
        If `path` is not a string or does not follow the grammar (naming what would).

    Examples
    --------
    >>> parse_path("booms[1].hinge[0]")
    ('booms', 1, 'hinge', 0)
    >>> parse_path("body.area")
    ('body', None, 'area', None)
    """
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


def fields_of(table: str, kind: str = "planar") -> dict[str, Field]:
    return {f.name: f for f in {
        "atmosphere": ATMOSPHERE_FIELDS, "body": body_fields(kind), "booms": boom_fields(kind),
        "boom_defaults": boom_fields(kind, defaults=True), "orbit": ORBIT_FIELDS,
        "flight": FLIGHT_FIELDS}.get(table, ())}


def value_range(path: str, kind: str = "planar", atmosphere_model: str = "constant",
                gas_surface_model: str = "paper") -> tuple[float, float, bool]:
    """``(low, high, low_open)``: the values the schema allows at the number ``path``.

    Parameters
    ----------
    path : str
        A configuration path of one number (``body.mass``, ``booms[0].rebound``).
    kind : str, optional
        The model kind (``"planar"`` or ``"spatial"``).
    atmosphere_model, gas_surface_model : str, optional
        The configuration's ``atmosphere.model`` and ``gas_surface.model`` (their inputs differ).

    Examples
    --------
    >>> value_range("body.mass"), value_range("thermal.accommodation")
    ((0.0, inf, True), (0.0, 1.0, False))
    """
    table, _, key, _ = parse_path(path)
    fields = {"atmosphere": ATMOSPHERE_MODELS[atmosphere_model],
              "gas_surface": GAS_SURFACE_FIELDS[gas_surface_model],
              **{name: tuple(f for f, _ in entries) for name, entries in (*HARDWARE_FIELDS.items(),
                                                                         *MISSION_FIELDS.items())}}.get(table)
    spec = {f.name: f for f in fields}.get(key) if fields is not None else fields_of(table, kind).get(key)
    if spec is None:
        raise ConfigError(f"{path}: no such number in the schema", path)
    if key == "heat_capacity_ratio":  # gamma > 1: the one bound the rules do not name
        return 1.0, math.inf, True
    return {"positive": (0.0, math.inf, True), "nonnegative": (0.0, math.inf, False),
            "unit": (0.0, 1.0, False), None: (-math.inf, math.inf, False)}[spec.rule]
