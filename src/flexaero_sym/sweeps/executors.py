"""Where a sweep's chunks are evaluated, and the resumable sweep store.

:func:`flexaero_sym.sweep` cuts the flattened grid into chunks of
:func:`~flexaero_sym.sweeps.sweep.default_chunk_size` points (chunk ``i`` is the flat, C-order
points ``i * chunk_size`` up to ``(i + 1) * chunk_size``) and hands the chunk ids to one of
the executors here; each yields ``(chunk_id, n_edge_on, arrays)`` as chunks finish, in
any order.  Every executor evaluates a chunk with the function the sweep hands it
(:func:`flexaero_sym.sweeps.chunks.evaluate_chunk`), so the results are bit-for-bit the same;
this module knows where chunks run, not what a chunk computes (it does not import
:mod:`~flexaero_sym.sweeps.chunks`, which keeps the import graph shallow).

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

Chunks are recorded by :class:`flexaero_sym.sweeps.store.SweepStore` (the on-disk format).
"""

from __future__ import annotations

import os

from ..parallel import BlasThreads
from ..config.configuration import load_config
from ..parallel import local_threads, stream_tasks
from ..errors import ExecutorError
from ..model.models import load_model
from .plan import SweepPlan, manifest_hash

__all__ = ["run", "run_chunk"]


# --------------------------------------------------------------------------- workers


def _plan_model(plan: SweepPlan):
    """The plan's generated model in this process (loaded and, for C, compiled once)."""
    return load_model(plan.n_booms, backend=plan.backend, gas_surface=plan.gas_surface, kind=plan.kind)


#: Per-process state of a worker: base configurations by plan key, the latest plan's scratch
#: dict for its chunks, manifest hashes, the BLAS limit applied, and the plan of a process-pool worker.
_WORKER = {"configs": {}, "scratch": {}, "manifests": {}, "blas": None, "plan": None}


def _worker_blas(limit) -> None:
    """Limit BLAS threads for the rest of this (worker) process's life."""
    if limit is None or _WORKER["blas"] == limit:
        return
    BlasThreads(limit).__enter__()  # kept: the worker process exists to run chunks
    _WORKER["blas"] = limit


def run_chunk(evaluate, plan: SweepPlan, chunk_id: int):
    """Evaluate one chunk in a worker process: ``(chunk_id, n_edge_on, arrays)``.

    The model and the base configuration are built once per process (and per plan).

    Parameters
    ----------
    evaluate : callable
        :func:`flexaero_sym.sweeps.chunks.evaluate_chunk` (importable by the workers).
    plan : SweepPlan
    chunk_id : int

    Returns
    -------
    (int, int, dict)
        The chunk id, its edge-on points and its arrays (as `evaluate` returns them).

    Raises
    ------
    ExecutorError
        If this process's generated model differs from the client's (manifest hash).
    """
    model = _plan_model(plan)
    directory = str(model.directory)
    if directory not in _WORKER["manifests"]:
        _WORKER["manifests"][directory] = manifest_hash(directory)
    if _WORKER["manifests"][directory] != plan.model_hash:
        raise ExecutorError(
            f"worker {os.uname().nodename} pid {os.getpid()}: its generated model {directory} differs "
            f"from the client's (manifest hash); install the same flexaero-sym and generated/ on every worker")
    configs, scratch = _WORKER["configs"], _WORKER["scratch"]
    if plan.key not in configs:
        if len(configs) > 8:
            configs.clear()
        configs[plan.key] = load_config(plan.config)
    if plan.key not in scratch:  # the latest plan's only: it holds working arrays
        scratch.clear()
        scratch[plan.key] = {}
    _worker_blas(plan.blas_threads)
    start, stop = plan.bounds(chunk_id)
    n_edge_on, arrays = evaluate(model, configs[plan.key], plan.items, plan.shape, plan.parts,
                                 plan.horizon, start, stop, plan.controller, plan.inputs, scratch[plan.key])
    return int(chunk_id), n_edge_on, arrays


