"""Where independent work runs: in this process (threads), in a pool of processes, or on a
dask.distributed cluster, and the BLAS thread limit of the workers.

The bottom of the house: :func:`stream_tasks` holds the local / process / dask branches once;
:mod:`flexaero_sym.sweeps.executors` runs sweep chunks through it and :func:`map_tasks` any
other independent tasks (the robustness Monte Carlo), so neither the control layer nor the
sweeps repeat them.

``"local"``
    In this process, on threads (the generated kernels and LAPACK release the GIL).
``"processes"``
    A :class:`concurrent.futures.ProcessPoolExecutor` started with ``spawn``.
``"dask"``
    ``dask.distributed`` tasks on a cluster (``pip install 'flexaero-sym[dask]'``; nothing else
    in the package imports dask).
"""

from __future__ import annotations

import os
from contextlib import contextmanager

from .errors import ExecutorError, OptionalDependencyError, SweepError
from .validation import integer

__all__ = ["DEFAULT_WORKERS", "EXECUTORS", "MAX_LOCAL_THREADS", "BlasThreads", "check_executor", "dask_client",
           "import_distributed", "local_threads", "map_tasks", "openblas_thread_controls", "stream_tasks"]


#: Names accepted by ``sweep(..., executor=...)``.
EXECUTORS = ("local", "processes", "dask")
#: Worker processes of ``"processes"`` and of the default dask ``LocalCluster``.
DEFAULT_WORKERS = 2
#: Most threads of the default ``"local"`` executor (each holds a chunk in memory).
MAX_LOCAL_THREADS = 8
DASK_HINT = "pip install 'flexaero-sym[dask]'"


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

def stream_tasks(function, tasks, *, executor="local", workers=None, scheduler=None, initializer=None,
                 initargs=(), name="flexaero-task"):
    """``(index, function(*task))`` for each task, as the tasks finish: the one home of the
    local / process / dask branches (the sweep executors and :func:`map_tasks` use it).

    Closing the iterator early (or an exception in the consumer) cancels the tasks not yet
    started and shuts the workers (and a cluster started here) down.

    Parameters
    ----------
    function : callable
        Importable by the workers for ``"processes"`` and ``"dask"``.
    tasks : sequence of tuple
        The arguments of each call.
    executor : {"local", "processes", "dask"}
        ``"local"``: on ``workers`` threads (default 1) of this process, at most one task
        more than threads in flight, results in task order; otherwise in any order.
    workers : int, optional
        Threads of ``"local"``; processes of the pool or of the default dask ``LocalCluster``
        (default :data:`DEFAULT_WORKERS`).
    scheduler : str or distributed.Client, optional
        For ``executor="dask"``.
    initializer : callable, optional
        Run with ``initargs`` once in each process of ``"processes"`` (before its tasks).
    initargs : tuple, optional
        Arguments of `initializer`.
    name : str, optional
        Prefix of the dask task keys (``name-<index>-<token>``).

    Returns
    -------
    iterator of (int, object)

    Examples
    --------
    >>> sorted(stream_tasks(pow, [(2, 3), (3, 2)], workers=2))
    [(0, 8), (1, 9)]
    """
    tasks = [tuple(task) for task in tasks]
    if executor == "local":
        return _local_tasks(function, tasks, 1 if workers is None else int(workers))
    workers = DEFAULT_WORKERS if workers is None else int(workers)
    if executor == "processes":
        return _process_tasks(function, tasks, workers, initializer, initargs)
    if executor == "dask":
        return _dask_tasks(function, tasks, scheduler, workers, name)
    raise SweepError(f"executor must be one of {', '.join(map(repr, EXECUTORS))}, got {executor!r}")


