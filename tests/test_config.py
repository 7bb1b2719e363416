"""Tests for flexaero_sym.config.configuration: schema, validation, loading, packing."""

from __future__ import annotations

import copy
import doctest
import math
import pickle
import tomllib
from pathlib import Path

import numpy as np
import pytest

from flexaero_sym.config import configuration as config_module
from flexaero_sym.config.configuration import (
    Config,
    ConfigError,
    ConfigFileNotFoundError,
    default_config,
    load_config,
    shipped_configs,
)

NOMINAL = {
    "atmosphere": {"density": 6.7e-9, "speed": 8300.0, "thermal_speed": 640.0},
    "body": {"mass": 500.0, "inertia": 11080.0, "area": 3.0, "cd0": 2.0, "cl0": 0.0,
             "cd_alpha": 0.0, "cl_alpha": 0.0, "aero_center": [0.0, 0.0]},
    "boom_defaults": {"mass": 1.0, "inertia": 8.333333333333334, "length": 10.0,
                      "area": 0.2, "stiffness": 4.0, "damping": 1.0, "hinge": [-2.5, 0.0],
                      "rebound": 0.5, "specular_fraction": 0.2},
    "booms": [{"neutral_angle": 135.0}, {"neutral_angle": -135.0}],
    "gas_surface": {"model": "paper"},
}

BOOM_KEYS = ["mass", "inertia", "length", "area", "stiffness", "damping", "hinge",
             "rebound", "specular_fraction", "neutral_angle"]


def raw():
    return copy.deepcopy(NOMINAL)


def reject(data, key, *fragments):
    """Assert that loading ``data`` fails on ``key``; return the error."""
    with pytest.raises(ConfigError) as info:
        load_config(data)
    err = info.value
    assert err.key == key, str(err)
    msg = str(err)
    assert msg.startswith(key), msg
    for fragment in fragments:
        assert fragment in msg, msg
    return err


def boom_label(i):
    return f"(boom {i + 1})"


def contract_parameters(n):
    """The docs/theory/model.md entries (12 + 11 N) of the docs/CONTRACT.md layout, as a manifest parameter list."""
    head = [
        ("rho", "atmosphere.density", "kg/m^3"),
        ("V_o", "atmosphere.speed", "m/s"),
        ("c", "atmosphere.thermal_speed", "m/s"),
        ("m_b", "body.mass", "kg"),
        ("J_b", "body.inertia", "kg m^2"),
        ("S_b", "body.area", "m^2"),
        ("C_Dob", "body.cd0", "1"),
        ("C_Lob", "body.cl0", "1"),
        ("C_Dab", "body.cd_alpha", "1/rad"),
        ("C_Lab", "body.cl_alpha", "1/rad"),
        ("x_acb", "body.aero_center[0]", "m"),
        ("z_acb", "body.aero_center[1]", "m"),
    ]
    params = [{"symbol": s, "path": p, "unit": u, "config_unit": u, "description": ""}
              for s, p, u in head]
    per_boom = [
        ("m", "mass", "kg"), ("J", "inertia", "kg m^2"), ("L", "length", "m"),
        ("S", "area", "m^2"), ("k", "stiffness", "N m/rad"),
        ("b", "damping", "N m s/rad"), ("x_b", "hinge[0]", "m"), ("z_b", "hinge[1]", "m"),
        ("epsilon", "rebound", "1"), ("xi", "specular_fraction", "1"),
    ]
    for i in range(n):
        for s, p, u in per_boom:
            params.append({"symbol": f"{s}_{i + 1}", "path": f"booms[{i}].{p}", "unit": u,
                           "config_unit": u, "description": ""})
        params.append({"symbol": f"theta_o{i + 1}", "path": f"booms[{i}].neutral_angle",
                       "unit": "rad", "config_unit": "deg", "description": ""})
    assert len(params) == 12 + 11 * n
    return params


# =========================================================================== shipped


def test_shipped_configs_listed():
    shipped = shipped_configs()
    assert {"paper_2boom", "paper_4boom"} <= set(shipped)
    for name, path in shipped.items():
        assert path.is_file() and path.name == f"{name}.toml"


@pytest.mark.parametrize("name", ["paper_2boom", "paper_4boom"])
def test_shipped_configs_match_nominal(name):
    cfg = load_config(name)
    n = 2 if name == "paper_2boom" else 4
    angles = [135.0, -135.0, 45.0, -45.0][:n]
    assert cfg.n_booms == n
    assert cfg.batch_shape == ()
    assert cfg.source == str(shipped_configs()[name])
    assert dict(cfg.atmosphere) == NOMINAL["atmosphere"]
    body = dict(cfg.body)
    assert body.pop("aero_center") == (0.0, 0.0)
    assert body == {k: v for k, v in NOMINAL["body"].items() if k != "aero_center"}
    for boom, angle in zip(cfg.booms, angles):
        assert set(boom) == set(BOOM_KEYS)
        assert boom["neutral_angle"] == angle
        assert boom["inertia"] == 8.333333333333334
        assert boom["hinge"] == (-2.5, 0.0)
        for key in ("mass", "length", "area", "stiffness", "damping", "rebound",
                    "specular_fraction"):
            assert boom[key] == NOMINAL["boom_defaults"][key]
    assert dict(cfg.gas_surface) == {"model": "paper"}


