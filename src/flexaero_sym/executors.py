"""Where a sweep's chunks are evaluated, and the resumable sweep store.

:func:`flexaero_sym.sweep` cuts the flattened grid into chunks of
:func:`~flexaero_sym.sweep.default_chunk_size` points (chunk ``i`` is the flat, C-order
points ``i * chunk_size`` up to ``(i + 1) * chunk_size``) and hands the chunk ids to one of
the executors here; each yields ``(chunk_id, n_edge_on, arrays)`` as chunks finish, in
any order.  Every executor evaluates a chunk with the same function
(:func:`flexaero_sym.sweep._evaluate_chunk`), so the results are bit-for-bit the same.

``"local"``
    The chunks one after the other in this process (the default).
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
writes each finished chunk's region of the flat point axis, then marks the chunk
completed, so a sweep killed at any moment and started again with the same ``out``
evaluates only the chunks not marked.  Layout (one zarr group)::

    <variable>            (point[, mode | angle])  float64; complex ones as
                                                   <variable>_real / <variable>_imag
    chunk_n_edge_on       (chunk)                  int64, edge-on points per chunk
    completed             (chunk)                  bool, written after the chunk's data
    attrs: flexaero_store ("sweep/1"), flexaero_sweep_hash (sha256 of the definition),
           flexaero_sweep_definition (JSON), flexaero_layout (JSON: coordinates,
           variable attributes, dataset attributes), n_points, n_chunks, chunk_size

``point`` is the flattened grid (C order over the grid paths, first path slowest); every
zarr chunk along it is exactly one sweep chunk.  :func:`flexaero_sym.load_dataset` reads a
finished store back into the gridded dataset ``sweep`` returns.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SweepStoreError
from .models import load_model

__all__ = ["DEFAULT_WORKERS", "EXECUTORS", "STORE_FORMAT", "SweepPlan", "SweepStore",
           "SweepStoreError", "run", "run_chunk"]

#: Names accepted by ``sweep(..., executor=...)``.
EXECUTORS = ("local", "processes", "dask")
#: Worker processes of ``"processes"`` and of the default dask ``LocalCluster``.
DEFAULT_WORKERS = 2
#: Value of the ``flexaero_store`` attribute of a sweep store (bumped on layout changes).
STORE_FORMAT = "sweep/1"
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
    key: str = ""
    controller: dict | None = None  # a fixed design (Controller.to_dict) for the closed loop

    @classmethod
    def build(cls, cfg, items, parts, *, model, backend, chunk_size, horizon, blas_threads, controller=None):
        from .sweep import _plain_json

        shape = tuple(len(v) for _, v in items)
        plan = cls(config=_plain_json(cfg.to_dict()), n_booms=int(cfg.n_booms),
                   gas_surface=str(cfg.gas_surface["model"]), backend=backend,
                   model_hash=_manifest_hash(model.directory),
                   items=tuple((p, np.array(v, dtype=np.float64)) for p, v in items),
                   parts=tuple(parts), shape=shape, total=int(np.prod(shape, dtype=np.int64)),
                   chunk_size=int(chunk_size), horizon=None if horizon is None else float(horizon),
                   blas_threads=blas_threads, controller=controller)
        key = hashlib.sha256(json.dumps(plan.definition(), sort_keys=True).encode()).hexdigest()
        object.__setattr__(plan, "key", key)
        return plan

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
        return definition

    @property
    def n_chunks(self) -> int:
        return -(-self.total // self.chunk_size)

    def bounds(self, chunk_id: int) -> tuple[int, int]:
        """Flat point range ``[start, stop)`` of a chunk."""
        start = int(chunk_id) * self.chunk_size
        return start, min(start + self.chunk_size, self.total)

    def size(self, chunk_id: int) -> int:
        start, stop = self.bounds(chunk_id)
        return stop - start


# --------------------------------------------------------------------------- workers


def _plan_model(plan: SweepPlan):
    """The plan's generated model in this process (loaded and, for C, compiled once)."""
    return load_model(plan.n_booms, backend=plan.backend, gas_surface=plan.gas_surface)


