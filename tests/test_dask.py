"""Tests for flexaero_sym.sweeps.executors: process-pool and dask sweeps, the resumable zarr store,
and dask staying optional.

Runs against a real ``dask.distributed.LocalCluster`` (2 worker processes, 1 thread each,
on 127.0.0.1); skipped as a whole where distributed (the ``dask`` extra) is not installed.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import warnings

import numpy as np
import pytest
import xarray as xr

from conftest import require, subprocess_env, unoptimized_compiler

distributed = require("distributed", "dask")
require("zarr", "dask")

import flexaero_sym as fx  # noqa: E402
from flexaero_sym import cli  # noqa: E402
from flexaero_sym.sweeps import executors, store  # noqa: E402
from flexaero_sym.model import models as models_module  # noqa: E402

# Three dimensions with edge-on neutral angles (0 and 180 deg): 90 points, 13 chunks of 7.
GRID = {
    "body.area": np.geomspace(0.1, 300.0, 6),
    "pair.neutral_angle": np.array([0.0, 60.0, 100.0, 135.0, 180.0]),
    "booms[1].stiffness": np.array([2.0, 4.0, 7.5]),
}
CHUNK = 7
EVERY_MEASURE = ("stability", "deflection", "controllability")  # the default leaves controllability out
N_CHUNKS = -(-90 // CHUNK)


@pytest.fixture(scope="module", autouse=True)
def private_c_cache(tmp_path_factory):
    """The C kernels in this module's own cache (inherited by the worker processes): the run's
    cache may receive another xdist worker's libraries while a test here lists its files."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler (cc): the sweep's default backend is C")
    folder = tmp_path_factory.mktemp("dask_xdg_cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(folder))
        mp.delenv("CC", raising=False)
        # compiled anew here, so at -O0 (2.5 s less): the libraries only need to run
        mp.setenv("CC", str(unoptimized_compiler(tmp_path_factory.mktemp("dask_cc"))))
        mp.setattr(models_module, "LOADED_MODELS", {})
        yield folder


@pytest.fixture(scope="module")
def base2():
    return fx.load_config("paper_2boom")


@pytest.fixture(scope="module")
def reference(base2):
    """The in-process sweep every executor must reproduce exactly."""
    return fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False)


@pytest.fixture(scope="module")
def cluster(private_c_cache, reference):
    # reference first: the client has compiled the C library before any worker starts
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        yield cluster


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster, set_as_default=False) as client:
        yield client


@pytest.fixture
def two_workers(client):
    """Every test starts with both workers up (the kill test restarts one)."""
    client.wait_for_workers(2)
    return client


class Stop(Exception):
    """Raised by a callback: the sweep stops as if killed."""


def stop_after(k, seen):
    """A callback recording chunk ids that stops the sweep once `k` chunks are recorded."""
    def callback(chunk_id, n_done, n_chunks):
        seen.append(chunk_id)
        if len(seen) >= k:
            raise Stop(chunk_id)
    return callback


def recorder(seen):
    return lambda chunk_id, n_done, n_chunks: seen.append(chunk_id)


# --------------------------------------------------------------------------- identical results


def test_dask_identical_to_in_process(base2, reference, two_workers, private_c_cache):
    libraries = sorted((private_c_cache / "flexaero-sym" / "c").glob("*/*.so"))
    mtimes = [p.stat().st_mtime_ns for p in libraries]
    seen = []
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, executor="dask", scheduler=two_workers,
                  callback=recorder(seen))
    xr.testing.assert_identical(ds, reference)  # values, coordinates and attributes, exactly
    assert sorted(seen) == list(range(N_CHUNKS))
    # workers found the client's compiled library: nothing was compiled again
    assert sorted((private_c_cache / "flexaero-sym" / "c").glob("*/*.so")) == libraries
    assert [p.stat().st_mtime_ns for p in libraries] == mtimes
    # BLAS is limited to one thread in the workers
    info = two_workers.run(lambda: __import__("threadpoolctl").threadpool_info())
    blas = [lib for libs in info.values() for lib in libs if lib["user_api"] == "blas"]
    assert blas and all(lib["num_threads"] == 1 for lib in blas)


