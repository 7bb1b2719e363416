"""Tests for the spatial model's configuration (``[model] kind = "spatial"``, docs/theory/spatial.md)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from flexaero_sym.config.configuration import ConfigError, default_config, load_config

SPATIAL = {
    "model": {"kind": "spatial"},
    "atmosphere": {"density": 6.7e-9, "speed": 8300.0, "thermal_speed": 640.0},
    "body": {"mass": 500.0, "inertia": 11080.0, "area": 3.0, "cd0": 2.0, "cl0": 0.0,
             "cd_alpha": 0.0, "cl_alpha": 0.0, "aero_center": [0.0, 0.0, 0.0]},
    "boom_defaults": {"mass": 1.0, "inertia": 8.333333333333334, "length": 10.0,
                      "area": 0.2, "stiffness": 4.0, "damping": 1.0, "hinge": [-2.5, 0.0, 0.0],
                      "rebound": 0.5, "specular_fraction": 0.2},
    "booms": [{"neutral_angle": 135.0}, {"neutral_angle": -135.0}],
}


def raw():
    return copy.deepcopy(SPATIAL)


def test_kind_defaults_to_planar_and_planar_dict_is_unchanged():
    cfg = default_config()
    assert cfg.kind == "planar"
    assert "model" not in cfg.to_dict()
    assert load_config({**cfg.to_dict(), "model": {"kind": "planar"}}) == cfg


def test_spatial_defaults_follow_spatial_md():
    cfg = load_config(raw())
    assert cfg.kind == "spatial"
    # out-of-plane = in-plane, I_xx = I_zz = J/2 (docs/theory/pass.md), everything else 0
    assert cfg.value("booms[1].out_of_plane_stiffness") == 4.0
    assert cfg.value("booms[1].out_of_plane_damping") == 1.0
    assert cfg.value("body.inertia_xx") == cfg.value("body.inertia_zz") == 5540.0
    for path in ("body.inertia_xy", "body.inertia_xz", "body.inertia_yz", "body.cy_beta",
                 "booms[0].axial_inertia", "booms[0].elevation", "booms[0].plate_roll",
                 "booms[0].hinge[1]", "body.aero_center[1]"):
        assert cfg.value(path) == 0.0, path
    # a derived default follows its source value through with_values
    assert cfg.with_values({"booms[0].stiffness": 7.0}).value("booms[0].out_of_plane_stiffness") == 7.0
    assert cfg.with_values({"booms[0].out_of_plane_stiffness": 2.0}).value("booms[0].stiffness") == 4.0


def test_spatial_round_trip_and_vector_paths():
    data = raw()
    data["booms"][0].update(elevation=30.0, plate_roll=10.0, out_of_plane_damping=0.5)
    data["boom_defaults"]["axial_inertia"] = 0.01
    cfg = load_config(data)
    assert cfg.to_dict()["model"] == {"kind": "spatial"}
    assert load_config(cfg.to_dict()) == cfg
    assert cfg != load_config({**cfg.to_dict(), "model": {"kind": "planar"},
                               "body": {**cfg.to_dict()["body"], "aero_center": [0.0, 0.0]},
                               "booms": [{k: (v[::2] if k == "hinge" else v) for k, v in b.items()
                                          if k not in ("elevation", "plate_roll", "out_of_plane_damping",
                                                       "axial_inertia")}
                                         for b in cfg.to_dict()["booms"]]})
    assert cfg.value("booms[1].axial_inertia") == 0.01
    moved = cfg.with_values({"booms[1].hinge[2]": 0.4, "boom_defaults.hinge[1]": 0.2})
    assert moved.value("booms[1].hinge") == (-2.5, 0.2, 0.4)
    with pytest.raises(ConfigError, match="index 3 out of range, hinge has 3 entries"):
        cfg.with_values({"booms[0].hinge[3]": 1.0})
    batched = cfg.with_values({"booms[0].elevation": np.array([0.0, 10.0, 20.0])})
    assert batched.batch_shape == (3,)


@pytest.mark.parametrize("where, key", [("body", "aero_center"), ("boom_defaults", "hinge")])
def test_two_vector_in_a_spatial_config_names_the_field_and_the_layout(where, key):
    data = raw()
    data[where][key] = [0.0, 0.0]
    with pytest.raises(ConfigError) as err:
        load_config(data)
    assert err.value.key == f"{where}.{key}"
    assert "exactly 3 numbers [x, y, z]" in str(err.value) and "[x, 0, z]" in str(err.value)


def test_three_vector_in_a_planar_config_is_refused():
    data = default_config().to_dict()
    data["body"]["aero_center"] = [0.0, 0.0, 0.0]
    with pytest.raises(ConfigError, match=r"body.aero_center: must be a list of exactly 2 numbers \[x, z\]"):
        load_config(data)


@pytest.mark.parametrize("table, key, value, message", [
    ("booms", "out_of_plane_stiffness", -1.0, "must be >= 0"),
    ("booms", "out_of_plane_damping", float("nan"), "must be finite"),
    ("booms", "axial_inertia", -0.1, "must be >= 0"),
    ("booms", "elevation", float("inf"), "must be finite"),
    ("booms", "plate_roll", "10", "must be a number"),
    ("body", "cy_beta", float("nan"), "must be finite"),
    ("body", "inertia_xy", True, "not a boolean"),
])
def test_spatial_fields_are_validated(table, key, value, message):
    data = raw()
    target = data["booms"][1] if table == "booms" else data["body"]
    target[key] = value
    with pytest.raises(ConfigError, match=message) as err:
        load_config(data)
    assert err.value.key == (f"booms[1].{key}" if table == "booms" else f"body.{key}")


def test_spatial_keys_in_a_planar_config_say_how_to_switch():
    data = default_config().to_dict()
    data["booms"][0]["elevation"] = 10.0
    with pytest.raises(ConfigError, match='booms\\[0\\].elevation \\(boom 1\\): unknown key; it belongs to the '
                                          'spatial model: set \\[model\\] kind = "spatial"') as err:
        load_config(data)
    assert err.value.key == "booms[0].elevation"


def test_unknown_keys_and_kinds():
    data = raw()
    data["booms"][0]["elevaton"] = 1.0
    with pytest.raises(ConfigError, match="unknown key") as err:
        load_config(data)
    assert err.value.key == "booms[0].elevaton"
    data = raw()
    data["model"] = {"kind": "3d"}
    with pytest.raises(ConfigError, match="model.kind: must be one of 'planar', 'spatial'"):
        load_config(data)
    data["model"] = {"kind": "spatial", "order": 2}
    with pytest.raises(ConfigError, match="model.order: unknown key"):
        load_config(data)
    with pytest.raises(ConfigError, match="model kind is structural"):
        load_config(raw()).with_values({"model.kind": "planar"})


def test_inertia_tensor_must_be_physical():
    data = raw()
    data["body"]["inertia_xy"] = 9000.0  # |I_xy| > sqrt(I_xx I_yy) breaks positive definiteness
    with pytest.raises(ConfigError, match="positive definite") as err:
        load_config(data)
    assert err.value.key == "body.inertia_xx"
    data = raw()
    data["body"].update(inertia_xx=1000.0, inertia_zz=1000.0)  # I_yy > I_xx + I_zz
    with pytest.raises(ConfigError, match="triangle inequality"):
        load_config(data)
    data = raw()
    data["body"].update(inertia_xy=100.0, inertia_xz=-50.0, inertia_yz=20.0)
    # The default I_xx + I_zz = I_yy is a hub flat in x-z, which has no products with y.
    with pytest.raises(ConfigError, match="triangle inequality"):
        load_config(data)
    data["body"].update(inertia_xx=8000.0, inertia_zz=8000.0)
    assert load_config(data).value("body.inertia_xz") == -50.0


def test_six_boom_example_layout():
    cfg = load_config("six_boom_example")
    assert cfg.kind == "spatial" and cfg.n_booms == 6
    assert [cfg.value(f"booms[{i}].neutral_angle") for i in range(4)] == [135.0, -135.0, 45.0, -45.0]
    assert [cfg.value(f"booms[{i}].elevation") for i in range(6)] == [0.0] * 4 + [90.0, -90.0]
    assert all(cfg.value(f"booms[{i}].stiffness") == 4.0 for i in range(6))
