"""The explorer without a browser: the craft's geometry by hand, the fields, the callbacks.

The geometry is checked against the formulas of docs/theory/model.md §1 and
docs/theory/spatial.md §1-2 written out here with plain trigonometry; the callbacks' map
and eigenvalues against ``Model.linearize`` point by point and NumPy's eigen-solver.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from conftest import require

import flexaero_sym as fx
from flexaero_sym.explore.analysis import least_stable, mode_shape
from flexaero_sym.explore.axes import MapAxis, default_axes
from flexaero_sym.explore.geometry import craft_geometry, exaggerate
from flexaero_sym.explore.parameters import field_errors, parameter_fields

require("dash", "explore")
require("plotly", "explore")

from flexaero_sym.explore.explorer import Explorer  # noqa: E402  (needs plotly)


# --------------------------------------------------------------------------- geometry


def test_planar_hinges_tips_and_aero_centre_by_hand():
    cfg = fx.load_config("paper_2boom").with_values({"body.aero_center": [0.5, 0.2], "booms[1].hinge": [-2.0, 0.4],
                                                     "booms[1].length": 7.0})
    pitch, d1, d2 = 0.3, 0.1, -0.2
    geo = craft_geometry(cfg, [pitch, d1, d2], flight_path_angle=0.05)
    c, s = math.cos(pitch), math.sin(pitch)
    # rot(θ_b) applied to a body point (x, z): (c x - s z, s x + c z)
    hinge1 = (-2.5 * c, -2.5 * s)
    hinge2 = (-2.0 * c - 0.4 * s, -2.0 * s + 0.4 * c)
    phi1 = pitch + math.radians(135.0) + d1
    phi2 = pitch + math.radians(-135.0) + d2
    tip1 = (hinge1[0] + 10.0 * math.cos(phi1), hinge1[1] + 10.0 * math.sin(phi1))
    tip2 = (hinge2[0] + 7.0 * math.cos(phi2), hinge2[1] + 7.0 * math.sin(phi2))
    for got, (x, z) in ((geo.hinges[0], hinge1), (geo.hinges[1], hinge2), (geo.tips[0], tip1), (geo.tips[1], tip2),
                        (geo.aero_center, (0.5 * c - 0.2 * s, 0.5 * s + 0.2 * c))):
        np.testing.assert_allclose(got, [x, 0.0, z], rtol=0, atol=1e-12)
    np.testing.assert_allclose(geo.flow, [-math.cos(0.05), 0.0, -math.sin(0.05)], atol=1e-15)
    # the hub: a square of side sqrt(S_b) = sqrt(3) about the centre of mass, turned with the hub
    np.testing.assert_allclose(np.linalg.norm(geo.hub[:4], axis=1), math.sqrt(3.0 / 2), rtol=1e-12)
    edge = geo.hub[1] - geo.hub[0]
    # the edge from corner (h, h) to (-h, h), turned by the pitch
    np.testing.assert_allclose(math.atan2(edge[2], edge[0]), pitch - math.pi, atol=1e-12)


def test_boom_lengths_are_kept_whatever_the_angles():
    cfg = fx.load_config("paper_4boom")
    rng = np.random.default_rng(3)
    geo = craft_geometry(cfg, rng.uniform(-1, 1, 5))
    lengths = [cfg.value(f"booms[{i}].length") for i in range(4)]
    np.testing.assert_allclose(np.linalg.norm(geo.tips - geo.hinges, axis=1), lengths, rtol=1e-12)


def test_spatial_booms_by_hand():
    cfg = fx.load_config("six_boom_example")
    n = cfg.n_booms
    zeros = np.zeros(3 + 2 * n)
    geo = craft_geometry(cfg, zeros)
    # booms 5 and 6 point along +-y (elevation +-90 deg) from the hinge (-2.5, 0, 0)
    np.testing.assert_allclose(geo.tips[4], [-2.5, 10.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(geo.tips[5], [-2.5, -10.0, 0.0], atol=1e-12)
    # theta_1 turns boom 1 in the x-z plane as the planar model does; psi_1 then toward +y
    angles = zeros.copy()
    angles[3], angles[3 + n] = 0.2, 0.3
    geo = craft_geometry(cfg, angles)
    phi = math.radians(135.0) + 0.2
    axis = (math.cos(0.3) * math.cos(phi), math.sin(0.3), math.cos(0.3) * math.sin(phi))
    np.testing.assert_allclose(geo.tips[0], [-2.5 + 10 * axis[0], 10 * axis[1], 10 * axis[2]], atol=1e-12)


def test_spatial_pitch_matches_planar_and_yaw_turns_about_z():
    spatial = fx.load_config("six_boom_example")
    n = spatial.n_booms
    angles = np.zeros(3 + 2 * n)
    angles[1] = 0.3  # pitch, the planar model's θ_b
    geo = craft_geometry(spatial, angles)
    np.testing.assert_allclose(geo.hinges[0], [-2.5 * math.cos(0.3), 0.0, -2.5 * math.sin(0.3)], atol=1e-12)
    angles[1], angles[2] = 0.0, 0.4  # yaw: right-handed about +z
    geo = craft_geometry(spatial, angles)
    np.testing.assert_allclose(geo.hinges[0], [-2.5 * math.cos(0.4), -2.5 * math.sin(0.4), 0.0], atol=1e-12)
    np.testing.assert_allclose(geo.flow, [-1.0, 0.0, 0.0])


def test_exaggeration_scales_the_deflections_only():
    assert exaggerate([0.1, 0.01, -0.02], 2, "planar", 10).tolist() == pytest.approx([0.1, 0.1, -0.2])
    spatial = exaggerate(np.arange(1.0, 8.0), 2, "spatial", 2.0)
    assert spatial.tolist() == [1, 2, 3, 8, 10, 12, 14]


def test_wrong_number_of_angles_is_named():
    with pytest.raises(fx.InvalidInputError, match="expected 3 angles"):
        craft_geometry(fx.load_config("paper_2boom"), [0.0, 0.0])


# --------------------------------------------------------------------------- fields


def test_every_numeric_schema_entry_is_a_field_with_its_unit():
    cfg = fx.load_config("paper_2boom_pass")
    fields = {f.path: f for f in parameter_fields(cfg)}
    for i in range(2):
        for key in ("mass", "inertia", "length", "area", "stiffness", "damping", "rebound", "specular_fraction",
                    "neutral_angle", "hinge[0]", "hinge[1]"):
            assert f"booms[{i}].{key}" in fields
    assert fields["booms[1].neutral_angle"].unit == "deg"
    assert fields["booms[1].neutral_angle"].value == -135.0
    assert fields["orbit.perigee_altitude"].unit == "km" and fields["orbit.window[0]"].value == -600.0
    assert fields["atmosphere.scale_height"].valid == "> 0"
    assert fields["actuator.max_torque"].unit == "N m" and math.isinf(fields["actuator.max_torque"].value)
    assert "flight.orbit_rate" not in fields  # set by the orbit on a pass


def test_field_errors_are_the_configuration_messages():
    cfg = fx.load_config("paper_2boom")
    with pytest.raises(fx.ConfigError) as mass:
        cfg.with_values({"body.mass": -1.0})
    with pytest.raises(fx.ConfigError) as rebound:
        cfg.with_values({"booms[1].rebound": 2.0})
    errors = field_errors(cfg, {"body.mass": "-1", "booms[1].rebound": "2", "body.area": "4"})
    assert errors == {"body.mass": str(mass.value), "booms[1].rebound": str(rebound.value)}
    # a problem only the fields together have is shown beside the field it names
    pass_cfg = fx.load_config("paper_2boom_pass")
    errors = field_errors(pass_cfg, {"orbit.perigee_altitude": "900", "orbit.apogee_altitude": "800"})
    assert list(errors) == ["orbit.apogee_altitude"] and "must be >= orbit.perigee_altitude" in errors[
        "orbit.apogee_altitude"]


# --------------------------------------------------------------------------- analysis


def test_least_stable_kinds():
    assert least_stable([-1.0, 0.3, -0.2 + 1j, -0.2 - 1j])["kind"] == "divergence"
    row = least_stable([-1.0, 0.1 + 2j, 0.1 - 2j])
    assert row["kind"] == "flutter" and row["eigenvalue"] == 0.1 + 2j
    assert row["frequency_hz"] == pytest.approx(2 / (2 * math.pi))
    assert row["damping_ratio"] == pytest.approx(-0.1 / abs(0.1 + 2j))
    assert least_stable([-1.0, -0.5])["kind"] == "stable, non-oscillatory"
    # the spatial model's neutral roll (an eigenvalue 0) is left out, as max_real_eigenvalue does
    assert least_stable([1e-18, -0.5, -0.1 + 1j, -0.1 - 1j], held=1)["eigenvalue"] == -0.1 + 1j


def test_mode_shape_is_an_eigenvector_of_a():
    cfg = fx.load_config("paper_4boom")
    lin = fx.model_for(cfg).linearize(cfg)
    for lam in np.linalg.eigvals(lin.A)[:3]:
        shape = mode_shape(lin, lam)
        v_q = shape["vector"]
        vector = np.concatenate([v_q, shape["eigenvalue"] * v_q])  # rates = λ angles
        np.testing.assert_allclose(lin.A @ vector, shape["eigenvalue"] * vector, atol=1e-10 * np.abs(lin.A).max())
        assert max(shape["amplitude"]) == pytest.approx(1.0)


def test_map_axis_ranges():
    assert MapAxis("body.area", 1.0, 100.0, 3, log=True).values().tolist() == pytest.approx([1.0, 10.0, 100.0])
    with pytest.raises(fx.InvalidInputError, match="logarithmic"):
        MapAxis("body.cd0", -1.0, 1.0, 5, log=True).values()
    for points in (1, 1001):
        with pytest.raises(fx.InvalidInputError, match="2 to 1000 points"):
            MapAxis("body.cd0", 0.0, 1.0, points).values()


# --------------------------------------------------------------------------- the explorer


@pytest.fixture(scope="module")
def explorer():
    return Explorer("paper_2boom")


def test_map_equals_pointwise_linearization(explorer):
    x, y = MapAxis("pair.neutral_angle", 20.0, 160.0, 5), MapAxis("body.area", 0.5, 50.0, 4, log=True)
    texts = {"booms[0].stiffness": "2.5"}
    figure, note = explorer.map_figure(texts, x, y)
    shown = np.asarray(figure.data[0].customdata)  # rows y, columns x
    cfg = fx.load_config("paper_2boom").with_values({"booms[0].stiffness": 2.5})
    model = fx.model_for(cfg)
    for j, area in enumerate(y.values()):
        for i, angle in enumerate(x.values()):
            point = cfg.with_values({"booms[0].neutral_angle": angle, "booms[1].neutral_angle": -angle,
                                     "body.area": area})
            expected = np.linalg.eigvals(model.linearize(point).A).real.max()
            assert shown[j, i] == pytest.approx(expected, rel=1e-9, abs=1e-15)
    marker = figure.data[-1]
    assert (marker.name, marker.x[0], marker.y[0]) == ("this design", 135.0, 3.0)
    assert "5 × 4 grid" in note


def test_the_exact_boundary_is_neutrally_stable_and_not_in_the_map(explorer):
    x, y = MapAxis("pair.neutral_angle", 60.0, 100.0, 5), MapAxis("body.area", 1.0, 10.0, 5, log=True)
    figure, _ = explorer.map_figure({}, x, y)
    assert "exact boundary" not in [trace.name for trace in figure.data]  # it follows, once traced
    traces, note = explorer.boundary({}, x, y)
    assert traces and {t["name"] for t in traces} == {"exact boundary"} and "exact boundary" in note
    cfg = fx.load_config("paper_2boom")
    model = fx.model_for(cfg)
    for trace in traces:
        cx, cy = np.asarray(trace["x"]), np.asarray(trace["y"])
        for k in (0, len(cx) // 2, len(cx) - 1):
            point = cfg.with_values({"booms[0].neutral_angle": cx[k], "booms[1].neutral_angle": -cx[k],
                                     "body.area": cy[k]})
            eig = np.linalg.eigvals(model.linearize(point).A)
            # the tracer promises |max Re λ| <= 1e-10 ρ(A); a factor 10 for the round-off of another route
            assert abs(eig.real.max()) <= 1e-9 * np.abs(eig).max(), (cx[k], cy[k])


def test_least_stable_shown_equals_the_eigen_solver(explorer):
    eig_figure, text, craft = explorer.design_figures({"body.cd0": "2.4"}, None, 1.0)
    cfg = fx.load_config("paper_2boom").with_values({"body.cd0": 2.4})
    eig = np.linalg.eigvals(fx.model_for(cfg).linearize(cfg).A)
    top = eig[np.argmax(eig.real + 1e-30 * eig.imag)]
    marked = eig_figure.data[1]
    assert marked.name == "least stable"
    assert marked.x[0] == pytest.approx(top.real, rel=1e-9) and marked.y[0] == pytest.approx(abs(top.imag), rel=1e-9)
    assert "stable, oscillatory" in text and f"{abs(top.imag) / (2 * math.pi) * 1e3:.4g} mHz" in text
    booms = next(t for t in craft.data if t.name == "booms")
    assert len(booms.x) == 6  # two segments broken by a gap


def test_trim_drawn_and_exaggerated(explorer):
    _, _, craft = explorer.design_figures({}, None, 10.0)
    trim = fx.trim(fx.load_config("paper_2boom")).theta
    booms = next(t for t in craft.data if t.name == "booms")
    # boom 1 drawn at 135 deg + 10 x its trim deflection (the hub stays at its trim pitch)
    angle = math.atan2(booms.y[1] - booms.y[0], booms.x[1] - booms.x[0])
    assert angle == pytest.approx(trim[0] + math.radians(135.0) + 10 * trim[1], abs=1e-9)


def test_downloads_read_back(explorer, tmp_path):
    text = explorer.toml_text({"body.area": "7", "booms[1].stiffness": "3"})
    back = fx.load_config(tomllib.loads(text))
    assert back == fx.load_config("paper_2boom").with_values({"body.area": 7.0, "booms[1].stiffness": 3.0})
    x, y = MapAxis("pair.neutral_angle", 30.0, 150.0, 3), MapAxis("body.area", 1.0, 10.0, 2, log=True)
    path = tmp_path / "map.nc"
    path.write_bytes(explorer.map_netcdf({}, x, y))
    ds = fx.load_dataset(path)
    reference = fx.sweep("paper_2boom", {"pair.neutral_angle": x.values(), "body.area": y.values()},
                         progress=False, measures=("stability",))
    np.testing.assert_allclose(ds["max_real_eigenvalue"].values, reference["max_real_eigenvalue"].values, rtol=1e-12)
    png = explorer.map_png({}, x, y)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_pass_cursor_moves_eigenvalues_and_craft():
    cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-120.0, 120.0]})
    explorer = Explorer(cfg)
    early, _, craft_early = explorer.design_figures({}, -120.0, 1.0)
    perigee, _, craft_perigee = explorer.design_figures({}, 0.0, 1.0)
    frozen = cfg.at_time(0.0, frozen=True)
    expected = fx.model_for(frozen).linearize(frozen, point="trim").eigenvalues()
    np.testing.assert_allclose(np.sort_complex(perigee.data[0].x + 1j * np.asarray(perigee.data[0].y)),
                               np.sort_complex(expected), rtol=1e-12)
    assert not np.allclose(early.data[0].x, perigee.data[0].x)
    timeline = explorer.timeline_figure({}, 30.0)
    assert timeline.layout.shapes[0].x0 == 30.0
    assert Explorer("paper_2boom").timeline_figure({}, None) is None


def test_spatial_design_is_drawn_in_3d():
    _, text, craft = Explorer("six_boom_example").design_figures({}, None, 1.0)
    assert craft.data[0].type == "scatter3d" and craft.layout.scene.camera.projection.type == "perspective"
    assert text.startswith("least stable")


def test_default_axes_are_fig7():
    x, y = default_axes(fx.load_config("paper_2boom"))
    assert (x.path, x.start, x.stop, y.path, y.start, y.stop, y.log) == (
        "pair.neutral_angle", 1.0, 179.0, "body.area", 0.1, 300.0, True)


def test_bad_map_requests_are_notes_not_errors(explorer):
    figure, note = explorer.map_figure({}, MapAxis("body.area", 1.0, 10.0, 3), MapAxis("body.area", 1.0, 3.0, 3))
    assert figure is None and note == "map: the map needs two different parameters, got 'body.area' twice"
    # neutral angles 0 and 180 deg put the booms edge-on: those points are blank and said so
    figure, note = explorer.map_figure({}, MapAxis("pair.neutral_angle", 0.0, 180.0, 5), MapAxis("body.cd0", 1, 3, 2))
    shown = np.asarray(figure.data[0].customdata)
    assert np.isnan(shown[:, [0, -1]]).all() and np.isfinite(shown[:, 1:-1]).all()
    assert "4 points with a boom edge-on to the flow" in note