def test_dask_by_address_into_store(base2, reference, two_workers, cluster, tmp_path):
    out = tmp_path / "sweep.zarr"
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, executor="dask",
                  scheduler=cluster.scheduler_address, out=out)
    xr.testing.assert_identical(ds, reference)
    xr.testing.assert_identical(fx.load_dataset(out), reference)
    import zarr

    group = zarr.open_group(str(out), mode="r")
    progress = group[store.PROGRESS_GROUP]
    assert bool(np.all(progress["completed"][:])) and progress["completed"].shape == (N_CHUNKS,)
    assert int(np.sum(progress["chunk_n_edge_on"][:])) == reference.attrs["n_edge_on"] == 36
    assert progress.attrs["flexaero_store"] == store.STORE_FORMAT
    # the variables have the grid's dimensions, in zarr chunks of contiguous flat runs
    assert group["max_real_eigenvalue"].chunks == store.grid_chunks((6, 5, 3), CHUNK) == (1, 2, 3)
    assert group["eigenvalues_real"].chunks == (1, 2, 3, 6)
    np.testing.assert_array_equal(group["max_real_eigenvalue"][:], reference.max_real_eigenvalue.values)


def test_processes_identical_to_in_process(base2, reference, tmp_path):
    """The default pool (two processes, chunks coming back in any order) into a store, then
    a pool of the given size (one: each started process imports the package, seconds)."""
    seen = []
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, executor="processes",
                  out=tmp_path / "p.zarr", callback=recorder(seen))
    xr.testing.assert_identical(ds, reference)
    assert sorted(seen) == list(range(N_CHUNKS))
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, executor="processes", workers=1)
    xr.testing.assert_identical(ds, reference)


def test_gas_surface_model_reaches_the_workers(two_workers):
    """Workers load the kernels of the configuration's gas-surface model, as the client does."""
    data = fx.load_config("paper_2boom").to_dict()
    data["gas_surface"] = {"model": "sentman", "energy_accommodation": 0.9, "wall_temperature_ratio": 0.3}
    cfg = fx.load_config(data)
    grid = {"body.area": [1.0, 3.0, 5.0], "gas_surface.energy_accommodation": [0.5, 0.9]}
    kw = {"chunk_size": 2, "progress": False, "backend": "numpy"}  # numpy: no compiling in this test
    reference = fx.sweep(cfg, grid, **kw)
    paper = fx.sweep("paper_2boom", {"body.area": [1.0, 3.0, 5.0]}, **kw)
    assert not np.allclose(reference.max_real_eigenvalue.values[:, 1], paper.max_real_eigenvalue.values)
    for executor, extra in (("dask", {"scheduler": two_workers}), ("processes", {"workers": 1})):
        ds = fx.sweep(cfg, grid, executor=executor, **extra, **kw)
        xr.testing.assert_identical(ds, reference)


def test_local_store_identical(base2, reference, tmp_path):
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, out=tmp_path / "l.zarr")
    xr.testing.assert_identical(ds, reference)
    # a finished store: nothing left to evaluate, the same dataset again
    seen = []
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, out=tmp_path / "l.zarr",
                  callback=recorder(seen))
    assert seen == []
    xr.testing.assert_identical(ds, reference)


