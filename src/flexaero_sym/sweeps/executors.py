"""Where a sweep's chunks are evaluated, and the resumable sweep store.

:func:`flexaero_sym.sweep` cuts the flattened grid into chunks of
:func:`~flexaero_sym.sweeps.sweep.default_chunk_size` points (chunk ``i`` is the flat, C-order
points ``i * chunk_size`` up to ``(i + 1) * chunk_size``) and hands the chunk ids to one of
the executors here; each yields ``(chunk_id, n_edge_on, arrays)`` as chunks finish, in
any order.  Every executor evaluates a chunk with the same function
(:func:`flexaero_sym.sweeps.chunks.evaluate_chunk`), so the results are bit-for-bit the same.

``"local"``
    In this process (the default), on ``workers`` threads (default :func:`local_threads`,
    the usable CPUs up to 8): the generated kernels and LAPACK release the GIL, so the
    threads run on separate cores; at most ``workers + 1`` chunks are in flight.
``"processes"``
    A :class:`concurrent.futures.ProcessPoolExecutor` of ``workers`` (default 2)
    processes, started with ``spawn``; the plan is sent once per process.
``"dask"``
    One ``dask.distributed`` task per chunk, on the cluster at ``scheduler`` (an address
    or a :class:`distributed.Client`) or on a ``LocalCluster`` of ``workers`` (default 2)
    single-threaded processes on 127.0.0.1.  A task lost with its worker is run again by
    the scheduler; the client records each chunk once.  Needs
    ``pip install 'flexaero-sym[dask]'``; nothing else in the package imports dask.

In a worker process the generated model is loaded once (:func:`load_model` caches per
process; the client compiles the C kernels before submitting, so workers sharing its cache
find the library), and BLAS is limited to ``blas_threads`` (default 1) for the life of the
process.

:class:`SweepStore` is the ``.zarr`` directory of ``sweep(..., out=...)``: the client
writes each finished chunk's points, then marks the chunk completed, so a sweep killed at
any moment and started again with the same ``out`` evaluates only the chunks not marked.
Its root group is the result as :func:`flexaero_sym.save_dataset` writes NetCDF, so a
finished store opened with plain ``xarray.open_zarr`` is the same labelled grid as the
NetCDF file opened with ``xarray.open_dataset``; the bookkeeping is in a subgroup, which
xarray does not open.  Layout (zarr format 2)::

    <grid path>, mode, angle   coordinates, with their attributes
    <variable>                 (<grid paths>[, mode | angle])  float64; complex ones as
                               <variable>_real / <variable>_imag (attribute
                               flexaero_complex_part), as in NetCDF
    attrs                      the dataset's attributes and flexaero_variable_order;
                               n_edge_on once finished
    flexaero_sweep/            the bookkeeping subgroup (PROGRESS_GROUP)
        chunk_n_edge_on (chunk)  int64, edge-on points per chunk
        completed       (chunk)  bool, written after the chunk's data
        attrs: flexaero_store ("sweep/2"), flexaero_sweep_hash (sha256 of the definition),
               flexaero_sweep_definition (JSON), n_points, n_chunks, chunk_size

A sweep chunk is a run of the flat (C-order) points, that is a set of grid indices,
written with a zarr coordinate selection.  The zarr chunks of the variables are also runs
of the flat points (:func:`grid_chunks`), so a sweep chunk touches only a few of them.
When every chunk is marked, :meth:`SweepStore.finish` records ``n_edge_on`` and
consolidates the metadata.  :func:`flexaero_sym.load_dataset` reads a finished store back
into the dataset ``sweep`` returns.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .chunks import (
    COMPLEX_VARIABLES,
    BlasThreads,
    evaluate_chunk,
)
from ..config.configuration import json_ready, load_config
from ..errors import ExecutorError, OptionalDependencyError, SweepError, SweepStoreError
from ..model.models import load_model
from ..validation import integer

__all__ = [
    "DEFAULT_WORKERS",
    "EXECUTORS",
    "MAX_LOCAL_THREADS",
    "PROGRESS_GROUP",
    "STORE_FORMAT",
    "ZARR_FORMAT",
    "SweepPlan",
    "SweepStore",
    "SweepStoreError",
    "check_executor",
    "dask_client",
    "grid_chunks",
    "import_distributed",
    "local_threads",
    "map_tasks",
    "run",
    "run_chunk",
]

#: Names accepted by ``sweep(..., executor=...)``.
EXECUTORS = ("local", "processes", "dask")
#: Worker processes of ``"processes"`` and of the default dask ``LocalCluster``.
DEFAULT_WORKERS = 2
#: Most threads of the default ``"local"`` executor (each holds a chunk in memory).
MAX_LOCAL_THREADS = 8
#: Value of the ``flexaero_store`` attribute of a sweep store (bumped on layout changes).
STORE_FORMAT = "sweep/2"
#: The store's subgroup of chunk bookkeeping; ``xarray.open_zarr`` does not see subgroups.
PROGRESS_GROUP = "flexaero_sweep"
#: zarr format of the store: version 2, where consolidated metadata and fixed-length
#: strings (the ``angle`` labels) are part of the specification (zarr 3 warns on both).
ZARR_FORMAT = 2
DASK_HINT = "pip install 'flexaero-sym[dask]'"


# --------------------------------------------------------------------------- plan


def _manifest_hash(directory) -> str:
    return hashlib.sha256((Path(directory) / "manifest.json").read_bytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class SweepPlan:
    """Everything a worker needs to evaluate any chunk of one sweep (small, picklable).

    Attributes
    ----------
    config : dict
        The base configuration as plain JSON data (``Config.to_dict``).
    items : tuple of (str, numpy.ndarray)
        The grid: paths and their 1-D values, in dimension order.
    key : str
        SHA-256 of :meth:`definition`: what a store is checked against on resume.
    """

    config: dict
    n_booms: int
    gas_surface: str
    backend: str
    model_hash: str
    items: tuple
    parts: tuple
    shape: tuple
    total: int
    chunk_size: int
    horizon: float | None
    blas_threads: int | None
    controller: dict | None = None  # a fixed design (Controller.to_dict) for the closed loop
    inputs: tuple | None = None  # the wheels the controllability measures see (None: all)
    kind: str = "planar"  # [model] kind of the configuration (its model folder)

    @classmethod
    def build(cls, cfg, items, parts, *, model, backend, chunk_size, horizon, blas_threads, controller=None,
              inputs=None):
        shape = tuple(len(v) for _, v in items)
        return cls(config=json_ready(cfg.to_dict()), n_booms=int(cfg.n_booms),
                   gas_surface=str(cfg.gas_surface["model"]), backend=backend,
                   model_hash=_manifest_hash(model.directory),
                   items=tuple((p, np.array(v, dtype=np.float64)) for p, v in items),
                   parts=tuple(parts), shape=shape, total=int(np.prod(shape, dtype=np.int64)),
                   chunk_size=int(chunk_size), horizon=None if horizon is None else float(horizon),
                   blas_threads=blas_threads, controller=controller,
                   inputs=None if inputs is None else tuple(inputs), kind=cfg.kind)

    @cached_property
    def key(self) -> str:
        """sha256 of :meth:`definition`: the store's identity and the workers' cache key.

        Computed on first use, not at build: printing a 10⁶-point grid as JSON costs as
        long as evaluating a tenth of the sweep, and an in-process sweep without a store
        never needs it (``run`` computes it before a plan is shipped to workers).
        """
        return hashlib.sha256(json.dumps(self.definition(), sort_keys=True).encode()).hexdigest()

    def definition(self) -> dict:
        """What determines the result: equal definitions give identical datasets."""
        definition = {
            "format": STORE_FORMAT,
            "n_booms": self.n_booms,
            "gas_surface": self.gas_surface,
            "backend": self.backend,
            "model": self.model_hash,
            "config": self.config,
            "grid": [[path, values.tolist()] for path, values in self.items],
            "measures": list(self.parts),
            "chunk_size": self.chunk_size,
            "horizon": self.horizon,
            "operating_point": "neutral",
        }
        if self.controller is not None:  # only then: earlier stores keep their hash
            definition["controller"] = self.controller
        if self.inputs is not None:
            definition["inputs"] = list(self.inputs)
        return definition

    @property
    def n_chunks(self) -> int:
        return -(-self.total // self.chunk_size)

    def bounds(self, chunk_id: int) -> tuple[int, int]:
        """Flat point range ``[start, stop)`` of a chunk.

        Parameters
        ----------
        chunk_id : int
            Chunk index.
        """
        start = int(chunk_id) * self.chunk_size
        return start, min(start + self.chunk_size, self.total)

    def size(self, chunk_id: int) -> int:
        """Number of points of a chunk.

        Parameters
        ----------
        chunk_id : int
            Chunk index.
        """
        start, stop = self.bounds(chunk_id)
        return stop - start


# --------------------------------------------------------------------------- workers


def _plan_model(plan: SweepPlan):
    """The plan's generated model in this process (loaded and, for C, compiled once)."""
    return load_model(plan.n_booms, backend=plan.backend, gas_surface=plan.gas_surface, kind=plan.kind)


