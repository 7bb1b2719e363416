"""fx.stability_boundary: every point on α = 0 by the plain route, stable and unstable on the two
sides, every sign change of a plain grid crossed by a traced curve, fewer evaluations than the grid."""

from __future__ import annotations

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym.studies.common import base_config

FIG7 = dict(x=("pair.neutral_angle", 1.0, 179.0), y=("body.area", 0.1, 300.0))
FIG11 = dict(x=("boom_defaults.hinge[0]", -3.0, -0.5), y=("body.aero_center[0]", -0.2, 0.8))


@pytest.fixture(scope="module")
def fig7():
    return fx.stability_boundary(base_config("paper_2boom"), **FIG7, resolution=(12, 12))


@pytest.fixture(scope="module")
def fig11():
    return fx.stability_boundary(base_config("paper_4boom"), **FIG11, resolution=(6, 6))


def plain(cfg, x_path, y_path, x, y):
    """max Re λ and the spectral radius at points (x, y) by with_values + Model.linearize."""
    c = cfg.with_values({x_path: np.asarray(x, dtype=float), y_path: np.asarray(y, dtype=float)})
    lin = fx.model_for(c).linearize(c)
    return lin.max_real_eigenvalue(), np.abs(lin.eigenvalues()).max(axis=-1)


def unit(values, lo, hi, log):
    return np.log(values / lo) / np.log(hi / lo) if log else (values - lo) / (hi - lo)


def from_unit(u, lo, hi, log):
    return lo * (hi / lo) ** u if log else lo + u * (hi - lo)


def segment_distance(line, point):
    """Distance from a point to a polyline (m, 2)."""
    if len(line) == 1:
        return float(np.linalg.norm(line[0] - point))
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", point - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - point, axis=-1)))


def check_curves(result, cfg, box, logs, offset=2e-4):
    (xp, xlo, xhi), (yp, ylo, yhi) = box["x"], box["y"]
    for curve in result.curves:
        x, y = np.array(curve["x"]), np.array(curve["y"])
        alpha, radius = plain(cfg, xp, yp, x, y)
        assert np.all(np.abs(alpha) <= 1e-9 * radius), "a returned point is off α = 0"
        # normals from the polyline in the unit square; step off the curve on both sides
        u = np.stack([unit(x, xlo, xhi, logs[0]), unit(y, ylo, yhi, logs[1])], axis=-1)
        tangent = np.gradient(u, axis=0)
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=-1)
        length = np.linalg.norm(normal, axis=-1)
        inner = np.flatnonzero(length > 0)[1:-1] if len(u) > 2 else np.flatnonzero(length > 0)
        normal[inner] /= length[inner, None]
        sides = []
        for sign in (+1, -1):
            v = np.clip(u[inner] + sign * offset * normal[inner], 0, 1)
            a, _ = plain(cfg, xp, yp, from_unit(v[:, 0], xlo, xhi, logs[0]), from_unit(v[:, 1], ylo, yhi, logs[1]))
            sides.append(np.sign(a))
        separated = sides[0] * sides[1] < 0
        # switch points (corners) may see the same sign on both sides of the chord; nowhere else
        corner = np.array(curve["switch"])[inner]
        assert np.all(separated | corner), "the curve does not separate stable from unstable"


def check_ends(result, box, logs):
    """Every curve that is not closed ends on the box edge both ways, exactly (to 1e-12 of the
    unit square); the points there are on α = 0 (check_curves checks every point)."""
    (_, xlo, xhi), (_, ylo, yhi) = box["x"], box["y"]
    for curve in result.curves:
        if curve["closed"]:
            continue
        assert curve["ends"] == ["box edge", "box edge"], curve["ends"]
        for end in (0, -1):
            u = np.array([unit(curve["x"][end], xlo, xhi, logs[0]), unit(curve["y"][end], ylo, yhi, logs[1])])
            assert np.all((u >= -1e-12) & (u <= 1 + 1e-12))
            assert np.min(np.minimum(np.abs(u), np.abs(1 - u))) <= 1e-12, "an end short of the box edge"


def test_fig11_points_are_on_the_boundary_and_separate(fig11):
    cfg = base_config("paper_4boom")
    assert fig11.curves
    check_curves(fig11, cfg, FIG11, (False, False))
    check_ends(fig11, FIG11, (False, False))