@pytest.mark.parametrize("executor", ["local", "processes"])
def test_store_opens_with_open_zarr_as_the_netcdf_grid(base2, executor, tmp_path):
    """The finished store, opened by plain xarray, is the grid NetCDF stores: the same
    dimensions, coordinates (with attributes), variables (complex ones as _real/_imag
    halves) and dataset attributes, and no warning (the metadata is consolidated)."""
    grid = {"body.area": np.geomspace(0.1, 300.0, 4), "pair.neutral_angle": [100.0, 135.0, 180.0]}
    kw = {"chunk_size": 5, "measures": EVERY_MEASURE, "progress": False}  # 5: chunks share zarr chunks
    fx.save_dataset(fx.sweep(base2, grid, **kw), tmp_path / "s.nc")
    fx.sweep(base2, grid, executor=executor, out=tmp_path / "s.zarr", **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        stored = xr.open_zarr(tmp_path / "s.zarr")
    with xr.open_dataset(tmp_path / "s.nc") as netcdf:
        # identical: values, dims, coordinates and all attributes.  (xarray compares values,
        # not dtypes: the scipy netCDF3 writer keeps mode as int32 and angle as object.)
        xr.testing.assert_identical(stored, netcdf)
        assert stored.attrs["n_edge_on"] == netcdf.attrs["n_edge_on"] == 4
        assert "least_controllable_mode_imag" in stored and stored.eigenvalues_real.dims[:2] == tuple(grid)


# --------------------------------------------------------------------------- a worker dies


def test_worker_killed_mid_sweep(base2, two_workers, tmp_path):
    """30 chunks of 400 points; once three are recorded, SIGKILL a worker (preferably one
    with a chunk in hand).

    The nanny restarts it, the scheduler runs again what was lost with it (chunks in hand or
    results not yet gathered), and every chunk is recorded exactly once with the in-process
    values. How much the kill takes away depends on how fast this machine is at that moment,
    so only what must hold in every case is asserted: no chunk lost, none recorded twice,
    the values identical, the worker replaced."""
    grid = {"body.area": np.geomspace(0.1, 300.0, 120), "pair.neutral_angle": np.linspace(95.0, 175.0, 100)}
    reference = fx.sweep(base2, grid, chunk_size=400, progress=False)
    pids = two_workers.run(os.getpid)
    killed = {}

    def callback(chunk_id, n_done, n_chunks):
        seen.append(chunk_id)
        if len(seen) == 3:
            busy = [w for w, keys in two_workers.processing().items() if keys and w in pids]
            killed["worker"] = (busy or sorted(pids))[0]
            os.kill(pids[killed["worker"]], signal.SIGKILL)

    seen = []
    out = tmp_path / "kill.zarr"
    ds = fx.sweep(base2, grid, chunk_size=400, progress=False, executor="dask", scheduler=two_workers,
                  out=out, callback=callback)
    assert killed  # the kill happened mid-sweep
    assert sorted(seen) == list(range(30))  # none lost, none recorded twice
    xr.testing.assert_identical(ds, reference)
    import zarr

    assert bool(np.all(zarr.open_group(str(out), mode="r")[store.PROGRESS_GROUP]["completed"][:]))
    two_workers.wait_for_workers(2)
    assert killed["worker"] not in two_workers.scheduler_info()["workers"]  # a new process took over


# --------------------------------------------------------------------------- resume


@pytest.mark.parametrize("first, then", [("local", "dask"), ("dask", "local"), ("processes", "local")])
def test_resume_after_interruption(base2, reference, two_workers, tmp_path, first, then):
    out = tmp_path / "resume.zarr"
    # one process is enough to be interrupted (two, chunks out of order: the test above)
    kw = {"scheduler": two_workers} if first == "dask" else {"workers": 1} if first == "processes" else {}
    seen = []
    with pytest.raises(Stop):
        fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, out=out, executor=first,
                 callback=stop_after(4, seen), **kw)
    import zarr

    completed = np.asarray(zarr.open_group(str(out), mode="r")[store.PROGRESS_GROUP]["completed"][:])
    assert completed.sum() == 4 and sorted(np.flatnonzero(completed)) == sorted(seen)
    with pytest.raises(ValueError, match="unfinished sweep store .4 of 13 chunks"):
        fx.load_dataset(out)
    resumed = []
    kw = {"scheduler": two_workers} if then == "dask" else {}
    ds = fx.sweep(base2, GRID, chunk_size=CHUNK, measures=EVERY_MEASURE, progress=False, out=out, executor=then,
                  callback=recorder(resumed), **kw)
    assert sorted(seen + resumed) == list(range(N_CHUNKS))  # only the missing chunks ran
    xr.testing.assert_identical(ds, reference)


def test_store_of_another_sweep_is_refused(base2, tmp_path):
    out = tmp_path / "s.zarr"
    small = {"body.area": [1.0, 2.0, 3.0]}
    fx.sweep(base2, small, chunk_size=2, measures=("stability",), progress=False, out=out)
    cases = [
        ((base2, {"body.area": [1.0, 2.0, 4.0]}), {}, "grid"),
        ((base2, small), {"chunk_size": 1}, "chunk_size"),
        ((base2.with_values({"body.cd0": 2.5}), small), {}, "config"),
        ((base2, small), {"measures": ("deflection",)}, "measures"),
        ((base2, small), {"backend": "numpy"}, "backend"),
    ]
    for args, extra, what in cases:
        kw = {"chunk_size": 2, "measures": ("stability",), **extra}
        with pytest.raises(fx.SweepStoreError, match=f"different sweep .its {what}"):
            fx.sweep(*args, progress=False, out=out, **kw)
    (tmp_path / "other.zarr").mkdir()
    (tmp_path / "other.zarr" / "x.txt").write_text("not a store")
    with pytest.raises(ValueError, match="not a flexaero-sym sweep store"):
        fx.sweep(base2, small, progress=False, out=tmp_path / "other.zarr")
    with pytest.raises(ValueError, match="ends in .zarr"):
        fx.sweep(base2, small, progress=False, out=tmp_path / "s.nc")