#: Per-process state of a worker: base configurations by plan key, manifest hashes, the
#: BLAS limit applied, and the plan of a process-pool worker.
_WORKER = {"configs": {}, "manifests": {}, "blas": None, "plan": None}


def _worker_blas(limit) -> None:
    """Limit BLAS threads for the rest of this (worker) process's life."""
    if limit is None or _WORKER["blas"] == limit:
        return
    BlasThreads(limit).__enter__()  # kept: the worker process exists to run chunks
    _WORKER["blas"] = limit


def run_chunk(plan: SweepPlan, chunk_id: int):
    """Evaluate one chunk in a worker process: ``(chunk_id, n_edge_on, arrays)``.

    The model and the base configuration are built once per process (and per plan).

    Parameters
    ----------
    plan : SweepPlan
    chunk_id : int

    Returns
    -------
    (int, int, dict)
        The chunk id, its edge-on points and its arrays
        (:func:`flexaero_sym.sweeps.chunks.evaluate_chunk`).

    Raises
    ------
    ExecutorError
        If this process's generated model differs from the client's (manifest hash).
    """
    model = _plan_model(plan)
    directory = str(model.directory)
    if directory not in _WORKER["manifests"]:
        _WORKER["manifests"][directory] = _manifest_hash(directory)
    if _WORKER["manifests"][directory] != plan.model_hash:
        raise ExecutorError(
            f"worker {os.uname().nodename} pid {os.getpid()}: its generated model {directory} differs "
            f"from the client's (manifest hash); install the same flexaero-sym and generated/ on every worker")
    configs = _WORKER["configs"]
    if plan.key not in configs:
        if len(configs) > 8:
            configs.clear()
        configs[plan.key] = load_config(plan.config)
    _worker_blas(plan.blas_threads)
    start, stop = plan.bounds(chunk_id)
    n_edge_on, arrays = evaluate_chunk(model, configs[plan.key], plan.items, plan.shape, plan.parts,
                                        plan.horizon, start, stop, plan.controller, plan.inputs)
    return int(chunk_id), n_edge_on, arrays


