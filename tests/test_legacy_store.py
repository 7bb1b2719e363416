"""Sweep stores written before the subpackage layout still resume and load.

``tests/data/legacy_store`` was written by the package as it was before the move
(``write_stores.py`` there, version in ``sweep.json``): a store stopped after its first of
three chunks, the same sweep finished, and its NetCDF file.  The current code must accept the
stopped store as the same sweep, evaluate only the two missing chunks, and give the grid the
finished store holds; the finished store and the NetCDF file must load as that grid too.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from conftest import require

import flexaero_sym as fx

require("zarr", "dask")

DATA = Path(__file__).parent / "data" / "legacy_store"
SWEEP = json.loads((DATA / "sweep.json").read_text())
# where and by which version it was written: not part of the result
VOLATILE = {"config_source", "flexaero_version"}
#: Controllability measures of an exactly uncontrollable craft, and the bound below which each
#: is zero to round-off (log10 of the normalized Kalman determinant; the others in their units).
ROUND_OFF = {"log10_doc": -14.0, "pbh_min_sigma": 1e-12, "gramian_lambda_min": 1e-12,
             "gramian_n_over_trace_inv": 1e-12, "gramian_det_root": 1e-8}


def assert_same_grid(ds, expected):
    assert set(ds.data_vars) == set(expected.data_vars)
    for name in expected.coords:
        np.testing.assert_array_equal(ds[name].values, expected[name].values)
    for name, var in expected.data_vars.items():
        assert ds[name].dims == var.dims, name
        actual, wanted = ds[name].values, var.values
        if name in ROUND_OFF:
            # paper_2boom's booms are mirror images: the craft is exactly uncontrollable and
            # these measures are round-off, which both builds must report as such (their
            # digits are not a property of the sweep)
            floor = ROUND_OFF[name]
            assert (wanted < floor).all() and (actual < floor).all(), name
            continue
        # values that are zero up to round-off (a symmetric craft's hub deflection) differ by
        # ~1e-15 of the variable's scale between builds of the same kernels
        scale = float(np.max(np.abs(np.nan_to_num(wanted)), initial=0.0))
        np.testing.assert_allclose(actual, wanted, rtol=1e-12, atol=1e-13 * scale, err_msg=name)
        assert ds[name].attrs == var.attrs, name
    strip = lambda attrs: {k: v for k, v in attrs.items() if k not in VOLATILE}
    assert strip(ds.attrs) == strip(expected.attrs)


@pytest.fixture(scope="module")
def finished():
    return fx.load_dataset(DATA / "complete.zarr")


def test_finished_store_and_netcdf_load_as_the_same_grid(finished):
    assert finished.sizes["atmosphere.density"] == 2 and finished.sizes["boom_defaults.length"] == 3
    assert finished.attrs["n_edge_on"] == 0
    assert np.iscomplexobj(finished["eigenvalues"].values)  # complex parts joined back
    assert_same_grid(fx.load_dataset(DATA / "complete.nc"), finished)


def test_stopped_store_resumes_only_its_missing_chunks(finished, tmp_path):
    out = tmp_path / "partial.zarr"
    shutil.copytree(DATA / "partial.zarr", out)
    ran = []
    with pytest.warns(UserWarning, match="before sweeps identified the model by its kernel contract"):
        ds = fx.sweep(SWEEP["config"], SWEEP["grid"], out=out, callback=lambda i, done, n: ran.append(i),
                      **SWEEP["args"])
    assert sorted(ran) == [1, 2]  # chunk 0 was recorded by the earlier code
    assert_same_grid(ds, finished)
    assert_same_grid(fx.load_dataset(out), finished)
    # plain xarray sees the same labelled grid in both stores (complex parts split)
    # (the round-off measures are checked above: they have no digits to compare)
    plain = lambda path: xr.open_zarr(path).load().drop_attrs().drop_vars(list(ROUND_OFF), errors="ignore")
    xr.testing.assert_allclose(plain(out), plain(DATA / "complete.zarr"))


def test_finished_store_resumes_with_nothing_to_do(finished, tmp_path):
    out = tmp_path / "complete.zarr"
    shutil.copytree(DATA / "complete.zarr", out)
    ran = []
    with pytest.warns(UserWarning, match="kernel contract"):
        ds = fx.sweep(SWEEP["config"], SWEEP["grid"], out=out, callback=lambda i, done, n: ran.append(i),
                      **SWEEP["args"])
    assert ran == []
    assert_same_grid(ds, finished)


def test_a_legacy_store_of_another_grid_is_still_refused(tmp_path):
    out = tmp_path / "partial.zarr"
    shutil.copytree(DATA / "partial.zarr", out)
    grid = {**SWEEP["grid"], "boom_defaults.length": [8.0, 10.0, 13.0]}
    with pytest.raises(fx.SweepStoreError, match="grid"):
        fx.sweep(SWEEP["config"], grid, out=out, **SWEEP["args"])