def test_bad_executor_arguments(base2):
    grid = {"body.area": [1.0]}
    with pytest.raises(fx.SweepError, match="executor must be one of"):
        fx.sweep(base2, grid, executor="threads")
    with pytest.raises(ValueError, match="scheduler= is for executor='dask'"):
        fx.sweep(base2, grid, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ValueError, match="workers must be"):
        fx.sweep(base2, grid, workers=0)  # the local executor's threads
    with pytest.raises(ValueError, match="workers must be"):
        fx.sweep(base2, grid, executor="processes", workers=0)


def test_unreachable_scheduler_is_a_clear_error(base2):
    import socket

    import dask

    with socket.socket() as sock:  # a free loopback port, closed again: nobody listens there
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(fx.ExecutorError, match=f"cannot reach the dask scheduler at tcp://127.0.0.1:{port}"):
            fx.sweep(base2, {"body.area": [1.0]}, executor="dask", scheduler=f"tcp://127.0.0.1:{port}")


# --------------------------------------------------------------------------- CLI


def test_cli_dask_scheduler_into_store_and_resume(reference, cluster, two_workers, tmp_path, capsys):
    out = tmp_path / "cli.zarr"
    argv = ["sweep", "paper_2boom", "--grid", "body.area=geomspace:0.1:300:6",
            "--grid", "pair.neutral_angle=values:0,60,100,135,180",
            "--grid", "booms[1].stiffness=values:2,4,7.5", "--chunk-size", str(CHUNK),
            "--measures", ",".join(EVERY_MEASURE),
            "--out", str(out), "--executor", "dask", "--scheduler", cluster.scheduler_address,
            "--no-progress"]
    status = cli.main(argv)
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert "sweep of 90 points" in captured.out and str(out) in captured.out
    xr.testing.assert_identical(fx.load_dataset(out), reference)
    assert cli.main(argv[:-5] + ["--executor", "processes", "--no-progress"]) == 0  # finished: resumes to the end
    capsys.readouterr()
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.area=values:1", "--out", str(tmp_path / "x.nc"),
                       "--scheduler", cluster.scheduler_address])
    assert status == 2 and "scheduler= is for executor='dask'" in capsys.readouterr().err
    status = cli.main(["sweep", "paper_2boom", "--grid", "body.area=values:1,2", "--out", str(out)])
    assert status == 2 and "different sweep" in capsys.readouterr().err


# --------------------------------------------------------------------------- dask stays optional

NO_DASK = r"""
import sys
sys.modules["dask"] = None
sys.modules["distributed"] = None
import numpy as np
import xarray as xr
import flexaero_sym as fx

if __name__ == "__main__":
    grid = {"body.area": [0.5, 1.0, 3.0], "pair.neutral_angle": [100.0, 180.0]}
    ref = fx.sweep("paper_2boom", grid, chunk_size=2, progress=False)
    assert ref.attrs["n_edge_on"] == 3
    procs = fx.sweep("paper_2boom", grid, chunk_size=2, progress=False, executor="processes", workers=1)
    xr.testing.assert_identical(procs, ref)
    try:
        import zarr  # noqa: F401
    except ImportError:
        pass
    else:
        stored = fx.sweep("paper_2boom", grid, chunk_size=2, progress=False, out=sys.argv[1])
        xr.testing.assert_identical(stored, ref)
    try:
        fx.sweep("paper_2boom", grid, executor="dask")
    except ImportError as exc:
        assert "pip install 'flexaero-sym[dask]'" in str(exc), exc
    else:
        raise AssertionError("executor='dask' without dask did not raise")
    # and the command line says how to install it
    import contextlib
    import io

    from flexaero_sym.cli import main

    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):
        status = main(["sweep", "paper_2boom", "--grid", "body.area=values:1", "--out", sys.argv[2],
                       "--executor", "dask"])
    assert status == 2 and "pip install 'flexaero-sym[dask]'" in stderr.getvalue(), (status, stderr.getvalue())
    assert sys.modules["dask"] is None and sys.modules["distributed"] is None
    print("no-dask ok")
"""


def test_everything_but_dask_works_without_dask(tmp_path, c_cache):
    script = tmp_path / "no_dask.py"
    script.write_text(NO_DASK)
    env = subprocess_env(XDG_CACHE_HOME=str(c_cache))
    env.pop("CC")  # the run's cache: the libraries of the default compiler, not this module's -O0 ones
    result = subprocess.run([sys.executable, str(script), str(tmp_path / "nodask.zarr"), str(tmp_path / "d.nc")],
                            cwd=tmp_path, env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "no-dask ok" in result.stdout