#: Per-process state of a worker: base configurations by plan key, manifest hashes, the
#: BLAS limit applied, and the plan of a process-pool worker.
_WORKER = {"configs": {}, "manifests": {}, "blas": None, "plan": None}


def _worker_blas(limit) -> None:
    """Limit BLAS threads for the rest of this (worker) process's life."""
    from .sweep import _BlasThreads

    if limit is None or _WORKER["blas"] == limit:
        return
    _BlasThreads(limit).__enter__()  # kept: the worker process exists to run chunks
    _WORKER["blas"] = limit


def run_chunk(plan: SweepPlan, chunk_id: int):
    """Evaluate one chunk in a worker process: ``(chunk_id, n_edge_on, arrays)``.

    The model and the base configuration are built once per process (and per plan).
    """
    from .config import load_config
    from .sweep import _evaluate_chunk

    model = _plan_model(plan)
    directory = str(model.directory)
    if directory not in _WORKER["manifests"]:
        _WORKER["manifests"][directory] = _manifest_hash(directory)
    if _WORKER["manifests"][directory] != plan.model_hash:
        raise RuntimeError(
            f"worker {os.uname().nodename} pid {os.getpid()}: its generated model {directory} differs "
            f"from the client's (manifest hash); install the same flexaero-sym and generated/ on every worker")
    configs = _WORKER["configs"]
    if plan.key not in configs:
        if len(configs) > 8:
            configs.clear()
        configs[plan.key] = load_config(plan.config)
    _worker_blas(plan.blas_threads)
    start, stop = plan.bounds(chunk_id)
    n_edge_on, arrays = _evaluate_chunk(model, configs[plan.key], plan.items, plan.shape, plan.parts,
                                        plan.horizon, start, stop, plan.controller)
    return int(chunk_id), n_edge_on, arrays


def _init_process(plan: SweepPlan) -> None:
    _WORKER["plan"] = plan
    _plan_model(plan)
    _worker_blas(plan.blas_threads)


def _process_chunk(chunk_id: int):
    return run_chunk(_WORKER["plan"], chunk_id)


# --------------------------------------------------------------------------- executors


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ImportError(f"executor='dask' needs dask.distributed, which is not installed: {DASK_HINT}") from exc
    return distributed


def check_executor(executor, scheduler, workers) -> None:
    """Validate ``executor``, ``scheduler`` and ``workers`` before any work starts."""
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(map(repr, EXECUTORS))}, got {executor!r}")
    if scheduler is not None and executor != "dask":
        raise ValueError(f"scheduler= is for executor='dask', not {executor!r}")
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        if executor == "local":
            raise ValueError("workers= is for executor='processes' or 'dask'; 'local' runs in this process")
        if scheduler is not None:
            raise ValueError("workers= sizes the default dask LocalCluster; a scheduler= cluster has its own")
    if executor == "dask":
        _import_distributed()


def run(plan: SweepPlan, chunk_ids, *, executor="local", scheduler=None, workers=None, model=None,
        cfg=None):
    """Evaluate the chunks ``chunk_ids``: an iterator of ``(chunk_id, n_edge_on, arrays)``.

    Results come as chunks finish (any order).  Closing the iterator early (or an
    exception in the consumer) cancels the chunks not yet started and shuts the workers
    (and a cluster it started) down.  ``model`` and ``cfg`` are the client's, used by
    ``"local"``.
    """
    chunk_ids = [int(i) for i in chunk_ids]
    workers = DEFAULT_WORKERS if workers is None else int(workers)
    if executor == "local":
        return _local(plan, chunk_ids, model, cfg)
    if executor == "processes":
        return _processes(plan, chunk_ids, workers)
    if executor == "dask":
        return _dask(plan, chunk_ids, scheduler, workers)
    raise ValueError(f"executor must be one of {', '.join(map(repr, EXECUTORS))}, got {executor!r}")


