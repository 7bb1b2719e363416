"""The on-disk form of a sweep: the resumable ``.zarr`` store and the NetCDF/CSV files.

The only module that knows the format.  :class:`SweepStore` is the ``.zarr`` directory of
``sweep(..., out=...)``: the client writes each finished chunk's points, then marks the
chunk completed, so a sweep killed at any moment and started again with the same ``out``
evaluates only the chunks not marked.  Its root group is the result as
:func:`save_dataset` writes NetCDF, so a finished store opened with plain
``xarray.open_zarr`` is the same labelled grid as the NetCDF file opened with
``xarray.open_dataset``; the bookkeeping is in a subgroup, which xarray does not open.
Layout (zarr format 2)::

    <grid path>, mode, angle   coordinates, with their attributes
    <variable>                 (<grid paths>[, mode | angle])  float64; complex ones as
                               <variable>_real / <variable>_imag (attribute
                               flexaero_complex_part), as in NetCDF
    attrs                      the dataset's attributes and flexaero_variable_order;
                               n_edge_on (and n_eigen_fallback) once finished
    flexaero_sweep/            the bookkeeping subgroup (PROGRESS_GROUP)
        chunk_n_edge_on (chunk)  int64, edge-on points per chunk
        chunk_n_eigen_fallback (chunk)  int64, points whose eigenvalues LAPACK re-solved
        completed       (chunk)  bool, written after the chunk's data
        attrs: flexaero_store ("sweep/2"), flexaero_sweep_hash (sha256 of the definition),
               flexaero_sweep_definition (JSON), n_points, n_chunks, chunk_size

A sweep chunk is a run of the flat (C-order) points, that is a set of grid indices,
written with a zarr coordinate selection.  The zarr chunks of the variables are also runs
of the flat points (:func:`grid_chunks`), so a sweep chunk touches only a few of them.
When every chunk is marked, :meth:`SweepStore.finish` records ``n_edge_on`` and
consolidates the metadata.  :func:`load_dataset` reads a finished store back into the
dataset ``sweep`` returns.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import uuid
import warnings
from pathlib import Path

import numpy as np

from .measures import COMPLEX_VARIABLES, EXTRA_DIMS
from ..parallel import DASK_HINT
from ..errors import OptionalDependencyError, SweepError, SweepStoreError
from .plan import STORE_FORMAT, SweepPlan, same_sweep_as_legacy

__all__ = ["PROGRESS_GROUP", "SAVE_FORMATS", "STORE_FORMAT", "STORE_SUFFIX", "ZARR_FORMAT", "SweepStore",
           "grid_chunks", "load_dataset", "save_dataset", "to_disk"]


#: The store's subgroup of chunk bookkeeping; ``xarray.open_zarr`` does not see subgroups.
PROGRESS_GROUP = "flexaero_sweep"
#: zarr format of the store: version 2, where consolidated metadata and fixed-length
#: strings (the ``angle`` labels) are part of the specification (zarr 3 warns on both).
ZARR_FORMAT = 2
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
            if same_sweep_as_legacy(stored, mine):
                warnings.warn(f"{path} was written before sweeps identified the model by its kernel contract; "
                              "resumed as the same sweep (grid, configuration, measures, backend and chunks agree)",
                              stacklevel=3)
                return cls(path, plan)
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
            progress.create_array("chunk_n_eigen_fallback", shape=(plan.n_chunks,), chunks=(1,), dtype="int64",
                                  fill_value=0, attributes={"long_name": "points of each chunk LAPACK re-solved"})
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

    def write(self, chunk_id: int, n_edge_on: int, arrays: dict, n_eigen_fallback: int = 0) -> None:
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
        n_eigen_fallback : int
            Points of the chunk whose eigenvalues LAPACK recomputed (``flexaero_sym.model.eigen``).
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
        if "chunk_n_eigen_fallback" in self._progress:  # not in a store from before the count was kept
            self._progress["chunk_n_eigen_fallback"][chunk_id] = int(n_eigen_fallback)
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
        fallbacks = self.eigen_fallbacks(self.path)
        if fallbacks is not None and "eigen_solver" in self._group.attrs:
            self._group.attrs["n_eigen_fallback"] = fallbacks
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

    @staticmethod
    def eigen_fallbacks(path) -> int | None:
        """Points whose eigenvalues LAPACK recomputed, over the chunks written so far (``None``
        for a store from before the count was kept).

        Parameters
        ----------
        path : path-like
            The store.
        """
        progress = _import_zarr().open_group(str(Path(path) / PROGRESS_GROUP), mode="r", use_consolidated=False)
        if "chunk_n_eigen_fallback" not in progress:
            return None
        return int(np.asarray(progress["chunk_n_eigen_fallback"][:]).sum())


# --------------------------------------------------------------------------- NetCDF and CSV


#: File formats of :func:`save_dataset` / :func:`load_dataset`, by extension.
SAVE_FORMATS = (".nc", ".csv")
#: Extension of the resumable sweep store (``sweep(..., out=...)``, a zarr directory).
STORE_SUFFIX = ".zarr"
_COMPLEX_PART = "flexaero_complex_part"  # attribute marking the real/imag halves on disk
_ORDER_ATTR = "flexaero_variable_order"  # file attribute: the data variables in order
# --------------------------------------------------------------------------- files


def _suffix(path) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in SAVE_FORMATS:
        raise SweepError(f"{path}: unsupported file type {suffix or '(none)'!r}; use "
                         f"{' or '.join(SAVE_FORMATS)} (NetCDF or CSV)")
    return suffix


def _split_complex(ds):
    """Complex variables as ``<name>_real`` / ``<name>_imag`` pairs, in place (order kept)."""
    import xarray as xr

    variables = {}
    for name, var in ds.data_vars.items():
        if np.iscomplexobj(var.values):
            for part, value in (("real", var.real), ("imag", var.imag)):
                variables[f"{name}_{part}"] = value.assign_attrs(var.attrs, **{_COMPLEX_PART: part})
        else:
            variables[name] = var
    return xr.Dataset(variables, coords=ds.coords, attrs=ds.attrs)


def _join_complex(ds):
    """Inverse of :func:`_split_complex` (order kept); ``mode`` back to int64."""
    import xarray as xr

    variables = {}
    for name, var in ds.data_vars.items():
        part = var.attrs.get(_COMPLEX_PART)
        base = name[:-5]
        if part == "real" and name.endswith("_real") and f"{base}_imag" in ds:
            attrs = {k: v for k, v in var.attrs.items() if k != _COMPLEX_PART}
            # both halves assigned, not real + 1j * imag: that can flip the sign of a zero
            value = np.empty(var.shape, dtype=np.complex128)
            value.real = var.values
            value.imag = ds[f"{base}_imag"].transpose(*var.dims).values
            variables[base] = (var.dims, value, attrs)
        elif part == "imag" and name.endswith("_imag") and f"{base}_real" in ds:
            continue
        else:
            variables[name] = var
    out = xr.Dataset(variables, coords=ds.coords, attrs=ds.attrs)
    if "mode" in out.coords:
        out = out.assign_coords(mode=out["mode"].astype(np.int64))
    return out


def to_disk(ds):
    """`ds` as files store it: complex variables split, their order in an attribute.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep's result (as :func:`~flexaero_sym.sweeps.sweep.sweep` returns it).
    """
    split = _split_complex(ds)
    # NetCDF writers and zarr groups may reorder variables: keep the order for load_dataset
    split.attrs[_ORDER_ATTR] = json.dumps(list(split.data_vars))
    return split


def _from_disk(ds):
    """Inverse of :func:`to_disk`: the variables in their order, complex ones joined."""
    order = json.loads(ds.attrs.pop(_ORDER_ATTR, "[]"))
    if sorted(order) == sorted(ds.data_vars):
        ds = ds[order]
    return _join_complex(ds)


def to_frame(ds):
    """One row per grid point: dimension columns (paths), then one column per value."""
    import pandas as pd

    split = _split_complex(ds)
    paths = json.loads(ds.attrs["grid_paths"]) if "grid_paths" in ds.attrs else \
        [d for d in ds.dims if d not in ("mode", "angle")]
    columns = {}
    index = None
    for name in split.data_vars:
        var = split[name]
        extra = [d for d in var.dims if d not in paths]
        var = var.transpose(*paths, *extra)
        if index is None:
            index = var.isel({d: 0 for d in extra}).to_series().index
        if not extra:
            columns[name] = var.values.reshape(-1)
            continue
        if len(extra) != 1:
            raise SweepError(f"{name}: CSV takes at most one extra dimension, got {extra}")
        for label in var[extra[0]].values:
            columns[f"{name}[{label}]"] = var.sel({extra[0]: label}).values.reshape(-1)
    frame = pd.DataFrame(columns, index=index)
    return frame.reset_index()


def save_dataset(ds, path) -> Path:
    """Write a sweep result to NetCDF (``.nc``) or CSV (``.csv``).

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`sweep`.
    path : str or pathlib.Path
        ``.nc``: NetCDF with whichever engine xarray finds (netCDF4, h5netcdf or scipy);
        complex variables (NetCDF has no complex type) are stored as ``<name>_real`` and
        ``<name>_imag`` marked with the attribute ``flexaero_complex_part``.
        ``.csv``: one row per grid point; the first columns are the grid paths, then one
        column per scalar variable, ``<name>[<label>]`` for each entry of a variable
        with an extra dimension (``eigenvalues_real[0]``, ``static_deflection_deg[theta_1]``)
        and ``_real``/``_imag`` halves of complex values.  CSV keeps no attributes.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    SweepError
        A ``ValueError``, for another file extension.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import flexaero_sym as fx
    >>> ds = fx.sweep("paper_2boom", {"body.area": [1.0, 3.0]}, backend="numpy",
    ...               measures=("stability",))
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> fx.save_dataset(ds, folder / "s.csv").read_text().splitlines()[0][:49]
    'body.area,max_real_eigenvalue,eigenvalues_real[0]'
    >>> back = fx.load_dataset(fx.save_dataset(ds, folder / "s.nc"))
    >>> bool((back.eigenvalues == ds.eigenvalues).all())
    True
    """
    path = Path(path)
    suffix = _suffix(path)
    if suffix == ".nc":
        to_disk(ds).to_netcdf(path)
    else:
        to_frame(ds).to_csv(path, index=False, float_format="%.17g")
    return path


_COLUMN_RE = re.compile(r"^(?P<name>[A-Za-z_][A-Za-z0-9_]*)\[(?P<label>[^\]]+)\]$")


def load_dataset(path):
    """Read a file written by :func:`save_dataset` back into a sweep dataset.

    NetCDF: the ``_real``/``_imag`` halves are joined into complex variables again and all
    attributes are restored.  A ``.zarr`` sweep store (``sweep(..., out=...)``), read the
    same way, gives the same dataset as the sweep that wrote it; an unfinished store raises
    :class:`~flexaero_sym.errors.SweepStoreError` (run the sweep again with the same ``out``
    to finish it).  CSV: columns whose name contains a ``.`` are the grid
    dimensions (every configuration path does), ``<name>[<label>]`` columns are stacked
    back into the extra dimension (``mode`` for eigenvalues, ``angle`` for the
    deflection); there are no attributes.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    See :func:`save_dataset`.
    """
    import pandas as pd
    import xarray as xr

    path = Path(path)
    if path.suffix.lower() == STORE_SUFFIX:
        n_edge_on = SweepStore.finished(path)
        # unconsolidated: a store whose last chunk is in but which was not finished yet
        ds = _from_disk(xr.open_zarr(path, chunks=None, consolidated=False).load())
        ds.attrs["n_edge_on"] = n_edge_on
        fallbacks = SweepStore.eigen_fallbacks(path)
        if fallbacks is not None and "eigen_solver" in ds.attrs:
            ds.attrs["n_eigen_fallback"] = fallbacks
        return ds
    if _suffix(path) == ".nc":
        return _from_disk(xr.load_dataset(path))
    frame = pd.read_csv(path, float_precision="round_trip")  # the written repr reads back exactly
    dims = [c for c in frame.columns if "." in c]
    if not dims:
        raise SweepError(f"{path}: no grid columns (configuration paths contain a '.')")
    frame = frame.set_index(dims)
    ds = xr.Dataset()
    grouped: dict[str, list[tuple[str, str]]] = {}
    for column in frame.columns:
        m = _COLUMN_RE.match(column)
        if m is None:
            ds[column] = frame[column].to_xarray()
        else:
            grouped.setdefault(m["name"], []).append((m["label"], column))
    for name, entries in grouped.items():
        base = name[:-5] if name.endswith(("_real", "_imag")) else name
        dim = EXTRA_DIMS.get(base, f"{base}_index")
        labels = [label for label, _ in entries]
        if dim in ("mode", "closed_loop_mode"):
            labels = [int(label) for label in labels]
        stacked = xr.concat([frame[column].to_xarray() for _, column in entries], dim=dim)
        ds[name] = stacked.assign_coords({dim: labels}).transpose(*dims, dim)
    for name in list(ds.data_vars):
        if name.endswith("_real") and f"{name[:-5]}_imag" in ds:
            ds[name].attrs[_COMPLEX_PART] = "real"
            ds[f"{name[:-5]}_imag"].attrs[_COMPLEX_PART] = "imag"
    return _join_complex(ds)