def _init_process(plan: SweepPlan) -> None:
    _WORKER["plan"] = plan
    _plan_model(plan)
    _worker_blas(plan.blas_threads)


def _process_chunk(chunk_id: int):
    return run_chunk(_WORKER["plan"], chunk_id)


# --------------------------------------------------------------------------- executors


def import_distributed():
    """The ``distributed`` module, or an :class:`OptionalDependencyError` naming the extra."""
    try:
        import distributed
    except ImportError as exc:
        raise OptionalDependencyError(
            f"executor='dask' needs dask.distributed, which is not installed: {DASK_HINT}") from exc
    return distributed


def check_executor(executor, scheduler, workers) -> None:
    """Validate ``executor``, ``scheduler`` and ``workers`` before any work starts.

    Parameters
    ----------
    executor, scheduler, workers
        As for :func:`flexaero_sym.sweeps.sweep.sweep`.

    Raises
    ------
    SweepError
        For an unknown executor or arguments that do not go with it.
    OptionalDependencyError
        For ``executor="dask"`` without dask.distributed.

    Examples
    --------
    >>> check_executor("processes", None, 2)
    >>> check_executor("local", None, 0)
    Traceback (most recent call last):
    ...
    flexaero_sym.errors.SweepError: workers must be an integer >= 1, got 0
    """
    if executor not in EXECUTORS:
        raise SweepError(f"executor must be one of {', '.join(map(repr, EXECUTORS))}, got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise SweepError(f"scheduler= is for executor='dask', not {executor!r}")
    if workers is not None:
        integer(workers, "workers", error=SweepError)
        if scheduler is not None:
            raise SweepError("workers= sizes the default dask LocalCluster; a scheduler= cluster has its own")
    if executor == "dask":
        import_distributed()


def run(plan: SweepPlan, chunk_ids, *, executor="local", scheduler=None, workers=None, model=None,
        cfg=None):
    """Evaluate the chunks ``chunk_ids``: an iterator of ``(chunk_id, n_edge_on, arrays)``.

    Results come as chunks finish (any order).  Closing the iterator early (or an
    exception in the consumer) cancels the chunks not yet started and shuts the workers
    (and a cluster it started) down.

    Parameters
    ----------
    plan : SweepPlan
    chunk_ids : iterable of int
    executor : {"local", "processes", "dask"}, optional
    scheduler : str or distributed.Client, optional
    workers : int, optional
        As for :func:`flexaero_sym.sweeps.sweep.sweep`.
    model, cfg : optional
        The client's model and base configuration, used by ``"local"`` (built from the
        plan when not given).

    Returns
    -------
    iterator of (int, int, dict)
        As :func:`run_chunk`.
    """
    chunk_ids = [int(i) for i in chunk_ids]
    if executor == "local":
        return _local(plan, chunk_ids, model, cfg, local_threads() if workers is None else int(workers))
    workers = DEFAULT_WORKERS if workers is None else int(workers)
    _ = plan.key  # computed once here, so the pickled plan carries it to every task
    if executor == "processes":
        return _processes(plan, chunk_ids, workers)
    if executor == "dask":
        return _dask(plan, chunk_ids, scheduler, workers)
    raise SweepError(f"executor must be one of {', '.join(map(repr, EXECUTORS))}, got {executor!r}")


def local_threads() -> int:
    """Threads of the ``"local"`` executor by default: the CPUs this process may use, at most
    :data:`MAX_LOCAL_THREADS`.

    Examples
    --------
    >>> 1 <= local_threads() <= MAX_LOCAL_THREADS
    True
    """
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(usable, MAX_LOCAL_THREADS))


