"""Where independent work runs: in this process (threads), in a pool of processes, or on a
dask.distributed cluster, and the BLAS thread limit of the workers.

The bottom of the house: :mod:`flexaero_sym.sweeps.executors` runs sweep chunks on these
executors, :func:`map_tasks` runs any other independent tasks on them (the robustness Monte
Carlo), so neither the control layer nor the sweeps repeat the local / process / dask branches.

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
           "import_distributed", "local_threads", "map_tasks", "openblas_thread_controls"]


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