def _local(plan, chunk_ids, model, cfg):
    from .config import load_config
    from .sweep import _BlasThreads, _evaluate_chunk

    model = model if model is not None else _plan_model(plan)
    cfg = cfg if cfg is not None else load_config(plan.config)
    limiter = _BlasThreads(plan.blas_threads).__enter__()
    try:
        for chunk_id in chunk_ids:
            start, stop = plan.bounds(chunk_id)
            yield (chunk_id, *_evaluate_chunk(model, cfg, plan.items, plan.shape, plan.parts,
                                              plan.horizon, start, stop, plan.controller))
    finally:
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


def _dask(plan, chunk_ids, scheduler, workers):
    distributed = _import_distributed()
    if not chunk_ids:
        return
    cluster = client = None
    owns_client = not isinstance(scheduler, distributed.Client)
    futures = []
    try:
        if not owns_client:
            client = scheduler
        else:
            if scheduler is None:
                cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                   host="127.0.0.1", dashboard_address=None)
            try:
                client = distributed.Client(cluster if scheduler is None else scheduler, set_as_default=False)
            except OSError as exc:  # includes the connect timeout
                raise RuntimeError(f"cannot reach the dask scheduler at {scheduler}: {exc}") from exc
        token = uuid.uuid4().hex[:8]
        futures = [client.submit(run_chunk, plan, chunk_id, key=f"flexaero-chunk-{chunk_id}-{token}")
                   for chunk_id in chunk_ids]
        for future in distributed.as_completed(futures, loop=client.loop):
            result = future.result()
            future.release()  # the client keeps the arrays; free the worker's copy
            yield result
    finally:
        if futures and client is not None:
            pending = [f for f in futures if not f.done()]
            if pending:
                client.cancel(pending)
        if owns_client and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


# --------------------------------------------------------------------------- store


def _import_zarr():
    try:
        import zarr
    except ImportError as exc:
        raise ImportError(f"out= (a resumable .zarr sweep store) needs zarr: {DASK_HINT} "
                          "or pip install zarr") from exc
    return zarr


def _store_names(name: str) -> tuple[str, ...]:
    from .sweep import _COMPLEX_VARIABLES

    return (f"{name}_real", f"{name}_imag") if name in _COMPLEX_VARIABLES else (name,)


def _read_attrs(path: Path) -> dict:
    zarr = _import_zarr()
    try:
        group = zarr.open_group(str(path), mode="r")
        attrs = dict(group.attrs)
    except Exception:
        attrs = {}
    if attrs.get("flexaero_store") != STORE_FORMAT or "flexaero_sweep_hash" not in attrs:
        raise SweepStoreError(f"{path} exists and is not a flexaero-sym sweep store (format {STORE_FORMAT}); "
                              "choose another out= path or delete it")
    return attrs


