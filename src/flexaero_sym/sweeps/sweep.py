"""Parameter sweeps: stability and static deflection (and, on request, controllability) over a grid.

:func:`sweep` evaluates a configuration over the outer product of 1-D value arrays
(one per configuration path) and returns an :class:`xarray.Dataset` with one dimension
per swept path.  The grid is flattened and evaluated in chunks of points: every chunk is
one batched :meth:`Config.with_values` + :meth:`Model.linearize` + batched eigenvalue,
deflection and (when asked for) controllability computations
(:func:`flexaero_sym.sweeps.chunks.evaluate_chunk`), so there is no Python loop per point and
the working memory is bounded by the chunk size (see :func:`default_chunk_size`).

:func:`save_dataset` / :func:`load_dataset` write and read the result as NetCDF
(``.nc``) or CSV (``.csv``, one row per grid point).

Examples
--------
>>> import numpy as np
>>> import flexaero_sym as fx
>>> ds = fx.sweep("paper_2boom", {"body.area": np.geomspace(0.1, 300, 4),
...                               "pair.neutral_angle": [100.0, 135.0, 170.0]},
...               backend="numpy", measures=("stability",))
>>> dict(ds.sizes)
{'body.area': 4, 'pair.neutral_angle': 3, 'mode': 6}
>>> ds["body.area"].attrs["units"], ds["pair.neutral_angle"].attrs["units"]
('m^2', 'deg')
"""

from __future__ import annotations

import json
import math
import re
import sys
from collections.abc import Mapping

import numpy as np

from ..analysis import controllability as ctr
from . import executors
from .._version import __version__
from .chunks import EIGEN_FALLBACK_KEY, evaluate_chunk, nan_variable
from .measures import part_variables
from ..config.configuration import Config, ConfigError, load_config
from ..config.paths import parse_path
from .store import SweepStore, load_dataset, to_disk
from .plan import SweepPlan
from ..parallel import check_executor
from .measures import DEFAULT_MEASURES, EXTRA_DIMS, MEASURE_PARTS, MEASURES
from ..errors import ExecutorError, SweepError
from ..gas_surface import GAS_SURFACE_MODELS
from ..model.linear import EdgeOnError
from ..model.models import model_for
from ..validation import integer

__all__ = [
    "DEFAULT_MEASURES",
    "DEFAULT_MEMORY_BUDGET",
    "MEASURES",
    "default_chunk_size",
    "parse_grid_spec",
    "sweep",
]

#: Default budget for the working arrays of one chunk, bytes.
DEFAULT_MEMORY_BUDGET = 64 * 2**20

# Working memory per point, in doubles per state-matrix entry (n_states**2), of each
# stage including the linearization: peaks measured with tracemalloc for N = 1..4 were
# stability/deflection 4-6, doc 8-9, pbh 12-14, gramian 16-17; the constants are twice
# that, as headroom for LAPACK workspace that tracemalloc does not see.
_DOUBLES_PER_ENTRY = {"stability": 12, "deflection": 12, "doc": 18, "pbh": 28, "gramian": 34,
                      "closed_loop": 48}  # closed loop: up to (2n)^2 entries (LQG), not measured
_BYTES_BASE = 2048  # parameter array, grid indices, kernel outputs and results, per point
_MIN_CHUNK = 256


_GAS_SURFACE_INFO = {i.key: ("1", i.description) for model in GAS_SURFACE_MODELS.values() for i in model.inputs}


# --------------------------------------------------------------------------- grid