def _local(plan, chunk_ids, model, cfg, threads: int):
    """In this process, on ``threads`` threads, each evaluating whole chunks
    (:func:`chunks.evaluate_chunk`). The kernels (ctypes calls) and LAPACK release the GIL,
    so the eigenvalues, which dominate, run on every core; one chunk more than there are
    threads is queued so that no thread waits while this generator's consumer records a
    result. Chunks are yielded in submission order."""
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor
    from itertools import islice

    model = model if model is not None else _plan_model(plan)
    cfg = cfg if cfg is not None else load_config(plan.config)
    if not chunk_ids:
        return

    def evaluate(chunk_id):
        start, stop = plan.bounds(chunk_id)
        return (chunk_id, *evaluate_chunk(model, cfg, plan.items, plan.shape, plan.parts, plan.horizon,
                                          start, stop, plan.controller, plan.inputs))

    limiter = BlasThreads(plan.blas_threads).__enter__()
    pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="flexaero-chunk")
    try:
        queue = iter(chunk_ids)
        pending = deque(pool.submit(evaluate, chunk_id) for chunk_id in islice(queue, threads + 1))
        while pending:
            result = pending.popleft().result()
            following = next(queue, None)
            if following is not None:
                pending.append(pool.submit(evaluate, following))
            yield result
    finally:
        # Closing early (the consumer stopped or failed): drop the queued chunks, let the
        # running ones finish, and only then give the BLAS thread pools back.
        pool.shutdown(wait=True, cancel_futures=True)
        limiter.__exit__(None, None, None)


def _processes(plan, chunk_ids, workers):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if not chunk_ids:
        return
    pool = ProcessPoolExecutor(max_workers=min(workers, len(chunk_ids)),
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_process, initargs=(plan,))
    try:
        futures = [pool.submit(_process_chunk, chunk_id) for chunk_id in chunk_ids]
        for future in as_completed(futures):
            yield future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@contextmanager
