"""``make bench`` (``python bench/flexaero_bench.py``): every performance figure, side by side in one run.

Outside the package on purpose, as python-control keeps ``benchmarks/``: it measures the
installed package (and imports SymPy and the generator for the derivation figures).

Sections (keys of the JSON report, see docs/BENCH.md for every field):

``derive``
    ``flexaero generate --booms N --out DIR`` for N = 1..12 as a user runs it: a fresh
    process (imports, derivation, lowering and printing on its worker processes, LaTeX,
    files), its wall and CPU seconds, and the op counts of the emitted kernels (from the C
    header); targets N = 8 <= 15 s, N = 12 <= 30 s.
``assembly``
    Points per second of :func:`flexaero_sym.model.linear.assemble` (A, B, F0) for N = 2, 4, 8
    with the NumPy and the C backend, against a ``sympy.lambdify`` baseline (NumPy
    module, ``cse=False``) of the same expressions fully expanded (no named
    intermediates, no CSE), with its build time and op count. A baseline whose build
    extrapolates beyond ``--baseline-budget`` seconds is reported as not run.
``stability``
    Full stability throughput (assembly + eigenvalues + max real part) against
    ``numpy.linalg.eigvals`` alone on the same stacked matrices, C backend, one BLAS
    thread; target full >= 0.8 x eigenvalues-only. With a cProfile breakdown of the
    assembly.
``parallel``
    The same stability evaluation in 2 worker processes (half the points each) against
    1 worker process; target speed-up >= 1.7.
``memory``
    Peak resident memory and wall time of a 10^6-point (1000 x 1000) N = 2
    ``fx.sweep(..., measures=("stability",))`` in a child process; target < 1 GB.

``sweep_limit``
    ``fx.sweep(cfg, {"body.area": geomspace(0.1, 300, 10^6)}, measures=("stability",))``
    (the public API: packing, fused linearization, edge-on test, eigenvalues, dataset)
    against ``numpy.linalg.eigvals`` alone on the same 10^6 stacked A, interleaved, for
    N = 2 and 4; target >= 0.95. The sweep runs on the local executor's default threads,
    and once more with ``workers=1`` (one core, for comparison). With the fused kernel's
    own time on those points.
``ensemble``
    1000 members (random initial deflections and rates) of the nominal 2-boom model over
    600 s: one batched ``fx.simulate`` against one-at-a-time ``fx.simulate`` (timed on a
    few members, interleaved, scaled to 1000); target >= 50 x; the largest angle
    difference between a batched member and its single run.
``spatial``
    ``flexaero generate --spatial --booms 6`` (the 3-D model, docs/theory/spatial.md) in a
    fresh process; target <= 60 s. With the compile time of its C library at the runtime's
    flags (``models.C_FLAGS``, -O3).
``cold_compile``
    First call of ``flexaero sensitivity paper_4boom`` in a child process with an empty
    compiler cache (both C units compiled), and the ∂/∂p unit alone at -O3 vs the cold-path
    flags; target < 15 s.
``eigen``
    The generated batched eigen-solver (``flexaero_sym.model.eigen.batched_eigvals``, LAPACK
    fallback included) against ``numpy.linalg.eigvals`` on the same 10^6 stacked A of
    ``paper_{N}boom`` over ``body.area`` (N = 2, 4; N = 8 reported, on fewer points), one
    BLAS thread; and ``fx.sweep(..., measures=("stability",))`` on one worker against
    ``eigvals`` on one thread, and on the local executor's threads against ``eigvals`` over the
    sweep's chunks on a thread pool of the same size, best of three interleaved repeats.
    Targets: solver >= 3 x, both sweeps >= 2.5 x. With the largest disagreement with LAPACK
    (sorted; relative to the point's spectral radius and to each eigenvalue) and the fallback
    counts. ``--only eigen`` runs
    this section alone.
``sweep_stages``
    Thread CPU time per point of each stage of one default-size stability chunk (packing,
    edge-on test, fused linearization, solver, max real part, the whole chunk as the sweep
    runs it and by the configuration route) against
    ``numpy.linalg.eigvals`` on the same A, one thread, N as ``eigen``: what the sweep spends
    outside the solver, as a share of LAPACK's time. ``--only sweep_stages`` (seconds).
``control``
    (a) ``fx.robustness`` of an LQG schedule designed over ``paper_2boom_pass`` (13 frozen
    times, −600..0 s): 10^4 draws, each with the closed-loop eigenvalues at 25 frozen pass
    conditions (−600..600 s), both worker processes; target < 60 s.  (b) ``fx.simulate_pass``
    of that schedule through the whole window (LQG estimator, wheel torque and momentum
    limits, sensor noise; 0.1 s samples, RK4 on the fused C right-hand side); target < 3 s.
``design``
    Evaluations and seconds of the Fig 7 stability boundary by continuation
    (``fx.stability_boundary``) against the 60 x 91 grid (target: < 10 % of its evaluations,
    every point |α| ≤ 1e-9 of the spectral radius), and of the most stable layout of the two-
    boom craft (pair angle, hinge x) and the four-boom craft (four boom angles) by
    ``fx.optimize_design`` against the grids that answer the same questions (89 x 36, 12^4).
    ``--only design`` runs this section alone.

``explore_map``
    The explorer's stability map (``flexaero explore``): the default 100 x 100 grid of the
    paper's Fig 7 axes on ``paper_2boom`` through ``fx.sweep`` (C backend, default local
    threads), and the whole map callback (sweep + the plotly figure the page receives);
    target < 0.5 s.
``monte_carlo``
    1000 dispersed closed-loop passes of ``paper_2boom_mission`` (its ``[dispersions]``,
    density perturbation, sensor noise and wheel limits; an LQG schedule designed on the
    nominal pass) in bulk (``fx.monte_carlo``, one chunk, local) against ``fx.simulate_pass``
    of the same draws one at a time (``design_config`` the nominal pass): a sample of the
    single calls is timed, interleaved, and scaled to 1000; target >= 20 x; the largest
    difference of peak pointing error and peak deflection (deg) between a bulk draw and its
    single call. ``--only monte_carlo`` runs this section alone.

Timing policy: every figure is the best (minimum) of several repetitions, and
figures that are compared with each other are measured interleaved in the same run, so
the ratios are what to read on a noisy machine. Nothing is cached between runs (the
baseline is rebuilt every time); models that are missing (N = 8) are generated into the
user cache once, as ``flexaero generate`` would.
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import json
import math
import os
import platform
import pstats
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

SCHEMA = "flexaero-bench/1"

TARGETS = {
    "design_boundary_fraction": 0.1,  # evaluations of the Fig 7 boundary / the 60 x 91 grid's, <
    "stability_ratio": 0.8,     # full sweep throughput / eigenvalues-only throughput, >=
    "parallel_speedup": 1.7,    # 2 worker processes / 1 worker process, >=
    "memory_peak_mb": 1024.0,   # peak RSS of the 10^6-point sweep, <
    "sweep_limit_ratio": 0.95,  # fx.sweep stability throughput / eigvals-only, 10^6 points, >=
    "ensemble_speedup": 50.0,   # batched / one-at-a-time simulation throughput, >=
    "ensemble_agreement_rad": 1e-6,  # batched member vs its single run, <
    "cold_sensitivity_s": 15.0,  # first `flexaero sensitivity paper_4boom` on a cold cache, <
    "generate_s": {8: 15.0, 12: 30.0},  # `flexaero generate --booms N`, fresh process, wall s, <=
    "spatial_generate_s": 60.0,  # `flexaero generate --spatial --booms 6`, fresh process, wall s, <=
    "robustness_pass_s": 60.0,  # 10^4 draws x 25 frozen pass conditions, closed-loop eigenvalues, <
    "closed_loop_pass_s": 3.0,  # LQG pass simulation with limits and noise, <
    "explore_map_s": 0.5,       # the explorer's 100 x 100 stability map callback, <
    "monte_carlo_speedup": 20.0,  # bulk dispersed closed-loop passes / one simulate_pass at a time, >=
    "monte_carlo_agreement_deg": 1e-6,  # bulk draw vs its single simulate_pass, peak angles, <
    "eigen_solver_ratio": 3.0,  # batched eigen-solver / numpy.linalg.eigvals, one thread each, >=
    "eigen_sweep_ratio": 2.5,   # fx.sweep stability / eigvals, same thread count on both sides, >=
}
DEFAULT_BASELINE_BUDGET = 300.0
# The sections of a report, in the order they run (``--only`` picks some).
SECTIONS = ("derive", "spatial", "assembly", "stability", "parallel", "memory", "sweep_limit", "ensemble",
            "eigen", "sweep_stages", "control", "design", "explore_map", "monte_carlo", "cold_compile", "baseline")

# Sizes of the full run and of --quick.
FULL = {
    "derive_booms": tuple(range(1, 13)),
    "assembly_booms": (2, 4, 8),
    "baseline_booms": (2, 4, 8),
    "stability_booms": (2, 4),
    "parallel_booms": (2, 4),
    "assembly_points": 20_000,
    "baseline_points": 2_000,
    "stability_points": 20_000,
    "parallel_points": 40_000,
    "memory_grid": (1000, 1000),
    "repeats": 5,
    "sweep_limit_booms": (2, 4),
    "sweep_limit_points": 1_000_000,
    "ensemble_members": 1000,
    "ensemble_t_end": 600.0,
    "ensemble_singles": 3,
    "cold_compile": True,
    "spatial_booms": 6,
    "control_draws": 10_000,
    "control_times": 25,
    "explore_points": 100,
    "monte_carlo_draws": 1000,
    "monte_carlo_singles": 20,
    "monte_carlo_window": (-600.0, 600.0),
    "eigen_booms": (2, 4),
    "eigen_points": 1_000_000,
    "eigen_reported_booms": (8,),
    "eigen_reported_points": 200_000,
}
QUICK = {
    "derive_booms": (1, 2),
    "assembly_booms": (2,),
    "baseline_booms": (),
    "stability_booms": (2,),
    "parallel_booms": (2,),
    "assembly_points": 2_000,
    "baseline_points": 200,
    "stability_points": 2_000,
    "parallel_points": 4_000,
    "memory_grid": (100, 100),
    "repeats": 2,
    "sweep_limit_booms": (2,),
    "sweep_limit_points": 20_000,
    "ensemble_members": 50,
    "ensemble_t_end": 60.0,
    "ensemble_singles": 2,
    "cold_compile": False,
    "spatial_booms": 1,
    "control_draws": 1_000,
    "control_times": 25,
    "explore_points": 100,
    "monte_carlo_draws": 100,
    "monte_carlo_singles": 4,
    "monte_carlo_window": (-60.0, 60.0),
    "eigen_booms": (2,),
    "eigen_points": 20_000,
    "eigen_reported_booms": (),
    "eigen_reported_points": 0,
}

# Default growth laws used to extrapolate the baseline when only one size was measured:
# un-CSE'd op counts grow like N^1.5 (1.37 M at N = 2, 3.87 M at N = 4) and the lambdify
# build time is taken proportional to the op count.
_OPS_EXPONENT_IN_N = 1.5
_BUILD_EXPONENT_IN_OPS = 1.0

_START = time.perf_counter()


def _log(message: str) -> None:
    print(f"[bench {time.perf_counter() - _START:7.1f} s] {message}", file=sys.stderr, flush=True)


# --------------------------------------------------------------------------- points


def bench_config(n_booms: int):
    """The nominal paper configuration with ``n_booms`` identical booms.

    Neutral angles spread over 35..145 deg with alternating signs (never near the
    edge-on 0 / 180 deg).
    """
    from flexaero_sym.config.configuration import default_config, load_config

    raw = default_config().to_dict()
    template = dict(raw["booms"][0])
    magnitudes = np.linspace(35.0, 145.0, n_booms) if n_booms > 1 else np.array([135.0])
    raw["booms"] = [dict(template, neutral_angle=float(m if i % 2 == 0 else -m))
                    for i, m in enumerate(magnitudes)]
    return load_config(raw)


def bench_points(model, points: int, seed: int = 0):
    """``(q, p)``: ``points`` random valid configurations of ``model`` at θ = 0.

    Every entry of the nominal parameter vector is scaled by an independent factor in
    [0.9, 1.1] (signs kept; neutral angles stay within 31..160 deg of the hub axis,
    rebound and specular fraction within [0, 1]).
    """
    nominal = model.parameter_array(bench_config(model.n_booms))
    rng = np.random.default_rng(seed)
    p = nominal * (1.0 + 0.1 * rng.uniform(-1.0, 1.0, (points, nominal.size)))
    q = np.zeros((points, model.n_q))
    return q, p


def _steal_s() -> float | None:
    """CPU time the host has withheld from this machine's CPUs so far (``steal`` of
    /proc/stat, summed over the CPUs), s; None where there is no such figure. On a shared
    virtual machine it is what a two-thread run loses that a one-thread run does not see."""
    try:
        with open("/proc/stat") as stat:
            fields = stat.readline().split()
        return int(fields[8]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


def _steal_text(seconds: float | None) -> str:
    return "n/a" if seconds is None else f"{seconds:.2f} s"


def _timed_with_steal(fn) -> tuple[float, float | None]:
    """Wall time of ``fn()`` and the host's steal during it (s)."""
    steal, start = _steal_s(), time.perf_counter()
    fn()
    elapsed, steal_end = time.perf_counter() - start, _steal_s()
    return elapsed, None if steal is None or steal_end is None else steal_end - steal