def _init_process(evaluate, plan: SweepPlan) -> None:
    _WORKER["plan"] = (evaluate, plan)
    _plan_model(plan)
    _worker_blas(plan.blas_threads)


def _process_chunk(chunk_id: int):
    return run_chunk(*_WORKER["plan"], chunk_id)


def run(plan: SweepPlan, chunk_ids, evaluate, *, executor="local", scheduler=None, workers=None, model=None,
        out=None):
    """Evaluate the chunks ``chunk_ids``: an iterator of ``(chunk_id, n_edge_on, arrays)``.

    Results come as chunks finish (any order).  Closing the iterator early (or an
    exception in the consumer) cancels the chunks not yet started and shuts the workers
    (and a cluster it started) down.  The branches per executor are
    :func:`flexaero_sym.parallel.stream_tasks`.

    Parameters
    ----------
    plan : SweepPlan
        The sweep, its base configuration included (``plan.config``).
    chunk_ids : iterable of int
    evaluate : callable
        What a chunk computes: :func:`flexaero_sym.sweeps.chunks.evaluate_chunk`.
    executor : {"local", "processes", "dask"}, optional
    scheduler : str or distributed.Client, optional
    workers : int, optional
        As for :func:`flexaero_sym.sweeps.sweep.sweep`.
    model : Model, optional
        The client's model, used by ``"local"`` (loaded from the plan when not given).
    out : dict, optional
        ``"local"`` only: the client's result arrays over the whole grid, which the chunks
        write into themselves (``evaluate``'s `out`); their variables are then not in the
        chunks' results.

    Returns
    -------
    iterator of (int, int, dict)
        As :func:`run_chunk`.
    """
    chunk_ids = [int(i) for i in chunk_ids]
    if executor == "local":
        return _local(plan, chunk_ids, evaluate, model, local_threads() if workers is None else int(workers), out)
    if out is not None:
        raise ExecutorError(f"only the local executor writes into the client's arrays, not {executor!r}")
    _ = plan.key  # computed once here, so the pickled plan carries it to every task
    if executor == "processes":
        tasks = stream_tasks(_process_chunk, [(i,) for i in chunk_ids], executor=executor, workers=workers,
                             initializer=_init_process, initargs=(evaluate, plan))
    else:
        tasks = stream_tasks(run_chunk, [(evaluate, plan, i) for i in chunk_ids], executor=executor,
                             workers=workers, scheduler=scheduler, name="flexaero-chunk")
    return _results(tasks)


def _results(tasks):
    """The results of :func:`~flexaero_sym.parallel.stream_tasks` without their task index."""
    try:
        for _, result in tasks:
            yield result
    finally:
        tasks.close()  # closed early: cancel the tasks not yet started


def _local(plan, chunk_ids, evaluate_chunk, model, threads: int, out=None):
    """In this process, on ``threads`` threads, each evaluating whole chunks
    (``evaluate_chunk``) with the client's model: the kernels (ctypes calls) and LAPACK
    release the GIL, so the eigenvalues, which dominate, run on every core. Chunks are
    yielded in submission order; with ``out`` they write their rows there."""
    model = model if model is not None else _plan_model(plan)
    cfg = load_config(plan.config)
    scratch = {}  # what evaluate_chunk keeps between the chunks of this sweep

    def evaluate(chunk_id):
        start, stop = plan.bounds(chunk_id)
        return (chunk_id, *evaluate_chunk(model, cfg, plan.items, plan.shape, plan.parts, plan.horizon,
                                          start, stop, plan.controller, plan.inputs, scratch, out=out))

    limiter = BlasThreads(plan.blas_threads).__enter__()
    try:
        # Closed early (the consumer stopped or failed): the queued chunks are dropped and the
        # running ones finish first; only then are the BLAS thread pools given back.
        yield from _results(stream_tasks(evaluate, [(i,) for i in chunk_ids], executor="local", workers=threads))
    finally:
        limiter.__exit__(None, None, None)