def dask_client(scheduler, workers: int):
    """A dask client for ``scheduler`` (an address or a ``Client``; ``None``: a new local
    cluster of ``workers`` single-threaded processes), closed on exit if made here.

    Parameters
    ----------
    scheduler : str, distributed.Client or None
        Scheduler address, an existing client, or None for a new local cluster.
    workers : int
        Processes of the new local cluster.

    Raises
    ------
    ExecutorError
        When the scheduler cannot be reached.
    OptionalDependencyError
        Without dask.distributed.
    """
    distributed = import_distributed()
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    cluster = client = None
    try:
        if scheduler is None:
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                               host="127.0.0.1", dashboard_address=None)
        try:
            client = distributed.Client(cluster if scheduler is None else scheduler, set_as_default=False)
        except OSError as exc:  # includes the connect timeout
            raise ExecutorError(f"cannot reach the dask scheduler at {scheduler}: {exc}") from exc
        yield client
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _dask(plan, chunk_ids, scheduler, workers):
    distributed = import_distributed()
    if not chunk_ids:
        return
    with dask_client(scheduler, workers) as client:
        token = uuid.uuid4().hex[:8]
        futures = [client.submit(run_chunk, plan, chunk_id, key=f"flexaero-chunk-{chunk_id}-{token}")
                   for chunk_id in chunk_ids]
        try:
            for future in distributed.as_completed(futures, loop=client.loop):
                result = future.result()
                future.release()  # the client keeps the arrays; free the worker's copy
                yield result
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                client.cancel(pending)


def map_tasks(function, tasks, *, executor="local", workers=None, scheduler=None) -> list:
    """``[function(*task) for task in tasks]`` on an executor, results in task order.

    The executors of sweeps for independent tasks that are not sweep chunks (for example
    :func:`flexaero_sym.robustness`); ``function`` must be importable by the workers.

    Parameters
    ----------
    function : callable
    tasks : sequence of tuple
    executor : {"local", "processes", "dask"}
    workers : int, optional
        Processes of the pool or of the default dask ``LocalCluster`` (default 2); with
        ``"local"``, threads (default: none, the tasks run one after the other; only worth
        it for functions that release the GIL, like the generated kernels and LAPACK).
    scheduler : str or distributed.Client, optional
        For ``executor="dask"``.

    Returns
    -------
    list

    Examples
    --------
    >>> map_tasks(pow, [(2, 3), (3, 2)])
    [8, 9]
    """
    check_executor(executor, scheduler, workers)
    tasks = [tuple(task) for task in tasks]
    if executor == "local" and workers is not None and len(tasks) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=min(int(workers), len(tasks))) as pool:
            return list(pool.map(function, *zip(*tasks)))
    if executor == "local" or not tasks:
        return [function(*task) for task in tasks]
    workers = DEFAULT_WORKERS if workers is None else int(workers)
    if executor == "processes":
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=min(workers, len(tasks)),
                                 mp_context=multiprocessing.get_context("spawn")) as pool:
            return list(pool.map(function, *zip(*tasks)))
    with dask_client(scheduler, workers) as client:
        return client.gather([client.submit(function, *task, pure=False) for task in tasks])


# --------------------------------------------------------------------------- store


def _import_zarr():
    try:
        import zarr
    except ImportError as exc:
        raise OptionalDependencyError(f"out= (a resumable .zarr sweep store) needs zarr: {DASK_HINT} "
                          "or pip install zarr") from exc
    return zarr


def _store_names(name: str) -> tuple[str, ...]:
    return (f"{name}_real", f"{name}_imag") if name in COMPLEX_VARIABLES else (name,)