def _best(fn, repeats: int) -> tuple[float, list[float]]:
    times = []
    for _ in range(max(1, repeats)):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times), times


def _max_real(model, q, p):
    from flexaero_sym.model.linear import assemble

    lin = assemble(model, q, p)
    return np.linalg.eigvals(lin.A).real.max(axis=-1)


# --------------------------------------------------------------------------- subprocesses


def _child_env() -> dict:
    """Environment of child processes: as this one's (BLAS settings included)."""
    return dict(os.environ)


def _popen_wait(proc, timeout):
    """Wait for ``proc`` with os.wait4 (for its own rusage), killing it after ``timeout`` s."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid == proc.pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return usage
        if deadline is not None and time.monotonic() > deadline:
            proc.kill()
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            raise subprocess.TimeoutExpired(proc.args, timeout)
        time.sleep(0.05)


def _child(code: str, args: list[str], timeout: float | None = None) -> tuple[dict, float, float]:
    """Run ``python -c code args`` in a fresh interpreter.

    Returns (the last JSON line printed, wall seconds, that child's peak RSS in MB). The
    peak is the child's own ``ru_maxrss`` (``os.wait4``): the per-child form of
    ``getrusage(RUSAGE_CHILDREN).ru_maxrss``, which is the maximum over *every* child so
    far (SymPy derive children included) and so cannot isolate one run.
    """
    import tempfile

    start = time.perf_counter()
    with tempfile.TemporaryFile("w+") as out:
        proc = subprocess.Popen([sys.executable, "-c", code, *args], stdout=out, env=_child_env(), text=True)
        try:
            usage = _popen_wait(proc, timeout)
        except BaseException:
            if proc.returncode is None:
                proc.kill()
                os.wait4(proc.pid, 0)
                proc.returncode = -9
            raise
        out.seek(0)
        text = out.read()
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"benchmark child {' '.join(args)} failed with exit status {proc.returncode}")
    lines = [line for line in text.splitlines() if line.startswith("{")]
    if not lines:
        raise RuntimeError(f"benchmark child {' '.join(args)} printed no result")
    return json.loads(lines[-1]), wall, usage.ru_maxrss / 1024.0


_CHILD = (f"import sys; sys.path.insert(0, {str(Path(__file__).resolve().parent)!r}); "
          "import flexaero_bench; flexaero_bench._child_main(sys.argv[1:])")


def _child_main(argv: list[str]) -> None:
    """Entry point of the benchmark's child processes: prints one JSON line."""
    kind, rest = argv[0], argv[1:]
    result = {"baseline": _child_baseline, "memory": _child_memory, "cold": _child_cold}[kind](*rest)
    print(json.dumps(result), flush=True)


# --------------------------------------------------------------------------- 1. derive


# The kernels of docs/CONTRACT.md (emitted for every N; parameter-sensitivity kernels come on top for small N).
_CONTRACT_FUNCTIONS = ("mass_matrix", "forcing", "jacobian_q", "jacobian_qd", "jacobian_u", "boom_flow_angle",
                       "boom_coefficients", "boom_force", "hub_force", "body_positions")


def _flexaero_command() -> list[str]:
    """The ``flexaero`` console script of this interpreter (``python -m flexaero_sym.cli`` without one)."""
    script = Path(sys.executable).with_name("flexaero")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "flexaero_sym.cli"]


def _header_op_counts(header: Path) -> dict:
    """``{kernel: ops}`` from the "Operation counts after CSE" block of an emitted C header."""
    counts, inside = {}, False
    for line in header.read_text().splitlines():
        if "Operation counts after CSE" in line:
            inside = True
        elif inside:
            fields = line.lstrip("/ ").split()
            if len(fields) != 2 or not fields[1].isdigit():
                break
            if fields[0] != "total":
                counts[fields[0]] = int(fields[1])
    return counts


def time_generate(n_booms: int, spatial: bool = False) -> dict:
    """``flexaero generate --booms N`` (``--spatial``) as a user runs it: a fresh process, timed.

    ``process_s`` is its wall time (the figure the targets and the pages quote), ``cpu_s`` the
    CPU seconds of the process and its worker processes, ``render_s`` what the command itself
    prints (derive + emit, imports excluded).
    """
    import tempfile

    flags = ["--spatial"] if spatial else []
    with tempfile.TemporaryDirectory(prefix="flexaero-generate-") as out_dir:
        argv = _flexaero_command() + ["generate", *flags, "--booms", str(n_booms), "--out", out_dir]
        start = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=_child_env(), text=True)
        text = proc.stdout.read()
        usage = _popen_wait(proc, None)
        wall = time.perf_counter() - start
        if proc.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} failed with exit status {proc.returncode}:\n{text}")
        folder = Path(out_dir) / (("spatial_" if spatial else "") + f"booms_{n_booms}")
        header = folder / f"flexaero_{'s' if spatial else 'b'}{n_booms}.h"
        ops = {}
        for path in (header, header.with_name(header.stem + "_dp.h")):  # the ∂/∂p unit, where emitted
            ops.update(_header_op_counts(path) if path.is_file() else {})
        result = {"n_booms": n_booms, "command": "flexaero generate " + " ".join(flags + ["--booms", str(n_booms)]),
                  "process_s": wall, "cpu_s": usage.ru_utime + usage.ru_stime,
                  "render_s": float(text.split("derived and emitted in ")[1].split(" s")[0]),
                  "total_ops": sum(ops.values()),
                  "contract_ops": sum(v for k, v in ops.items() if k in _CONTRACT_FUNCTIONS),
                  "n_functions": len(ops), "op_counts": ops, "peak_rss_mb": usage.ru_maxrss / 1024.0}
        if spatial:
            source = header.with_suffix(".c")
            from flexaero_sym.model.kernels import C_FLAGS, c_compiler

            start = time.perf_counter()
            subprocess.run([c_compiler(), *C_FLAGS, "-I", str(folder), "-o", str(source.with_suffix(".so")),
                            str(source), "-lm"], check=True, capture_output=True)
            result.update(compile_O3_s=time.perf_counter() - start, c_flags=" ".join(C_FLAGS))
    return result


def bench_derive(booms) -> list[dict]:
    rows = []
    for n in booms:
        row = time_generate(n)
        target = TARGETS["generate_s"].get(n)
        if target is not None:
            row.update(target_s=target, **{"pass": bool(row["process_s"] <= target)})
        rows.append(row)
        _log(f"{row['command']}: {row['process_s']:.2f} s ({row['cpu_s']:.2f} CPU s, derive + emit "
             f"{row['render_s']:.2f} s), {row['total_ops']} ops, {row['peak_rss_mb']:.0f} MB")
    return rows


def bench_spatial(n_booms: int) -> dict:
    """``flexaero generate --spatial --booms N`` in a fresh process, then its C library's compile time."""
    result = time_generate(n_booms, spatial=True)
    result.update(target_s=TARGETS["spatial_generate_s"],
                  **{"pass": bool(result["process_s"] <= TARGETS["spatial_generate_s"])})
    _log(f"{result['command']}: {result['process_s']:.1f} s ({result['cpu_s']:.1f} CPU s), "
         f"{result['total_ops']} ops, C compile {result['compile_O3_s']:.1f} s at {result['c_flags'].split()[0]}")
    return result


# --------------------------------------------------------------------------- 2. assembly


class LambdifiedModel:
    """``sympy.lambdify`` functions behind the kernel interface :func:`linear.assemble` uses.

    ``functions[name]`` is a lambdified function of ``(q, qd, qdd, u, p)`` (sequences of
    entries, as the generated NumPy module takes) returning the nested list of entries
    of ``name``; ``shapes[name]`` is the output shape.
    """

    # What linear.assemble asks of a model besides its kernels: a planar one, one wheel.
    kind = "planar"
    input_names = ("u",)

    def __init__(self, functions: dict, shapes: dict, n_q: int, state_names):
        self.functions = functions
        self.shapes = shapes
        self.n_q = n_q
        self.state_names = tuple(state_names)

    def _call(self, name, q, qd, qdd, u, p):
        batch = np.broadcast_shapes(q.shape[:-1], p.shape[:-1])
        value = self.functions[name](np.moveaxis(q, -1, 0), np.moveaxis(qd, -1, 0),
                                     np.moveaxis(qdd, -1, 0), u, np.moveaxis(p, -1, 0))
        shape = self.shapes[name]
        out = np.empty(batch + shape)
        flat = out.reshape(batch + (-1,))
        entries = value
        for _ in range(len(shape) - 1):
            entries = [e for row in entries for e in row]
        for k, entry in enumerate(entries):
            flat[..., k] = entry
        return flat.reshape(batch + shape)

    def _zeros(self, q):
        return np.zeros(q.shape[:-1] + (self.n_q,))

    def mass_matrix(self, q, p):
        z = self._zeros(q)
        return self._call("mass_matrix", q, z, z, z[..., 0], p)

    def forcing(self, q, qd, u, p):
        return self._call("forcing", q, qd, self._zeros(q), u, p)

    def jacobian_q(self, q, qd, qdd, u, p):
        return self._call("jacobian_q", q, qd, qdd, u, p)

    def jacobian_qd(self, q, qd, p):
        z = self._zeros(q)
        return self._call("jacobian_qd", q, qd, z, z[..., 0], p)

    def jacobian_u(self, q, p):
        z = self._zeros(q)
        return self._call("jacobian_u", q, z, z, z[..., 0], p)


_BASELINE_FUNCTIONS = ("mass_matrix", "forcing", "jacobian_q", "jacobian_qd", "jacobian_u")


def _nested_map(fn, nested):
    if isinstance(nested, (list, tuple)):
        return [_nested_map(fn, e) for e in nested]
    return fn(nested)


def _nested_shape(nested) -> tuple:
    if isinstance(nested, (list, tuple)):
        return (len(nested),) + _nested_shape(nested[0])
    return ()


def _nested_flat(nested):
    if isinstance(nested, (list, tuple)):
        return [e for x in nested for e in _nested_flat(x)]
    return [nested]