class SweepStore:
    """The ``.zarr`` directory of a resumable sweep (layout in the module docstring)."""

    def __init__(self, path: Path, plan: SweepPlan):
        zarr = _import_zarr()
        self.path = Path(path)
        self.plan = plan
        self._group = zarr.open_group(str(self.path), mode="r+")
        self._arrays = {}

    @classmethod
    def open(cls, path, plan: SweepPlan, layout: dict) -> "SweepStore":
        """Create the store of `plan` at `path`, or reopen it to resume.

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
            cls._create(path, plan, layout)
        attrs = _read_attrs(path)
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
    def _create(path: Path, plan: SweepPlan, layout: dict) -> None:
        """The full skeleton (metadata, no data) in a sibling folder, then one rename."""
        import xarray as xr

        sizes = {dim: len(values) for _, dim, values, _ in layout["coords"]}
        data_vars, encoding = {}, {}
        for name, extra, attrs in layout["variables"]:
            dims = ("point",) + ((extra,) if extra else ())
            shape = (plan.total,) + ((sizes[extra],) if extra else ())
            for store_name in _store_names(name):
                # zero-strided: the skeleton costs no memory and, all fill value, no chunk files
                data_vars[store_name] = (dims, np.broadcast_to(np.float64(np.nan), shape), attrs)
                encoding[store_name] = {"chunks": (plan.chunk_size,) + shape[1:]}
        data_vars["chunk_n_edge_on"] = (("chunk",), np.zeros(plan.n_chunks, dtype=np.int64),
                                        {"long_name": "edge-on points of each chunk"})
        data_vars["completed"] = (("chunk",), np.zeros(plan.n_chunks, dtype=bool),
                                  {"long_name": "chunk written (set after its data)"})
        encoding["chunk_n_edge_on"] = {"chunks": (1,)}
        encoding["completed"] = {"chunks": (1,)}
        attrs = {
            "flexaero_store": STORE_FORMAT,
            "flexaero_sweep_hash": plan.key,
            "flexaero_sweep_definition": json.dumps(plan.definition(), sort_keys=True),
            "flexaero_layout": json.dumps(layout),
            "n_points": plan.total,
            "n_chunks": plan.n_chunks,
            "chunk_size": plan.chunk_size,
            "point_order": "C order over " + json.dumps(layout["paths"]),
        }
        tmp = path.with_name(f"{path.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:6]}")
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            xr.Dataset(data_vars, attrs=attrs).to_zarr(str(tmp), mode="w-", encoding=encoding,
                                                       consolidated=False)
            try:
                os.rename(tmp, path)
            except OSError:
                if not path.exists():  # pragma: no cover - an unexpected file-system failure
                    raise
                # another process created it first: use (and check) that one
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)

    def _array(self, name):
        if name not in self._arrays:
            self._arrays[name] = self._group[name]
        return self._arrays[name]

    def completed(self) -> np.ndarray:
        return np.asarray(self._array("completed")[:], dtype=bool)

    def pending(self) -> list[int]:
        """Chunk ids not yet marked completed."""
        return [int(i) for i in np.flatnonzero(~self.completed())]

    def write(self, chunk_id: int, n_edge_on: int, arrays: dict) -> None:
        """Write one chunk's region, its edge-on count, then (last) its completed mark."""
        start, stop = self.plan.bounds(chunk_id)
        for name, value in arrays.items():
            names = _store_names(name)
            if len(names) == 2:
                self._array(names[0])[start:stop] = np.ascontiguousarray(value.real)
                self._array(names[1])[start:stop] = np.ascontiguousarray(value.imag)
            else:
                self._array(name)[start:stop] = value
        self._array("chunk_n_edge_on")[chunk_id] = int(n_edge_on)
        self._array("completed")[chunk_id] = True

    @staticmethod
    def read(path) -> tuple[dict, dict, int]:
        """``(layout, flat variables, n_edge_on)`` of a finished store.

        Raises
        ------
        SweepStoreError
            If the store is not finished (naming how many chunks are missing).
        """
        zarr = _import_zarr()
        path = Path(path)
        attrs = _read_attrs(path)
        group = zarr.open_group(str(path), mode="r")
        completed = np.asarray(group["completed"][:], dtype=bool)
        if not completed.all():
            raise SweepStoreError(
                f"{path}: unfinished sweep store ({int(completed.sum())} of {completed.size} chunks done); "
                "run the same sweep again with this out= to finish it")
        layout = json.loads(attrs["flexaero_layout"])
        flat = {}
        for name, _, _ in layout["variables"]:
            names = _store_names(name)
            if len(names) == 2:
                real = np.asarray(group[names[0]][:])
                value = np.empty(real.shape, dtype=np.complex128)
                value.real = real
                value.imag = np.asarray(group[names[1]][:])
            else:
                value = np.asarray(group[name][:], dtype=np.float64)
            flat[name] = value
        n_edge_on = int(np.asarray(group["chunk_n_edge_on"][:]).sum())
        return layout, flat, n_edge_on
