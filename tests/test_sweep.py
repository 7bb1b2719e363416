"""Tests for flexaero_sym.sweeps.sweep (grid sweeps) and the ``flexaero sweep`` command."""

from __future__ import annotations

import importlib
import json
import shutil
import tracemalloc

import numpy as np
import pytest
import xarray as xr

import flexaero_sym as fx
from flexaero_sym import cli, parallel
from flexaero_sym.sweeps import chunks
from flexaero_sym import controllability as ctr
from flexaero_sym.model import models as models_module

sweep_module = importlib.import_module("flexaero_sym.sweeps.sweep")
store_module = importlib.import_module("flexaero_sym.sweeps.store")

SCALARS = ("max_real_eigenvalue", "log10_doc", "pbh_min_sigma", "gramian_lambda_min",
           "gramian_n_over_trace_inv", "gramian_det_root")
ALL_VARIABLES = SCALARS + ("eigenvalues", "static_deflection_deg", "least_controllable_mode")
EVERY_MEASURE = ("stability", "deflection", "controllability")  # the default leaves controllability out


@pytest.fixture(scope="module", autouse=True)
def private_c_cache(c_cache):
    """Compile the C kernels into the session's private cache, not the user's."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler (cc): the sweep's default backend is C")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(c_cache))
        mp.delenv("CC", raising=False)
        mp.setattr(models_module, "LOADED_MODELS", {})
        yield


@pytest.fixture
def rng():
    return np.random.default_rng(20020805)


@pytest.fixture(scope="module")
def base2():
    return fx.load_config("paper_2boom")


@pytest.fixture(scope="module")
def grid3():
    """Three dimensions, including edge-on neutral angles (0 and 180 deg)."""
    return {
        "body.area": np.geomspace(0.1, 300.0, 4),
        "pair.neutral_angle": np.array([0.0, 60.0, 100.0, 135.0, 180.0]),
        "booms[1].stiffness": np.array([2.0, 4.0, 7.5]),
    }


@pytest.fixture(scope="module")
def ds3(base2, grid3):
    return fx.sweep(base2, grid3, chunk_size=7, measures=EVERY_MEASURE, progress=False)


def point_reference(cfg, values, horizon):
    """Every measure of one grid point from its own scalar configuration."""
    lin = fx.load_model(cfg.n_booms, "c").linearize(cfg.with_values(values))
    assert lin.batch_shape == ()
    res = ctr.pbh(lin.A, lin.B)
    gm = ctr.gramian_measures(lin.A, lin.B, horizon)
    return {
        "eigenvalues": lin.eigenvalues(),
        "max_real_eigenvalue": lin.max_real_eigenvalue(),
        "static_deflection_deg": lin.static_deflection(degrees=True),
        "log10_doc": ctr.log10_degree_of_controllability(lin.A, lin.B),
        "pbh_min_sigma": res.least_sigma_min,
        "least_controllable_mode": res.least_controllable_eigenvalue,
        "gramian_lambda_min": gm.lambda_min,
        "gramian_n_over_trace_inv": gm.n_over_trace_inv,
        "gramian_det_root": gm.det_root,
    }


def assert_close(actual, expected, name, rtol=1e-10):
    actual, expected = np.asarray(actual), np.asarray(expected)
    scale = np.max(np.abs(expected[np.isfinite(expected)]), initial=0.0)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale, err_msg=name)


# --------------------------------------------------------------------------- values


def test_values_match_per_point_linearization(base2, grid3, ds3, rng):
    paths = list(grid3)
    horizon = ds3.attrs["gramian_horizon"]
    angles = grid3["pair.neutral_angle"]
    good = [j for j, a in enumerate(angles) if a not in (0.0, 180.0)]
    for _ in range(6):
        index = (int(rng.integers(4)), int(rng.choice(good)), int(rng.integers(3)))
        values = {p: float(grid3[p][i]) for p, i in zip(paths, index)}
        reference = point_reference(base2, values, horizon)
        point = ds3.isel(dict(zip(paths, index)))
        for name, expected in reference.items():
            assert_close(point[name].values, expected, f"{name} at {values}")


def test_four_boom_hinge_and_aero_centre_sweep():
    """Figs 10-11 style: 4 booms, hinge location (all booms) and hub aero centre."""
    cfg = fx.load_config("paper_4boom")
    grid = {"boom_defaults.hinge[0]": np.linspace(-3.0, 1.0, 5),
            "body.aero_center[0]": np.linspace(-1.0, 1.0, 3)}
    ds = fx.sweep(cfg, grid, chunk_size=4, measures=EVERY_MEASURE, progress=False)
    assert dict(ds.sizes) == {"boom_defaults.hinge[0]": 5, "body.aero_center[0]": 3, "mode": 10, "angle": 5}
    assert ds.attrs["n_edge_on"] == 0 and ds.attrs["n_booms"] == 4
    for i, j in ((0, 0), (3, 2), (4, 1)):
        values = {"boom_defaults.hinge[0]": float(grid["boom_defaults.hinge[0]"][i]),
                  "body.aero_center[0]": float(grid["body.aero_center[0]"][j])}
        reference = point_reference(cfg, values, ds.attrs["gramian_horizon"])
        point = ds.isel({"boom_defaults.hinge[0]": i, "body.aero_center[0]": j})
        for name, expected in reference.items():
            assert_close(point[name].values, expected, f"{name} at {values}")


@pytest.mark.parametrize("chunk_size", [1, 7, None, 10**6])
def test_result_independent_of_chunk_size(base2, grid3, ds3, chunk_size):
    ds = fx.sweep(base2, grid3, chunk_size=chunk_size, measures=EVERY_MEASURE, progress=False)
    xr.testing.assert_identical(ds.drop_attrs(), ds3.drop_attrs())
    assert ds.attrs["n_edge_on"] == ds3.attrs["n_edge_on"]


def test_numpy_backend_agrees_with_c(base2, grid3, ds3):
    ds = fx.sweep(base2, grid3, backend="numpy", measures=EVERY_MEASURE, progress=False)
    assert ds.attrs["backend"] == "numpy"
    for name in ALL_VARIABLES:
        assert_close(ds[name].values, ds3[name].values, name, rtol=1e-8)


def test_measure_subsets(base2, grid3, ds3):
    ds = fx.sweep(base2, grid3, measures=("stability",), progress=False)
    assert set(ds.data_vars) == {"max_real_eigenvalue", "eigenvalues"}
    assert "angle" not in ds.dims and "gramian_horizon" not in ds.attrs
    xr.testing.assert_identical(ds.max_real_eigenvalue, ds3.max_real_eigenvalue)
    ds = fx.sweep(base2, grid3, measures=("deflection", "doc"), progress=False)
    assert set(ds.data_vars) == {"static_deflection_deg", "log10_doc"}
    with pytest.raises(fx.SweepError, match="unknown measure 'bogus'"):
        fx.sweep(base2, grid3, measures=("bogus",))


def test_default_measures_are_stability_and_deflection(base2):
    ds = fx.sweep(base2, {"body.area": [1.0, 3.0]}, progress=False)
    assert list(ds.data_vars) == ["max_real_eigenvalue", "eigenvalues", "static_deflection_deg"]
    assert ds.attrs["measures"] == "stability,deflection" and "gramian_horizon" not in ds.attrs
    assert sweep_module.DEFAULT_MEASURES == ("stability", "deflection")


def test_horizon_default_and_given(base2):
    grid = {"body.area": [1.0, 3.0]}
    ds = fx.sweep(base2, grid, measures=("gramian",), progress=False)
    nominal = float(ctr.default_horizon(fx.load_model(2, "c").linearize(base2).A))
    assert ds.attrs["gramian_horizon"] == pytest.approx(nominal, rel=1e-12)
    assert "base configuration" in ds.attrs["gramian_horizon_source"]
    assert ds.gramian_det_root.attrs["horizon"] == ds.attrs["gramian_horizon"]
    ds = fx.sweep(base2, grid, measures=("gramian",), horizon=50.0, progress=False)
    assert ds.attrs["gramian_horizon"] == 50.0 and ds.attrs["gramian_horizon_source"] == "given"
    reference = point_reference(base2, {"body.area": 3.0}, 50.0)
    assert_close(ds.gramian_lambda_min.values[1], reference["gramian_lambda_min"], "lambda_min")
    with pytest.raises(ValueError, match="horizon"):
        fx.sweep(base2, grid, measures=("gramian",), horizon=-1.0)


def test_horizon_falls_back_to_grid_middle_when_base_is_edge_on(base2):
    base = base2.with_values({"pair.neutral_angle": 180.0})
    ds = fx.sweep(base, {"pair.neutral_angle": [120.0, 135.0, 150.0]}, measures=("gramian",),
                  progress=False)
    assert "middle point" in ds.attrs["gramian_horizon_source"]
    A = fx.load_model(2, "c").linearize(base2).A  # the middle point is the nominal 135 deg
    assert ds.attrs["gramian_horizon"] == pytest.approx(float(ctr.default_horizon(A)), rel=1e-12)


# --------------------------------------------------------------------------- edge-on


def test_edge_on_points_are_nan_and_counted(ds3, grid3):
    angles = ds3["pair.neutral_angle"]
    edge = angles.isin([0.0, 180.0])
    for name in ALL_VARIABLES:
        assert bool(ds3[name].where(edge, drop=True).isnull().all()), name
        assert not bool(ds3[name].where(~edge, drop=True).isnull().any()), name
    assert ds3.attrs["n_edge_on"] == 2 * 4 * 3


def test_edge_on_only_in_an_atmosphere(base2):
    grid = {"atmosphere.density": [0.0, 6.7e-9], "pair.neutral_angle": [135.0, 180.0]}
    ds = fx.sweep(base2, grid, chunk_size=1, progress=False)
    assert ds.attrs["n_edge_on"] == 1
    mask = ds.max_real_eigenvalue.isnull().values
    assert mask.tolist() == [[False, False], [False, True]]
    # free space: the hub is a free rigid body, A is singular, no static deflection
    assert bool(ds.static_deflection_deg.isel({"atmosphere.density": 0}).isnull().all())


def test_every_point_edge_on(base2):
    ds = fx.sweep(base2, {"pair.neutral_angle": [0.0, 180.0]}, measures=EVERY_MEASURE, horizon=10.0,
                  progress=False)
    assert ds.attrs["n_edge_on"] == 2
    assert all(bool(ds[name].isnull().all()) for name in ALL_VARIABLES)
    assert ds.eigenvalues.dtype == complex and ds.eigenvalues.shape == (2, 6)


# --------------------------------------------------------------------------- layout


def test_dims_coords_units_and_attrs(base2, grid3, ds3):
    assert list(ds3.dims) == ["body.area", "pair.neutral_angle", "booms[1].stiffness", "mode", "angle"]
    assert ds3.max_real_eigenvalue.dims == tuple(grid3)
    assert ds3.eigenvalues.dims == tuple(grid3) + ("mode",)
    assert ds3.static_deflection_deg.dims == tuple(grid3) + ("angle",)
    assert ds3.angle.values.tolist() == ["theta_b", "theta_1", "theta_2"]
    assert ds3.mode.values.tolist() == list(range(6))
    for path, values in grid3.items():
        np.testing.assert_array_equal(ds3[path].values, values)
        assert ds3[path].attrs["path"] == path and ds3[path].attrs["long_name"]
    assert ds3["body.area"].attrs["units"] == "m^2"
    assert ds3["pair.neutral_angle"].attrs["units"] == "deg"
    assert "pairs" in ds3["pair.neutral_angle"].attrs["long_name"]
    assert ds3["booms[1].stiffness"].attrs["units"] == "N m/rad"
    assert ds3["booms[1].stiffness"].attrs["long_name"].endswith("(boom 2)")
    assert ds3.static_deflection_deg.attrs["units"] == "deg"
    assert np.iscomplexobj(ds3.eigenvalues) and np.iscomplexobj(ds3.least_controllable_mode)
    attrs = ds3.attrs
    assert attrs["n_booms"] == 2 and attrs["backend"] == "c"
    assert attrs["config_source"].endswith("paper_2boom.toml")
    assert fx.load_config(json.loads(attrs["base_config"])) == base2
    assert json.loads(attrs["grid_paths"]) == list(grid3)
    assert attrs["flexaero_version"] == fx.__version__
    assert attrs["n_points"] == 60 and attrs["chunk_size"] == 7
    # eigenvalues sorted by real part, then imaginary part, as LinearModel.eigenvalues()
    eig = ds3.eigenvalues.values.reshape(-1, 6)
    eig = eig[~np.isnan(eig).any(axis=1)]
    np.testing.assert_array_equal(eig, np.sort(eig, axis=-1))


def test_units_of_broad_paths(base2):
    ds = fx.sweep(base2, {"boom_defaults.hinge[0]": [-2.5, -1.0], "boom_defaults.damping": [0.5, 1.0]},
                  measures=("stability",), progress=False)
    assert ds["boom_defaults.hinge[0]"].attrs["units"] == "m"
    assert ds["boom_defaults.damping"].attrs["units"] == "N m s/rad"
    assert ds["boom_defaults.damping"].attrs["long_name"].endswith("(all booms)")


def test_default_chunk_size_policy():
    assert sweep_module.default_chunk_size(2, EVERY_MEASURE) == 64 * 2**20 // (2048 + 8 * 34 * 36)
    assert sweep_module.default_chunk_size(2) == 64 * 2**20 // (2048 + 8 * 12 * 36)  # the default measures
    assert sweep_module.default_chunk_size(4) < sweep_module.default_chunk_size(2)
    assert sweep_module.default_chunk_size(2, ("stability",)) > sweep_module.default_chunk_size(2, EVERY_MEASURE)
    assert sweep_module.default_chunk_size(40, memory_budget=1000) == 256
    ds = fx.sweep("paper_2boom", {"body.area": np.linspace(1, 5, 9)}, measures=("stability",),
                  memory_budget=1, progress=False)
    assert ds.attrs["chunk_size"] == 9  # never more than the grid


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize("grid, key, match", [
    ({"body.aera": [1.0]}, "body.aera", "unknown key"),
    ({"booms[5].stiffness": [1.0]}, "booms[5].stiffness", "out of range"),
    ({"body..area": [1.0]}, "body..area", "unrecognized"),
    ({"pair.stiffness": [1.0]}, "pair.stiffness", "pair"),
    ({"boom_defaults.aera": [1.0]}, "boom_defaults.aera", "unknown key"),
    ({"boom_defaults.neutral_angle": [1.0]}, "boom_defaults.neutral_angle", "per boom"),
    ({"body.area": [1.0, -2.0]}, "body.area", "must be > 0"),
    ({"boom_defaults.rebound": [0.5, 1.5]}, "boom_defaults.rebound", r"\[0, 1\]"),
    ({"body.area": [1.0, np.nan]}, "body.area", "finite"),
    ({"body.area": [[1.0, 2.0]]}, "body.area", "1-D"),
    ({"body.area": []}, "body.area", "empty"),
    ({"body.area": ["big"]}, "body.area", "numbers"),
    ({"body.aero_center": [0.0, 1.0]}, "body.aero_center", r"aero_center\[0\]"),
    ({"gas_surface.model": [1.0]}, "gas_surface.model", "numeric"),
])
def test_bad_grid_raises_config_error_naming_the_path(base2, grid, key, match):
    with pytest.raises(fx.ConfigError, match=match) as info:
        fx.sweep(base2, grid, progress=False)
    assert info.value.key == key
    assert key in str(info.value)


def test_bad_arguments(base2):
    with pytest.raises(fx.ConfigError, match="non-empty"):
        fx.sweep(base2, {})
    with pytest.raises(fx.ConfigError, match="batch shape"):
        fx.sweep(base2.with_values({"body.area": np.array([1.0, 2.0])}), {"body.cd0": [1.0]})
    with pytest.raises(fx.SweepError, match="chunk_size"):
        fx.sweep(base2, {"body.area": [1.0]}, chunk_size=0)
    with pytest.raises(ValueError, match="backend"):
        fx.sweep(base2, {"body.area": [1.0]}, backend="fortran")


# --------------------------------------------------------------------------- progress


def test_progress_bar_on_stderr_and_results_unchanged(base2, grid3, ds3, capsys):
    ds_on = fx.sweep(base2, grid3, chunk_size=7, measures=EVERY_MEASURE, progress=True)
    err = capsys.readouterr().err
    assert "sweep" in err and "60/60" in err
    ds_off = fx.sweep(base2, grid3, chunk_size=7, measures=EVERY_MEASURE, progress=False)
    assert capsys.readouterr().err == ""
    ds_default_one_chunk = fx.sweep(base2, grid3, measures=EVERY_MEASURE)  # one chunk: no bar
    assert capsys.readouterr().err == ""
    for ds in (ds_on, ds_off, ds_default_one_chunk):
        xr.testing.assert_identical(ds.drop_attrs(), ds3.drop_attrs())


# --------------------------------------------------------------------------- files


def test_netcdf_round_trip(ds3, tmp_path):
    path = fx.save_dataset(ds3, tmp_path / "sweep.nc")
    raw = xr.load_dataset(path)
    assert not any(np.iscomplexobj(v) for v in raw.data_vars.values())
    assert {"eigenvalues_real", "eigenvalues_imag", "least_controllable_mode_real"} <= set(raw.data_vars)
    back = fx.load_dataset(path)
    assert list(back.data_vars) == list(ds3.data_vars)
    xr.testing.assert_identical(back, ds3)
    assert back.mode.dtype == np.int64 and back["body.area"].attrs["units"] == "m^2"


def test_csv_round_trip(ds3, tmp_path):
    path = fx.save_dataset(ds3, tmp_path / "sweep.csv")
    lines = path.read_text().splitlines()
    assert len(lines) == 1 + 60  # header + one row per grid point
    header = lines[0].split(",")
    assert header[:3] == ["body.area", "pair.neutral_angle", "booms[1].stiffness"]
    assert {"eigenvalues_real[0]", "eigenvalues_imag[5]", "static_deflection_deg[theta_2]",
            "least_controllable_mode_real", "gramian_det_root"} <= set(header)
    back = fx.load_dataset(path)
    assert back.attrs == {}
    assert set(back.data_vars) == set(ds3.data_vars)
    xr.testing.assert_equal(back, ds3.drop_attrs().transpose(*back.dims))
    # the frame itself: one row per point, grid order
    frame = store_module.to_frame(ds3)
    np.testing.assert_array_equal(frame["max_real_eigenvalue"], ds3.max_real_eigenvalue.values.ravel())


def test_unsupported_extension(ds3, tmp_path):
    with pytest.raises(ValueError, match=r"\.nc or \.csv"):
        fx.save_dataset(ds3, tmp_path / "sweep.xlsx")
    with pytest.raises(ValueError, match="unsupported"):
        fx.load_dataset(tmp_path / "sweep")


# --------------------------------------------------------------------------- memory


def test_large_sweep_with_small_chunks_completes():
    """200 000 N = 2 points in chunks of 2 000 (100 chunks)."""
    grid = {"body.area": np.geomspace(0.1, 300.0, 500), "pair.neutral_angle": np.linspace(90.5, 179.5, 400)}
    ds = fx.sweep("paper_2boom", grid, chunk_size=2000, measures=("stability", "deflection"), progress=False)
    assert ds.max_real_eigenvalue.shape == (500, 400) and ds.eigenvalues.shape == (500, 400, 6)
    assert ds.attrs["n_points"] == 200_000 and ds.attrs["n_edge_on"] == 0
    assert bool(ds.max_real_eigenvalue.notnull().all())
    # spot check against a one-chunk evaluation of a few rows
    rows = {"body.area": grid["body.area"][[0, 250, 499]], "pair.neutral_angle": grid["pair.neutral_angle"]}
    small = fx.sweep("paper_2boom", rows, measures=("stability", "deflection"), progress=False)
    xr.testing.assert_identical(ds.isel({"body.area": [0, 250, 499]}).drop_attrs(), small.drop_attrs())


@pytest.mark.parametrize("workers", [1, 3])
def test_working_memory_is_bounded_by_the_chunks_in_flight(workers):
    """All measures, 4 000 points in chunks of 250: the traced peak beyond the result
    stays at the working arrays of the ``workers + 1`` chunks the local executor holds
    (one chunk of all 4 000 points needs ~20 MB)."""
    grid = {"body.area": np.geomspace(0.1, 300.0, 40), "pair.neutral_angle": np.linspace(90.5, 179.5, 100)}
    fx.sweep("paper_2boom", {"body.area": [1.0]}, measures=EVERY_MEASURE, progress=False)  # imports, model loading
    tracemalloc.start()
    try:
        ds = fx.sweep("paper_2boom", grid, chunk_size=250, measures=EVERY_MEASURE, progress=False,
                      workers=workers)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    result = sum(v.nbytes for v in ds.data_vars.values())
    per_point = 2048 + 8 * 34 * 36  # default_chunk_size's (conservative) estimate
    assert peak - result < (workers + 1) * 250 * per_point + 2**20, (peak, result)


@pytest.mark.parametrize("workers", [1, 2, 5])
def test_local_threads_give_identical_results(base2, grid3, ds3, workers):
    """Any number of local threads: every chunk once, the same values bit for bit (more
    threads than chunks included)."""
    ds = fx.sweep(base2, grid3, chunk_size=7, measures=EVERY_MEASURE, progress=False, workers=workers)
    xr.testing.assert_identical(ds.drop_attrs(), ds3.drop_attrs())
    assert ds.attrs["n_edge_on"] == ds3.attrs["n_edge_on"]


def test_local_sweep_stopped_by_its_callback_leaves_no_thread_behind(base2, grid3):
    """An exception in the consumer (here the progress callback) cancels the queued chunks
    and joins the running ones before the error reaches the caller."""
    import threading

    def stop(chunk_id, done, total):
        raise KeyboardInterrupt

    before = {t for t in threading.enumerate() if t.name.startswith("flexaero-chunk")}
    with pytest.raises(KeyboardInterrupt):
        fx.sweep(base2, grid3, chunk_size=1, progress=False, workers=2, callback=stop)
    after = {t for t in threading.enumerate() if t.name.startswith("flexaero-chunk")}
    assert after <= before


# --------------------------------------------------------------------------- grid specs and CLI


@pytest.mark.parametrize("spec, expected", [
    ("linspace:90:180:3", [90.0, 135.0, 180.0]),
    ("linspace:-1:1:1", [-1.0]),
    ("geomspace:1:100:3", [1.0, 10.0, 100.0]),
    ("geomspace:-1:-100:3", [-1.0, -10.0, -100.0]),
    ("arange:0:1:0.5", [0.0, 0.5]),
    ("arange:1:0:-0.5", [1.0, 0.5]),
    ("values:3", [3.0]),
    ("values:1e-9, 2.5,-3", [1e-9, 2.5, -3.0]),
])
def test_parse_grid_spec(spec, expected):
    np.testing.assert_allclose(sweep_module.parse_grid_spec(spec), expected, rtol=1e-14)


@pytest.mark.parametrize("spec", [
    "linspace:1:2", "linspace:1:2:x", "linspace:1:2:0", "linspace:a:2:3", "linspace:1:inf:3",
    "geomspace:0:1:3", "geomspace:-1:1:3", "arange:0:1:0", "arange:0:1:-1", "values:", "values:1,,2",
    "logspace:1:2:3", "1,2,3", "",
])
def test_parse_grid_spec_rejects(spec):
    with pytest.raises(fx.SweepError, match="grid spec"):
        sweep_module.parse_grid_spec(spec)


def test_cli_sweep_writes_file_and_summary(tmp_path, capsys):
    out = tmp_path / "s.nc"
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.area=geomspace:0.1:300:4",
                       "--grid", "pair.neutral_angle=values:100,135,180", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert "12 points" in captured.out and "points/s" in captured.out and "% of 8 evaluated" in captured.out
    assert "4 edge-on" in captured.out and captured.err == ""
    ds = fx.load_dataset(out)
    assert list(ds.max_real_eigenvalue.dims) == ["body.area", "pair.neutral_angle"]
    reference = fx.sweep("paper_2boom", {"body.area": np.geomspace(0.1, 300, 4),
                                         "pair.neutral_angle": [100.0, 135.0, 180.0]}, progress=False)
    xr.testing.assert_identical(ds.drop_attrs(), reference.drop_attrs())


def test_cli_sweep_measures_by_name(tmp_path, capsys):
    out = tmp_path / "s.nc"
    argv = ["sweep", "paper_2boom", "--grid", "body.area=values:1,3", "--out", str(out), "--no-progress"]
    assert cli.main(argv + ["--measures", "deflection, doc"]) == 0
    assert "stable" not in capsys.readouterr().out  # no stability asked for: no stable fraction
    assert list(fx.load_dataset(out).data_vars) == ["static_deflection_deg", "log10_doc"]
    assert cli.main(argv + ["--measures", "stability,controllability"]) == 0
    capsys.readouterr()
    assert set(fx.load_dataset(out).data_vars) == {"max_real_eigenvalue", "eigenvalues", *SCALARS[1:],
                                                   "least_controllable_mode"}
    assert cli.main(argv + ["--measures", "kalman"]) == 2
    assert "unknown measure 'kalman'" in capsys.readouterr().err


def test_cli_sweep_csv_numpy_backend(tmp_path, capsys):
    out = tmp_path / "s.csv"
    status = cli.main(["sweep", "paper_2boom", "--grid", "booms[1].stiffness=arange:3:4.5:0.5",
                       "--out", str(out), "--backend", "numpy", "--chunk-size", "2", "--no-progress"])
    assert status == 0, capsys.readouterr().err
    assert len(out.read_text().splitlines()) == 1 + 3


@pytest.mark.parametrize("argument, match", [
    ("body.area=geomspace:0.1:300", "--grid 'body.area=geomspace:0.1:300'"),
    ("body.area=logspace:1:2:3", "unknown kind 'logspace'"),
    ("body.area", "expected PATH=SPEC"),
    ("=values:1", "expected PATH=SPEC"),
])
def test_cli_bad_spec_exits_2_naming_the_argument(argument, match, tmp_path, capsys):
    status = cli.main(["sweep", "paper_2boom", "--grid", argument, "--out", str(tmp_path / "s.nc")])
    err = capsys.readouterr().err
    assert status == 2
    assert "--grid" in err and match in err
    assert not (tmp_path / "s.nc").exists()


def test_cli_bad_path_value_and_extension_exit_2(tmp_path, capsys):
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.aera=values:1", "--out", str(tmp_path / "s.nc")])
    assert status == 2 and "body.aera" in capsys.readouterr().err
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.area=values:1,-1", "--out", str(tmp_path / "s.nc")])
    assert status == 2 and "body.area" in capsys.readouterr().err
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.area=values:1", "--out", str(tmp_path / "s.json")])
    assert status == 2 and "--out" in capsys.readouterr().err
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.area=values:1", "--grid", "body.area=values:2",
                       "--out", str(tmp_path / "s.nc")])
    assert status == 2 and "twice" in capsys.readouterr().err


# --------------------------------------------------------------------------- BLAS threads


def test_blas_thread_limit_restored_and_results_unchanged(base2, grid3, ds3, monkeypatch):
    controls = parallel.openblas_thread_controls()
    before = [getter() for getter, _ in controls]
    monkeypatch.setitem(__import__("sys").modules, "threadpoolctl", None)  # the ctypes fallback
    ds = fx.sweep(base2, grid3, chunk_size=7, measures=EVERY_MEASURE, progress=False)
    assert [getter() for getter, _ in controls] == before
    xr.testing.assert_identical(ds.drop_attrs(), ds3.drop_attrs())
    ds = fx.sweep(base2, grid3, chunk_size=7, measures=EVERY_MEASURE, progress=False, blas_threads=None)
    xr.testing.assert_identical(ds.drop_attrs(), ds3.drop_attrs())