def parse_grid_spec(spec: str) -> np.ndarray:
    """Values of a command-line grid specification.

    Parameters
    ----------
    spec : str
        ``linspace:a:b:n`` (``n`` points from ``a`` to ``b`` inclusive),
        ``geomspace:a:b:n`` (``a``, ``b`` nonzero with the same sign),
        ``arange:a:b:step`` (``numpy.arange``: ``b`` excluded) or
        ``values:v1,v2,...``.

    Returns
    -------
    numpy.ndarray
        1-D float array with at least one entry.

    Raises
    ------
    SweepError
        A ``ValueError``, naming what is wrong with ``spec``.

    Examples
    --------
    >>> parse_grid_spec("linspace:90:180:5").tolist()
    [90.0, 112.5, 135.0, 157.5, 180.0]
    >>> parse_grid_spec("geomspace:0.1:1000:5").round(6).tolist()
    [0.1, 1.0, 10.0, 100.0, 1000.0]
    >>> parse_grid_spec("arange:0:1:0.25").tolist()
    [0.0, 0.25, 0.5, 0.75]
    >>> parse_grid_spec("values:1,2.5,-3").tolist()
    [1.0, 2.5, -3.0]
    """
    kinds = "linspace:a:b:n, geomspace:a:b:n, arange:a:b:step or values:v1,v2,..."
    if not isinstance(spec, str) or ":" not in spec:
        raise SweepError(f"grid spec {spec!r}: expected {kinds}")
    kind, _, rest = spec.partition(":")
    kind = kind.strip().lower()

    def number(text, what):
        try:
            x = float(text)
        except ValueError:
            raise SweepError(f"grid spec {spec!r}: {what} must be a number, got {text!r}") from None
        if not math.isfinite(x):
            raise SweepError(f"grid spec {spec!r}: {what} must be finite, got {text!r}")
        return x

    if kind == "values":
        items = [t for t in rest.split(",")]
        if not rest.strip() or any(not t.strip() for t in items):
            raise SweepError(f"grid spec {spec!r}: values:v1,v2,... needs comma-separated numbers")
        return np.array([number(t.strip(), "every value") for t in items])
    if kind not in ("linspace", "geomspace", "arange"):
        raise SweepError(f"grid spec {spec!r}: unknown kind {kind!r}; expected {kinds}")
    parts = rest.split(":")
    last = "step" if kind == "arange" else "n"
    if len(parts) != 3:
        raise SweepError(f"grid spec {spec!r}: {kind} takes exactly 3 fields {kind}:a:b:{last}")
    a, b = number(parts[0], "a"), number(parts[1], "b")
    if kind == "arange":
        step = number(parts[2], "step")
        if step == 0:
            raise SweepError(f"grid spec {spec!r}: step must be nonzero")
        values = np.arange(a, b, step)
        if values.size == 0:
            raise SweepError(f"grid spec {spec!r}: arange gives no values (b - a and step differ in sign)")
        if values.size > 10**8:
            raise SweepError(f"grid spec {spec!r}: {values.size} values is too many")
        return values.astype(float)
    try:
        n = int(parts[2])
    except ValueError:
        raise SweepError(f"grid spec {spec!r}: n must be an integer, got {parts[2]!r}") from None
    if n < 1:
        raise SweepError(f"grid spec {spec!r}: n must be >= 1, got {n}")
    if kind == "geomspace" and (a == 0 or b == 0 or (a < 0) != (b < 0)):
        raise SweepError(f"grid spec {spec!r}: geomspace needs nonzero a and b of the same sign")
    return (np.linspace if kind == "linspace" else np.geomspace)(a, b, n)


def _scalar_path(path: str) -> str:
    """The resolved ``booms[0]...`` path a broad path (boom_defaults, pair) stands for."""
    table, _, key, index = parse_path(path)
    if table in ("boom_defaults", "pair"):
        return f"booms[0].{key}" + ("" if index is None else f"[{index}]")
    return path.strip()


def _check_grid(cfg: Config, grid) -> list[tuple[str, np.ndarray]]:
    """Validate the grid up front (every path and every value) and return it as a list."""
    if not isinstance(grid, Mapping) or not grid:
        raise ConfigError(f"sweep grid must be a non-empty mapping path -> 1-D values, got {grid!r}", None)
    out = []
    for path, raw in grid.items():
        if not isinstance(path, str):
            raise ConfigError(f"{path!r}: a grid path must be a string", str(path))
        try:
            values = np.asarray(raw, dtype=np.float64)
        except (TypeError, ValueError):
            raise ConfigError(f"{path}: grid values must be numbers, got {raw!r}", path) from None
        if values.ndim != 1:
            raise ConfigError(f"{path}: grid values must be a 1-D array, got shape {values.shape}", path)
        if values.size == 0:
            raise ConfigError(f"{path}: grid values must not be empty", path)
        try:
            current = cfg.value(_scalar_path(path))
        except ConfigError:
            cfg.with_values({path: values})  # the same error, naming the path as given
            raise
        if isinstance(current, tuple):
            raise ConfigError(f"{path}: is a 2-vector; sweep one entry, e.g. '{path}[0]'", path)
        if isinstance(current, str):
            raise ConfigError(f"{path}: is not numeric and cannot be swept", path)
        cfg.with_values({path: values})  # validates the path and every value (names the path)
        out.append((path, values))
    return out