def _child_baseline(n: str, points: str, seed: str, count: str, budget: str, prior: str) -> dict:
    """Build the lambdify baseline of N booms and time ``assemble`` with it (child process).

    ``prior`` (JSON) holds earlier (ops, build_s) measurements; once the op count is
    known the build time is extrapolated from them and the build skipped when that
    exceeds ``budget``. A build that runs past twice the budget is interrupted.
    """
    import signal

    import sympy as sp

    from flexaero_sym.model import linear
    from flexaero_sym.model.generation import generator
    from flexaero_sym.model.models import load_model

    n_booms, points, seed, budget = int(n), int(points), int(seed), float(budget)
    prior = json.loads(prior)
    package = generator().__name__.rpartition(".")[0]
    derive_linearize = importlib.import_module(f"{package}.linearize")
    derive_model = importlib.import_module(f"{package}.model")

    result = {"n_booms": n_booms, "points": points}
    start = time.perf_counter()
    model = derive_model.build(n_booms)
    jac = derive_linearize.jacobians(model)
    outputs = {"mass_matrix": model.mass_matrix, "forcing": model.forcing, **jac}
    expanded = {name: _nested_map(model.graph.expand, outputs[name]) for name in _BASELINE_FUNCTIONS}
    result["expand_s"] = time.perf_counter() - start

    if count == "1":
        start = time.perf_counter()
        result["ops_by_function"] = {name: int(sum(sp.count_ops(e) for e in _nested_flat(expanded[name])))
                                     for name in _BASELINE_FUNCTIONS}
        result["ops"] = sum(result["ops_by_function"].values())
        result["count_ops_s"] = time.perf_counter() - start
        estimate = _extrapolate_build(prior, n_booms, result["ops"])
        result["estimated_build_s"] = estimate
        if estimate is not None and estimate > budget:
            result.update(status="not run", reason=f"extrapolated build time {estimate:.0f} s > budget {budget:.0f} s")
            return result

    args = [list(model.q), list(model.qd), list(model.qdd), model.u, list(model.parameters)]
    modules = [{"sgn": np.sign}, "numpy"]

    def interrupt(signum, frame):
        raise TimeoutError

    limit = 2.0 * budget
    signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, limit)
    functions, build_by_function = {}, {}
    start = time.perf_counter()
    try:
        for name in _BASELINE_FUNCTIONS:
            t0 = time.perf_counter()
            functions[name] = sp.lambdify(args, expanded[name], modules=modules, cse=False)
            build_by_function[name] = time.perf_counter() - t0
    except TimeoutError:
        result.update(status="not run", reason=f"build interrupted after {limit:.0f} s (2 x budget)",
                      build_s=None, partial_build_s=time.perf_counter() - start)
        return result
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    result["build_s"] = time.perf_counter() - start
    result["build_by_function_s"] = build_by_function
    del expanded

    shapes = {name: _nested_shape(outputs[name]) for name in _BASELINE_FUNCTIONS}
    baseline = LambdifiedModel(functions, shapes, len(model.q), model.state_names)
    reference_model = load_model(n_booms, backend="c")
    q, p = bench_points(reference_model, points, seed)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        first = time.perf_counter()
        lin = linear.assemble(baseline, q, p)
        first = time.perf_counter() - first
        times = [first]
        if first < 10.0:
            times.append(_best(lambda: linear.assemble(baseline, q, p), 1)[0])
        reference = linear.assemble(reference_model, q, p)
    scale = max(float(np.abs(reference.A).max()), 1e-300)
    result.update(
        status="run", seconds=min(times), times_s=times, points_per_s=points / min(times),
        max_rel_diff_A_vs_c=float(np.abs(lin.A - reference.A).max() / scale),
    )
    return result


def _extrapolate_build(prior: list[dict], n_booms: int, ops: float | None) -> float | None:
    """Lambdify build seconds for ``n_booms`` (op count ``ops`` if known) from earlier runs.

    ``prior``: measured ``{"n_booms", "ops", "build_s"}`` rows, smallest N first. With two
    or more rows the exponents of ``ops ~ N^a`` and ``build ~ ops^b`` come from the last
    two; with one, the defaults (a = 1.5, b = 1). ``None`` without any measurement.
    """
    rows = [r for r in prior if r.get("build_s")]
    if not rows:
        return None
    last = rows[-1]
    counted = [r for r in prior if r.get("ops")]
    if ops is None:
        if len(counted) >= 2:
            a = math.log(counted[-1]["ops"] / counted[-2]["ops"]) / math.log(counted[-1]["n_booms"] / counted[-2]["n_booms"])
        else:
            a = _OPS_EXPONENT_IN_N
        if last.get("ops"):
            ops = last["ops"] * (n_booms / last["n_booms"]) ** a
        else:  # no op counts at all: scale the build time with N directly
            return last["build_s"] * (n_booms / last["n_booms"]) ** (a * _BUILD_EXPONENT_IN_OPS)
    if len(rows) >= 2 and rows[-2].get("ops") and last.get("ops") and rows[-2]["ops"] != last["ops"]:
        b = math.log(last["build_s"] / rows[-2]["build_s"]) / math.log(last["ops"] / rows[-2]["ops"])
    else:
        b = _BUILD_EXPONENT_IN_OPS
    return last["build_s"] * (ops / last["ops"]) ** b if last.get("ops") else None


def _extrapolate_ops(prior: list[dict], n_booms: int) -> float | None:
    counted = [r for r in prior if r.get("ops")]
    if not counted:
        return None
    if len(counted) >= 2:
        a = math.log(counted[-1]["ops"] / counted[-2]["ops"]) / math.log(counted[-1]["n_booms"] / counted[-2]["n_booms"])
    else:
        a = _OPS_EXPONENT_IN_N
    return counted[-1]["ops"] * (n_booms / counted[-1]["n_booms"]) ** a


def bench_baseline(booms, points: int, budget: float, count_ops: bool = True, seed: int = 1) -> list[dict]:
    rows, prior = [], []
    for n in booms:
        ops = _extrapolate_ops(prior, n)
        estimate = _extrapolate_build(prior, n, ops)
        if prior and estimate is None:
            estimate = math.inf
        # Counting the un-CSE'd ops is itself minutes at N = 8: decide from extrapolation
        # first, and count in the child only when the build may fit.
        if estimate is not None and estimate > budget:
            row = {"n_booms": n, "points": points, "status": "not run", "estimated_build_s": estimate,
                   "ops_extrapolated": ops,
                   "reason": f"extrapolated build time {estimate:.0f} s > budget {budget:.0f} s"}
            rows.append(row)
            _log(f"baseline N={n}: not run (extrapolated build time {estimate:.0f} s > {budget:.0f} s)")
            continue
        _log(f"baseline N={n}: building sympy.lambdify of the expanded expressions "
             f"(budget {budget:.0f} s{'' if estimate is None else f', extrapolated {estimate:.0f} s'}) ...")
        try:
            row, wall, peak = _child(_CHILD, ["baseline", str(n), str(points), str(seed), "1" if count_ops else "0",
                                              str(budget), json.dumps(prior)], timeout=4 * budget + 900)
        except subprocess.TimeoutExpired:
            row, wall, peak = {"n_booms": n, "points": points, "status": "not run",
                               "reason": "child process killed after its time limit"}, None, None
        row.update(process_s=wall, peak_rss_mb=peak)
        rows.append(row)
        if row.get("build_s"):
            prior.append({"n_booms": n, "ops": row.get("ops"), "build_s": row["build_s"]})
            _log(f"baseline N={n}: build {row['build_s']:.1f} s, {row.get('ops') or '?'} ops, "
                 f"{row['points_per_s']:.0f} points/s (max rel diff of A vs C {row['max_rel_diff_A_vs_c']:.1e})")
        else:
            _log(f"baseline N={n}: not run ({row.get('reason')})")
    return rows


def _ensure_model(n_booms: int) -> str:
    """Find the model for ``n_booms`` or generate it into the user cache; returns where."""
    from flexaero_sym.model.generation import generate
    from flexaero_sym.model.models import ModelNotFoundError, find_model_dir

    try:
        return str(find_model_dir(n_booms, generate=False))
    except ModelNotFoundError:
        _log(f"no generated model for N={n_booms}: generating it into the user cache ...")
        report = generate(n_booms)
        return report["path"]


def bench_assembly(booms, points: int, repeats: int) -> list[dict]:
    from flexaero_sym.model.linear import assemble
    from flexaero_sym.model.models import load_model

    rows = []
    for n in booms:
        directory = _ensure_model(n)
        models = {backend: load_model(n, backend=backend) for backend in ("numpy", "c")}
        q, p = bench_points(models["c"], points)
        for model in models.values():
            assemble(model, q[:100], p[:100])  # warm-up (C compile / import)
        times = {backend: [] for backend in models}
        for _ in range(repeats):  # interleaved, so noise hits both backends alike
            for backend, model in models.items():
                times[backend].append(_best(lambda: assemble(model, q, p), 1)[0])
        row = {"n_booms": n, "points": points, "model": Path(directory).name}  # the folder, not this machine's path
        for backend in models:
            best = min(times[backend])
            row[backend] = {"seconds": best, "points_per_s": points / best, "times_s": times[backend]}
        row["c_over_numpy"] = row["c"]["points_per_s"] / row["numpy"]["points_per_s"]
        rows.append(row)
        _log(f"assembly N={n}: NumPy {row['numpy']['points_per_s']:.0f}, C {row['c']['points_per_s']:.0f} points/s")
    return rows


# --------------------------------------------------------------------------- 3. stability


def _profile_assembly(model, q, p, top: int = 6) -> list[dict]:
    """cProfile of ``assemble``: the functions with the most own time (ufuncs such as
    matmul count toward the Python function that calls them)."""
    from flexaero_sym.model.linear import assemble

    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(3):
        assemble(model, q, p)
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    total = sum(v[2] for v in stats.values()) or 1e-300
    rows = sorted(((v[2], v[3], v[0], k) for k, v in stats.items()), reverse=True)[:top]
    return [{"function": f"{Path(k[0]).name}:{k[1]}({k[2]})", "calls": int(calls),
             "own_s": own / 3, "cumulative_s": cum / 3, "fraction": own / total}
            for own, cum, calls, k in rows]


def bench_stability(booms, points: int, repeats: int) -> list[dict]:
    from flexaero_sym.model.linear import assemble
    from flexaero_sym.model.models import load_model

    rows = []
    for n in booms:
        model = load_model(n, backend="c")
        q, p = bench_points(model, points, seed=2)
        A = assemble(model, q, p).A
        _max_real(model, q[:100], p[:100])
        t_full, t_eig, t_asm = [], [], []
        for _ in range(repeats):  # interleaved
            t_full.append(_best(lambda: _max_real(model, q, p), 1)[0])
            t_eig.append(_best(lambda: np.linalg.eigvals(A), 1)[0])
            t_asm.append(_best(lambda: assemble(model, q, p), 1)[0])
        full, eig, asm = min(t_full), min(t_eig), min(t_asm)
        ratio = eig / full  # (points/full) / (points/eig)
        row = {
            "n_booms": n, "points": points, "backend": "c", "blas_threads": 1,
            "full_s": full, "eig_only_s": eig, "assemble_s": asm,
            "full_points_per_s": points / full, "eig_only_points_per_s": points / eig,
            "assemble_points_per_s": points / asm,
            "ratio_full_over_eig_only": ratio, "target": TARGETS["stability_ratio"],
            "pass": bool(ratio >= TARGETS["stability_ratio"]),
            "times_s": {"full": t_full, "eig_only": t_eig, "assemble": t_asm},
            "assembly_profile": _profile_assembly(model, q, p),
        }
        rows.append(row)
        _log(f"stability N={n}: full {points / full:.0f}, eig-only {points / eig:.0f} points/s, "
             f"ratio {ratio:.3f} (target >= {TARGETS['stability_ratio']})")
    return rows


# --------------------------------------------------------------------------- 4. parallel

_WORKER: dict = {}


def _worker_init(booms, points, seed):
    from threadpoolctl import threadpool_limits

    from flexaero_sym.model.models import load_model

    _WORKER["blas"] = threadpool_limits(limits=1)  # kept for the life of the worker
    for n in booms:
        model = load_model(n, backend="c")
        q, p = bench_points(model, points, seed)
        half = points // 2
        _WORKER[n] = (model, ((q[:half], p[:half]), (q[half:], p[half:])))
        _max_real(model, q[:50], p[:50])


