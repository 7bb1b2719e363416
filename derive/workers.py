"""Run the independent steps of one rendering (lowering and printing each kernel, the LaTeX)
on several processes.

Once the model and its Jacobians are derived, every emitted function is lowered (CSE),
counted and printed on its own, and the presentation LaTeX needs nothing from them: those
steps are spread over forked worker processes, which inherit the derived model (and SymPy's
cache) instead of receiving it pickled. Each step is deterministic, so the bytes do not
depend on the number of workers. Without ``fork`` (Windows) or inside a worker process
(``derive.check`` already runs one model per process) the steps run one after the other.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

__all__ = ["default_workers", "run"]

# The steps of the rendering in progress; set before the pool forks, read by the workers.
_STEPS: list = []


def default_workers() -> int:
    """The CPUs this process may use, or 1 inside a worker process (no nested pools).

    Examples
    --------
    >>> default_workers() >= 1
    True
    """
    if multiprocessing.parent_process() is not None:
        return 1
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _run_step(index: int):
    function, args = _STEPS[index]
    return function(*args)


def run(steps, workers: int | None = None) -> list:
    """``[function(*args) for function, args in steps]``, on up to ``workers`` processes.

    The steps are handed out in the order given (put the slowest first); the results come
    back in that order. Each result must be picklable.

    Examples
    --------
    >>> run([(pow, (2, 3)), (divmod, (7, 2))], workers=1)
    [8, (3, 1)]
    """
    steps = list(steps)
    workers = min(default_workers() if workers is None else workers, len(steps))
    if workers <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return [function(*args) for function, args in steps]
    global _STEPS
    _STEPS = steps
    try:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
            return list(pool.map(_run_step, range(len(steps))))
    finally:
        _STEPS = []
