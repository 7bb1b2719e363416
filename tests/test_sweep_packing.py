"""A sweep chunk's parameters gathered from the grid's columns (packed once per sweep, kept in
the caller's ``scratch``) against the configuration route (a ``Config.with_values`` per chunk)
and against every point linearized from its own scalar configuration."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym.model import models as models_module
from flexaero_sym.sweeps import chunks

PARTS = ("stability", "deflection")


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


def chunked(cfg, grid, scratch, chunk_size):
    """Every chunk of the grid through evaluate_chunk with one scratch dict (or none)."""
    model = fx.model_for(cfg)
    items = [(path, np.asarray(values, dtype=np.float64)) for path, values in grid.items()]
    shape = tuple(len(values) for _, values in items)
    total = int(np.prod(shape))
    return [chunks.evaluate_chunk(model, cfg, items, shape, PARTS, None, start, min(start + chunk_size, total),
                                  scratch=scratch)
            for start in range(0, total, chunk_size)]


# Grids whose paths set disjoint columns (gathered), one derived value among them
# (body.inertia_xx and _zz are body.inertia / 2), and edge-on points (180 deg).
GATHERED = [
    {"body.inertia": [100.0, 11080.0, 25000.0], "boom_defaults.length": [5.0, 10.0, 14.0]},
    {"pair.neutral_angle": [100.0, 135.0, 180.0], "booms[1].stiffness": [0.5, 4.0], "body.area": [0.1, 3.0, 300.0]},
]
# Two paths setting one value (booms[0].neutral_angle overrides pair.neutral_angle): chunk by chunk.
OVERLAPPING = {"pair.neutral_angle": [100.0, 135.0, 170.0], "booms[0].neutral_angle": [120.0, 150.0]}


@pytest.mark.parametrize("grid", GATHERED + [OVERLAPPING], ids=["derived", "edge_on", "overlapping"])
def test_gathered_columns_give_the_configuration_route_bit_for_bit(grid):
    cfg = fx.load_config("paper_2boom")
    scratch = {}
    gathered, packed = chunked(cfg, grid, scratch, 5), chunked(cfg, grid, None, 5)
    assert (scratch["grid_columns"] is None) == (grid is OVERLAPPING)
    for (edge_on, arrays), (edge_on_ref, reference) in zip(gathered, packed):
        assert edge_on == edge_on_ref
        assert sorted(arrays) == sorted(reference)
        for name, value in arrays.items():
            np.testing.assert_array_equal(value, reference[name], err_msg=name)
    assert sum(edge_on for edge_on, _ in gathered) == (6 if "pair.neutral_angle" in grid and grid is not OVERLAPPING
                                                       else 0)


@pytest.mark.parametrize("grid", GATHERED + [OVERLAPPING], ids=["derived", "edge_on", "overlapping"])
def test_sweep_matches_each_point_linearized_alone(grid):
    cfg = fx.load_config("paper_2boom")
    ds = fx.sweep(cfg, grid, chunk_size=4, measures=PARTS, progress=False)
    model = fx.model_for(cfg)
    for index in np.ndindex(*ds.max_real_eigenvalue.shape):
        point = {path: float(ds[path].values[i]) for path, i in zip(grid, index)}
        booms = [cfg.with_values(point).value(f"booms[{b}].neutral_angle") for b in range(cfg.n_booms)]
        if any(abs(np.sin(np.radians(angle))) < 1e-9 for angle in booms):  # edge-on: masked
            assert np.isnan(ds.max_real_eigenvalue.values[index])
            continue
        lin = model.linearize(cfg.with_values(point))
        expected = np.sort_complex(np.linalg.eigvals(lin.A))
        np.testing.assert_allclose(ds.eigenvalues.values[index], expected, rtol=0,
                                   atol=1e-10 * np.abs(expected).max())
        np.testing.assert_allclose(ds.static_deflection_deg.values[index], lin.static_deflection(degrees=True),
                                   rtol=1e-10, atol=1e-12)


def test_a_derived_value_follows_its_source():
    """body.inertia_xx = inertia / 2 where the file does not give it: the gathered column moves
    with the swept inertia, as the configuration says it does."""
    cfg = fx.load_config("paper_2boom")
    swept = cfg.with_values({"body.inertia": np.array([100.0, 300.0])})
    np.testing.assert_array_equal(swept.value("body.inertia_xx"), [50.0, 150.0])
    scratch = {}
    chunked(cfg, {"body.inertia": [100.0, 300.0]}, scratch, 2)
    model = fx.model_for(cfg)
    column = model.parameter_names.index("I_xxb")
    p = scratch["grid_columns"].pack((np.array([0, 1]),))
    np.testing.assert_array_equal(p[:, column], [50.0, 150.0])


@pytest.mark.parametrize("grid", GATHERED, ids=["derived", "edge_on"])
def test_chunks_writing_into_the_result_give_the_returned_arrays(grid):
    """``out`` (the in-process sweep's result arrays): each chunk writes its rows there, edge-on
    rows NaN, and returns only what is not there; the same values as the returned route."""
    cfg = fx.load_config("paper_2boom")
    model = fx.model_for(cfg)
    items = [(path, np.asarray(values, dtype=np.float64)) for path, values in grid.items()]
    shape = tuple(len(values) for _, values in items)
    total = int(np.prod(shape))
    out = {"eigenvalues": np.full((total, 6), 7.0 + 0j), "static_deflection_deg": np.full((total, 3), 7.0)}
    scratch = {}
    for start, (edge_on_ref, reference) in zip(range(0, total, 5), chunked(cfg, grid, None, 5)):
        stop = min(start + 5, total)
        edge_on, arrays = chunks.evaluate_chunk(model, cfg, items, shape, PARTS, None, start, stop,
                                                scratch=scratch, out=out)
        assert edge_on == edge_on_ref
        assert sorted(arrays) == ["max_real_eigenvalue", "n_eigen_fallback"]
        np.testing.assert_array_equal(arrays["max_real_eigenvalue"], reference["max_real_eigenvalue"])
        for name, array in out.items():
            np.testing.assert_array_equal(array[start:stop], reference[name], err_msg=name)
    assert not (out["eigenvalues"] == 7.0).any()  # every row written