def _worker_task(job):
    """Stability of one half of the points; returns (max real parts, wall s, CPU s)."""
    n, chunk = job
    model, chunks = _WORKER[n]
    q, p = chunks[chunk]
    wall, cpu = time.perf_counter(), time.process_time()
    result = _max_real(model, q, p)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def _worker_spin(iterations):
    """Fixed pure-Python work: calibrates how much parallelism the machine gives right now."""
    wall, cpu = time.perf_counter(), time.process_time()
    total = 0
    for i in range(iterations):
        total += i * i
    return total, time.perf_counter() - wall, time.process_time() - cpu


def _worker_sleep(seconds):
    time.sleep(seconds)
    return os.getpid()


def bench_parallel(booms, points: int, repeats: int, seed: int = 3) -> list[dict]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")
    pools = {w: ProcessPoolExecutor(w, mp_context=context, initializer=_worker_init,
                                    initargs=(tuple(booms), points, seed)) for w in (1, 2)}
    rows = []
    try:
        for workers, pool in pools.items():  # start (and initialize) every worker first
            pids = set(pool.map(_worker_sleep, [1.0] * workers))
            if len(pids) != workers:
                _log(f"parallel: warm-up reached {len(pids)} of {workers} workers")
        def timed(pool, task, jobs):
            start = time.perf_counter()
            out = list(pool.map(task, jobs))
            wall = time.perf_counter() - start
            # CPU share each task got while it ran: < 1 means it waited for a core
            share = sum(cpu for _, _, cpu in out) / max(sum(w for _, w, _ in out), 1e-12)
            return wall, share, [r for r, _, _ in out]

        spin = {1: [], 2: []}
        for _ in range(repeats):  # the machine's parallel capacity, same protocol
            for workers, pool in pools.items():
                spin[workers].append(timed(pool, _worker_spin, [2_000_000, 2_000_000])[:2])
        spin_speedup = min(w for w, _ in spin[1]) / min(w for w, _ in spin[2])
        _log(f"parallel: pure-Python calibration speed-up with 2 processes {spin_speedup:.2f}")
        for n in booms:
            jobs = [(n, 0), (n, 1)]
            times = {1: [], 2: []}
            shares = {1: [], 2: []}
            results = {}
            for _ in range(repeats):  # interleaved
                for workers, pool in pools.items():
                    wall, share, out = timed(pool, _worker_task, jobs)
                    results[workers] = np.concatenate(out)
                    times[workers].append(wall)
                    shares[workers].append(share)
            one, two = min(times[1]), min(times[2])
            speedup = one / two
            same = bool(np.array_equal(results[1], results[2]))
            row = {
                "n_booms": n, "points": points, "backend": "c", "blas_threads_per_worker": 1,
                "one_process_s": one, "two_processes_s": two,
                "one_process_points_per_s": points / one, "two_processes_points_per_s": points / two,
                "speedup": speedup, "target": TARGETS["parallel_speedup"],
                "pass": bool(speedup >= TARGETS["parallel_speedup"]),
                "results_identical": same, "times_s": {"1": times[1], "2": times[2]},
                "cpu_share": {"1": shares[1][int(np.argmin(times[1]))], "2": shares[2][int(np.argmin(times[2]))]},
                "calibration_speedup": spin_speedup,
                "calibration_times_s": {str(w): [x for x, _ in spin[w]] for w in spin},
                "cpu_count": os.cpu_count(),
                "load_average": list(os.getloadavg()),
            }
            rows.append(row)
            _log(f"parallel N={n}: 1 process {points / one:.0f}, 2 processes {points / two:.0f} points/s, "
                 f"speed-up {speedup:.2f} (target >= {TARGETS['parallel_speedup']}); CPU share per task "
                 f"{row['cpu_share']['2']:.2f} with 2 processes, {row['cpu_share']['1']:.2f} with 1")
    finally:
        for pool in pools.values():
            pool.shutdown()
    return rows


# --------------------------------------------------------------------------- 5. memory


def _memory_grid(n_area: int, n_angle: int) -> dict:
    return {"body.area": np.geomspace(0.1, 300.0, n_area),
            "pair.neutral_angle": np.linspace(5.0, 175.0, n_angle)}