# --------------------------------------------------------------------------- chunking


def _parts(measures) -> tuple[str, ...]:
    if isinstance(measures, str):
        measures = (measures,)
    parts = []
    for m in measures:
        if m not in MEASURE_PARTS:
            raise SweepError(f"unknown measure {m!r}; expected some of {', '.join(MEASURE_PARTS)}")
        parts.extend(p for p in MEASURE_PARTS[m] if p not in parts)
    if not parts:
        raise SweepError("measures must name at least one measure")
    return tuple(parts)


def default_chunk_size(n_booms: int, measures=DEFAULT_MEASURES, memory_budget: int = DEFAULT_MEMORY_BUDGET,
                       n_states: int | None = None) -> int:
    """Number of grid points evaluated together, from the working memory per point.

    Policy: the heaviest stage of the requested measures, linearization included, needs
    about ``c * n**2`` doubles per point (``n = 2N + 2`` states); ``c`` is twice the peak
    measured with tracemalloc for N = 1..4 (12 for eigenvalues/deflection, 18 for the
    Kalman measure, 28 for PBH, 34 for the Gramian).  With a fixed 2 kB per point on top,
    the chunk is ``memory_budget // bytes_per_point``, but at least 256 points (below a
    few hundred points the per-call overhead dominates).  Throughput is flat from about
    1 000 to 20 000 points per chunk.

    Parameters
    ----------
    n_booms : int
    measures : sequence of str, optional
        As for :func:`sweep` (default :data:`DEFAULT_MEASURES`).
    memory_budget : int, optional
        Bytes of working arrays per chunk (default 64 MiB).
    n_states : int, optional
        States of the model when not the planar ``2N + 2`` (the spatial model: ``2 (3 + 2N)``).

    Returns
    -------
    int

    Examples
    --------
    >>> default_chunk_size(2)          # stability and deflection: ~5.5 kB per point
    12192
    >>> default_chunk_size(2, measures=MEASURES)          # every measure: ~11.8 kB per point
    5667
    >>> default_chunk_size(4, measures=MEASURES)
    2294
    >>> default_chunk_size(2, measures=("stability",)) > default_chunk_size(2, measures=MEASURES)
    True
    """
    n = 2 * int(n_booms) + 2 if n_states is None else int(n_states)
    per_entry = max(_DOUBLES_PER_ENTRY[p] for p in _parts(measures))
    per_point = _BYTES_BASE + 8 * per_entry * n * n
    return max(_MIN_CHUNK, int(memory_budget) // per_point)


# --------------------------------------------------------------------------- evaluation


def _nominal_horizon(model, cfg: Config, grid) -> tuple[float, str]:
    """One Gramian horizon for the whole grid: ``default_horizon`` of the base config.

    Falls back to the grid's middle point when the base configuration is edge-on.
    """
    try:
        A = model.linearize(cfg).A
        where = "default_horizon of the base configuration"
    except EdgeOnError:
        middle = {path: values[len(values) // 2: len(values) // 2 + 1] for path, values in grid}
        try:
            A = model.linearize(cfg.with_values(middle)).A[0]
        except EdgeOnError:
            raise SweepError("sweep: the base configuration and the grid's middle point are both "
                             "edge-on; give horizon= explicitly") from None
        where = "default_horizon of the grid's middle point (the base configuration is edge-on)"
    return float(ctr.default_horizon(A)), where


_VARIABLE_ATTRS = {
    "max_real_eigenvalue": ("1/s", "largest real part of the eigenvalues of A (stable when < 0; spatial model: "
                                   "without the neutral roll about the free stream, one eigenvalue 0)"),
    "eigenvalues": ("1/s", "eigenvalues of A, sorted by real then imaginary part"),
    "static_deflection_deg": ("deg", "static deflection x_ss = x_op - A^-1 F0 (NaN where A is singular)"),
    "log10_doc": ("1", "log10 |det[B, AB, ..]| / prod ||A^k B|| (paper measure, Hadamard-normalized; "
                       "several wheels: log10 sqrt(det(C_hat C_hat^T / m)))"),
    "log10_doc_per_input": ("1", "log10_doc of each wheel alone"),
    "pbh_min_sigma": ("mixed", "smallest sigma_min([A - lambda I, B]) over the eigenvalues (PBH)"),
    "least_controllable_mode": ("1/s", "eigenvalue with the smallest PBH sigma_min"),
    "gramian_lambda_min": ("mixed", "smallest eigenvalue of the finite-horizon Gramian W(T)"),
    "gramian_n_over_trace_inv": ("mixed", "n / tr(W(T)^-1)"),
    "gramian_det_root": ("mixed", "det(W(T))^(1/n)"),
    "closed_loop_max_real_eigenvalue": ("1/s", "largest real part of the closed-loop eigenvalues (fixed design)"),
    "closed_loop_eigenvalues": ("1/s", ("closed-loop eigenvalues (plant + compensator), sorted by real then "
                                        "imaginary part")),
}


def _coordinate_attrs(model, path: str) -> dict:
    """``units`` (configuration units: degrees for angles) and ``long_name`` of a grid path."""
    table, _, key, _ = parse_path(path)
    if table == "gas_surface":
        units, name = _GAS_SURFACE_INFO.get(key, ("1", key))
        return {"units": units, "long_name": name, "path": path}
    scalar = _scalar_path(path)
    row = next((r for r in model.parameters if r["path"] == scalar), None)
    if row is None:
        return {"units": "1", "long_name": path, "path": path}
    units = row.get("config_unit", row["unit"])
    name = row.get("description", path)
    if table == "boom_defaults":
        name = re.sub(r"\s*\(boom 1\)$", "", name) + " (all booms)"
    elif table == "pair":
        name = re.sub(r"\s*\(boom 1\)$", "", name) + " (pairs: booms 2k at +value, 2k+1 at -value)"
    return {"units": units, "long_name": name, "path": path}


def sweep(cfg, grid, *, backend=None, chunk_size=None, progress=None, measures=DEFAULT_MEASURES,
          horizon=None, memory_budget=DEFAULT_MEMORY_BUDGET, blas_threads=1,
          executor="local", scheduler=None, workers=None, out=None, callback=None, controller=None,
          inputs=None):
    """Evaluate stability and static deflection (controllability on request) over a grid.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        The base configuration (anything :func:`load_config` accepts); every value must
        be a scalar.  Values not on the grid keep their base value.
    grid : Mapping
        Configuration path -> 1-D array of values (configuration units: degrees for
        angles).  Paths are those of :meth:`Config.with_values`, including
        ``boom_defaults.<key>`` (all booms) and ``pair.neutral_angle`` (booms ``2k`` at
        ``+theta``, ``2k+1`` at ``-theta``).  The grid is the outer product; the
        mapping's order is the order of the dimensions.
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists, else NumPy; see
        :func:`flexaero_sym.model.kernels.default_backend`).
    chunk_size : int, optional
        Grid points evaluated together; default :func:`default_chunk_size` (from N,
        the measures and `memory_budget`).  Results do not depend on it.
    progress : bool or None, optional
        ``None`` / ``True``: a tqdm bar on stderr when there is more than one chunk;
        ``False``: none.
    measures : sequence of str, optional
        Any of ``"stability"`` (``eigenvalues``, ``max_real_eigenvalue``),
        ``"deflection"`` (``static_deflection_deg``) and ``"controllability"``
        (all of ``"doc"``: ``log10_doc``; ``"pbh"``: ``pbh_min_sigma``,
        ``least_controllable_mode``; ``"gramian"``: ``gramian_lambda_min``,
        ``gramian_n_over_trace_inv``, ``gramian_det_root``).  Default
        :data:`DEFAULT_MEASURES`: ``("stability", "deflection")``; the controllability
        measures are evaluated only when named (e.g. ``measures=MEASURES`` for all).
    horizon : float, optional
        Horizon ``T`` (s) of the Gramian measures, one for the whole grid so the points
        are comparable.  Default: :func:`flexaero_sym.analysis.controllability.default_horizon`
        of the base configuration (of the grid's middle point if the base is edge-on).
    memory_budget : int, optional
        Bytes of working arrays per chunk when `chunk_size` is not given (64 MiB); the
        local executor holds ``workers + 1`` chunks at a time, each worker process one.
    blas_threads : int or None, optional
        BLAS/LAPACK threads during the sweep (default 1: the matrices are tiny and
        threading them only costs, up to 50 x on a busy machine); through threadpoolctl
        when installed, else OpenBLAS's own ``set_num_threads``; restored afterwards.
        ``None`` leaves the thread pools alone.  Applies in every executor's workers too.
    executor : {"local", "processes", "dask"}, optional
        Where the chunks are evaluated (see :mod:`flexaero_sym.sweeps.executors`).
        ``"local"`` (default): in this process, on `workers` threads (the kernels and
        LAPACK release the GIL, so they use every core).  ``"processes"``: a
        :class:`concurrent.futures.ProcessPoolExecutor` of `workers` processes (default
        2; started with ``spawn``, so a script calling it needs the usual
        ``if __name__ == "__main__":`` guard).  ``"dask"``: tasks on a
        ``dask.distributed`` cluster (needs ``pip install 'flexaero-sym[dask]'``),
        surviving the loss of workers.  The result does not depend on the executor.
    scheduler : str or distributed.Client, optional
        ``executor="dask"`` only: the scheduler address (``"tcp://host:8786"``) or a
        connected client.  Default: a ``LocalCluster`` on 127.0.0.1 with `workers`
        (default 2) single-threaded worker processes, closed afterwards.
    workers : int, optional
        Threads of ``"local"`` (default :func:`flexaero_sym.sweeps.executors.local_threads`: the
        usable CPUs, at most 8), worker processes of ``"processes"`` and of the default dask
        ``LocalCluster`` (default 2).
    out : str or pathlib.Path, optional
        A ``.zarr`` directory: results are written there chunk by chunk as they finish,
        and a sweep started again with the same `out` (and the same definition) only
        evaluates the chunks not yet recorded.  A store of a different sweep (grid,
        configuration, measures, backend, chunk size or horizon) raises
        :class:`~flexaero_sym.errors.SweepStoreError` (a ``ValueError``).  Needs ``zarr``.
        The returned dataset is read back from the store; the finished store also opens
        with plain ``xarray.open_zarr`` as the grid the NetCDF file of :func:`save_dataset`
        holds (layout in :mod:`flexaero_sym.sweeps.executors`).
    callback : callable, optional
        ``callback(chunk_id, n_done, n_chunks)`` after each chunk is recorded (written to
        `out` when given); an exception it raises stops the sweep (with `out`, a later
        call resumes from there).
    controller : controllers.Controller or path, optional
        A fixed design (or its ``.toml``/``.json`` file): adds ``closed_loop_max_real_eigenvalue``
        and ``closed_loop_eigenvalues`` (dimension ``closed_loop_mode``) of the plant at every
        point with this controller; a scheduled design uses the gains at each point's q̄.
    inputs : sequence of str, optional
        The wheels the controllability measures see, from the model's ``input_names``
        (the spatial model: ``("u_roll", "u_pitch", "u_yaw")``, e.g. ``("u_pitch",)``);
        default all. With more than one, ``"doc"`` adds ``log10_doc_per_input``
        (dimension ``input``: each wheel alone) beside ``log10_doc`` (all together).

    Returns
    -------
    xarray.Dataset
        Dimensions: the grid paths (coordinates with ``units``, ``long_name``,
        ``path`` attributes), plus ``mode`` (eigenvalue index) and ``angle``
        (``theta_b, theta_1, ...``; spatial: ``roll, pitch, yaw, theta_1.., psi_1..``) and,
        for several wheels, ``input``.  Variables (those of the requested measures):
        ``max_real_eigenvalue``, ``eigenvalues`` (complex), ``static_deflection_deg``,
        ``log10_doc``, ``pbh_min_sigma``, ``least_controllable_mode`` (complex),
        ``gramian_lambda_min``, ``gramian_n_over_trace_inv``, ``gramian_det_root``.
        Attributes: ``n_booms``, ``backend``, ``config_source``, ``base_config`` (JSON),
        ``grid_paths`` (JSON list), ``measures``, ``n_points``, ``n_edge_on``,
        ``chunk_size``, ``operating_point``, ``flexaero_version``; with the part
        ``"stability"`` ``eigen_solver`` and ``n_eigen_fallback``,
        the points whose eigenvalues LAPACK recomputed because the generated solver (the C
        backend's) flagged them (docs/theory/eigensolver.md); with the Gramian,
        ``gramian_horizon`` (s) and ``gramian_horizon_source``.

    Raises
    ------
    ConfigError
        For an unknown grid path or an invalid grid value (naming the path), or a
        base configuration with array values.
    SweepError
        A ``ValueError``: unknown measures, an invalid chunk size / horizon or executor
        arguments.
    SweepStoreError
        For an `out` store of another sweep, or a path that is not a sweep store.
    OptionalDependencyError
        An ``ImportError``: ``executor="dask"`` without dask, `out` without zarr.
    ExecutorError
        A ``RuntimeError``: an unreachable scheduler, a worker with another model.

    Notes
    -----
    *Edge-on points.*  Where a boom is edge-on to the flow (neutral angle 0 or 180 deg in
    an atmosphere) the model cannot be linearized (:class:`EdgeOnError`).  Such points do
    not stop the sweep: when a chunk raises it, the offending points are found with the
    same test (``|sin alpha| < EDGE_ON_TOLERANCE`` and density > 0), every variable is
    NaN there, the rest of the chunk is evaluated, and the count is the attribute
    ``n_edge_on``.

    *Memory.*  Working arrays are bounded by the chunk; the result itself holds
    ``points * (2 n + ~10)`` doubles (``n = 2N + 2``).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> ds = fx.sweep("paper_2boom", {"pair.neutral_angle": [135.0, 180.0]},
    ...               backend="numpy", measures=("stability", "deflection"))
    >>> (ds.max_real_eigenvalue.values < 0).tolist()     # 180 deg is edge-on: NaN
    [True, False]
    >>> ds.attrs["n_edge_on"]
    1
    >>> ds.static_deflection_deg.sel(angle="theta_1").values.round(4).tolist()
    [4.2352, nan]
    """
    if not isinstance(cfg, Config):
        cfg = load_config(cfg)
    if cfg.batch_shape:
        raise ConfigError(f"sweep needs a base configuration of scalars; this one has array values "
                          f"(batch shape {cfg.batch_shape}): put them on the grid", None)
    check_executor(executor, scheduler, workers)
    items = _check_grid(cfg, grid)
    parts = _parts(measures)
    if controller is not None:
        from ..control.controllers import load_controller

        controller = load_controller(controller)
        parts = parts + (() if "closed_loop" in parts else ("closed_loop",))
    elif "closed_loop" in parts:
        raise SweepError("measure 'closed_loop' needs a design: sweep(..., controller=...)")
    # The model of the configuration's boom count and gas-surface model; loading compiles
    # the C kernels (once, into the cache) before any worker needs them.
    model = model_for(cfg, backend=backend)
    if inputs is not None:
        names = (inputs,) if isinstance(inputs, str) else tuple(inputs)
        if not names or len(set(names)) != len(names) or any(n not in model.input_names for n in names):
            raise SweepError(f"inputs must be distinct names among {', '.join(model.input_names)}, got {list(names)}")
        inputs = names
    n_inputs = len(model.input_names if inputs is None else inputs)
    n_compensator = 0
    if controller is not None:
        if tuple(controller.state_names) != tuple(model.state_names):
            raise SweepError(f"controller: designed for states {', '.join(controller.state_names)}, this model "
                             f"has {', '.join(model.state_names)}")
        n_compensator = controller.n_compensator_states
    shape = tuple(len(v) for _, v in items)
    total = int(np.prod(shape, dtype=np.int64))

    horizon_source = None
    if "gramian" in parts:
        if horizon is None:
            horizon, horizon_source = _nominal_horizon(model, cfg, items)
        else:
            horizon_source = "given"
        horizon = float(horizon)
        if not (math.isfinite(horizon) and horizon > 0):
            raise SweepError(f"horizon must be finite and > 0, got {horizon!r}")

    if chunk_size is None:
        chunk_size = default_chunk_size(cfg.n_booms, parts, memory_budget, n_states=2 * model.n_q)
    integer(chunk_size, "chunk_size", error=SweepError)
    chunk_size = int(min(chunk_size, total))

    plan = SweepPlan.build(cfg, items, parts, model=model, backend=model.backend,
                                     chunk_size=chunk_size, horizon=horizon, blas_threads=blas_threads,
                                     controller=None if controller is None else controller.to_dict(),
                                     inputs=inputs)
    layout = _layout(model, cfg, plan, horizon_source)
    store = None
    if out is not None:
        skeleton = to_disk(_assemble(layout, _unwritten(layout, model.n_q, n_inputs), None))
        store = SweepStore.open(out, plan, skeleton)
        todo = store.pending()
    else:
        todo = list(range(plan.n_chunks))
    done = set(range(plan.n_chunks)) - set(todo)

    results: dict[str, np.ndarray] = {}
    if store is None:
        for name, *_ in layout["variables"]:
            # Uninitialized: every chunk writes its whole slice (NaN at edge-on points) and
            # a missing chunk is an error below; filling 10⁶ rows with NaN first cost 5 %.
            row = nan_variable(name, (1,), model.n_q, n_compensator, n_inputs)
            results[name] = np.empty((total,) + row.shape[1:], dtype=row.dtype)

    bar = None
    if progress is not False and plan.n_chunks > 1 and todo:
        from tqdm.auto import tqdm

        bar = tqdm(total=total, initial=total - sum(plan.size(i) for i in todo), unit="pt",
                   desc="sweep", file=sys.stderr, dynamic_ncols=True)
    n_edge_on = n_eigen_fallback = 0
    # In-process threads write their rows of the results themselves, so this thread copies
    # nothing (for 10⁶ two-boom points the copies had cost it 0.07-0.2 s).
    direct = results if executor == "local" and store is None else None
    chunks = executors.run(plan, todo, evaluate_chunk, executor=executor, scheduler=scheduler, workers=workers,
                           model=model, out=direct)
    try:
        for chunk_id, edge_on, arrays in chunks:
            if chunk_id in done:  # a task run twice (lost worker): already recorded
                continue
            chunk_fallbacks = arrays.pop(EIGEN_FALLBACK_KEY, 0)
            n_eigen_fallback += chunk_fallbacks
            if store is not None:
                store.write(chunk_id, edge_on, arrays, chunk_fallbacks)
            else:
                start, stop = plan.bounds(chunk_id)
                for name, value in arrays.items():
                    results[name][start:stop] = value
                n_edge_on += edge_on
            done.add(chunk_id)
            if bar is not None:
                bar.update(plan.size(chunk_id))
            if callback is not None:
                callback(chunk_id, len(done), plan.n_chunks)
    finally:
        chunks.close()  # stops the workers (and a cluster it started) at once, also on errors
        if bar is not None:
            bar.close()
    if len(done) != plan.n_chunks:  # pragma: no cover - an executor that lost a chunk
        missing = sorted(set(range(plan.n_chunks)) - done)
        raise ExecutorError(f"sweep: chunks {missing[:10]} were never evaluated")
    if store is not None:
        store.finish()
        return load_dataset(store.path)
    ds = _assemble(layout, results, n_edge_on)
    if "stability" in plan.parts:
        ds.attrs["n_eigen_fallback"] = int(n_eigen_fallback)
    return ds


def _layout(model, cfg: Config, plan, horizon_source) -> dict:
    """Everything of the result dataset except the values, as plain data.

    ``paths``, ``shape``; ``coords``: ``[name, dim, values, attrs]`` (a grid path's values
    are its float64 array: to a list of 10⁶ floats and back took 0.1 s); ``variables``:
    ``[name, extra_dim or None, attrs]`` in dataset order; ``attrs``: the dataset's
    attributes (``n_edge_on`` is filled in by :func:`_assemble`).
    """
    paths = [p for p, _ in plan.items]
    n_q = model.n_q
    coords = [[path, path, values, _coordinate_attrs(model, path)] for path, values in plan.items]
    if "stability" in plan.parts:
        coords.append(["mode", "mode", list(range(2 * n_q)),
                       {"long_name": "eigenvalue index (sorted by real, then imaginary part)"}])
    if "deflection" in plan.parts:
        coords.append(["angle", "angle", list(model.state_names[:n_q]),
                       {"long_name": "angle of the static deflection (hub, booms)"}])
    inputs = list(model.input_names if plan.inputs is None else plan.inputs)
    if "doc" in plan.parts and len(inputs) > 1:
        coords.append(["input", "input", inputs, {"long_name": "wheel torque driving the system alone"}])
    if "closed_loop" in plan.parts:
        from ..control.controllers import load_controller

        width = 2 * n_q + load_controller(plan.controller).n_compensator_states
        coords.append(["closed_loop_mode", "closed_loop_mode", list(range(width)),
                       {"long_name": "closed-loop eigenvalue index (sorted by real, then imaginary part)"}])
    variables = []
    for part in plan.parts:
        for name in part_variables(part, len(inputs)):
            units, long_name = _VARIABLE_ATTRS[name]
            attrs = {"units": units, "long_name": long_name}
            if part == "gramian":
                attrs["horizon"] = plan.horizon
            variables.append([name, EXTRA_DIMS.get(name), attrs])
    attrs = {
        "title": "flexaero-sym parameter sweep",
        "n_booms": cfg.n_booms,
        "backend": plan.backend,
        "config_source": cfg.source or "",
        "base_config": json.dumps(plan.config),
        "grid_paths": json.dumps(paths),
        "measures": ",".join(plan.parts),
        "n_points": plan.total,
        "n_edge_on": None,
        **({"eigen_solver": "generated (LAPACK where flagged)" if plan.backend == "c" else "LAPACK"}
           if "stability" in plan.parts else {}),
        "chunk_size": plan.chunk_size,
        "operating_point": "neutral",
        "flexaero_version": __version__,
    }
    if cfg.kind != "planar":  # only then: a planar dataset keeps its attributes
        attrs["model_kind"] = cfg.kind
        attrs["inputs"] = ",".join(inputs)
    if "closed_loop" in plan.parts:
        attrs["controller"] = json.dumps(plan.controller)
    if "gramian" in plan.parts:
        attrs["gramian_horizon"] = plan.horizon
        attrs["gramian_horizon_source"] = horizon_source
    return {"paths": paths, "shape": list(plan.shape), "coords": coords, "variables": variables,
            "attrs": attrs}


def _assemble(layout: dict, flat: Mapping, n_edge_on: int | None):
    """The sweep dataset from its layout and the flat (point-major) variables.

    ``n_edge_on=None`` (a store's skeleton, before any chunk) leaves that attribute out.
    """
    import xarray as xr

    paths, shape = list(layout["paths"]), tuple(layout["shape"])
    coords = {}
    for name, dim, values, attrs in layout["coords"]:
        array = np.array(values, dtype=np.float64) if name in paths else np.array(values)
        coords[name] = (dim, array, dict(attrs))
    data_vars = {}
    for name, extra, attrs in layout["variables"]:
        array = np.asarray(flat[name])
        dims = tuple(paths) + ((extra,) if extra else ())
        data_vars[name] = (dims, array.reshape(shape + array.shape[1:]), dict(attrs))
    attrs = dict(layout["attrs"])
    if n_edge_on is None:
        del attrs["n_edge_on"]
    else:
        attrs["n_edge_on"] = int(n_edge_on)
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def _unwritten(layout: dict, n_q: int, n_inputs: int = 1) -> dict[str, np.ndarray]:
    """All-NaN flat variables for a store's skeleton, zero-strided: no memory, and zarr
    writes no chunk that is all fill value.  Complex ones are NaN in both halves."""
    total = int(np.prod(layout["shape"], dtype=np.int64))
    n_closed = next((len(values) for name, _, values, _ in layout["coords"] if name == "closed_loop_mode"), 2 * n_q)
    out = {}
    for name, *_ in layout["variables"]:
        row = nan_variable(name, (1,), n_q, n_closed - 2 * n_q, n_inputs)
        if np.iscomplexobj(row):
            row.imag = np.nan
        out[name] = np.broadcast_to(row, (total,) + row.shape[1:])
    return out