def test_shipped_file_layout_is_the_spec_layout():
    # the file itself (not only the resolved config) uses boom_defaults + bare booms
    for name in ("paper_2boom", "paper_4boom"):
        text = shipped_configs()[name].read_text()
        data = tomllib.loads(text)
        assert list(data) == ["atmosphere", "body", "boom_defaults", "booms", "gas_surface"]
        assert all(list(b) == ["neutral_angle"] for b in data["booms"])
        assert "# rho, kg/m^3" in text and "# theta_on, degrees from hub +x toward +z" in text
        assert "# a key that the chosen model does not use is an error" in text


@pytest.mark.parametrize("name", ["paper_2boom", "paper_2boom.toml", "paper_4boom.toml",
                                  Path("paper_4boom")])
def test_load_by_bare_name(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no such file in the working directory
    cfg = load_config(name)
    assert cfg.n_booms == (2 if "2boom" in str(name) else 4)


def test_local_file_wins_over_shipped_name(tmp_path, monkeypatch):
    text = shipped_configs()["paper_2boom"].read_text().replace("area = 3.0", "area = 7.0")
    (tmp_path / "paper_2boom.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert load_config("paper_2boom.toml").value("body.area") == 7.0
    assert load_config("paper_2boom").value("body.area") == 3.0  # no file "paper_2boom"


def test_default_config_is_paper_2boom():
    assert default_config() == load_config("paper_2boom")
    assert default_config().n_booms == 2


def test_missing_file_lists_shipped_names(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError) as info:
        load_config(missing)
    err = info.value
    assert isinstance(err, FileNotFoundError)
    assert isinstance(err, ConfigFileNotFoundError)
    assert err.key is None
    assert "nope.toml" in str(err)
    assert "paper_2boom" in str(err) and "paper_4boom" in str(err)
    # a path with a directory part never falls back to a shipped file
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "paper_2boom.toml")


def test_toml_syntax_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[atmosphere]\ndensity = = 1\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert "broken.toml" in msg and "invalid TOML" in msg
    try:
        tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        assert str(exc) in msg
    assert info.value.key is None


def test_load_from_toml_file(tmp_path):
    text = shipped_configs()["paper_2boom"].read_text().replace(
        "[[booms]]\nneutral_angle = -135.0\n",
        "[[booms]]\nneutral_angle = -135.0\nstiffness = 3\narea = 0.3\n")
    path = tmp_path / "custom.toml"
    path.write_text(text)
    cfg = load_config(str(path))
    assert cfg.source == str(path)
    assert cfg.booms[0]["stiffness"] == 4.0 and cfg.booms[1]["stiffness"] == 3.0
    assert isinstance(cfg.booms[1]["stiffness"], float)  # integer -> float
    assert cfg.booms[1]["area"] == 0.3 and cfg.booms[0]["area"] == 0.2


# =========================================================================== positive


def test_mapping_source_and_overrides_per_boom():
    data = raw()
    data["booms"][1].update({"area": 0.3, "hinge": [-1.0, 0.5], "rebound": 1})
    cfg = load_config(data)
    assert cfg.source is None
    assert cfg.booms[0]["area"] == 0.2 and cfg.booms[1]["area"] == 0.3
    assert cfg.booms[0]["hinge"] == (-2.5, 0.0) and cfg.booms[1]["hinge"] == (-1.0, 0.5)
    assert cfg.booms[1]["rebound"] == 1.0 and type(cfg.booms[1]["rebound"]) is float
    # the input mapping is not modified, and the config does not alias it
    assert data["booms"][0] == {"neutral_angle": 135.0}


def test_boom_defaults_optional():
    data = raw()
    defaults = data.pop("boom_defaults")
    data["booms"] = [dict(defaults, neutral_angle=135.0), dict(defaults, neutral_angle=-135.0)]
    assert load_config(data) == default_config()


def test_gas_surface_optional_defaults_to_paper():
    data = raw()
    del data["gas_surface"]
    cfg = load_config(data)
    assert dict(cfg.gas_surface) == {"model": "paper"}
    assert cfg == default_config()


def test_gas_surface_models_accepted():
    data = raw()
    data["gas_surface"] = {"model": "sentman", "energy_accommodation": 1,
                           "wall_temperature_ratio": 0.3}
    cfg = load_config(data)
    assert dict(cfg.gas_surface) == {"model": "sentman", "energy_accommodation": 1.0,
                                     "wall_temperature_ratio": 0.3}
    assert cfg.value("gas_surface.energy_accommodation") == 1.0
    data["gas_surface"] = {"model": "schaaf_chambre", "normal_accommodation": 0.0,
                           "tangential_accommodation": 0.9, "wall_temperature_ratio": 2.0}
    assert load_config(data).gas_surface["model"] == "schaaf_chambre"


def test_boundary_values_accepted():
    data = raw()
    data["atmosphere"]["density"] = 0.0  # free space
    data["atmosphere"]["thermal_speed"] = 0
    data["boom_defaults"].update(stiffness=0.0, damping=0.0, rebound=0.0,
                                 specular_fraction=1.0)
    data["body"].update(cd0=-1.0, cl_alpha=-3.0, aero_center=[1, -1])
    cfg = load_config(data)
    assert cfg.value("atmosphere.density") == 0.0
    assert cfg.value("body.aero_center[0]") == 1.0
    assert cfg.booms[1]["specular_fraction"] == 1.0


def test_numpy_scalars_accepted():
    data = raw()
    data["body"]["mass"] = np.float32(500.0)
    data["body"]["area"] = np.int64(3)
    data["booms"][0]["neutral_angle"] = np.array(135.0)  # 0-d array -> float
    cfg = load_config(data)
    assert cfg.value("body.mass") == 500.0 and type(cfg.value("body.mass")) is float
    assert cfg.value("booms[0].neutral_angle") == 135.0
    assert cfg.batch_shape == ()


def test_config_is_immutable():
    cfg = default_config()
    with pytest.raises(AttributeError):
        cfg.atmosphere = {}
    with pytest.raises(TypeError):
        cfg.atmosphere["density"] = 1.0
    with pytest.raises(TypeError):
        cfg.booms[0]["mass"] = 2.0
    arr_cfg = cfg.with_values({"body.area": np.array([1.0, 2.0])})
    with pytest.raises(ValueError):
        arr_cfg.body["area"][0] = 5.0


def test_direct_construction_validates():
    cfg = default_config()
    again = Config(cfg.atmosphere, cfg.body, cfg.booms, cfg.gas_surface, source="x")
    assert again == cfg and again.source == "x"
    bad = dict(cfg.booms[1], damping=-2.0)
    with pytest.raises(ConfigError) as info:
        Config(cfg.atmosphere, cfg.body, (cfg.booms[0], bad))
    assert info.value.key == "booms[1].damping"


def test_error_pickles_with_key():
    err = ConfigError("body.mass: must be > 0, got 0.0", "body.mass")
    back = pickle.loads(pickle.dumps(err))
    assert back.key == "body.mass" and str(back) == str(err)


# =========================================================================== arrays


def test_arrays_broadcast_to_batch_shape():
    data = raw()
    data["body"]["area"] = np.linspace(1.0, 5.0, 3)[:, None]
    data["booms"][1]["stiffness"] = np.arange(4.0)
    data["body"]["aero_center"] = [np.zeros(4), 0.0]
    cfg = load_config(data)
    assert cfg.batch_shape == (3, 4)
    assert isinstance(cfg.value("body.area"), np.ndarray)
    assert cfg.value("booms[0].stiffness") == 4.0


def test_integer_arrays_become_float():
    data = raw()
    data["booms"][0]["stiffness"] = np.array([1, 2, 3])
    value = load_config(data).value("booms[0].stiffness")
    assert value.dtype == np.float64
    np.testing.assert_array_equal(value, [1.0, 2.0, 3.0])


def test_vector_as_array_along_first_axis():
    data = raw()
    data["booms"][0]["hinge"] = np.array([[-2.5, -2.0], [0.0, 0.1]])  # (2, P)
    cfg = load_config(data)
    np.testing.assert_array_equal(cfg.value("booms[0].hinge[0]"), [-2.5, -2.0])
    assert cfg.batch_shape == (2,)


def test_array_validation_elementwise_reports_first_offender():
    data = raw()
    data["booms"][1]["stiffness"] = np.array([[1.0, 2.0], [-3.0, -4.0]])
    err = reject(data, "booms[1].stiffness", boom_label(1), "must be >= 0", "got -3.0",
                 "(1, 0)")
    data = raw()
    data["atmosphere"]["density"] = np.array([1e-9, np.nan, np.inf])
    reject(data, "atmosphere.density", "must be finite", "got nan", "(1,)")
    data = raw()
    data["boom_defaults"]["rebound"] = np.array([0.0, 0.5, 1.5])
    reject(data, "boom_defaults.rebound", "must be in [0, 1]", "got 1.5")
    assert err is not None


def test_array_type_errors():
    data = raw()
    data["body"]["mass"] = np.array([True, False])
    reject(data, "body.mass", "boolean")
    data = raw()
    data["body"]["mass"] = np.array(["a", "b"])
    reject(data, "body.mass", "number")
    data = raw()
    data["body"]["mass"] = np.array([1 + 1j])
    reject(data, "body.mass", "number")


def test_non_broadcastable_arrays_rejected():
    data = raw()
    data["body"]["area"] = np.ones(3)
    data["booms"][1]["area"] = np.ones(4)
    reject(data, "booms[1].area", boom_label(1), "broadcast", "(4,)", "(3,)")


# =========================================================================== rejection


POSITIVE_KEYS = [("atmosphere", "speed"), ("body", "mass"), ("body", "inertia"),
                 ("body", "area")]
NONNEGATIVE_KEYS = [("atmosphere", "density"), ("atmosphere", "thermal_speed")]
BOOM_POSITIVE = ["mass", "inertia", "length", "area"]
BOOM_NONNEGATIVE = ["stiffness", "damping"]
BOOM_UNIT = ["rebound", "specular_fraction"]


@pytest.mark.parametrize("table,key", POSITIVE_KEYS)
@pytest.mark.parametrize("bad", [0.0, -1.0, 0])
def test_positive_table_keys(table, key, bad):
    data = raw()
    data[table][key] = bad
    reject(data, f"{table}.{key}", "must be > 0", f"got {float(bad)!r}")


@pytest.mark.parametrize("table,key", NONNEGATIVE_KEYS)
def test_nonnegative_table_keys(table, key):
    data = raw()
    data[table][key] = -1e-12
    reject(data, f"{table}.{key}", "must be >= 0", "got -1e-12")


@pytest.mark.parametrize("key", BOOM_POSITIVE)
@pytest.mark.parametrize("bad", [0.0, -2.0])
def test_boom_positive_keys(key, bad):
    # in the boom's own table
    data = raw()
    data["booms"][1][key] = bad
    err = reject(data, f"booms[1].{key}", boom_label(1), "must be > 0", f"got {bad!r}")
    assert str(err) == f"booms[1].{key} (boom 2): must be > 0, got {bad!r}"
    # in boom_defaults
    data = raw()
    data["boom_defaults"][key] = bad
    reject(data, f"boom_defaults.{key}", "must be > 0", f"got {bad!r}")


@pytest.mark.parametrize("key", BOOM_NONNEGATIVE)
def test_boom_nonnegative_keys(key):
    data = raw()
    data["booms"][1][key] = -1.0
    err = reject(data, f"booms[1].{key}", boom_label(1))
    assert str(err) == f"booms[1].{key} (boom 2): must be >= 0, got -1.0"
    data = raw()
    data["boom_defaults"][key] = -1
    reject(data, f"boom_defaults.{key}", "must be >= 0", "got -1.0")


@pytest.mark.parametrize("key", BOOM_UNIT)
@pytest.mark.parametrize("bad", [-0.1, 1.1])
def test_boom_unit_interval_keys(key, bad):
    data = raw()
    data["booms"][0][key] = bad
    reject(data, f"booms[0].{key}", boom_label(0), "must be in [0, 1]", f"got {bad!r}")
    data = raw()
    data["boom_defaults"][key] = bad
    reject(data, f"boom_defaults.{key}", "must be in [0, 1]", f"got {bad!r}")


def test_bad_boom_default_rejected_even_if_overridden():
    data = raw()
    data["boom_defaults"]["stiffness"] = -1.0
    for boom in data["booms"]:
        boom["stiffness"] = 4.0
    reject(data, "boom_defaults.stiffness", "must be >= 0")


def test_boom_override_fixes_nothing_else():
    # a valid override on one boom does not hide an invalid override on another
    data = raw()
    data["booms"][0]["area"] = 0.5
    data["booms"][1]["area"] = -0.5
    reject(data, "booms[1].area", boom_label(1))


NONFINITE_CASES = [
    (("atmosphere", "density"), "atmosphere.density", None),
    (("body", "cd0"), "body.cd0", None),
    (("body", "cl_alpha"), "body.cl_alpha", None),
    (("boom_defaults", "length"), "boom_defaults.length", None),
    (("booms", 1, "neutral_angle"), "booms[1].neutral_angle", 1),
    (("booms", 0, "damping"), "booms[0].damping", 0),
]


def _set(data, where, value):
    target = data
    for step in where[:-1]:
        target = target[step]
    target[where[-1]] = value


@pytest.mark.parametrize("where,key,boom", NONFINITE_CASES)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(where, key, boom, bad):
    data = raw()
    _set(data, where, bad)
    fragments = ["must be finite", f"got {bad!r}"]
    if boom is not None:
        fragments.append(boom_label(boom))
    reject(data, key, *fragments)


@pytest.mark.parametrize("vector,key,boom", [
    (("body", "aero_center"), "body.aero_center", None),
    (("boom_defaults", "hinge"), "boom_defaults.hinge", None),
    (("booms", 1, "hinge"), "booms[1].hinge", 1),
])
def test_vector_entry_non_finite_and_type(vector, key, boom):
    for bad, what in [(math.nan, "must be finite"), (True, "boolean"), ("1", "number")]:
        data = raw()
        _set(data, vector, [0.0, bad])
        err = reject(data, f"{key}[1]", what)
        if boom is not None:
            assert boom_label(boom) in str(err)


@pytest.mark.parametrize("where,key,boom", [
    (("atmosphere", "speed"), "atmosphere.speed", None),
    (("body", "mass"), "body.mass", None),
    (("boom_defaults", "damping"), "boom_defaults.damping", None),
    (("booms", 0, "damping"), "booms[0].damping", 0),
    (("booms", 1, "neutral_angle"), "booms[1].neutral_angle", 1),
])
@pytest.mark.parametrize("bad,fragment", [
    (True, "(not a boolean)"), (False, "(not a boolean)"), (np.bool_(True), "(not a boolean)"),
    ("1.0", "must be a number"), (None, "must be a number"),
    ([1.0], "not a list"), ((1.0, 2.0), "not a list"), ({"a": 1}, "must be a number"),
    (1 + 2j, "must be a number"),
])
def test_wrong_types_rejected(where, key, boom, bad, fragment):
    data = raw()
    _set(data, where, bad)
    err = reject(data, key, fragment, "got")
    if boom is not None:
        assert boom_label(boom) in str(err)


@pytest.mark.parametrize("where,key,boom", [
    (("body", "aero_center"), "body.aero_center", None),
    (("boom_defaults", "hinge"), "boom_defaults.hinge", None),
    (("booms", 1, "hinge"), "booms[1].hinge", 1),
])
@pytest.mark.parametrize("bad,fragment", [
    ([0.0], "exactly 2"), ([0.0, 1.0, 2.0], "exactly 2"), ([], "exactly 2"),
    (0.0, "exactly 2"), ("ab", "exactly 2"), (np.zeros(3), "exactly 2"),
])
def test_wrong_vector_rejected(where, key, boom, bad, fragment):
    data = raw()
    _set(data, where, bad)
    err = reject(data, key, fragment)
    if boom is not None:
        assert boom_label(boom) in str(err)


@pytest.mark.parametrize("table", ["atmosphere", "body", "boom_defaults"])
def test_unknown_key_in_table(table):
    data = raw()
    data[table]["colour"] = 1.0
    reject(data, f"{table}.colour", "unknown key")


def test_unknown_key_in_boom_table():
    data = raw()
    data["booms"][1]["stifness"] = 4.0  # typo
    reject(data, "booms[1].stifness", boom_label(1), "unknown key", "stiffness")


def test_unknown_top_level_table():
    data = raw()
    data["atmosphre"] = {"density": 0.0}
    reject(data, "atmosphre", "unknown top-level table")


def test_unknown_top_level_table_in_toml(tmp_path):
    path = tmp_path / "extra.toml"
    path.write_text(shipped_configs()["paper_2boom"].read_text() + "\n[wheel]\ninertia = 1.0\n")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.key == "wheel" and "unknown top-level table" in str(info.value)


def test_neutral_angle_not_allowed_in_boom_defaults():
    data = raw()
    data["boom_defaults"]["neutral_angle"] = 90.0
    reject(data, "boom_defaults.neutral_angle", "not allowed")


@pytest.mark.parametrize("table,key", [("atmosphere", "speed"), ("atmosphere", "density"),
                                       ("body", "cl0"), ("body", "aero_center")])
def test_missing_key_in_table(table, key):
    data = raw()
    del data[table][key]
    reject(data, f"{table}.{key}", "missing")


@pytest.mark.parametrize("table", ["atmosphere", "body"])
def test_missing_table(table):
    data = raw()
    del data[table]
    reject(data, table, "missing")


@pytest.mark.parametrize("key", [k for k in BOOM_KEYS if k != "neutral_angle"])
def test_boom_key_missing_from_defaults_and_boom(key):
    data = raw()
    del data["boom_defaults"][key]
    data["booms"][0][key] = NOMINAL["boom_defaults"][key]  # boom 1 has it, boom 2 not
    reject(data, f"booms[1].{key}", boom_label(1), "missing", "boom_defaults")


def test_neutral_angle_required_in_each_boom():
    data = raw()
    del data["booms"][1]["neutral_angle"]
    data["booms"][1]["area"] = 0.3
    reject(data, "booms[1].neutral_angle", boom_label(1), "missing")


def test_zero_booms():
    data = raw()
    data["booms"] = []
    reject(data, "booms", "at least one", "got 0")
    data = raw()
    del data["booms"]
    reject(data, "booms", "at least one")


def test_zero_booms_in_toml(tmp_path):
    text = shipped_configs()["paper_2boom"].read_text()
    text = text.replace("[[booms]]\nneutral_angle = 135.0     "
                        "# theta_on, degrees from hub +x toward +z\n", "")
    text = text.replace("[[booms]]\nneutral_angle = -135.0\n", "")
    path = tmp_path / "none.toml"
    path.write_text(text)
    assert "[[booms]]" not in text
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.key == "booms"


def test_booms_must_be_array_of_tables():
    data = raw()
    data["booms"] = {"neutral_angle": 135.0}  # [booms] instead of [[booms]]
    reject(data, "booms", "array of tables")
    data = raw()
    data["booms"][1] = 3.0
    reject(data, "booms[1]", boom_label(1), "must be a table")


def test_table_must_be_table():
    data = raw()
    data["body"] = 3.0
    reject(data, "body", "must be a table")


def test_list_for_scalar_in_toml(tmp_path):
    text = shipped_configs()["paper_2boom"].read_text().replace(
        "mass = 500.0 ", "mass = [500.0, 600.0] ")
    path = tmp_path / "list.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.key == "body.mass"
    assert "not a list" in str(info.value)


def test_bool_and_string_in_toml(tmp_path):
    base = shipped_configs()["paper_2boom"].read_text()
    for old, new, key in [
        ("[[booms]]\nneutral_angle = -135.0\n",
         "[[booms]]\nneutral_angle = -135.0\nstiffness = true\n", "booms[1].stiffness"),
        ("speed = 8300.0", 'speed = "8300"', "atmosphere.speed"),
        ("damping = 1.0 ", "damping = nan ", "boom_defaults.damping"),
        ("area = 3.0 ", "area = inf ", "body.area"),
    ]:
        path = tmp_path / "t.toml"
        path.write_text(base.replace(old, new))
        with pytest.raises(ConfigError) as info:
            load_config(path)
        assert info.value.key == key, str(info.value)
        assert str(info.value).startswith(key)
    path.write_text(base.replace("[[booms]]\nneutral_angle = -135.0\n",
                                 "[[booms]]\nneutral_angle = -135.0\nstiffness = true\n"))
    with pytest.raises(ConfigError, match=r"\(boom 2\)"):
        load_config(path)


# --------------------------------------------------------------------------- gas surface


def gas(table):
    data = raw()
    data["gas_surface"] = table
    return data


def test_gas_surface_unknown_model():
    reject(gas({"model": "cercignani"}), "gas_surface.model", "must be one of", "sentman",
           "'cercignani'")


def test_gas_surface_model_not_string():
    reject(gas({"model": 1}), "gas_surface.model", "must be one of")


def test_gas_surface_model_missing_when_table_present():
    reject(gas({"energy_accommodation": 0.5}), "gas_surface.model", "missing")


def test_gas_surface_paper_takes_no_parameters():
    reject(gas({"model": "paper", "energy_accommodation": 0.5}),
           "gas_surface.energy_accommodation", "not used", "'paper'")


def test_gas_surface_key_of_other_model():
    reject(gas({"model": "sentman", "energy_accommodation": 0.5,
                "wall_temperature_ratio": 1.0, "normal_accommodation": 0.5}),
           "gas_surface.normal_accommodation", "not used", "'sentman'")
    reject(gas({"model": "schaaf_chambre", "normal_accommodation": 0.5,
                "tangential_accommodation": 0.5, "wall_temperature_ratio": 1.0,
                "energy_accommodation": 0.5}),
           "gas_surface.energy_accommodation", "not used", "'schaaf_chambre'")


def test_gas_surface_unknown_key():
    reject(gas({"model": "sentman", "energy_accommodation": 0.5,
                "wall_temperature_ratio": 1.0, "temperature": 300.0}),
           "gas_surface.temperature", "not used")


@pytest.mark.parametrize("table,key", [
    ({"model": "sentman", "energy_accommodation": 0.5}, "wall_temperature_ratio"),
    ({"model": "sentman", "wall_temperature_ratio": 0.5}, "energy_accommodation"),
    ({"model": "schaaf_chambre", "normal_accommodation": 0.5,
      "wall_temperature_ratio": 1.0}, "tangential_accommodation"),
    ({"model": "schaaf_chambre", "tangential_accommodation": 0.5,
      "wall_temperature_ratio": 1.0}, "normal_accommodation"),
    ({"model": "schaaf_chambre", "normal_accommodation": 0.5,
      "tangential_accommodation": 0.5}, "wall_temperature_ratio"),
])
def test_gas_surface_missing_parameter(table, key):
    reject(gas(table), f"gas_surface.{key}", "missing")


SENTMAN = {"model": "sentman", "energy_accommodation": 0.9, "wall_temperature_ratio": 0.5}
SCHAAF = {"model": "schaaf_chambre", "normal_accommodation": 0.9,
          "tangential_accommodation": 0.9, "wall_temperature_ratio": 0.5}


@pytest.mark.parametrize("base,key,bad,what", [
    (SENTMAN, "energy_accommodation", 1.01, "must be in [0, 1]"),
    (SENTMAN, "energy_accommodation", -0.01, "must be in [0, 1]"),
    (SENTMAN, "wall_temperature_ratio", 0.0, "must be > 0"),
    (SENTMAN, "wall_temperature_ratio", math.nan, "must be finite"),
    (SENTMAN, "energy_accommodation", True, "boolean"),
    (SCHAAF, "normal_accommodation", 2.0, "must be in [0, 1]"),
    (SCHAAF, "tangential_accommodation", -1.0, "must be in [0, 1]"),
    (SCHAAF, "wall_temperature_ratio", -1.0, "must be > 0"),
    (SCHAAF, "normal_accommodation", "0.5", "number"),
])
def test_gas_surface_bad_values(base, key, bad, what):
    reject(gas(dict(base, **{key: bad})), f"gas_surface.{key}", what)


def test_gas_surface_must_be_table():
    reject(gas("paper"), "gas_surface", "must be a table")


# =========================================================================== value()


def test_value_paths():
    cfg = load_config("paper_4boom")
    assert cfg.value("atmosphere.density") == 6.7e-9
    assert cfg.value("body.aero_center[0]") == 0.0
    assert cfg.value("body.aero_center") == (0.0, 0.0)
    assert cfg.value("booms[1].hinge[1]") == 0.0
    assert cfg.value("booms[2].neutral_angle") == 45.0
    assert cfg.value("booms[3].neutral_angle") == -45.0
    assert cfg.value("gas_surface.model") == "paper"


@pytest.mark.parametrize("path", [
    "boom_defaults.mass", "pair.neutral_angle", "booms[2].mass", "body.colour",
    "body.mass[0]", "body.aero_center[2]", "wheel.inertia", "booms.mass", "booms[-1].mass",
    "", "atmosphere", "gas_surface.energy_accommodation",
])
def test_value_bad_paths(path):
    with pytest.raises(ConfigError) as info:
        default_config().value(path)
    assert info.value.key == path


# =========================================================================== packing


def test_parameter_array_small_hand_written_list():
    params = [
        {"path": "booms[1].neutral_angle", "unit": "rad", "config_unit": "deg"},
        {"path": "body.area", "unit": "m^2", "config_unit": "m^2"},
        {"path": "booms[0].hinge[0]", "unit": "m"},  # config_unit defaults to unit
        {"path": "booms[0].neutral_angle", "unit": "deg", "config_unit": "deg"},
    ]
    p = default_config().parameter_array(params)
    assert p.shape == (4,) and p.dtype == np.float64
    np.testing.assert_allclose(p, [-0.75 * np.pi, 3.0, -2.5, 135.0])


def test_parameter_array_contract_layout():
    for name, n in (("paper_2boom", 2), ("paper_4boom", 4)):
        cfg = load_config(name)
        params = contract_parameters(n)
        p = cfg.parameter_array(params)
        assert p.shape == (12 + 11 * n,)
        np.testing.assert_array_equal(
            p[:12], [6.7e-9, 8300.0, 640.0, 500.0, 11080.0, 3.0, 2.0, 0.0, 0.0, 0.0,
                     0.0, 0.0])
        angles = [135.0, -135.0, 45.0, -45.0]
        for i in range(n):
            block = p[12 + 11 * i: 12 + 11 * (i + 1)]
            np.testing.assert_allclose(
                block, [1.0, 8.333333333333334, 10.0, 0.2, 4.0, 1.0, -2.5, 0.0, 0.5, 0.2,
                        np.deg2rad(angles[i])])


def test_parameter_array_per_boom_values_land_in_their_slots():
    data = raw()
    data["booms"][1].update(stiffness=2.5, hinge=[-1.0, 0.25], specular_fraction=0.7)
    p = load_config(data).parameter_array(contract_parameters(2))
    off = 12 + 11
    assert p[off + 4] == 2.5 and p[12 + 4] == 4.0
    assert p[off + 6] == -1.0 and p[off + 7] == 0.25
    assert p[off + 9] == 0.7
    assert p[off + 10] == pytest.approx(-0.75 * np.pi)


def test_parameter_array_batched():
    areas = np.array([1.0, 2.0, 3.0])[:, None]
    angles = np.array([45.0, 90.0, 135.0, 180.0])
    cfg = default_config().with_values({"body.area": areas, "pair.neutral_angle": angles})
    params = contract_parameters(2)
    p = cfg.parameter_array(params)
    assert p.shape == (3, 4, 34)
    np.testing.assert_array_equal(p[..., 5], np.broadcast_to(areas, (3, 4)))
    np.testing.assert_allclose(p[..., 12 + 10], np.broadcast_to(np.deg2rad(angles), (3, 4)))
    np.testing.assert_allclose(p[..., 23 + 10], np.broadcast_to(-np.deg2rad(angles), (3, 4)))
    np.testing.assert_array_equal(p[..., 0], np.full((3, 4), 6.7e-9))
    # the runtime's convention: p_array.T rows are parameters
    flat = p.reshape(-1, 34)
    assert flat.T.shape == (34, 12)


def test_parameter_array_errors():
    cfg = default_config()
    with pytest.raises(ConfigError) as info:
        cfg.parameter_array([{"path": "body.colour", "unit": "1"}])
    assert info.value.key == "body.colour"
    with pytest.raises(ConfigError) as info:
        cfg.parameter_array([{"path": "body.mass", "unit": "g", "config_unit": "kg"}])
    assert info.value.key == "body.mass"
    with pytest.raises(ConfigError):
        cfg.parameter_array([{"path": "body.aero_center", "unit": "m"}])
    assert cfg.parameter_array([]).shape == (0,)


# =========================================================================== with_values


def test_with_values_returns_new_validated_config():
    cfg = default_config()
    new = cfg.with_values({"atmosphere.density": 0, "body.aero_center[0]": 0.35,
                           "booms[1].stiffness": 3.7, "booms[1].hinge[1]": 0.1})
    assert new is not cfg and new.source == cfg.source
    assert cfg.value("atmosphere.density") == 6.7e-9  # unchanged
    assert new.value("atmosphere.density") == 0.0
    assert new.value("body.aero_center") == (0.35, 0.0)
    assert new.booms[1]["stiffness"] == 3.7 and new.booms[0]["stiffness"] == 4.0
    assert new.booms[1]["hinge"] == (-2.5, 0.1) and new.booms[0]["hinge"] == (-2.5, 0.0)


def test_with_values_boom_defaults():
    cfg = load_config("paper_4boom").with_values({"boom_defaults.hinge[0]": -1.1,
                                                  "boom_defaults.area": 0.3})
    assert all(b["hinge"] == (-1.1, 0.0) for b in cfg.booms)
    assert all(b["area"] == 0.3 for b in cfg.booms)
    arr = np.linspace(-3, 0, 5)
    cfg = load_config("paper_4boom").with_values({"boom_defaults.hinge[0]": arr})
    for b in cfg.booms:
        np.testing.assert_array_equal(b["hinge"][0], arr)
    assert cfg.batch_shape == (5,)
    cfg = default_config().with_values({"boom_defaults.hinge": [-1.0, 0.5]})
    assert all(b["hinge"] == (-1.0, 0.5) for b in cfg.booms)


def test_with_values_specific_beats_broad_regardless_of_order():
    cfg = default_config().with_values({"booms[1].stiffness": 2.0,
                                        "boom_defaults.stiffness": 6.0})
    assert [b["stiffness"] for b in cfg.booms] == [6.0, 2.0]


def test_with_values_pair_neutral_angle():
    cfg = load_config("paper_4boom").with_values({"pair.neutral_angle": 100.0})
    assert [b["neutral_angle"] for b in cfg.booms] == [100.0, -100.0, 100.0, -100.0]
    angles = np.array([30.0, 150.0])
    cfg = default_config().with_values({"pair.neutral_angle": angles})
    np.testing.assert_array_equal(cfg.booms[0]["neutral_angle"], angles)
    np.testing.assert_array_equal(cfg.booms[1]["neutral_angle"], -angles)


def test_with_values_pair_needs_even_booms():
    data = raw()
    data["booms"].append({"neutral_angle": 0.0})
    cfg = load_config(data)
    assert cfg.n_booms == 3
    with pytest.raises(ConfigError) as info:
        cfg.with_values({"pair.neutral_angle": 120.0})
    assert info.value.key == "pair.neutral_angle" and "even" in str(info.value)


@pytest.mark.parametrize("values,key,fragment", [
    ({"booms[1].stiffness": -1.0}, "booms[1].stiffness", "(boom 2): must be >= 0"),
    ({"body.mass": np.array([1.0, 0.0])}, "body.mass", "must be > 0"),
    ({"booms[5].mass": 1.0}, "booms[5].mass", "out of range"),
    ({"body.colour": 1.0}, "body.colour", "unknown key"),
    ({"boom_defaults.colour": 1.0}, "boom_defaults.colour", "unknown key"),
    ({"boom_defaults.stiffness": -1.0}, "boom_defaults.stiffness", "must be >= 0"),
    ({"boom_defaults.hinge[0]": math.nan}, "boom_defaults.hinge[0]", "must be finite"),
    ({"boom_defaults.neutral_angle": 90.0}, "boom_defaults.neutral_angle", "per boom"),
    ({"pair.neutral_angle": "90"}, "pair.neutral_angle", "number"),
    ({"pair.neutral_angle": math.inf}, "pair.neutral_angle", "must be finite"),
    ({"pair.area": 1.0}, "pair.area", "pair"),
    ({"body.mass[0]": 1.0}, "body.mass[0]", "not a vector"),
    ({"booms[0].hinge[2]": 1.0}, "booms[0].hinge[2]", "out of range"),
    ({"body.aero_center[1]": True}, "body.aero_center[1]", "boolean"),
    ({"atmosphere.speed": [1.0, 2.0]}, "atmosphere.speed", "not a list"),
    ({"nonsense": 1.0}, "nonsense", "unrecognized"),
    ({"gas_surface.energy_accommodation": 0.5}, "gas_surface.energy_accommodation",
     "not used"),
    ({"gas_surface.model": "sentman"}, "gas_surface.energy_accommodation", "missing"),
    ({"body.area": np.ones(3), "booms[0].area": np.ones(2)}, "booms[0].area",
     "broadcast"),
])
def test_with_values_rejections(values, key, fragment):
    cfg = default_config()
    with pytest.raises(ConfigError) as info:
        cfg.with_values(values)
    assert info.value.key == key, str(info.value)
    assert fragment in str(info.value)
    assert str(info.value).startswith(key)


def test_with_values_switch_gas_surface_model():
    cfg = default_config().with_values({"gas_surface.model": "sentman",
                                        "gas_surface.energy_accommodation": 1.0,
                                        "gas_surface.wall_temperature_ratio": 0.1})
    assert dict(cfg.gas_surface) == {"model": "sentman", "energy_accommodation": 1.0,
                                     "wall_temperature_ratio": 0.1}


# =========================================================================== to_dict


def test_to_dict_layout():
    d = load_config("paper_4boom").to_dict()
    assert list(d) == ["atmosphere", "body", "booms", "gas_surface"]
    assert "boom_defaults" not in d
    assert len(d["booms"]) == 4 and all(set(b) == set(BOOM_KEYS) for b in d["booms"])
    assert d["body"]["aero_center"] == [0.0, 0.0]
    assert d["booms"][2]["hinge"] == [-2.5, 0.0]
    assert d["gas_surface"] == {"model": "paper"}


def test_to_dict_round_trip():
    cfg = load_config("paper_4boom").with_values({
        "booms[2].area": 0.3, "body.area": np.array([1.0, 2.0]),
        "booms[0].hinge[1]": np.array([[0.1], [0.2]])})
    d = cfg.to_dict()
    assert isinstance(d["body"]["area"], np.ndarray)
    again = load_config(d)
    assert again == cfg
    assert again.batch_shape == cfg.batch_shape == (2, 2)
    np.testing.assert_array_equal(again.parameter_array(contract_parameters(4)),
                                  cfg.parameter_array(contract_parameters(4)))
    # to_dict gives copies: mutating it does not touch the config
    d["body"]["area"][0] = 99.0
    d["booms"][0]["mass"] = 99.0
    assert cfg.value("body.area")[0] == 1.0 and cfg.booms[0]["mass"] == 1.0


def test_to_dict_round_trip_gas_surface():
    cfg = load_config(gas(dict(SCHAAF)))
    assert load_config(cfg.to_dict()) == cfg


def test_equality():
    a = default_config()
    assert a == load_config(a.to_dict())
    assert a != a.with_values({"booms[1].stiffness": 3.0})
    assert a != load_config("paper_4boom")
    assert a != a.with_values({"body.area": np.array([3.0])})  # shape differs
    with pytest.raises(TypeError):
        hash(a)


# =========================================================================== docs


def test_docstring_examples():
    result = doctest.testmod(config_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_public_api_documented():
    for obj in (ConfigError, Config, load_config, default_config, shipped_configs,
                Config.value, Config.parameter_array, Config.with_values, Config.to_dict,
                Config.n_booms, Config.batch_shape):
        doc = obj.__doc__ or ""
        assert "Examples" in doc, obj
