"""Timings of the pass (not asserted in tests): frozen-time analysis and simulation.

    PYTHONPATH=src:. python bench/bench_pass.py

Targets: the frozen-time analysis of the shipped pass over 241 times (trim, eigenvalues,
deflection) under 3 s for 2 booms; a 1200 s nonlinear pass simulation under 2 s. Each is
run once to warm up (C compilation, imports) and then timed as the best of three.
"""

from __future__ import annotations

import time

import flexaero_sym as fx


def best_of(function, repeats: int = 3) -> float:
    function()  # warm-up: compiles the C kernels once, fills caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    cfg = fx.load_config("paper_2boom_pass")
    analysis = best_of(lambda: fx.flight_pass(cfg, points=241, backend="c"))
    print(f"frozen-time analysis, 241 times, 2 booms (C): {analysis:.3f} s (target < 3 s)")
    result = fx.simulate(cfg, backend="c")
    simulation = best_of(lambda: fx.simulate(cfg, backend="c"))
    print(f"nonlinear pass simulation -600..+600 s, default tolerances (C): {simulation:.3f} s "
          f"({result.nfev} right-hand sides; target < 2 s)")


if __name__ == "__main__":
    main()