def _child_memory(n_area: str, n_angle: str) -> dict:
    import resource

    import flexaero_sym as fx

    grid = _memory_grid(int(n_area), int(n_angle))
    cfg = fx.load_config("paper_2boom")
    start = time.perf_counter()
    ds = fx.sweep(cfg, grid, measures=("stability",), progress=False)
    wall = time.perf_counter() - start
    stable = float((ds["max_real_eigenvalue"] < 0).mean())
    return {"wall_s": wall, "n_points": int(ds.attrs["n_points"]), "n_edge_on": int(ds.attrs["n_edge_on"]),
            "chunk_size": int(ds.attrs.get("chunk_size", 0)), "stable_fraction": stable,
            "self_peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def bench_memory(grid_shape) -> dict:
    n_area, n_angle = grid_shape
    _log(f"memory: {n_area} x {n_angle} N=2 stability sweep in a child process ...")
    result, wall, peak = _child(_CHILD, ["memory", str(n_area), str(n_angle)])
    result.update({
        "grid": {"body.area": f"geomspace(0.1, 300, {n_area})",
                 "pair.neutral_angle": f"linspace(5, 175, {n_angle}) deg"},
        "n_booms": 2, "backend": "c", "measures": ["stability"],
        "process_s": wall, "peak_rss_mb": peak, "points_per_s": result["n_points"] / result["wall_s"],
        "target_mb": TARGETS["memory_peak_mb"], "pass": bool(peak < TARGETS["memory_peak_mb"]),
    })
    _log(f"memory: peak RSS {peak:.0f} MB, sweep {result['wall_s']:.1f} s "
         f"({result['points_per_s']:.0f} points/s)")
    return result


# --------------------------------------------------------------------------- 6. sweep at the limit


def bench_sweep_limit(booms, points: int, repeats: int) -> list[dict]:
    import flexaero_sym as fx
    from flexaero_sym.parallel import local_threads

    area = np.geomspace(0.1, 300.0, points)
    rows = []
    for n in booms:
        cfg = fx.load_config(f"paper_{n}boom")
        model = fx.model_for(cfg, backend="c")
        batch = cfg.with_values({"body.area": area})
        A = model.linearize(batch).A
        p = model.parameter_array(batch)
        q = np.zeros(p.shape[:-1] + (model.n_q,))
        fx.sweep(cfg, {"body.area": area[:1000]}, measures=("stability",), progress=False)  # warm-up
        t_sweep, t_single, t_eig, t_fused = [], [], [], []
        for _ in range(repeats):  # interleaved
            t_sweep.append(_best(lambda: fx.sweep(cfg, {"body.area": area}, measures=("stability",),
                                                  progress=False, backend="c"), 1)[0])
            t_single.append(_best(lambda: fx.sweep(cfg, {"body.area": area}, measures=("stability",),
                                                   progress=False, backend="c", workers=1), 1)[0])
            t_eig.append(_best(lambda: np.linalg.eigvals(A), 1)[0])
            t_fused.append(_best(lambda: model.linearization(q, p), 1)[0])
        sweep_s, single_s, eig_s, fused_s = min(t_sweep), min(t_single), min(t_eig), min(t_fused)
        ratio = eig_s / sweep_s
        rows.append({
            "n_booms": n, "points": points, "backend": "c", "blas_threads": 1, "threads": local_threads(),
            "sweep_s": sweep_s, "sweep_one_thread_s": single_s, "eig_only_s": eig_s,
            "fused_linearization_s": fused_s,
            "sweep_points_per_s": points / sweep_s, "eig_only_points_per_s": points / eig_s,
            "fused_points_per_s": points / fused_s, "ratio_sweep_over_eig_only": ratio,
            "ratio_one_thread_over_eig_only": eig_s / single_s,
            "target": TARGETS["sweep_limit_ratio"], "pass": bool(ratio >= TARGETS["sweep_limit_ratio"]),
            "times_s": {"sweep": t_sweep, "sweep_one_thread": t_single, "eig_only": t_eig, "fused": t_fused},
        })
        _log(f"sweep limit N={n}: fx.sweep {points / sweep_s:.0f} ({local_threads()} threads; one thread "
             f"{points / single_s:.0f}), eig-only {points / eig_s:.0f}, fused kernel {points / fused_s:.0f} "
             f"points/s, ratio {ratio:.3f} (one thread {eig_s / single_s:.3f}; target >= "
             f"{TARGETS['sweep_limit_ratio']})")
        del A
    return rows


# --------------------------------------------------------------------------- 6b. batched eigen-solver


def _eigvals_on_threads(A, threads: int, chunk: int) -> None:
    """``numpy.linalg.eigvals`` over chunks of ``A`` on a pool of ``threads`` (LAPACK releases the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(lambda start: np.linalg.eigvals(A[start:start + chunk]), range(0, len(A), chunk)))


def _disagreement(eig, ref) -> dict:
    """Largest difference from LAPACK's sorted eigenvalues: relative to each point's spectral
    radius, and to each eigenvalue (|lambda| > 0); points beyond 1e-10 of either kind."""
    diff = np.abs(eig - ref)
    radius = np.abs(ref).max(axis=-1, keepdims=True)
    by_radius = diff / radius
    with np.errstate(divide="ignore", invalid="ignore"):
        by_value = np.where(np.abs(ref) > 0, diff / np.abs(ref), 0.0)
    return {"max_rel_radius": float(by_radius.max()), "max_rel_eigenvalue": float(by_value.max()),
            "points_over_1e-10": int(((by_radius > 1e-10) | (by_value > 1e-10)).any(axis=-1).sum())}


def bench_eigen(booms, points: int, repeats: int, reported=(), reported_points: int = 0) -> list[dict]:
    import flexaero_sym as fx
    from flexaero_sym.model.eigen import batched_eigvals, lapack_eigvals, solver_lanes
    from flexaero_sym.parallel import local_threads

    threads = local_threads()
    rows = []
    for n, count in [(n, points) for n in booms] + [(n, reported_points) for n in reported]:
        _ensure_model(n)
        cfg = fx.load_config(f"paper_{n}boom") if n <= 4 else bench_config(n)
        grid = {"body.area": np.geomspace(0.1, 300.0, count)}
        A = fx.model_for(cfg, backend="c").linearize(cfg.with_values(grid)).A
        batched_eigvals(A[:1000], "c")  # warm-up: compile (once, cached) and load the solver
        fx.sweep(cfg, {"body.area": grid["body.area"][:1000]}, measures=("stability",), progress=False)
        times = {k: [] for k in ("solver", "eigvals", "sweep_one", "sweep_all", "eigvals_all")}
        steal = {k: [] for k in times}
        results = {}

        def measure(key, fn, keep=True):
            # what is kept stays alive through the next measurements, as a caller's result would
            def run():
                value = fn()
                results[key] = value if keep else None

            elapsed, stolen = _timed_with_steal(run)
            times[key].append(elapsed)
            steal[key].append(stolen)

        for _ in range(repeats):  # interleaved
            measure("solver", lambda: batched_eigvals(A, "c"))
            measure("eigvals", lambda: np.linalg.eigvals(A), keep=False)
            measure("sweep_one", lambda: fx.sweep(cfg, grid, measures=("stability",), progress=False, backend="c",
                                                  workers=1))
            measure("sweep_all", lambda: fx.sweep(cfg, grid, measures=("stability",), progress=False, backend="c",
                                                  workers=threads))
            chunk = int(results["sweep_all"].attrs["chunk_size"])
            measure("eigvals_all", lambda: _eigvals_on_threads(A, threads, chunk), keep=False)
        eig, n_fallback = results["solver"]
        ds = results["sweep_all"]
        best = {k: min(v) for k, v in times.items()}
        # the host's steal during the fastest run of each measurement
        best_steal = {k: steal[k][times[k].index(best[k])] for k in times}
        ref = lapack_eigvals(A)
        row = {
            "n_booms": n, "n_states": A.shape[-1], "points": count, "threads": threads, "blas_threads": 1,
            "solver_lanes": solver_lanes(A.shape[-1]),
            "reported_only": n in reported, "chunk_size": chunk, **{f"{k}_s": v for k, v in best.items()},
            "ratio_solver": best["eigvals"] / best["solver"],
            "ratio_sweep_one_thread": best["eigvals"] / best["sweep_one"],
            "ratio_sweep_all_threads": best["eigvals_all"] / best["sweep_all"],
            "solver_fallbacks": int(n_fallback), "sweep_fallbacks": int(ds.attrs["n_eigen_fallback"]),
            "solver_vs_lapack": _disagreement(eig, ref),
            "sweep_vs_lapack": _disagreement(ds.eigenvalues.values, ref),
            "times_s": times, "steal_s": steal, "best_steal_s": best_steal,
            # each repeat's two-thread pair, measured back to back: the machine's speed drifts
            # less within a pair than between the best runs of the two sides
            "paired_ratios_sweep_all_threads": [e / s for s, e in zip(times["sweep_all"], times["eigvals_all"])],
        }
        row["pass"] = bool(row["ratio_solver"] >= TARGETS["eigen_solver_ratio"]
                           and min(row["ratio_sweep_one_thread"], row["ratio_sweep_all_threads"])
                           >= TARGETS["eigen_sweep_ratio"])
        rows.append(row)
        _log(f"eigen N={n} ({count} points, {threads} threads): solver / eigvals {row['ratio_solver']:.2f}, "
             f"sweep(workers=1) / eigvals {row['ratio_sweep_one_thread']:.2f}, sweep({threads} threads) / "
             f"eigvals on {threads} threads {row['ratio_sweep_all_threads']:.2f}; fallbacks {n_fallback} (solver), "
             f"{row['sweep_fallbacks']} (sweep); max rel. difference from LAPACK "
             f"{row['sweep_vs_lapack']['max_rel_radius']:.1e} (of the radius), "
             f"{row['sweep_vs_lapack']['max_rel_eigenvalue']:.1e} (of the eigenvalue); host steal during the "
             f"fastest sweep({threads} threads) / eigvals({threads} threads) {_steal_text(best_steal['sweep_all'])} / "
             f"{_steal_text(best_steal['eigvals_all'])}; two-thread ratio of each repeat's back-to-back pair "
             + ", ".join(f"{r:.2f}" for r in row["paired_ratios_sweep_all_threads"]))
        del A, eig, ref, ds, results
    return rows


# --------------------------------------------------------------------------- 6c. a sweep chunk, stage by stage


def bench_sweep_stages(booms, repeats: int) -> list[dict]:
    """CPU time per point of each stage of one default-size stability chunk, one thread.

    The stages of ``evaluate_chunk`` called one by one on ``paper_{N}boom`` over
    ``body.area``: packing a configuration of the chunk (``with_values`` +
    ``parameter_array``), the fused linearization with the edge-on test on its ``sin α``
    (``assemble_neutral_off_edge``), the solver
    (``batched_eigvals``), ``max_real_part``; then the whole chunk as the sweep runs it (its
    ``scratch`` kept: the grid's columns gathered) and by the configuration route (no
    scratch), and ``numpy.linalg.eigvals`` on the same A. Thread CPU time
    (``time.thread_time``), best of ``repeats`` interleaved: on a shared machine it moves far
    less than wall time.
    """
    import flexaero_sym as fx
    from flexaero_sym.model.eigen import batched_eigvals
    from flexaero_sym.model.linear import assemble_neutral_off_edge, max_real_part
    from flexaero_sym.sweeps.chunks import evaluate_chunk
    from flexaero_sym.sweeps.sweep import default_chunk_size

    rows = []
    for n in booms:
        _ensure_model(n)
        cfg = fx.load_config(f"paper_{n}boom")
        model = fx.model_for(cfg, backend="c")
        size = default_chunk_size(n, ("stability",))
        items = [("body.area", np.geomspace(0.1, 300.0, size))]
        state, scratch = {}, {}
        evaluate_chunk(model, cfg, items, (size,), ("stability",), None, 0, size, scratch=scratch)
        stages = {
            "pack": lambda: state.update(p=model.parameter_array(cfg.with_values(dict(items)))),
            "linearization": lambda: state.update(A=assemble_neutral_off_edge(model, state["p"])[1].A),
            "solver": lambda: state.update(eig=batched_eigvals(state["A"], "c").eigenvalues),
            "max_real": lambda: max_real_part(state["eig"]),
            "chunk": lambda: evaluate_chunk(model, cfg, items, (size,), ("stability",), None, 0, size,
                                            scratch=scratch),
            "chunk_packed": lambda: evaluate_chunk(model, cfg, items, (size,), ("stability",), None, 0, size),
            "eigvals": lambda: np.linalg.eigvals(state["A"]),
        }
        times = {name: [] for name in stages}
        for _ in range(repeats):
            for name, stage in stages.items():
                start = time.thread_time()
                stage()
                times[name].append(time.thread_time() - start)
        us = {name: 1e6 * min(v) / size for name, v in times.items()}
        outside = us["chunk"] - us["solver"]
        rows.append({"n_booms": n, "chunk_size": size, "us_per_point": us, "outside_solver_us": outside,
                     "outside_solver_over_eigvals": outside / us["eigvals"]})
        _log(f"sweep stages N={n} (chunk {size}, CPU us/point): " + ", ".join(f"{k} {v:.3f}" for k, v in us.items())
             + f"; outside the solver {outside:.3f} = {outside / us['eigvals']:.1%} of eigvals")
    return rows


def format_sweep_stages(rows) -> list[str]:
    """The table of :func:`bench_sweep_stages`."""
    names = list(rows[0]["us_per_point"])
    out = ["sweep stages: CPU us per point of one default stability chunk (thread time, best of the repeats), "
           "one thread", ""]
    return out + _table(["N", "chunk"] + names + ["outside solver", "of eigvals"],
                        [[r["n_booms"], r["chunk_size"]] + [f"{r['us_per_point'][k]:.3f}" for k in names]
                         + [f"{r['outside_solver_us']:.3f}", f"{r['outside_solver_over_eigvals']:.1%}"] for r in rows])


def format_eigen(rows) -> list[str]:
    """The table of :func:`bench_eigen`."""
    out = ["eigen: generated batched eigen-solver vs numpy.linalg.eigvals (1 BLAS thread per call), "
           "sweep stability throughput, same thread count on both sides; target solver >= "
           f"{TARGETS['eigen_solver_ratio']}, sweeps >= {TARGETS['eigen_sweep_ratio']}", ""]
    out += _table(["N", "n", "points", "threads", "lanes", "solver s", "eigvals s", "solver x", "sweep(1) s", "sweep(1) x",
                   "sweep(T) s", "eigvals(T) s", "sweep(T) x", "steal sweep(T)/eigvals(T) s", "fallbacks solver/sweep",
                   "max rel. diff (radius / eigenvalue)", "pts > 1e-10", "pass"],
                  [[r["n_booms"], r["n_states"], r["points"], r["threads"], r.get("solver_lanes", "—"),
                    _fmt(r["solver_s"], "{:.2f}"),
                    _fmt(r["eigvals_s"], "{:.2f}"), _fmt(r["ratio_solver"], "{:.2f}"),
                    _fmt(r["sweep_one_s"], "{:.2f}"), _fmt(r["ratio_sweep_one_thread"], "{:.2f}"),
                    _fmt(r["sweep_all_s"], "{:.2f}"), _fmt(r["eigvals_all_s"], "{:.2f}"),
                    _fmt(r["ratio_sweep_all_threads"], "{:.2f}"),
                    "/".join(_fmt(r.get("best_steal_s", {}).get(k), "{:.2f}") for k in ("sweep_all", "eigvals_all")),
                    f"{r['solver_fallbacks']}/{r['sweep_fallbacks']}",
                    f"{r['sweep_vs_lapack']['max_rel_radius']:.1e} / {r['sweep_vs_lapack']['max_rel_eigenvalue']:.1e}",
                    r["sweep_vs_lapack"]["points_over_1e-10"],
                    "reported" if r["reported_only"] else ("yes" if r["pass"] else "NO")] for r in rows])
    return out


# --------------------------------------------------------------------------- 7. bulk simulation


def bench_ensemble(members: int, t_end: float, singles: int) -> dict:
    import flexaero_sym as fx

    rng = np.random.default_rng(7)
    cfg = fx.default_config()
    x0 = np.zeros((members, 6))
    x0[:, 1:3] = rng.uniform(-0.3, 0.3, (members, 2))
    x0[:, 3:] = rng.uniform(-0.05, 0.05, (members, 3))
    t_eval = np.linspace(0.0, t_end, int(t_end) + 1)
    fx.simulate(cfg, 1.0, x0=x0[:2], backend="c")  # warm-up (compile)
    single_s, single_theta = [], []

    def one(i):
        start = time.perf_counter()
        res = fx.simulate(cfg, t_end, x0=x0[i], t_eval=t_eval, backend="c", linear_point=None)
        single_s.append(time.perf_counter() - start)
        single_theta.append(res.theta)

    for i in range(singles // 2 or 1):  # interleaved: singles before and after the batch
        one(i)
    start = time.perf_counter()
    batch = fx.simulate(cfg, t_end, x0=x0, t_eval=t_eval, backend="c")
    batch_s = time.perf_counter() - start
    for i in range(singles // 2 or 1, singles):
        one(i)
    per_member = float(np.median(single_s))
    speedup = per_member * members / batch_s
    agreement = max(float(np.max(np.abs(theta - batch.theta[i]))) for i, theta in enumerate(single_theta))
    result = {
        "members": members, "t_end_s": t_end, "backend": "c", "method": batch.info["method"],
        "rtol": batch.info["rtol"], "atol": batch.info["atol"],
        "batch_s": batch_s, "single_run_s": single_s, "one_at_a_time_s_estimated": per_member * members,
        "speedup": speedup, "max_angle_difference_rad": agreement,
        "mean_steps_per_member": float(batch.n_steps.mean()), "mean_nfev_per_member": float(batch.nfev.mean()),
        "target_speedup": TARGETS["ensemble_speedup"], "target_agreement_rad": TARGETS["ensemble_agreement_rad"],
        "pass": bool(speedup >= TARGETS["ensemble_speedup"] and agreement < TARGETS["ensemble_agreement_rad"]),
    }
    _log(f"ensemble: {members} members x {t_end:g} s batched {batch_s:.1f} s, one at a time {per_member:.2f} s "
         f"each -> {speedup:.0f} x; max |dtheta| {agreement:.2e} rad")
    return result


# --------------------------------------------------------------------------- 9. control along the pass


def bench_control(draws: int, n_times: int) -> dict:
    """Robustness at frozen pass conditions and the closed-loop LQG pass simulation (section 9)."""
    import flexaero_sym as fx

    cfg = fx.load_config("paper_2boom_pass").with_values(
        {"actuator.max_torque": 0.05, "actuator.max_momentum": 5.0, "sensors.attitude_noise": 0.01,
         "sensors.rate_noise": 0.001})
    sched = fx.design_schedule(cfg, method="lqg", times=np.linspace(-600.0, 0.0, 13))
    times = np.linspace(*cfg.orbit["window"], n_times)
    fx.robustness(cfg, sched, draws=10, times=times[:2], backend="c")  # warm-up (compile)
    start = time.perf_counter()
    res = fx.robustness(cfg, sched, draws=draws, seed=0, times=times, executor="processes", workers=2,
                        chunk_size=max(1, draws // 8), backend="c")
    robust_s = time.perf_counter() - start
    fx.simulate_pass(cfg, sched, seed=0, t_end=-590.0, backend="c")  # warm-up
    start = time.perf_counter()
    run = fx.simulate_pass(cfg, sched, seed=0, backend="c")
    sim_s = time.perf_counter() - start
    summary = run.summary()
    out = {
        "draws": draws, "times": n_times, "closed_loop_points": draws * n_times, "robustness_s": robust_s,
        "robustness_points_per_s": draws * n_times / robust_s, "stable_fraction": res.stable_fraction,
        "worst_max_real_eigenvalue": res.worst_max_real_eigenvalue, "simulation_s": sim_s,
        "samples": int(run.t.size), "sample_time_s": run.sample_time, "substeps": run.info["substeps"],
        "max_abs_torque": summary["max_abs_torque"], "max_abs_momentum": summary["max_abs_momentum"],
        "pointing_error_max_deg": summary["pointing_error_max_deg"],
        "target_robustness_s": TARGETS["robustness_pass_s"], "target_simulation_s": TARGETS["closed_loop_pass_s"],
    }
    out["pass"] = bool(robust_s < TARGETS["robustness_pass_s"] and sim_s < TARGETS["closed_loop_pass_s"])
    _log(f"control: robustness {draws} draws x {n_times} times {robust_s:.1f} s; closed-loop LQG pass "
         f"{run.t.size} samples {sim_s:.2f} s")
    return out


# --------------------------------------------------------------------------- 11. design answers

#: The design benchmark's questions: Fig 7's boundary, and the most stable layout of the two- and
#: the four-boom craft (boxes as in docs/guide/design.md), each against the grid that answers it.
DESIGN_FIG7 = {"x": ("pair.neutral_angle", 1.0, 179.0), "y": ("body.area", 0.1, 300.0), "grid": (91, 60)}
DESIGN_TWO = {"pair.neutral_angle": (91.0, 179.0), "boom_defaults.hinge[0]": (-4.0, -0.5)}
DESIGN_FOUR = {"booms[0].neutral_angle": (95.0, 175.0), "booms[1].neutral_angle": (-175.0, -95.0),
               "booms[2].neutral_angle": (5.0, 85.0), "booms[3].neutral_angle": (-85.0, -5.0)}


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def bench_design(grid_two=(89, 36), grid_four=12) -> dict:
    """Evaluations and seconds of the design answers against the grids that answer the same questions."""
    import flexaero_sym as fx
    from flexaero_sym.studies.common import base_config

    two, four = base_config("paper_2boom"), base_config("paper_4boom")
    fx.onset(two, "body.area", (1.0, 2.0), resolution=2)  # warm-up (compile)
    (x_path, x_lo, x_hi), (y_path, y_lo, y_hi) = DESIGN_FIG7["x"], DESIGN_FIG7["y"]
    boundary, boundary_s = _timed(lambda: fx.stability_boundary(two, DESIGN_FIG7["x"], DESIGN_FIG7["y"]))
    nx, ny = DESIGN_FIG7["grid"]
    grid = {x_path: np.linspace(x_lo, x_hi, nx), y_path: np.geomspace(y_lo, y_hi, ny)}
    _, grid_s = _timed(lambda: fx.sweep(two, grid, measures=("stability",), progress=False))
    fig7 = {"evaluations": boundary.evaluations, "s": boundary_s, "curves": len(boundary.curves),
            "points": sum(len(c["x"]) for c in boundary.curves), "grid_points": nx * ny, "grid_s": grid_s,
            "fraction_of_grid": boundary.evaluations / (nx * ny),
            "max_relative_alpha": max(abs(a) / r for c in boundary.curves for a, r in zip(c["alpha"], c["scale"]))}
    rows = []
    for name, cfg, vary, sizes in (("two-boom, 2 variables", two, DESIGN_TWO, grid_two),
                                    ("four-boom, 4 variables", four, DESIGN_FOUR, (grid_four,) * 4)):
        result, s = _timed(lambda: fx.optimize_design(cfg, vary, starts=4))
        axes = {p: np.linspace(lo, hi, n) for (p, (lo, hi)), n in zip(vary.items(), sizes)}
        ds, g_s = _timed(lambda: fx.sweep(cfg, axes, measures=("stability",), progress=False))
        alpha = ds["max_real_eigenvalue"].values
        rows.append({"question": name, "variables": len(vary), "evaluations": result.evaluations, "s": s,
                     "objective": result.objective, "start_objective": result.start_objective,
                     "converged": result.converged, "grid_points": int(alpha.size), "grid_s": g_s,
                     "grid_objective": float(alpha.min()),
                     "optimum_beats_grid": bool(result.objective <= alpha.min())})
    out = {"fig7_boundary": fig7, "optimization": rows,
           "target_fraction_of_grid": TARGETS["design_boundary_fraction"]}
    out["pass"] = bool(fig7["fraction_of_grid"] < TARGETS["design_boundary_fraction"]
                       and fig7["max_relative_alpha"] <= 1e-9 and all(r["optimum_beats_grid"] for r in rows))
    _log(f"design: Fig 7 boundary {fig7['evaluations']} evaluations ({100 * fig7['fraction_of_grid']:.1f} % of the "
         f"{nx} x {ny} grid) in {boundary_s:.1f} s; optimizations " +
         ", ".join(f"{r['question']}: {r['evaluations']} evaluations vs {r['grid_points']}" for r in rows))
    return out


def format_design(design) -> list[str]:
    """The design section's tables (Markdown)."""
    f7 = design["fig7_boundary"]
    out = ["11. design answers against the grid that answers the same question (C backend)", ""]
    out += _table(["question", "evaluations", "s", "grid points", "grid s", "evaluations / grid", "result"],
                  [["Fig 7 boundary (continuation, α within 1e-9 ρ of 0)", f7["evaluations"], _fmt(f7["s"], "{:.2f}"),
                    f7["grid_points"], _fmt(f7["grid_s"], "{:.2f}"), _fmt(f7["fraction_of_grid"], "{:.3f}"),
                    "PASS" if f7["fraction_of_grid"] < design["target_fraction_of_grid"] else "FAIL"]]
                  + [[f"optimum, {r['question']} (α {r['objective']:.6e} vs grid {r['grid_objective']:.6e})",
                      r["evaluations"], _fmt(r["s"], "{:.2f}"), r["grid_points"], _fmt(r["grid_s"], "{:.2f}"),
                      _fmt(r["evaluations"] / r["grid_points"], "{:.3f}"),
                      "PASS" if r["optimum_beats_grid"] else "FAIL"] for r in design["optimization"]])
    return out


# --------------------------------------------------------------------------- 10. the explorer's map


def bench_explore_map(points: int, repeats: int) -> dict:
    """The explorer's map: fx.sweep of the Fig 7 axes and the whole callback, best of ``repeats`` (section 10)."""
    from flexaero_sym.explore.analysis import stability_map
    from flexaero_sym.explore.axes import MapAxis
    from flexaero_sym.explore.explorer import Explorer

    explorer = Explorer("paper_2boom", backend="c")
    x = MapAxis("pair.neutral_angle", 1.0, 179.0, points)
    y = MapAxis("body.area", 0.1, 300.0, points, log=True)
    stability_map(explorer.base, x, y, backend="c")  # warm-up (compile, thread pool)
    sweep_s, _ = _best(lambda: stability_map(explorer.base, x, y, backend="c"), repeats)
    # A new design every time, so the callback's cache never answers.
    stiffness = iter(np.linspace(3.0, 5.0, repeats))
    callback_s, _ = _best(lambda: explorer.map_figure({"booms[0].stiffness": str(next(stiffness))}, x, y), repeats)
    # The exact boundary follows the map in its own callback (traced once: it takes seconds).
    boundary_s, _ = _best(lambda: explorer.boundary({"booms[0].stiffness": "4.25"}, x, y), 1)
    out = {"points": points * points, "sweep_s": sweep_s, "callback_s": callback_s, "boundary_s": boundary_s,
           "target_s": TARGETS["explore_map_s"], "pass": bool(callback_s < TARGETS["explore_map_s"])}
    _log(f"explore map: {points} x {points} sweep {sweep_s:.3f} s, whole callback {callback_s:.3f} s, "
         f"exact boundary after it {boundary_s:.3f} s")
    return out


# --------------------------------------------------------------------------- 12. Monte Carlo of the pass


def bench_monte_carlo(draws: int, singles: int, window) -> dict:
    """Bulk dispersed closed-loop passes against one simulate_pass per draw (section 12)."""
    import flexaero_sym as fx
    from flexaero_sym.flight.dispersions import draw, nominal_config
    from flexaero_sym.environment.perturbation import with_perturbation_seed

    cfg = fx.load_config("paper_2boom_mission").with_values({"orbit.window": list(window)})
    nominal = nominal_config(cfg)
    sched = fx.design_schedule(nominal, method="lqg", times=np.linspace(window[0], 0.0, 7))
    seed = 0
    drawn = draw(cfg, 0, singles, seed)
    model = fx.model_for(nominal, "c")
    fx.monte_carlo(cfg.with_values({"orbit.window": [window[0], window[0] + 2.0]}), sched, draws=2, backend="c")
    single_s, single = [], []

    def one(i):
        flown = with_perturbation_seed(cfg.with_values({k: float(v[i]) for k, v in drawn.values.items()}),
                                       int(drawn.perturbation_seeds[i]))
        start = time.perf_counter()
        x0 = model.linearize(flown.at_time(window[0], frozen=True), point="trim").x_op + drawn.initial_state[i]
        run = fx.simulate_pass(flown, sched, seed=int(drawn.noise_seeds[i]), x0=x0, design_config=nominal,
                               backend="c")
        single_s.append(time.perf_counter() - start)
        summary = run.summary()
        single.append((summary["pointing_error_max_deg"], max(summary["boom_deflection_max_deg"])))

    for i in range(singles // 2 or 1):  # interleaved: singles before and after the bulk run
        one(i)
    start = time.perf_counter()
    bulk = fx.monte_carlo(cfg, sched, draws=draws, seed=seed, chunk_size=draws, backend="c").dataset
    bulk_s = time.perf_counter() - start
    for i in range(singles // 2 or 1, singles):
        one(i)
    per_pass = float(np.median(single_s))
    speedup = per_pass * draws / bulk_s
    agreement = max(max(abs(p - float(bulk["peak_pointing_error_deg"][i])),
                        abs(d - float(bulk["peak_deflection_deg"][i]))) for i, (p, d) in enumerate(single))
    result = {
        "draws": draws, "window_s": list(window), "samples": int(math.ceil((window[1] - window[0]) / 0.1 - 1e-9)) + 1,
        "controller": "lqg schedule (7 frozen times)", "bulk_s": bulk_s, "single_pass_s": single_s,
        "one_at_a_time_s_estimated": per_pass * draws, "singles_timed": singles, "speedup": speedup,
        "max_peak_difference_deg": agreement,
        "failure_probability": float(bulk["failure_probability"].sel(requirement="any")),
        "target_speedup": TARGETS["monte_carlo_speedup"], "target_agreement_deg": TARGETS["monte_carlo_agreement_deg"],
        "pass": bool(speedup >= TARGETS["monte_carlo_speedup"] and agreement < TARGETS["monte_carlo_agreement_deg"]),
    }
    _log(f"monte carlo: {draws} dispersed closed-loop passes ({window[0]:g}..{window[1]:g} s) in bulk {bulk_s:.1f} s, "
         f"one simulate_pass {per_pass:.2f} s (median of {singles}) -> {speedup:.1f} x; max |d peak| {agreement:.2e} deg")
    return result


def format_monte_carlo(result: dict) -> str:
    """The Monte Carlo section as a table (also ``--only monte_carlo``)."""
    out = ["12. Monte Carlo of the pass: bulk dispersed closed-loop passes vs one fx.simulate_pass per draw "
           f"(the median of {result['singles_timed']} timed singles x {result['draws']})", ""]
    out += _table(["draws", "window (s)", "bulk (s)", "one pass (s)", "one at a time est. (s)", "speed-up",
                   "max |d peak| (deg)", "target", "result"],
                  [[result["draws"], f"{result['window_s'][0]:g}..{result['window_s'][1]:g}", f"{result['bulk_s']:.1f}",
                    f"{float(np.median(result['single_pass_s'])):.3f}", f"{result['one_at_a_time_s_estimated']:.0f}",
                    f"{result['speedup']:.1f}", f"{result['max_peak_difference_deg']:.1e}",
                    f">= {result['target_speedup']:.0f} x", "PASS" if result["pass"] else "FAIL"]])
    return "\n".join(out)


# --------------------------------------------------------------------------- 8. cold compile


def _child_cold() -> dict:
    import flexaero_sym as fx
    from flexaero_sym.analysis.sensitivity import eigenvalue_sensitivities

    start = time.perf_counter()
    eigenvalue_sensitivities(fx.load_config("paper_4boom"))
    return {"first_call_s": time.perf_counter() - start}


def bench_cold_compile() -> dict:
    import shutil
    import tempfile

    from flexaero_sym.model.kernels import C_FLAGS, COLD_C_FLAGS, c_compiler
    from flexaero_sym.model.models import find_model_dir

    source = find_model_dir(4) / "flexaero_b4_dp.c"
    out = {}
    with tempfile.TemporaryDirectory(prefix="flexaero-cold-") as cache:
        old = os.environ.get("XDG_CACHE_HOME")
        os.environ["XDG_CACHE_HOME"] = cache  # the child inherits it: an empty compiler cache
        try:
            result, wall, _ = _child(_CHILD, ["cold"])
        finally:
            if old is None:
                del os.environ["XDG_CACHE_HOME"]
            else:
                os.environ["XDG_CACHE_HOME"] = old
        out["first_call_s"], out["process_s"] = result["first_call_s"], wall
        for label, flags in (("dp_unit_O3_s", C_FLAGS), ("dp_unit_cold_flags_s", COLD_C_FLAGS)):
            target = Path(cache) / f"{label}.so"
            start = time.perf_counter()
            subprocess.run([c_compiler(), *flags, "-I", str(source.parent), "-o", str(target), str(source), "-lm"],
                           check=True, capture_output=True)
            out[label] = time.perf_counter() - start
        shutil.rmtree(cache, ignore_errors=True)
    out.update({"cold_flags": " ".join(COLD_C_FLAGS), "target_s": TARGETS["cold_sensitivity_s"],
                "pass": bool(out["first_call_s"] < TARGETS["cold_sensitivity_s"])})
    _log(f"cold compile: first sensitivity call N=4 {out['first_call_s']:.1f} s; d/dp unit "
         f"{out['dp_unit_O3_s']:.1f} s at -O3, {out['dp_unit_cold_flags_s']:.1f} s at {COLD_C_FLAGS[0]}")
    return out


# --------------------------------------------------------------------------- run + report


def _machine() -> dict:
    import sympy
    from threadpoolctl import threadpool_info

    return {
        "platform": platform.platform(), "machine": platform.machine(), "python": platform.python_version(),
        "numpy": np.__version__, "sympy": sympy.__version__, "cpu_count": os.cpu_count(),
        "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "environment": {k: os.environ[k] for k in ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE", "OPENBLAS_NUM_THREADS",
                                                    "OMP_NUM_THREADS", "CC") if k in os.environ},
        "blas": [{k: lib.get(k) for k in ("internal_api", "version", "num_threads", "architecture", "prefix")}
                 for lib in threadpool_info()],
    }


def _eigen_section(sizes) -> list[dict]:
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        # best of three interleaved: on this shared 2-core machine one repeat in two can be 20-40 %
        # slow on either side
        return bench_eigen(sizes["eigen_booms"], sizes["eigen_points"], 3, sizes["eigen_reported_booms"],
                           sizes["eigen_reported_points"])


def run(quick: bool = False, baseline_budget: float = DEFAULT_BASELINE_BUDGET, command: str | None = None,
        only=None) -> dict:
    """Run every benchmark (or the sections named in ``only``) and return the report (the ``--json`` object)."""
    from threadpoolctl import threadpool_limits

    sizes = QUICK if quick else FULL
    started = datetime.now(timezone.utc)
    wall = time.perf_counter()
    report = {
        "schema": SCHEMA, "command": command or ("make bench ARGS=--quick" if quick else "make bench"),
        "quick": quick, "started_at": started.isoformat(timespec="seconds"), "machine": _machine(),
        "sizes": {k: list(v) if isinstance(v, tuple) else v for k, v in sizes.items()},
        "baseline_budget_s": baseline_budget, "targets": {},
    }
    _log(f"{report['command']}: {'quick' if quick else 'full'} run on {os.cpu_count()} CPUs")
    wanted = set(SECTIONS if only is None else only)
    if "derive" in wanted:
        report["derive"] = bench_derive(sizes["derive_booms"])
    if "spatial" in wanted:
        report["spatial"] = bench_spatial(sizes["spatial_booms"])
    with threadpool_limits(limits=1):
        if "assembly" in wanted:
            report["assembly"] = bench_assembly(sizes["assembly_booms"], sizes["assembly_points"], sizes["repeats"])
        if "stability" in wanted:
            report["stability"] = bench_stability(sizes["stability_booms"], sizes["stability_points"],
                                                  sizes["repeats"])
    if "parallel" in wanted:
        report["parallel"] = bench_parallel(sizes["parallel_booms"], sizes["parallel_points"],
                                            max(2, sizes["repeats"] - 2))
    if "memory" in wanted:
        report["memory"] = bench_memory(sizes["memory_grid"])
    with threadpool_limits(limits=1):
        if "sweep_limit" in wanted:
            report["sweep_limit"] = bench_sweep_limit(sizes["sweep_limit_booms"], sizes["sweep_limit_points"],
                                                      max(2, sizes["repeats"] - 3))
        if "ensemble" in wanted:
            report["ensemble"] = bench_ensemble(sizes["ensemble_members"], sizes["ensemble_t_end"],
                                                sizes["ensemble_singles"])
    if "eigen" in wanted:
        report["eigen"] = _eigen_section(sizes)
    if "sweep_stages" in wanted:
        with threadpool_limits(limits=1):
            report["sweep_stages"] = bench_sweep_stages(sizes["eigen_booms"], 8 * sizes["repeats"])
    if "control" in wanted:
        report["control"] = bench_control(sizes["control_draws"], sizes["control_times"])
    if "design" in wanted:
        report["design"] = bench_design()
    if "explore_map" in wanted:
        report["explore_map"] = bench_explore_map(sizes["explore_points"], sizes["repeats"])
    if "monte_carlo" in wanted:
        report["monte_carlo"] = bench_monte_carlo(sizes["monte_carlo_draws"], sizes["monte_carlo_singles"],
                                                  sizes["monte_carlo_window"])
    if "cold_compile" in wanted:
        report["cold_compile"] = bench_cold_compile() if sizes["cold_compile"] else {"status": "not run (--quick)"}
    if "baseline" in wanted:
        if sizes["baseline_booms"]:
            report["baseline"] = bench_baseline(sizes["baseline_booms"], sizes["baseline_points"], baseline_budget)
        else:
            report["baseline"] = [{"n_booms": n, "status": "not run", "reason": "--quick"}
                                  for n in FULL["baseline_booms"]]
    _speedups(report)
    report["targets"] = _targets(report)
    report["wall_s"] = time.perf_counter() - wall
    report["load_average_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    _log(f"done in {report['wall_s']:.0f} s")
    return report


def _speedups(report) -> None:
    """C and NumPy against the lambdify baseline, into each assembly row."""
    baseline = {row["n_booms"]: row for row in report.get("baseline", [])}
    for row in report.get("assembly", []):
        b = baseline.get(row["n_booms"], {})
        row["baseline"] = {k: b.get(k) for k in ("status", "reason", "points_per_s", "build_s", "ops",
                                                 "estimated_build_s", "ops_extrapolated")}
        if b.get("points_per_s"):
            row["c_over_baseline"] = row["c"]["points_per_s"] / b["points_per_s"]
            row["numpy_over_baseline"] = row["numpy"]["points_per_s"] / b["points_per_s"]


def _targets(report) -> dict:
    out = {}
    for row in report.get("stability", []):
        out[f"stability_ratio_N{row['n_booms']}"] = {
            "measured": row["ratio_full_over_eig_only"], "target": f">= {TARGETS['stability_ratio']}",
            "pass": row["pass"], "what": f"full sweep / eigvals-only throughput, N = {row['n_booms']}, C, 1 thread"}
    for row in report.get("parallel", []):
        out[f"parallel_speedup_N{row['n_booms']}"] = {
            "measured": row["speedup"], "target": f">= {TARGETS['parallel_speedup']}", "pass": row["pass"],
            "what": f"2 worker processes / 1, N = {row['n_booms']}, {row['points']} points"}
    for row in report.get("sweep_limit", []):
        out[f"sweep_limit_ratio_N{row['n_booms']}"] = {
            "measured": row["ratio_sweep_over_eig_only"], "target": f">= {TARGETS['sweep_limit_ratio']}",
            "pass": row["pass"], "what": f"fx.sweep stability / eigvals-only, {row['points']} points, N = {row['n_booms']}"}
    ens = report.get("ensemble")
    if ens:
        out["ensemble_speedup"] = {
            "measured": ens["speedup"], "target": f">= {TARGETS['ensemble_speedup']:.0f}",
            "pass": bool(ens["speedup"] >= TARGETS["ensemble_speedup"]),
            "what": f"{ens['members']} members x {ens['t_end_s']:g} s, batched / one at a time"}
        out["ensemble_agreement_rad"] = {
            "measured": ens["max_angle_difference_rad"], "target": f"< {TARGETS['ensemble_agreement_rad']:g}",
            "pass": bool(ens["max_angle_difference_rad"] < TARGETS["ensemble_agreement_rad"]),
            "what": "largest angle difference, batched member vs its single run"}
    cold = report.get("cold_compile", {})
    if "first_call_s" in cold:
        out["cold_sensitivity_s"] = {
            "measured": cold["first_call_s"], "target": f"< {TARGETS['cold_sensitivity_s']:.0f}",
            "pass": cold["pass"], "what": "first eigenvalue_sensitivities(paper_4boom), empty compiler cache, s"}
    for row in report.get("derive", []):
        if "target_s" in row:
            out[f"generate_N{row['n_booms']}_s"] = {
                "measured": row["process_s"], "target": f"<= {row['target_s']:.0f}", "pass": row["pass"],
                "what": f"`{row['command']}`, fresh process, wall s"}
    spatial = report.get("spatial")
    if spatial:
        out["spatial_generate_s"] = {
            "measured": spatial["process_s"], "target": f"<= {spatial['target_s']:.0f}", "pass": spatial["pass"],
            "what": f"`{spatial['command']}`, fresh process, wall s"}
    control = report.get("control")
    if control:
        out["robustness_pass_s"] = {
            "measured": control["robustness_s"], "target": f"< {TARGETS['robustness_pass_s']:.0f}",
            "pass": bool(control["robustness_s"] < TARGETS["robustness_pass_s"]),
            "what": f"fx.robustness, {control['draws']} draws x {control['times']} frozen pass conditions, s"}
        out["closed_loop_pass_s"] = {
            "measured": control["simulation_s"], "target": f"< {TARGETS['closed_loop_pass_s']:.0f}",
            "pass": bool(control["simulation_s"] < TARGETS["closed_loop_pass_s"]),
            "what": "fx.simulate_pass, LQG schedule, limits and noise, the whole shipped pass, s"}
    design = report.get("design")
    if design:
        out["design_boundary_fraction"] = {
            "measured": design["fig7_boundary"]["fraction_of_grid"],
            "target": f"< {TARGETS['design_boundary_fraction']}", "pass": design["pass"],
            "what": "evaluations of the Fig 7 boundary by continuation / the 60 x 91 grid's"}
    explore = report.get("explore_map")
    if explore:
        out["explore_map_s"] = {
            "measured": explore["callback_s"], "target": f"< {TARGETS['explore_map_s']}", "pass": explore["pass"],
            "what": f"the explorer's map callback, {explore['points']} points (fx.sweep + figure), s"}
    monte_carlo = report.get("monte_carlo")
    if monte_carlo:
        out["monte_carlo_speedup"] = {
            "measured": monte_carlo["speedup"], "target": f">= {TARGETS['monte_carlo_speedup']:.0f}",
            "pass": monte_carlo["pass"],
            "what": f"fx.monte_carlo bulk / simulate_pass one at a time, {monte_carlo['draws']} dispersed LQG passes"}
    for row in report.get("eigen", []):
        if row["reported_only"]:
            continue
        for key, measured, target in (("solver", row["ratio_solver"], "eigen_solver_ratio"),
                                      ("sweep_one_thread", row["ratio_sweep_one_thread"], "eigen_sweep_ratio"),
                                      ("sweep_all_threads", row["ratio_sweep_all_threads"], "eigen_sweep_ratio")):
            out[f"eigen_{key}_N{row['n_booms']}"] = {
                "measured": measured, "target": f">= {TARGETS[target]}", "pass": bool(measured >= TARGETS[target]),
                "what": f"{key.replace('_', ' ')} / numpy.linalg.eigvals, {row['points']} points, N = {row['n_booms']}"}
    memory = report.get("memory")
    if memory:
        out["memory_peak_mb"] = {
            "measured": memory["peak_rss_mb"], "target": f"< {TARGETS['memory_peak_mb']:.0f}",
            "pass": memory["pass"], "what": f"peak RSS of the {memory['n_points']}-point N = 2 stability sweep, MB"}
    return out


def _fmt(x, spec="{:.0f}", none="-"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return none
    return spec.format(x)


def _table(headers, rows) -> list[str]:
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(cells[0], widths)) + " |",
             "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    lines += ["| " + " | ".join(c.rjust(w) for c, w in zip(r, widths)) + " |" for r in cells[1:]]
    return lines


def format_report(report) -> str:
    """The human-readable tables (Markdown) of a report."""
    m = report["machine"]
    out = [f"flexaero bench ({'quick' if report['quick'] else 'full'} run), {report['started_at']}, "
           f"{m['cpu_count']} CPUs, Python {m['python']}, NumPy {m['numpy']}, SymPy {m['sympy']}",
           f"command: {report['command']}", ""]

    if report.get("derive"):
        out += ["1. `flexaero generate --booms N --out DIR`, one fresh process per N (wall s: what a user waits)", ""]
        out += _table(["N", "command s", "CPU s", "derive + emit s (printed)", "kernels", "emitted ops (all)",
                       "ops of the 10 contract kernels", "peak RSS MB"],
                      [[r["n_booms"], _fmt(r["process_s"], "{:.2f}"), _fmt(r["cpu_s"], "{:.2f}"),
                        _fmt(r["render_s"], "{:.2f}"), r["n_functions"], r["total_ops"], r["contract_ops"],
                        _fmt(r["peak_rss_mb"])] for r in report["derive"]])

    spatial = report.get("spatial")
    if spatial:
        out += ["", f"1b. `{spatial['command']}`: {spatial['process_s']:.1f} s ({spatial['cpu_s']:.1f} CPU s; target "
                f"<= {spatial['target_s']:.0f} s), {spatial['total_ops']} ops, C library compile "
                f"{spatial['compile_O3_s']:.1f} s ({spatial['c_flags']})"]
    if report.get("assembly"):
        out += ["", "2. A/B/F0 assembly (linear.assemble), points/s; 1 BLAS thread", ""]
        rows = []
        for r in report["assembly"]:
            b = r["baseline"]
            if b.get("points_per_s"):
                base = _fmt(b["points_per_s"], "{:.1f}")
            else:
                base = f"not run ({b.get('reason') or '-'})"
            rows.append([r["n_booms"], r["points"], _fmt(r["numpy"]["points_per_s"]), _fmt(r["c"]["points_per_s"]),
                         base, _fmt(r.get("c_over_baseline"), "{:.0f} x"), _fmt(b.get("build_s"), "{:.0f}"),
                         _fmt(b.get("ops") or b.get("ops_extrapolated"),
                              "{:.3g}" + ("" if b.get("ops") else " (extrap.)"))])
        out += _table(["N", "points", "NumPy", "C", "sympy.lambdify (un-CSE'd)", "C / lambdify",
                       "lambdify build s", "un-CSE'd ops"], rows)

    if report.get("stability"):
        out += ["", "3. stability sweep: assemble + eigvals + max real part vs eigvals only; C, 1 BLAS thread", ""]
        out += _table(["N", "points", "assemble pts/s", "eig-only pts/s", "full pts/s", "full / eig-only",
                       "target", "result"],
                      [[r["n_booms"], r["points"], _fmt(r["assemble_points_per_s"]), _fmt(r["eig_only_points_per_s"]),
                        _fmt(r["full_points_per_s"]), _fmt(r["ratio_full_over_eig_only"], "{:.3f}"),
                        f">= {r['target']}", "PASS" if r["pass"] else "FAIL"] for r in report["stability"]])
        for r in report["stability"]:
            parts = ", ".join(f"{e['function']} {100 * e['fraction']:.0f} %" for e in r["assembly_profile"][:4])
            out.append(f"   assembly profile N={r['n_booms']} (own time): {parts}")

    if report.get("parallel"):
        out += ["", "4. stability sweep in 2 worker processes vs 1 (ProcessPoolExecutor, 1 BLAS thread each)", ""]
        out += _table(["N", "points", "1 process pts/s", "2 processes pts/s", "speed-up", "target", "result"],
                      [[r["n_booms"], r["points"], _fmt(r["one_process_points_per_s"]),
                        _fmt(r["two_processes_points_per_s"]), _fmt(r["speedup"], "{:.2f}"), f">= {r['target']}",
                        "PASS" if r["pass"] else "FAIL"] for r in report["parallel"]])

    if "memory" in report:
        mem = report["memory"]
        out += ["", f"5. fx.sweep(paper_2boom, {mem['grid']['body.area']} x {mem['grid']['pair.neutral_angle']}, "
                    f"measures=('stability',)) in a child process", ""]
        out += _table(["points", "wall s", "points/s", "peak RSS MB", "target", "result"],
                      [[mem["n_points"], _fmt(mem["wall_s"], "{:.1f}"), _fmt(mem["points_per_s"]),
                        _fmt(mem["peak_rss_mb"]), f"< {mem['target_mb']:.0f}", "PASS" if mem["pass"] else "FAIL"]])

    if report.get("sweep_limit"):
        out += ["", "6. fx.sweep(paper_N, body.area = geomspace(0.1, 300, points), measures=('stability',)) "
                    "vs eigvals only on the same A; C, 1 BLAS thread, default local threads (and workers=1)", ""]
        out += _table(["N", "points", "fused kernel pts/s", "eig-only pts/s", "fx.sweep pts/s", "threads",
                       "sweep / eig-only", "one thread / eig-only", "target", "result"],
                      [[r["n_booms"], r["points"], _fmt(r["fused_points_per_s"]), _fmt(r["eig_only_points_per_s"]),
                        _fmt(r["sweep_points_per_s"]), r.get("threads", 1), _fmt(r["ratio_sweep_over_eig_only"], "{:.3f}"),
                        _fmt(r.get("ratio_one_thread_over_eig_only"), "{:.3f}"),
                        f">= {r['target']}", "PASS" if r["pass"] else "FAIL"] for r in report.get("sweep_limit", [])])

    if report.get("eigen"):
        out += [""] + format_eigen(report["eigen"])
    if report.get("sweep_stages"):
        out += [""] + format_sweep_stages(report["sweep_stages"])
    ens = report.get("ensemble")
    if ens:
        out += ["", f"7. bulk simulation: {ens['members']} members x {ens['t_end_s']:g} s, nominal 2-boom model, "
                    f"{ens['method']}, rtol {ens['rtol']:g}", ""]
        out += _table(["batched s", "one run s (median)", "1000 one at a time s (est.)", "speed-up",
                       "max |dtheta| rad", "steps/member", "result"],
                      [[_fmt(ens["batch_s"], "{:.1f}"), _fmt(float(np.median(ens["single_run_s"])), "{:.2f}"),
                        _fmt(ens["one_at_a_time_s_estimated"]), _fmt(ens["speedup"], "{:.0f} x"),
                        _fmt(ens["max_angle_difference_rad"], "{:.1e}"), _fmt(ens["mean_steps_per_member"]),
                        "PASS" if ens["pass"] else "FAIL"]])
    cold = report.get("cold_compile", {})
    if "first_call_s" in cold:
        out += ["", "8. cold compile: first eigenvalue_sensitivities(paper_4boom) with an empty compiler cache", ""]
        out += _table(["first call s", "d/dp unit at -O3 s", f"d/dp unit at {cold['cold_flags'].split()[0]} s",
                       "target", "result"],
                      [[_fmt(cold["first_call_s"], "{:.1f}"), _fmt(cold["dp_unit_O3_s"], "{:.1f}"),
                        _fmt(cold["dp_unit_cold_flags_s"], "{:.1f}"), f"< {cold['target_s']:.0f}",
                        "PASS" if cold["pass"] else "FAIL"]])

    control = report.get("control")
    if control:
        out += ["", "9. control along the pass: LQG schedule on paper_2boom_pass (limits, noise)", ""]
        out += _table(["robustness draws x times", "robustness s", "closed-loop pts/s", "stable fraction",
                       "pass simulation samples", "simulation s", "result"],
                      [[f"{control['draws']} x {control['times']}", _fmt(control["robustness_s"], "{:.1f}"),
                        _fmt(control["robustness_points_per_s"]), _fmt(control["stable_fraction"], "{:.4f}"),
                        control["samples"], _fmt(control["simulation_s"], "{:.2f}"),
                        "PASS" if control["pass"] else "FAIL"]])
    if report.get("monte_carlo"):
        out += ["", format_monte_carlo(report["monte_carlo"])]

    if report.get("design"):
        out += [""] + format_design(report["design"])
    explore = report.get("explore_map")
    if explore:
        out += ["", "10. the explorer's stability map: paper_2boom, Fig 7 axes, C backend", ""]
        out += _table(["points", "fx.sweep s", "map callback s", "target", "result"],
                      [[explore["points"], _fmt(explore["sweep_s"], "{:.3f}"), _fmt(explore["callback_s"], "{:.3f}"),
                        f"< {explore['target_s']}", "PASS" if explore["pass"] else "FAIL"]])

    out += ["", "targets", ""]
    out += _table(["target", "measured", "wanted", "result"],
                  [[k, _fmt(v["measured"], "{:.0f}" if k.endswith("_mb") else "{:.1e}" if k.endswith("_rad") else "{:.3f}"), v["target"],
                    "PASS" if v["pass"] else "FAIL"] for k, v in report["targets"].items()])
    out.append(f"\nwall time of the benchmark: {report.get('wall_s', 0):.0f} s")
    return "\n".join(out)


def write_json(report, path) -> None:
    Path(path).write_text(json.dumps(report, indent=2, default=float) + "\n", encoding="utf-8")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", default=None, metavar="FILE", help="also write every figure to FILE (JSON)")
    parser.add_argument("--quick", action="store_true", help="a reduced set in about a minute (no lambdify baseline)")
    parser.add_argument("--baseline-budget", type=float, default=DEFAULT_BASELINE_BUDGET, metavar="S",
                        help="skip a sympy.lambdify baseline whose build extrapolates beyond S seconds")
    parser.add_argument("--only", default=None, metavar="SECTIONS",
                        help=f"run only these comma-separated sections ({', '.join(SECTIONS)})")
    args = parser.parse_args(argv)
    only = None if args.only is None else tuple(args.only.split(","))
    if only is not None and not set(only) <= set(SECTIONS):
        parser.error(f"--only: unknown sections {sorted(set(only) - set(SECTIONS))}; choose from {', '.join(SECTIONS)}")
    if not args.baseline_budget > 0:
        parser.error(f"--baseline-budget must be > 0 seconds, got {args.baseline_budget}")
    command = "python bench/flexaero_bench.py" + " ".join([""] + (argv if argv is not None else sys.argv[1:]))
    report = run(quick=args.quick, baseline_budget=args.baseline_budget, command=command.strip(), only=only)
    if args.json:
        write_json(report, args.json)
    print(format_report(report))
    if args.json:
        print(f"figures: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