def _local_tasks(function, tasks, threads: int):
    """On ``threads`` threads (the generated kernels and LAPACK release the GIL); one task
    more than there are threads is queued so that no thread waits while the consumer handles
    a result."""
    from collections import deque
    from concurrent.futures import ThreadPoolExecutor

    if not tasks:
        return
    pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="flexaero-task")
    try:
        queue = iter(enumerate(tasks))
        pending = deque()
        for index, task in queue:
            pending.append((index, pool.submit(function, *task)))
            if len(pending) > threads:
                break
        while pending:
            index, future = pending.popleft()
            result = future.result()
            following = next(queue, None)
            if following is not None:
                pending.append((following[0], pool.submit(function, *following[1])))
            yield index, result
    finally:
        # Closing early: drop the queued tasks and let the running ones finish.
        pool.shutdown(wait=True, cancel_futures=True)


def _process_tasks(function, tasks, workers, initializer, initargs):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if not tasks:
        return
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=multiprocessing.get_context("spawn"),
                               initializer=initializer, initargs=initargs)
    try:
        futures = {pool.submit(function, *task): index for index, task in enumerate(tasks)}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask_tasks(function, tasks, scheduler, workers, name):
    import uuid

    distributed = import_distributed()
    if not tasks:
        return
    with dask_client(scheduler, workers) as client:
        token = uuid.uuid4().hex[:8]
        futures = {client.submit(function, *task, key=f"{name}-{index}-{token}"): index
                   for index, task in enumerate(tasks)}
        try:
            for future in distributed.as_completed(list(futures), loop=client.loop):
                result = future.result()
                future.release()  # the client keeps the result; free the worker's copy
                yield futures[future], result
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
    if executor == "local" and workers is None:
        return [function(*task) for task in tasks]
    results = dict(stream_tasks(function, tasks, executor=executor, workers=workers, scheduler=scheduler))
    return [results[index] for index in range(len(tasks))]


# --------------------------------------------------------------------------- BLAS threads


def openblas_thread_controls():
    """``(get, set)`` ctypes functions of every OpenBLAS loaded in this process (Linux).

    The fallback when threadpoolctl is not installed: NumPy and SciPy wheels each bundle
    an OpenBLAS whose symbols carry a build prefix/suffix (``scipy_openblas_set_num_threads64_``).

    Returns
    -------
    list of (callable, callable)
        Empty where ``/proc/self/maps`` is missing or names no OpenBLAS.

    Examples
    --------
    >>> all(getter() >= 1 for getter, _ in openblas_thread_controls())
    True
    """
    import ctypes

    try:
        with open("/proc/self/maps") as fh:
            paths = sorted({line.split()[-1] for line in fh
                            if "openblas" in line.lower() and line.split()[-1].startswith("/")})
    except OSError:
        return []
    controls = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in ("scipy_openblas", "openblas"):
            for suffix in ("64_", ""):
                getter = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                setter = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if getter is not None and setter is not None:
                    getter.restype, setter.argtypes = ctypes.c_int, [ctypes.c_int]
                    controls.append((getter, setter))
                    break
            else:
                continue
            break
    return controls


class BlasThreads:
    """Limit BLAS/LAPACK threads while the sweep runs.

    The sweep works on stacks of tiny matrices (``n = 2N + 2``); a multi-threaded
    OpenBLAS spends far more time starting threads per matrix than computing (measured
    on a busy 2-core machine: a 5 000-point sweep 81 s with 2 threads, 1.7 s with 1).
    Uses threadpoolctl when installed, else the ``*_set_num_threads`` functions of the
    OpenBLAS libraries loaded in the process (Linux); restores the counts on exit.

    Parameters
    ----------
    limit : int or None
        Threads while the context is active; ``None`` leaves the thread pools alone.

    Examples
    --------
    >>> with BlasThreads(1):
    ...     pass
    """

    def __init__(self, limit):
        self.limit = limit
        self._ctx = None
        self._restore = []

    def __enter__(self):
        if self.limit is None:
            return self
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            for getter, setter in openblas_thread_controls():
                try:
                    self._restore.append((setter, getter()))
                    setter(int(self.limit))
                except Exception:  # pragma: no cover - a foreign ABI: leave it alone
                    continue
            return self
        self._ctx = threadpool_limits(limits=int(self.limit), user_api="blas")
        return self

    def __exit__(self, *exc):
        if self._ctx is not None:
            self._ctx.unregister()
        for setter, count in reversed(self._restore):
            setter(count)
        self._restore = []
        return False
