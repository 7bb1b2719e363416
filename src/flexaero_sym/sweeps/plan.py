"""The plan of a sweep: everything a worker needs to evaluate any chunk (small, picklable),
its chunk bounds, and its definition, whose SHA-256 identifies a resumable store.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..plain_data import json_ready

__all__ = ["MODEL_IDENTITY", "STORE_FORMAT", "SweepPlan", "manifest_hash", "same_sweep_as_legacy"]

#: Value of the ``flexaero_store`` attribute of a sweep store (bumped on layout changes).
STORE_FORMAT = "sweep/2"


#: How the definition's ``model`` identifies the kernels (absent in stores written before it).
MODEL_IDENTITY = "manifest without provenance"


def manifest_hash(directory) -> str:
    """SHA-256 of a model's kernel contract: its manifest without the ``provenance`` entry.

    The provenance says which generator run wrote the files (its inputs' hash changes with
    any edit of the generator); the rest (parameters, inputs, functions, operation counts)
    is what the kernels compute, so a regenerated but unchanged model keeps its stores.

    Parameters
    ----------
    directory : str or pathlib.Path
        The model's folder (holding ``manifest.json``).

    Returns
    -------
    str
        Hex digest.
    """
    manifest = json.loads((Path(directory) / "manifest.json").read_text(encoding="utf-8"))
    manifest.pop("provenance", None)
    return hashlib.sha256(json.dumps(manifest, sort_keys=True).encode()).hexdigest()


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
    controller: dict | None = None  # a fixed design (Controller.to_dict) for the closed loop
    inputs: tuple | None = None  # the wheels the controllability measures see (None: all)
    kind: str = "planar"  # [model] kind of the configuration (its model folder)

    @classmethod
    def build(cls, cfg, items, parts, *, model, backend, chunk_size, horizon, blas_threads, controller=None,
              inputs=None):
        shape = tuple(len(v) for _, v in items)
        return cls(config=json_ready(cfg.to_dict()), n_booms=int(cfg.n_booms),
                   gas_surface=str(cfg.gas_surface["model"]), backend=backend,
                   model_hash=manifest_hash(model.directory),
                   items=tuple((p, np.array(v, dtype=np.float64)) for p, v in items),
                   parts=tuple(parts), shape=shape, total=int(np.prod(shape, dtype=np.int64)),
                   chunk_size=int(chunk_size), horizon=None if horizon is None else float(horizon),
                   blas_threads=blas_threads, controller=controller,
                   inputs=None if inputs is None else tuple(inputs), kind=cfg.kind)

    @cached_property
    def key(self) -> str:
        """sha256 of :meth:`definition`: the store's identity and the workers' cache key.

        Computed on first use, not at build: printing a 10⁶-point grid as JSON costs as
        long as evaluating a tenth of the sweep, and an in-process sweep without a store
        never needs it (``run`` computes it before a plan is shipped to workers).
        """
        return hashlib.sha256(json.dumps(self.definition(), sort_keys=True).encode()).hexdigest()

    def definition(self) -> dict:
        """What determines the result: equal definitions give identical datasets."""
        definition = {
            "format": STORE_FORMAT,
            "n_booms": self.n_booms,
            "gas_surface": self.gas_surface,
            "backend": self.backend,
            "model": self.model_hash,
            "model_identity": MODEL_IDENTITY,
            "config": self.config,
            "grid": [[path, values.tolist()] for path, values in self.items],
            "measures": list(self.parts),
            "chunk_size": self.chunk_size,
            "horizon": self.horizon,
            "operating_point": "neutral",
        }
        if self.controller is not None:  # only then: earlier stores keep their hash
            definition["controller"] = self.controller
        if self.inputs is not None:
            definition["inputs"] = list(self.inputs)
        return definition

    @property
    def n_chunks(self) -> int:
        return -(-self.total // self.chunk_size)

    def bounds(self, chunk_id: int) -> tuple[int, int]:
        """Flat point range ``[start, stop)`` of a chunk.

        Parameters
        ----------
        chunk_id : int
            Chunk index.
        """
        start = int(chunk_id) * self.chunk_size
        return start, min(start + self.chunk_size, self.total)

    def size(self, chunk_id: int) -> int:
        """Number of points of a chunk.

        Parameters
        ----------
        chunk_id : int
            Chunk index.
        """
        start, stop = self.bounds(chunk_id)
        return stop - start


def same_sweep_as_legacy(stored: dict, mine: dict) -> bool:
    """Whether a store written before the model contract hash holds this sweep.

    Such a store identified the model by the hash of its whole manifest, provenance included,
    which no later generator run reproduces; every other entry of the definition must agree.

    Parameters
    ----------
    stored : dict
        The store's recorded definition.
    mine : dict
        :meth:`SweepPlan.definition` of the sweep being resumed.

    Returns
    -------
    bool

    Examples
    --------
    >>> same_sweep_as_legacy({"grid": [1], "model": "a"}, {"grid": [1], "model": "b", "model_identity": MODEL_IDENTITY})
    True
    """
    if "model_identity" in stored:
        return False
    ignored = {"model", "model_identity"}
    return {k: v for k, v in stored.items() if k not in ignored} == {k: v for k, v in mine.items() if k not in ignored}

