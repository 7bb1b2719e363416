"""Configuration: schema, loading, validation, defaults and packing.

A configuration describes one spacecraft (hub + N hinged booms), its atmosphere and the
gas-surface interaction model, in the TOML layout of ``docs/theory/model.md`` section 7 (SI units,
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

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..environment.condition import flight_condition
from ..errors import ConfigError, ConfigFileNotFoundError, InvalidInputError
from .schema import BOOM_SHAPES, DERIVED_DEFAULTS, HARDWARE_FIELDS, MISSION_FIELDS, NEUTRAL_ANGLE_FIELD, OPTIONAL_BODY_FIELDS, boom_fields
from .checks import batch_shape, check_field, hardware_plain, is_list, is_table, iter_values, label, nested_plain, normalize, number, plain, type_label
from ..plain_data import json_ready
from .paths import fields_of, parse_path, value_range

__all__ = [
    "Config",
    "ConfigError",
    "ConfigFileNotFoundError",
    "default_config",
    "json_ready",
    "load_config",
    "shipped_configs",
]

CONFIG_DIR = Path(__file__).resolve().parent / "shipped"
DEFAULT_CONFIG_NAME = "paper_2boom"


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
        reaction wheel (docs/theory/control.md §1); limits default to ``inf`` (unlimited), the initial
        momentum to 0.
    sensors : Mapping, optional
        Measurement noise standard deviations ``attitude_noise`` (deg), ``rate_noise``
        (deg/s), ``deflection_noise`` (deg), default 0, and ``seed`` (int or ``None``).
    orbit : Mapping or None, optional
        ``perigee_altitude``, ``apogee_altitude`` (km), ``window`` (s around perigee, default
        ``(-600, 600)``), ``gravity_gradient`` (default true): a perigee pass (docs/theory/pass.md); then
        ``atmosphere`` has a ``model`` (``exponential``, ``table`` or ``msis``) instead of
        fixed values and :meth:`at_time` gives the flight condition.
    flight : Mapping or None, optional
        The frozen flight condition of docs/theory/pass.md §3 (``flight_path_angle`` rad,
        ``orbit_rate`` rad/s, ``orbit_acceleration`` rad/s², ``gravity_gradient`` μ/r³ 1/s²);
        absent = all 0, docs/theory/model.md's inertial frame. Not allowed together with ``orbit``.
    perturbation : Mapping or None, optional
        ``[atmosphere.perturbation]`` of a pass: ``model`` (``"ou"``), ``sigma`` (std of ln ρ),
        ``correlation_time`` (s), ``time_step`` (s, default 1), ``seed`` (default 0); the density
        of the pass is ``ρ̄(h) exp(δ − σ²/2)``
        (:mod:`flexaero_sym.environment.perturbation`). Given inside ``atmosphere`` in a file.
    thermal : Mapping, optional
        Free-molecular heating: ``accommodation`` (default 1), ``wall_temperature_ratio``
        (T_w/T∞, default 0.6), ``heat_capacity_ratio`` (γ, default 1.4).
    requirements : Mapping, optional
        Limits of a successful pass: ``max_pointing_error_deg``, ``max_deflection_deg``,
        ``max_heat_load`` (J/m²), default ``inf`` (none).
    dispersions : Mapping or None, optional
        ``parameters`` (configuration path → distribution) and ``initial_state`` (state name →
        distribution, deg and deg/s): :mod:`flexaero_sym.flight.dispersions`.
    model : Mapping, optional
        ``kind``: ``"planar"`` (default, docs/theory/model.md) or ``"spatial"`` (docs/theory/spatial.md: vectors are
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
            "booms": list(self.booms) if is_list(self.booms) else self.booms,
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
        parts = normalize(raw)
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
        """``"planar"`` (docs/theory/model.md, the default) or ``"spatial"`` (docs/theory/spatial.md), from ``[model] kind``.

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
        return batch_shape(self.atmosphere, self.body, self.booms, self.gas_surface, self.orbit, self.flight)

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
        table, boom, key, index = parse_path(path)
        if table in ("boom_defaults", "pair"):
            raise ConfigError(
                f"{path}: a resolved configuration has no {table} values; ask for "
                "'booms[i].<key>' instead", path)
        if table == "booms":
            if boom >= self.n_booms:
                raise ConfigError(
                    f"{label(path, boom)}: boom index {boom} out of range (this configuration has "
                    f"{self.n_booms} booms, indices 0..{self.n_booms - 1})", path)
            container = self.booms[boom]
        else:
            container = getattr(self, table)
            if container is None:
                raise ConfigError(f"{path}: this configuration has no [{table}] section", path)
        derived = DERIVED_DEFAULTS.get((table, key))
        if derived is not None and key not in container and (
                self.kind == "spatial" or key in OPTIONAL_BODY_FIELDS):
            # An absent optional key (docs/theory/spatial.md's defaults; the hub second moments of docs/theory/pass.md:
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
        return value_range(path, self.kind, self.atmosphere.get("model", "constant"), self.gas_surface["model"])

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
        row = np.empty(len(entries), dtype=np.float64)
        columns = {}  # the array values, written after the scalars
        for j, entry in enumerate(entries):
            if not is_table(entry) or "path" not in entry:
                raise ConfigError(
                    f"parameters[{j}]: must be a mapping with 'path' and 'unit', got "
                    f"{type_label(entry)}", None)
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
            if np.ndim(value):
                columns[j] = value
            else:
                row[j] = value
        # The scalars in one pass, then the arrays: a pass per column is slow on a sweep chunk.
        out = np.empty(shape + (len(entries),), dtype=np.float64)
        out[...] = row
        for j, value in columns.items():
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
        if not is_table(values):
            raise ConfigError(f"with_values needs a mapping path -> value, got "
                              f"{type_label(values)}", None)
        data = self.to_dict()
        n = self.n_booms
        parsed = [(path, parse_path(path), value) for path, value in values.items()]
        broad = [item for item in parsed if item[1][0] in ("boom_defaults", "pair")]
        specific = [item for item in parsed if item[1][0] not in ("boom_defaults", "pair")]

        def assign(target: dict, key: str, index: int | None, value: Any, path: str,
                   table: str):
            if index is None:
                target[key] = value
                return
            spec = fields_of(table, self.kind).get(key)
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
                theta = number(value, path, None, None)
                for i in range(n):
                    data["booms"][i]["neutral_angle"] = theta if i % 2 == 0 else -theta
                continue
            # boom_defaults
            if key == NEUTRAL_ANGLE_FIELD.name:
                raise ConfigError(
                    f"{path}: neutral_angle is per boom; use 'booms[i].neutral_angle' or "
                    "'pair.neutral_angle'", path)
            spec = fields_of("boom_defaults", self.kind).get(key)
            if spec is None:
                raise ConfigError(
                    f"{path}: unknown key; expected one of: "
                    f"{', '.join(f.name for f in boom_fields(self.kind, defaults=True))}", path)
            if index is None:
                check_field(spec, value, path, None)
            else:
                number(value, path, None, spec.rule)
            for i in range(n):
                assign(data["booms"][i], key, index, value, path, "booms")

        if "gas_surface.model" in values:
            # A new model starts from an empty table: the old model's inputs do not apply.
            data["gas_surface"] = {}
        for path, (table, boom, key, index), value in specific:
            if table == "booms":
                if boom >= n:
                    raise ConfigError(
                        f"{label(path, boom)}: boom index {boom} out of range (this "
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

        parts = normalize(data)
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
            # [model] only for the spatial kind: a planar configuration's dict is docs/theory/model.md's layout.
            **({} if self.kind == "planar" else {"model": dict(self.model)}),
            "atmosphere": {k: plain(v) for k, v in self.atmosphere.items()},
            "body": {k: plain(v) for k, v in self.body.items()},
            "booms": [{k: plain(v) for k, v in b.items()} for b in self.booms],
            "gas_surface": {k: plain(v) for k, v in self.gas_surface.items()},
            **({} if self.orbit is None else {"orbit": {k: plain(v) for k, v in self.orbit.items()}}),
            # The flight condition only when it differs from docs/theory/model.md's (all zero).
            **({"flight": {k: plain(v) for k, v in self.flight.items()}}
               if any(np.ndim(v) or v != 0.0 for v in self.flight.values()) else {}),
        }
        for name in HARDWARE_FIELDS:
            table = hardware_plain(getattr(self, name), name)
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
            out["dispersions"] = nested_plain(self.dispersions)
        return out

    def at_time(self, t, *, frozen: bool = False) -> Config:
        """The flight condition of the pass at time(s) ``t``, as a configuration without orbit.

        Parameters
        ----------
        t : float or array_like
            Seconds from perigee passage.
        frozen : bool, optional
            ``True``: the condition held constant at ``t`` (``flight.orbit_acceleration = 0``),
            as the frozen-time analysis and its trim need (docs/theory/pass.md §4); ``False``: the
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
        c = flight_condition(self.orbit, self.atmosphere, t, self.perturbation)
        data = self.to_dict()
        data.pop("orbit")
        data.pop("dispersions", None)  # the dispersed paths may be the pass's (orbit, atmosphere model)
        data["atmosphere"] = {"density": c.density, "speed": c.speed, "thermal_speed": c.thermal_speed}
        data["flight"] = {
            "flight_path_angle": c.flight_path_angle,
            "orbit_rate": c.orbit_rate,
            "orbit_acceleration": np.zeros_like(c.t) if frozen else c.orbit_acceleration,
            "gravity_gradient": c.gravity_gradient,
        }
        if np.ndim(t) == 0:
            data["atmosphere"] = {k: float(v) for k, v in data["atmosphere"].items()}
            data["flight"] = {k: float(v) for k, v in data["flight"].items()}
        return Config(**normalize(data), source=self.source)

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
        if any(nested_plain(getattr(self, name)) != nested_plain(getattr(other, name))
               for name in ("perturbation", "thermal", "requirements", "dispersions")):
            return False
        if (self.orbit is None) != (other.orbit is None) or \
                self.atmosphere.get("model") != other.atmosphere.get("model"):
            return False
        mine = list(iter_values(self.atmosphere, self.body, self.booms, self.gas_surface,
                                 self.orbit, self.flight))
        theirs = list(iter_values(other.atmosphere, other.body, other.booms,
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
        return Config(**normalize(source), source=None)
    if not isinstance(source, (str, Path)):
        raise ConfigError(
            f"load_config needs a path, a shipped configuration name or a mapping, got "
            f"{type_label(source)}", None)
    path = _resolve_file(source)
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"{path}: invalid TOML: {err}", None) from err
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: invalid TOML: not UTF-8 text ({err})", None) from err
    atmosphere = raw.get("atmosphere")
    if is_table(atmosphere) and isinstance(atmosphere.get("file"), str):
        # A table file named relative to the configuration file, not to the working directory.
        atmosphere["file"] = str((path.parent / atmosphere["file"]).resolve())
    return Config(**normalize(raw), source=str(path))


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
