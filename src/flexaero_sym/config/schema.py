"""The configuration schema: every table's keys, their kinds (scalar, vector, text), rules and
units, the keys of the spatial model, the derived defaults and the hardware tables
(docs/theory/model.md §7, docs/theory/spatial.md §1-2, docs/theory/control.md §1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any


from ..gas_surface import GAS_SURFACE_MODELS

# The names other layers use; the rest serve the configuration package itself.
__all__ = ["BOOM_SHAPES", "DISPERSION_DISTRIBUTIONS", "DISPERSION_FIELDS", "HARDWARE_FIELDS", "KEY_DOCS",
           "MISSION_FIELDS", "MODEL_KINDS", "PERTURBATION_FIELDS", "PERTURBATION_MODELS", "RULES", "TOP_LEVEL_TABLES",
           "Field", "key_comment"]


# --------------------------------------------------------------------------- schema


@dataclass(frozen=True)
class Field:
    name: str
    kind: str = "scalar"  # "scalar" | "vector" (exactly `size` entries)
    rule: str | None = None  # None (finite only) | "positive" | "nonnegative" | "unit"
    unit: str | None = None  # where no generated parameter carries it (the hardware tables)
    size: int = 2  # entries of a vector: 2 in the planar model ([x, z]), 3 in the spatial one


RULES = {
    "positive": ("must be > 0", lambda a: a > 0),
    "nonnegative": ("must be >= 0", lambda a: a >= 0),
    "unit": ("must be in [0, 1]", lambda a: (a >= 0) & (a <= 1)),
}

ATMOSPHERE_FIELDS = (
    Field("density", rule="nonnegative"),  # 0 = free space
    Field("speed", rule="positive"),
    Field("thermal_speed", rule="nonnegative"),
)
# [atmosphere] model -> its inputs (docs/theory/pass.md §2); "constant" is docs/theory/model.md's fixed condition.
# Kinds "text" (a string) and "date" (ISO 8601, or a TOML date/datetime) are not numbers.
ATMOSPHERE_MODELS: dict[str, tuple[Field, ...]] = {
    "constant": ATMOSPHERE_FIELDS,
    "exponential": (
        Field("ref_altitude", rule="nonnegative"),  # km
        Field("ref_density", rule="positive"),
        Field("scale_height", rule="positive"),  # km
        Field("thermal_speed", rule="nonnegative"),
    ),
    "table": (Field("file", kind="text"),),
    # a measured density profile along time from perigee (CSV: time_s, density)
    "time_table": (Field("file", kind="text"), Field("thermal_speed", rule="nonnegative")),
    "msis": (
        Field("date", kind="date"),
        Field("latitude"),
        Field("longitude"),
        Field("f107", rule="positive"),
        Field("f107a", rule="positive"),
        Field("ap", rule="nonnegative"),
    ),
}
ORBIT_FIELDS = (
    Field("perigee_altitude", rule="positive"),  # km
    Field("apogee_altitude", rule="positive"),  # km
    Field("window", kind="vector"),  # s around perigee
    Field("gravity_gradient", kind="bool"),
)
ORBIT_DEFAULTS = {"window": (-600.0, 600.0), "gravity_gradient": True}
# The frozen flight condition of docs/theory/pass.md §3 in the parameter vector; all 0 = docs/theory/model.md.
FLIGHT_FIELDS = (
    Field("flight_path_angle"),  # rad
    Field("orbit_rate"),  # rad/s, = -(true-anomaly rate)
    Field("orbit_acceleration"),  # rad/s^2
    Field("gravity_gradient", rule="nonnegative"),  # mu/r^3, 1/s^2
)
BODY_FIELDS = (
    Field("mass", rule="positive"),
    Field("inertia", rule="positive"),
    Field("area", rule="positive"),
    Field("cd0"),
    Field("cl0"),
    Field("cd_alpha"),
    Field("cl_alpha"),
    Field("aero_center", kind="vector"),
    # Second-moment inertias for gravity gradient; absent = inertia / 2 each (see Config.value).
    Field("inertia_xx", rule="positive"),
    Field("inertia_zz", rule="positive"),
)
OPTIONAL_BODY_FIELDS = ("inertia_xx", "inertia_zz")
BOOM_DEFAULT_FIELDS = (
    Field("mass", rule="positive"),
    Field("inertia", rule="positive"),
    Field("length", rule="positive"),
    Field("area", rule="positive"),
    Field("stiffness", rule="nonnegative"),
    Field("damping", rule="nonnegative"),
    Field("hinge", kind="vector"),
    Field("rebound", rule="unit"),
    Field("specular_fraction", rule="unit"),
)
NEUTRAL_ANGLE_FIELD = Field("neutral_angle")
BOOM_FIELDS = BOOM_DEFAULT_FIELDS + (NEUTRAL_ANGLE_FIELD,)

# [model] kind: docs/theory/model.md's planar model or docs/theory/spatial.md's 3-D one.
MODEL_KINDS = ("planar", "spatial")
MODEL_FIELDS = (Field("kind", kind="text"),)
# The spatial model (docs/theory/spatial.md): hinges and aero centre as [x, y, z], the hub inertia tensor's
# products and side-force slope, the out-of-plane hinge axis and the boom's 3-D orientation.
# Each new key may be absent; its default is in DERIVED_DEFAULTS.
SPATIAL_BODY_EXTRA = (
    Field("inertia_xy"),  # inertia tensor entries (I_xy = -integral of x y dm)
    Field("inertia_xz"),
    Field("inertia_yz"),
    Field("cy_beta"),
)
SPATIAL_BOOM_EXTRA = (
    Field("axial_inertia", rule="nonnegative"),
    Field("out_of_plane_stiffness", rule="nonnegative"),
    Field("out_of_plane_damping", rule="nonnegative"),
    Field("elevation"),  # deg, out of the x-z plane toward +y
    Field("plate_roll"),  # deg, plate normal turned about the neutral boom axis
    Field("shape", kind="text"),  # one of BOOM_SHAPES
    Field("diameter", rule="nonnegative"),  # m, of a cylinder boom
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
# Keys that may be absent, and their value then (docs/theory/spatial.md §1-2, docs/theory/pass.md for the hub moments).
DERIVED_DEFAULTS = {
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

GAS_SURFACE_FIELDS: dict[str, tuple[Field, ...]] = {
    name: tuple(Field(i.key, rule=i.rule) for i in model.inputs) for name, model in GAS_SURFACE_MODELS.items()
}

TOP_LEVEL_TABLES = ("model", "atmosphere", "body", "boom_defaults", "booms", "gas_surface", "actuator",
                    "sensors", "orbit", "flight", "thermal", "dispersions", "requirements")

# Hardware tables of docs/theory/control.md §1 (optional; scalars only, not part of the batch):
# name -> (field, default).  ``inf`` limits mean unlimited; ``None`` seed means unseeded.
HARDWARE_FIELDS: dict[str, tuple[tuple[Field, Any], ...]] = {
    "actuator": (
        (Field("max_torque", rule="positive", unit="N m"), math.inf),          # u_max
        (Field("max_momentum", rule="positive", unit="N m s"), math.inf),      # h_max
        (Field("initial_momentum", unit="N m s"), 0.0),                        # h_w(0)
    ),
    "sensors": (
        (Field("attitude_noise", rule="nonnegative", unit="deg"), 0.0),        # std of theta_b
        (Field("rate_noise", rule="nonnegative", unit="deg/s"), 0.0),          # std of its rate
        (Field("deflection_noise", rule="nonnegative", unit="deg"), 0.0),      # std of theta_n
        (Field("seed", unit="1"), None),                                       # integer >= 0
    ),
}

# [atmosphere.perturbation] (a pass only): the log-density process of docs/theory/pass.md §2.
PERTURBATION_MODELS = ("ou",)
PERTURBATION_FIELDS: tuple[tuple[Field, Any], ...] = (
    (Field("model", kind="text"), "ou"),
    (Field("sigma", rule="nonnegative", unit="1"), None),               # std of ln rho, required
    (Field("correlation_time", rule="positive", unit="s"), None),       # tau, required
    (Field("time_step", rule="positive", unit="s"), 1.0),               # grid of the exact draws
    (Field("seed", unit="1"), 0),                                       # integer >= 0
)
# Free-molecular heating (Schaaf–Chambre) and the limits that make a pass fail (optional tables,
# scalars only): name -> (field, default); ``inf`` limits mean none.
MISSION_FIELDS: dict[str, tuple[tuple[Field, Any], ...]] = {
    "thermal": (
        (Field("accommodation", rule="unit", unit="1"), 1.0),                  # thermal alpha
        (Field("wall_temperature_ratio", rule="positive", unit="1"), 0.6),     # T_w / T_inf
        (Field("heat_capacity_ratio", rule="positive", unit="1"), 1.4),        # gamma > 1
    ),
    "requirements": (
        (Field("max_pointing_error_deg", rule="positive", unit="deg"), math.inf),
        (Field("max_deflection_deg", rule="positive", unit="deg"), math.inf),
        (Field("max_heat_load", rule="positive", unit="J/m^2"), math.inf),
    ),
}
# [dispersions.parameters."<path>"] / [dispersions.initial_state.<state>]: one distribution each.
DISPERSION_DISTRIBUTIONS = ("normal", "uniform", "lognormal")
DISPERSION_FIELDS: tuple[tuple[Field, Any], ...] = (
    (Field("distribution", kind="text"), None),       # required
    (Field("std", rule="nonnegative"), None),          # normal, lognormal (std of ln)
    (Field("half_width", rule="nonnegative"), None),   # uniform
    (Field("relative", kind="bool"), False),           # spread as a fraction of the nominal
    (Field("min"), None),                              # further bounds of the clip
    (Field("max"), None),
)

_VECTOR_NAMES = {"aero_center": "[x, z]", "hinge": "[x, z]", "window": "[start, end] (s)"}
_VECTOR_NAMES_3D = {"aero_center": "[x, y, z]", "hinge": "[x, y, z]"}


def vector_layout(spec: Field) -> str:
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




# --------------------------------------------------------------------------- key documentation

#: ``"<table>.<key>"`` -> ``(unit, meaning)`` of every key (``booms.<key>`` also documents
#: ``boom_defaults.<key>``; the gas-surface inputs are documented by their registry).  What
#: ``flexaero config`` writes beside each key and what the configuration page lists.
KEY_DOCS: dict[str, tuple[str, str]] = {
    "model.kind": ("", '"planar" (one wheel, in-plane booms) or "spatial" (three wheels, 3-D)'),
    "atmosphere.model": ("", '"constant" | "exponential" | "table" | "time_table" | "msis" (along a pass with [orbit])'),
    "atmosphere.density": ("kg/m^3", "free-stream density rho"),
    "atmosphere.speed": ("m/s", "free-stream speed V_o"),
    "atmosphere.thermal_speed": ("m/s", "thermal speed c of the gas"),
    "atmosphere.ref_altitude": ("km", "reference altitude of the exponential atmosphere"),
    "atmosphere.ref_density": ("kg/m^3", "density at the reference altitude"),
    "atmosphere.scale_height": ("km", "scale height H"),
    "atmosphere.file": ("", "CSV table of altitude (km), density (kg/m^3), thermal speed (m/s); "
                        "time_table: time from perigee (s), density (kg/m^3)"),
    "atmosphere.date": ("", "NRLMSIS date/time (ISO 8601)"),
    "atmosphere.latitude": ("deg", "NRLMSIS latitude"),
    "atmosphere.longitude": ("deg", "NRLMSIS longitude"),
    "atmosphere.f107": ("sfu", "daily F10.7 solar flux"),
    "atmosphere.f107a": ("sfu", "81-day mean F10.7"),
    "atmosphere.ap": ("1", "geomagnetic Ap index"),
    "body.mass": ("kg", "hub mass m_b"),
    "body.inertia": ("kg m^2", "hub pitch inertia J_b about its centre of mass"),
    "body.area": ("m^2", "hub reference area S_b"),
    "body.cd0": ("1", "hub drag coefficient C_Dob"),
    "body.cl0": ("1", "hub lift coefficient C_Lob"),
    "body.cd_alpha": ("1/rad", "hub drag slope C_Dab"),
    "body.cl_alpha": ("1/rad", "hub lift slope C_Lab"),
    "body.aero_center": ("m", "hub aerodynamic centre in hub body axes"),
    "body.inertia_xx": ("kg m^2", "hub roll inertia (spatial)"),
    "body.inertia_zz": ("kg m^2", "hub yaw inertia (spatial)"),
    "body.inertia_xy": ("kg m^2", "hub product of inertia xy (spatial)"),
    "body.inertia_xz": ("kg m^2", "hub product of inertia xz (spatial)"),
    "body.inertia_yz": ("kg m^2", "hub product of inertia yz (spatial)"),
    "body.cy_beta": ("1/rad", "hub side-force slope (spatial)"),
    "booms.mass": ("kg", "boom mass m_n"),
    "booms.inertia": ("kg m^2", "boom inertia J_n about its own centre of mass"),
    "booms.length": ("m", "boom length L_n"),
    "booms.area": ("m^2", "boom plate area S_n"),
    "booms.stiffness": ("N m/rad", "hinge stiffness k_n"),
    "booms.damping": ("N m s/rad", "hinge damping b_n"),
    "booms.hinge": ("m", "hinge position x_bn in hub body axes"),
    "booms.rebound": ("1", "rebound coefficient epsilon (paper gas-surface model)"),
    "booms.specular_fraction": ("1", "specular fraction xi (paper gas-surface model)"),
    "booms.neutral_angle": ("deg", "neutral angle theta_on from hub +x toward +z"),
    "booms.axial_inertia": ("kg m^2", "boom inertia about its own axis (spatial)"),
    "booms.out_of_plane_stiffness": ("N m/rad", "out-of-plane hinge stiffness (spatial)"),
    "booms.out_of_plane_damping": ("N m s/rad", "out-of-plane hinge damping (spatial)"),
    "booms.elevation": ("deg", "neutral elevation out of the x-z plane (spatial)"),
    "booms.plate_roll": ("deg", "roll of the boom plate about the boom axis (spatial)"),
    "booms.shape": ("", '"plate" or "cylinder" (spatial)'),
    "booms.diameter": ("m", "cylinder diameter (spatial, shape = cylinder)"),
    "gas_surface.model": ("", '"paper" | "sentman" | "schaaf_chambre"'),
    "orbit.perigee_altitude": ("km", "perigee altitude of the pass"),
    "orbit.apogee_altitude": ("km", "apogee altitude"),
    "orbit.window": ("s", "[start, end] of the pass around perigee"),
    "orbit.gravity_gradient": ("", "include the gravity-gradient torque mu/r^3"),
    "flight.flight_path_angle": ("rad", "flight-path angle gamma of a frozen condition"),
    "flight.orbit_rate": ("rad/s", "frame rate omega_o = -true-anomaly rate"),
    "flight.orbit_acceleration": ("rad/s^2", "frame angular acceleration"),
    "flight.gravity_gradient": ("1/s^2", "mu/r^3 (0: off)"),
    "actuator.max_torque": ("N m", "wheel torque limit u_max (inf: none)"),
    "actuator.max_momentum": ("N m s", "wheel momentum limit h_max (inf: none)"),
    "actuator.initial_momentum": ("N m s", "wheel momentum at the start h_w(0)"),
    "sensors.attitude_noise": ("deg", "standard deviation of the measured hub angle"),
    "sensors.rate_noise": ("deg/s", "standard deviation of the measured hub rate"),
    "sensors.deflection_noise": ("deg", "standard deviation of the measured boom angles"),
    "sensors.seed": ("1", "seed of the sensor noise (absent: unseeded)"),
    "atmosphere.perturbation.model": ("", '"ou": Ornstein-Uhlenbeck log-density along the pass'),
    "atmosphere.perturbation.sigma": ("1", "stationary standard deviation of ln rho"),
    "atmosphere.perturbation.correlation_time": ("s", "correlation time tau of the log-density"),
    "atmosphere.perturbation.time_step": ("s", "grid step of the exact draws"),
    "atmosphere.perturbation.seed": ("1", "seed of the density realization"),
    "thermal.accommodation": ("1", "thermal accommodation coefficient alpha"),
    "thermal.wall_temperature_ratio": ("1", "wall to free-stream temperature ratio T_w/T_inf"),
    "thermal.heat_capacity_ratio": ("1", "heat capacity ratio gamma of the gas (> 1)"),
    "requirements.max_pointing_error_deg": ("deg", "largest hub pointing error of a successful pass (inf: none)"),
    "requirements.max_deflection_deg": ("deg", "largest boom deflection of a successful pass (inf: none)"),
    "requirements.max_heat_load": ("J/m^2", "largest heat load of any surface (inf: none)"),
    "dispersions.distribution": ("", '"normal" | "uniform" | "lognormal" (of the nominal value)'),
    "dispersions.std": ("", "standard deviation (lognormal: of the log), in the value's unit or relative"),
    "dispersions.half_width": ("", "half width of a uniform draw, in the value's unit or relative"),
    "dispersions.relative": ("", "spread as a fraction of the nominal value"),
    "dispersions.min": ("", "lower bound of the clip, besides the schema's range"),
    "dispersions.max": ("", "upper bound of the clip, besides the schema's range"),
    **{f"gas_surface.{i.key.split('.')[-1]}": ("1", i.description)
       for model in GAS_SURFACE_MODELS.values() for i in model.inputs},
}


def key_comment(path: str) -> str | None:
    """The comment of a configuration key: ``"<unit>, <meaning>"`` (``None`` for a table).

    Parameters
    ----------
    path : str
        ``"<table>.<key>"`` as :func:`flexaero_sym.toml_text.dumps` passes it
        (``booms.length`` for every boom, ``boom_defaults.length``).

    Examples
    --------
    >>> key_comment("booms.length")
    'm, boom length L_n'
    >>> key_comment("body") is None
    True
    >>> key_comment("dispersions.parameters.body.cd0.std").startswith("standard deviation")
    True
    """
    table, _, key = path.partition(".")
    if table == "dispersions":  # dispersions.parameters.<path>.<field>: documented by its field
        key = key.rpartition(".")[2]
    entry = KEY_DOCS.get(f"{'booms' if table == 'boom_defaults' else table}.{key}")
    if entry is None:
        return None
    unit, meaning = entry
    return f"{unit}, {meaning}" if unit else meaning
