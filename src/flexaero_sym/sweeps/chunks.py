"""Evaluate one chunk of a sweep: the unit of work every executor runs.

:func:`flexaero_sym.sweeps.sweep.sweep` flattens its grid (C order) and cuts it into chunks of
points; :func:`evaluate_chunk` evaluates one of them: its parameter array (gathered from the
grid's columns, packed once per sweep, or one batched :meth:`Config.with_values`), one
edge-on mask, one batched linearization and batched eigenvalue, deflection and
controllability computations.  :data:`PART_VARIABLES`, :data:`COMPLEX_VARIABLES` and
:func:`nan_variable` say which arrays a chunk returns; :class:`BlasThreads` keeps
BLAS/LAPACK to the thread count the sweep asks for.

Both :mod:`flexaero_sym.sweeps.sweep` (the client: grid, datasets, files) and
:mod:`flexaero_sym.sweeps.executors` (where chunks run, the store) import this module; it imports
neither, so there is no import cycle between them.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from ..analysis import controllability as ctr
from ..model.eigen import batched_eigvals
from ..model.linear import assemble_neutral_off_edge, max_real_part
from .measures import COMPLEX_VARIABLES, part_variables

__all__ = [
    "EIGEN_FALLBACK_KEY",
    "evaluate_chunk",
    "nan_variable",
]


@dataclass(frozen=True)
class _PreparedChunk:
    """Stage 1 of a chunk: its points packed and linearized (kernels only, no eigenvalues).

    Attributes
    ----------
    ok : ndarray of bool
        The points evaluated (not edge-on).
    lin : LinearModel or None
        Their linear models (``None`` when every point is edge-on).
    values : dict
        The chunk's configuration values (path -> 1-D arrays, all points).
    size : int
        Points in the chunk.
    """

    ok: np.ndarray
    lin: object
    values: dict
    size: int


class _GridColumns:
    """The parameter columns each grid path sets, packed once per sweep for all of its values.

    A chunk's parameter array is then the base configuration's vector with these columns
    gathered at the chunk's grid indices: no :meth:`Config.with_values` and no packing of
    a configuration per chunk (together ~1 ms of Python per chunk). A path sets the
    columns whose configuration value becomes an array when the path alone is swept (its
    own and any value derived from it, e.g. ``body.inertia_xx`` from ``body.inertia``).
    Used only where that is the whole story: every path sets a column and no two paths set
    the same one; :meth:`build` also checks the grid's corners against the configuration
    route and returns ``None`` (that route, chunk by chunk) where they differ.
    """

    def __init__(self, base: np.ndarray, columns: list, tables: list):
        self.base, self.columns, self.tables = base, columns, tables

    @classmethod
    def build(cls, model, cfg, items):
        """The columns of the grid ``items`` about ``cfg`` (None where they do not apply)."""
        rows = list(model.parameters)
        base = model.parameter_array(cfg)  # the model's checks (kind, booms, flight terms) on the base
        columns, tables = [], []
        for path, values in items:
            swept = cfg.with_values({path: values})
            changed = [j for j, row in enumerate(rows) if np.ndim(swept.value(row["path"]))]
            if not changed:  # e.g. a flight term this model lacks: the configuration route raises
                return None
            columns.append(np.array(changed))
            tables.append(swept.parameter_array([rows[j] for j in changed]))
        every = np.concatenate(columns)
        if len(np.unique(every)) != len(every):  # two paths set one value (pair. and booms[i].)
            return None
        packer = cls(base, columns, tables)
        ends = [np.unique([0, len(values) - 1]) for _, values in items]
        corners = tuple(axis.ravel() for axis in np.meshgrid(*ends, indexing="ij"))
        reference = model.parameter_array(cfg.with_values(
            {path: values[corners[k]] for k, (path, values) in enumerate(items)}))
        return packer if np.array_equal(packer.pack(corners), reference) else None

    def pack(self, index: tuple, out: np.ndarray | None = None) -> np.ndarray:
        """The parameter array (points, n_params) at the grid indices ``index`` (one array per
        path), written into ``out`` when given."""
        p = np.empty((len(index[0]), len(self.base))) if out is None else out
        p[...] = self.base
        for k, (columns, table) in enumerate(zip(self.columns, self.tables)):
            p[:, columns] = table[index[k]]
        return p


def _working_arrays(model, scratch, size: int):
    """This thread's parameter array and ``(A, B, F0, sin_alpha)`` for ``size`` points, kept in
    ``scratch`` from chunk to chunk (None without it).

    Fresh multi-megabyte arrays for every chunk cost their page faults each time; keeping
    them made a stability chunk take 10–15 % less CPU time. Nothing a chunk returns is a
    view of them.
    """
    if scratch is None:
        return None
    key = ("working_arrays", threading.get_ident())
    arrays = scratch.get(key)
    if arrays is None or len(arrays[0]) < size:
        n = 2 * model.n_q
        arrays = (np.empty((size, len(model.parameters))), np.empty((size, n, n)),
                  np.empty((size, n, len(model.input_names))), np.empty((size, n)),
                  np.empty((size, model.n_booms)))
        scratch[key] = arrays
    return tuple(array[:size] for array in arrays)


def _parameters(model, cfg, items, index, values, scratch, out) -> np.ndarray:
    """The chunk's parameter array: from the grid's columns kept in ``scratch`` (into ``out``),
    else packed."""
    if scratch is not None:
        if "grid_columns" not in scratch:  # threads may build it twice; it is the same
            scratch["grid_columns"] = _GridColumns.build(model, cfg, items)
        if scratch["grid_columns"] is not None:
            return scratch["grid_columns"].pack(index, out)
    return model.parameter_array(cfg.with_values(values))


def _prepare_chunk(model, cfg, items, shape, start: int, stop: int, scratch=None) -> _PreparedChunk:
    """Stage 1 of :func:`evaluate_chunk`: pack and linearize the flat grid points ``start:stop``.

    Parameters
    ----------
    model, cfg, items, shape, start, stop, scratch
        As for :func:`evaluate_chunk`.

    Returns
    -------
    _PreparedChunk
    """
    index = np.unravel_index(np.arange(start, stop), shape)
    values = {path: grid_values[index[k]] for k, (path, grid_values) in enumerate(items)}
    working = _working_arrays(model, scratch, stop - start)
    p = _parameters(model, cfg, items, index, values, scratch, None if working is None else working[0])
    # The test Model.linearize makes, once: the edge-on points are masked, not raised.
    ok, lin = assemble_neutral_off_edge(model, p, None if working is None else working[1:])
    return _PreparedChunk(ok, lin, values, stop - start)


#: The key of a chunk's result that counts the points whose eigenvalues LAPACK recomputed
#: (the generated solver flagged them: :func:`flexaero_sym.model.eigen.batched_eigvals`); an
#: int beside the arrays, present with the part ``"stability"``.
EIGEN_FALLBACK_KEY = "n_eigen_fallback"


def _measures(lin, cfg, prepared: _PreparedChunk, parts, horizon, controller=None, inputs=None,
              backend="numpy", eigenvalues=None) -> dict:
    """Every requested measure of the evaluated points (one row per evaluated point).

    The controllability measures see the wheels ``inputs`` (default: all of the model's);
    the eigenvalues come from the generated solver with the C ``backend``, else LAPACK,
    written into ``eigenvalues`` when given.
    """
    out = {}
    driven = lin.with_inputs(inputs)
    if "stability" in parts:
        eig, out[EIGEN_FALLBACK_KEY] = batched_eigvals(lin.A, backend, eigenvalues)
        out["eigenvalues"] = eig
        out["max_real_eigenvalue"] = max_real_part(eig, len(lin.held))
    if "deflection" in parts:
        out["static_deflection_deg"] = lin.static_deflection(degrees=True)
    if "doc" in parts:
        out["log10_doc"] = ctr.log10_degree_of_controllability(driven.A, driven.B)
        if driven.B.shape[-1] > 1:  # each wheel alone, beside all of them together
            out["log10_doc_per_input"] = np.stack(
                [ctr.log10_degree_of_controllability(driven.A, driven.B[..., [j]])
                 for j in range(driven.B.shape[-1])], axis=-1)
    if "pbh" in parts:
        res = ctr.pbh(driven.A, driven.B)
        out["pbh_min_sigma"] = res.least_sigma_min
        out["least_controllable_mode"] = res.least_controllable_eigenvalue
    if "gramian" in parts:
        with np.errstate(over="ignore", invalid="ignore"):
            gm = ctr.gramian_measures(driven.A, driven.B, horizon)
        out["gramian_lambda_min"] = gm.lambda_min
        out["gramian_n_over_trace_inv"] = gm.n_over_trace_inv
        out["gramian_det_root"] = gm.det_root
    if "closed_loop" in parts:  # a fixed design (controllers.Controller) on every point
        from ..control.closed_loop import linear_closed_loop_eigenvalues
        from ..environment.condition import dynamic_pressure

        qbar = None
        if controller.scheduled:  # the gains at each evaluated point's dynamic pressure
            ok = prepared.ok
            qbar = dynamic_pressure(cfg.with_values(
                prepared.values if ok.all() else {k: v[ok] for k, v in prepared.values.items()}))
        cl = linear_closed_loop_eigenvalues(lin, controller, qbar)
        out["closed_loop_eigenvalues"] = cl
        out["closed_loop_max_real_eigenvalue"] = cl.real.max(axis=-1)
    return out




def nan_variable(name: str, leading: tuple[int, ...], n_q: int, n_compensator: int = 0,
                 n_inputs: int = 1) -> np.ndarray:
    """An all-NaN array for variable `name`: shape ``leading`` + its extra dimension.

    Parameters
    ----------
    name : str
        A variable of :data:`PART_VARIABLES`.
    leading : tuple of int
        The point dimensions (``(n_points,)`` for a flat chunk).
    n_q : int
        Angles of the model (``N + 1``): ``eigenvalues`` has ``2 n_q`` entries per point
        (``mode``), ``static_deflection_deg`` ``n_q`` (``angle``).
    n_compensator : int, optional
        States of a fixed design's compensator: ``closed_loop_eigenvalues`` has
        ``2 n_q + n_compensator`` entries (``closed_loop_mode``).
    n_inputs : int, optional
        Wheels the controllability measures see: ``log10_doc_per_input`` has one entry each
        (``input``).

    Returns
    -------
    numpy.ndarray
        complex128 for :data:`COMPLEX_VARIABLES`, else float64.

    Examples
    --------
    >>> nan_variable("eigenvalues", (4,), n_q=3).shape, nan_variable("log10_doc", (4,), 3).dtype
    ((4, 6), dtype('float64'))
    """
    widths = {"eigenvalues": (2 * n_q,), "static_deflection_deg": (n_q,),
              "closed_loop_eigenvalues": (2 * n_q + n_compensator,), "log10_doc_per_input": (n_inputs,)}
    dtype = np.complex128 if name in COMPLEX_VARIABLES else np.float64
    return np.full(tuple(leading) + widths.get(name, ()), np.nan, dtype=dtype)


def evaluate_chunk(model, cfg, items, shape, parts, horizon, start: int, stop: int, controller=None,
                   inputs=None, scratch=None, out=None):
    """Every requested variable at the flat grid points ``start:stop``.

    This is the unit of work of every executor (in-process, process pool, dask worker),
    so their results are bit-for-bit the same.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
        The generated model of `cfg` (boom count and gas-surface model).
    cfg : flexaero_sym.config.configuration.Config
        The base configuration (scalars).
    items : sequence of (str, numpy.ndarray)
        The grid: configuration paths and their 1-D values, in dimension order.
    shape : tuple of int
        The grid's shape (the lengths of the values of `items`).
    parts : sequence of str
        Measure parts, keys of :data:`PART_VARIABLES`.
    horizon : float or None
        Gramian horizon, s (needed with the part ``"gramian"``).
    start, stop : int
        The flat (C-order) point range.
    controller : controllers.Controller or dict, optional
        The fixed design of the part ``"closed_loop"`` (a plan carries it as plain data).
    inputs : sequence of str, optional
        The wheels (``model.input_names``) the controllability measures see; default all.
    scratch : dict, optional
        Kept by the caller for the chunks of one sweep (the same `model`, `cfg` and
        `items`): the parameter columns of the grid are packed there once, for all its
        values, and each chunk gathers its own. Without it every chunk packs a
        configuration of its points; the results are the same.
    out : dict, optional
        Variable name -> an array over the whole flat grid (one row per point, C-contiguous):
        the chunk writes its rows ``start:stop`` there itself (the solver straight into
        ``out["eigenvalues"]``) and leaves those variables out of what it returns. The
        in-process executor passes the sweep's result arrays, so that the client thread
        copies nothing.

    Returns
    -------
    (int, dict)
        The number of edge-on points and, for every variable of `parts` not in `out`, an
        array with one row per point of the chunk (NaN at edge-on points); with the part
        ``"stability"`` also :data:`EIGEN_FALLBACK_KEY`: the points whose eigenvalues
        LAPACK recomputed.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom")
    >>> items = [("pair.neutral_angle", np.array([135.0, 180.0]))]
    >>> n_edge_on, arrays = evaluate_chunk(fx.load_model(2, "numpy"), cfg, items, (2,),
    ...                                    ("stability",), None, 0, 2)
    >>> n_edge_on, sorted(arrays), arrays["eigenvalues"].shape
    (1, ['eigenvalues', 'max_real_eigenvalue', 'n_eigen_fallback'], (2, 6))
    """
    rows = None if out is None else {name: array[start:stop] for name, array in out.items()}
    return _measure_chunk(_prepare_chunk(model, cfg, items, shape, start, stop, scratch), model, cfg, parts,
                          horizon, controller, inputs, rows)


def _measure_chunk(prepared: _PreparedChunk, model, cfg, parts, horizon, controller=None, inputs=None,
                   rows=None):
    """Stage 2 of :func:`evaluate_chunk`: the measures of a :class:`_PreparedChunk`.

    Parameters
    ----------
    prepared : _PreparedChunk
        From :func:`_prepare_chunk`.
    model, cfg, parts, horizon, controller, inputs
        As for :func:`evaluate_chunk`.
    rows : dict, optional
        Variable name -> the chunk's rows of `evaluate_chunk`'s `out`.

    Returns
    -------
    (int, dict)
        As :func:`evaluate_chunk`.
    """
    rows = {} if rows is None else rows
    n_compensator = 0
    if controller is not None:
        from ..control.controllers import load_controller

        controller = load_controller(controller)
        n_compensator = controller.n_compensator_states
    ok = prepared.ok
    # With no edge-on point the solver writes straight into the result's rows.
    eigenvalues = rows.get("eigenvalues") if ok.all() else None
    out = None if prepared.lin is None else _measures(prepared.lin, cfg, prepared, parts, horizon, controller,
                                                      inputs, model.backend, eigenvalues)
    n_inputs = len(model.input_names if inputs is None else inputs)
    arrays = {}
    for part in parts:
        for name in part_variables(part, n_inputs):
            if out is not None and ok.all():  # the usual case: no copy into a NaN array
                array = out[name]
            else:
                array = nan_variable(name, (prepared.size,), model.n_q, n_compensator, n_inputs)
                if out is not None:
                    array[ok] = out[name]
            if name not in rows:
                arrays[name] = array
            elif array is not rows[name]:
                rows[name][...] = array
    if "stability" in parts:
        arrays[EIGEN_FALLBACK_KEY] = 0 if out is None else int(out[EIGEN_FALLBACK_KEY])
    return int((~ok).sum()), arrays