def grid_chunks(shape, chunk_size: int) -> tuple[int, ...]:
    """zarr chunk shape of the grid dimensions: each zarr chunk is a contiguous run of the
    flat (C-order) points, of at most `chunk_size` points.

    The trailing dimensions are whole while they fit, the next one is cut into
    ``chunk_size // (points of the trailing ones)`` entries and the leading ones into 1,
    so a sweep chunk (a flat range of `chunk_size` points) touches only a few zarr chunks
    (those of more than half its size, plus the smaller ones at the end of a dimension),
    and the zarr chunks fill in the order the sweep's chunks are numbered.

    Parameters
    ----------
    shape : tuple of int
        The grid's shape.
    chunk_size : int
        Points of a sweep chunk.

    Returns
    -------
    tuple of int

    Examples
    --------
    >>> grid_chunks((6, 5, 3), 7), grid_chunks((6, 5, 3), 40), grid_chunks((6, 5, 3), 2)
    ((1, 2, 3), (2, 5, 3), (1, 1, 2))
    """
    chunks = [1] * len(shape)
    block = 1  # points of the whole trailing dimensions
    for axis in reversed(range(len(shape))):
        if block * shape[axis] > chunk_size:
            chunks[axis] = max(1, chunk_size // block)
            break
        chunks[axis] = shape[axis]
        block *= shape[axis]
    return tuple(chunks)


def _progress_attrs(path: Path) -> dict:
    zarr = _import_zarr()
    try:
        attrs = dict(zarr.open_group(str(path / PROGRESS_GROUP), mode="r", use_consolidated=False).attrs)
    except Exception:
        attrs = {}
    if attrs.get("flexaero_store") != STORE_FORMAT or "flexaero_sweep_hash" not in attrs:
        raise SweepStoreError(f"{path} exists and is not a flexaero-sym sweep store (format {STORE_FORMAT}); "
                              "choose another out= path or delete it")
    return attrs


class SweepStore:
    """The ``.zarr`` directory of a resumable sweep (layout in the module docstring).

    Use :meth:`open` to create or reopen one, :meth:`pending` for the chunks still to
    evaluate, :meth:`write` for each finished chunk and :meth:`finish` at the end.
    """

    def __init__(self, path: Path, plan: SweepPlan):
        zarr = _import_zarr()
        self.path = Path(path)
        self.plan = plan
        # unconsolidated: the writer must see (and change) the metadata itself
        self._group = zarr.open_group(str(self.path), mode="r+", use_consolidated=False)
        self._progress = self._group[PROGRESS_GROUP]

    @classmethod
    def open(cls, path, plan: SweepPlan, skeleton) -> "SweepStore":
        """Create the store of `plan` at `path`, or reopen it to resume.

        Parameters
        ----------
        path : str or pathlib.Path
            A directory whose name ends in ``.zarr``.
        plan : SweepPlan
        skeleton : xarray.Dataset
            The result's on-disk form (complex variables split, as in NetCDF) with its
            coordinates and attributes and all-NaN, zero-strided variables; written when
            the store is created.

        Returns
        -------
        SweepStore

        Raises
        ------
        SweepStoreError
            If `path` holds another sweep (its definition differs: names what) or is not
            a sweep store.
        """
        path = Path(path)
        if path.suffix.lower() != ".zarr":
            raise SweepStoreError(f"out={str(path)!r}: a sweep store is a directory whose name ends in .zarr")
        _import_zarr()
        if not path.exists():
            cls._create(path, plan, skeleton)
        attrs = _progress_attrs(path)
        if attrs["flexaero_sweep_hash"] != plan.key:
            try:
                stored = json.loads(attrs.get("flexaero_sweep_definition", "{}"))
            except ValueError:
                stored = {}
            mine = plan.definition()
            differ = [k for k in mine if stored.get(k) != mine[k]] or ["definition"]
            raise SweepStoreError(
                f"{path} holds a different sweep (its {', '.join(differ)} differ from this one's); "
                "resume only with the same grid, configuration, measures, backend, chunk size and "
                "horizon, or use another out= path (or delete the store to start over)")
        return cls(path, plan)

    @staticmethod
    def _create(path: Path, plan: SweepPlan, skeleton) -> None:
        """The full skeleton (metadata, no data) in a sibling folder, then one rename."""
        zarr = _import_zarr()
        grid = grid_chunks(plan.shape, plan.chunk_size)
        encoding = {name: {"chunks": grid + var.shape[len(grid):]} for name, var in skeleton.data_vars.items()}
        attrs = {
            "flexaero_store": STORE_FORMAT,
            "flexaero_sweep_hash": plan.key,
            "flexaero_sweep_definition": json.dumps(plan.definition(), sort_keys=True),
            "n_points": plan.total,
            "n_chunks": plan.n_chunks,
            "chunk_size": plan.chunk_size,
        }
        tmp = path.with_name(f"{path.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:6]}")
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            skeleton.to_zarr(str(tmp), mode="w-", encoding=encoding, consolidated=False, zarr_format=ZARR_FORMAT)
            progress = zarr.open_group(str(tmp), mode="r+", use_consolidated=False).create_group(
                PROGRESS_GROUP, attributes=attrs)
            # chunks of one entry: marking one sweep chunk never rewrites another's mark
            progress.create_array("chunk_n_edge_on", shape=(plan.n_chunks,), chunks=(1,), dtype="int64",
                                  fill_value=0, attributes={"long_name": "edge-on points of each chunk"})
            progress.create_array("completed", shape=(plan.n_chunks,), chunks=(1,), dtype="bool",
                                  fill_value=False, attributes={"long_name": "chunk written (set after its data)"})
            try:
                os.rename(tmp, path)
            except OSError:
                if not path.exists():  # pragma: no cover - an unexpected file-system failure
                    raise
                # another process created it first: use (and check) that one
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    def completed(self) -> np.ndarray:
        """One flag per chunk: its data is in the store."""
        return np.asarray(self._progress["completed"][:], dtype=bool)

    def pending(self) -> list[int]:
        """Chunk ids not yet marked completed."""
        return [int(i) for i in np.flatnonzero(~self.completed())]

    def write(self, chunk_id: int, n_edge_on: int, arrays: dict) -> None:
        """Write one chunk's points, its edge-on count, then (last) its completed mark.

        The chunk's flat points are a C-order run of grid indices, written with one
        coordinate selection per array.  A zarr chunk shared with a neighbouring sweep
        chunk is read, updated and rewritten; zarr writes each chunk file through a
        temporary file and a rename, so a kill leaves the neighbour's points intact.

        Parameters
        ----------
        chunk_id : int
            Chunk index.
        n_edge_on : int
            Edge-on points of the chunk.
        arrays : dict of str to ndarray
            The chunk's results by variable name.
        """
        start, stop = self.plan.bounds(chunk_id)
        index = np.unravel_index(np.arange(start, stop), self.plan.shape)
        for name, value in arrays.items():
            names = _store_names(name)
            halves = (value.real, value.imag) if len(names) == 2 else (value,)
            for store_name, half in zip(names, halves):
                selection = index
                if half.ndim > 1:  # the extra dimension (mode, angle): every entry of each point
                    selection = tuple(i[:, None] for i in index) + (np.arange(half.shape[1])[None, :],)
                self._group[store_name].set_coordinate_selection(selection, np.ascontiguousarray(half))
        self._progress["chunk_n_edge_on"][chunk_id] = int(n_edge_on)
        self._progress["completed"][chunk_id] = True

    def finish(self) -> None:
        """Record ``n_edge_on`` and consolidate the metadata: the store now opens with
        plain ``xarray.open_zarr`` as the result's grid.  Idempotent (a resumed finished
        store is finished again).

        Raises
        ------
        SweepStoreError
            If a chunk is not marked completed.
        """
        self._group.attrs["n_edge_on"] = self.finished(self.path)
        _import_zarr().consolidate_metadata(str(self.path), zarr_format=ZARR_FORMAT)

    @staticmethod
    def finished(path) -> int:
        """The edge-on count of a store whose every chunk is marked completed.

        Raises
        ------
        SweepStoreError
            If the store is not finished (naming how many chunks are missing).
        """
        zarr = _import_zarr()
        path = Path(path)
        _progress_attrs(path)
        progress = zarr.open_group(str(path / PROGRESS_GROUP), mode="r", use_consolidated=False)
        completed = np.asarray(progress["completed"][:], dtype=bool)
        if not completed.all():
            raise SweepStoreError(
                f"{path}: unfinished sweep store ({int(completed.sum())} of {completed.size} chunks done); "
                "run the same sweep again with this out= to finish it")
        return int(np.asarray(progress["chunk_n_edge_on"][:]).sum())