def test_fig7_boundary_by_continuation(fig7):
    cfg = base_config("paper_2boom")
    check_curves(fig7, cfg, FIG7, (False, True))
    check_ends(fig7, FIG7, (False, True))
    assert fig7.evaluations < 0.1 * 60 * 91
    assert fig7.derivative == "exact"
    assert set(k for c in fig7.curves for k in c["kind"]) <= {"divergence", "flutter"}


def test_fig7_curves_cross_every_sign_change_of_a_plain_grid(fig7):
    """Each sign change between neighbours of a 60 x 91 fx.sweep lies between the two points'
    sides of some traced curve: the traced curves leave no part of the grid's boundary out."""
    cfg = base_config("paper_2boom")
    area, angle = np.geomspace(0.1, 300.0, 60), np.linspace(1.0, 179.0, 91)
    grid = fx.sweep(cfg, {"body.area": area, "pair.neutral_angle": angle}, measures=("stability",),
                    progress=False)["max_real_eigenvalue"].values
    polylines = [np.stack([unit(np.array(c["x"]), 1.0, 179.0, False), unit(np.array(c["y"]), 0.1, 300.0, True)],
                          axis=-1) for c in fig7.curves]
    gu, gv = unit(angle, 1.0, 179.0, False), unit(area, 0.1, 300.0, True)
    cell = max(gu[1] - gu[0], gv[1] - gv[0])
    s = np.sign(grid)
    for (di, dj) in ((1, 0), (0, 1)):
        a = s[:s.shape[0] - di, :s.shape[1] - dj]
        b = s[di:, dj:]
        for i, j in np.argwhere(a * b < 0):
            mid = np.array([(gu[j] + gu[j + dj]) / 2, (gv[i] + gv[i + di]) / 2])
            # a traced curve passes within a cell of the grid edge with the sign change
            assert min(segment_distance(line, mid) for line in polylines) < cell


def test_dataset_csv_and_netcdf(fig11, tmp_path):
    ds = fig11.to_dataset()
    n = sum(len(c["x"]) for c in fig11.curves)
    assert ds.sizes["point"] == n
    assert set(ds["kind"].values) <= {"divergence", "flutter"}
    csv = fig11.save(tmp_path / "b.csv")
    assert len(csv.read_text().splitlines()) == n + 1
    import xarray as xr

    back = xr.open_dataset(fig11.save(tmp_path / "b.nc"))
    np.testing.assert_array_equal(back["x"].values, ds["x"].values)
    assert back.attrs["evaluations"] == fig11.evaluations


def test_json_has_exactly_the_cli_keys(fig11):
    report = fig11.to_json()
    assert set(report) == {"curves", "evaluations"}
    assert all(set(c) == {"x", "y", "kind"} for c in report["curves"])


def test_overlay_draws_onto_a_sweep_map(fig11, tmp_path):
    from flexaero_sym import plots

    path = plots.boundary_figure(fig11, tmp_path / "b.png")
    assert path.stat().st_size > 1000


def test_bad_axis_names_the_path():
    with pytest.raises(fx.InvalidInputError, match="body.area"):
        fx.stability_boundary(base_config("paper_2boom"), x=("body.area", 2.0, 1.0), y=FIG7["x"])
    with pytest.raises(fx.InvalidInputError, match="log"):
        fx.stability_boundary(base_config("paper_4boom"), **FIG11, scale=("log", None))


def test_spatial_twin_by_finite_differences():
    """The 3-D model (no ∂/∂p kernels): its points are on α = 0 and separate the two sides too.
    Near the x = −3 m edge a lateral divergence takes over from the pitch divergence at a corner
    0.0023 m from the edge: the curve passes the corner and ends on the edge, one curve."""
    data = base_config("paper_4boom").to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [data["body"]["aero_center"][0], 0.0, data["body"]["aero_center"][1]]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
    cfg = fx.load_config(data)
    result = fx.stability_boundary(cfg, **FIG11, resolution=(5, 5))
    assert result.derivative == "finite_difference"
    assert sum(len(c["x"]) for c in result.curves) >= 10
    check_curves(result, cfg, FIG11, (False, False))
    check_ends(result, FIG11, (False, False))
    assert len(result.curves) == 1 and any(result.curves[0]["switch"])
    ends = [(result.curves[0]["x"][e], result.curves[0]["y"][e]) for e in (0, -1)]
    assert {round(x, 12) for x, _ in ends} == {-3.0, -0.5}
