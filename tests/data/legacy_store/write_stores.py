"""Write the sweep stores of ``tests/test_legacy_store.py`` (run once, with the package as it
was before the subpackage layout; the stores are committed so that the current code is tested
against files written by the earlier one).

    python tests/data/legacy_store/write_stores.py tests/data/legacy_store

Writes ``partial.zarr`` (one of three chunks recorded: the sweep was stopped by its callback),
``complete.zarr`` (the same sweep finished), ``complete.nc`` (its NetCDF file) and
``sweep.json`` (the sweep's arguments, so the test repeats exactly this sweep).
"""

import json
import sys
from pathlib import Path

import flexaero_sym as fx

GRID = {"atmosphere.density": [5.0e-9, 6.7e-9], "boom_defaults.length": [8.0, 10.0, 12.0]}
ARGS = {"chunk_size": 2, "backend": "numpy", "measures": ["stability", "deflection", "controllability"],
        "workers": 1, "progress": False}


class Stop(Exception):
    pass


def stop_after_first(chunk_id, n_done, n_chunks):
    raise Stop


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    try:
        fx.sweep("paper_2boom", GRID, out=out / "partial.zarr", callback=stop_after_first, **ARGS)
    except Stop:
        pass
    ds = fx.sweep("paper_2boom", GRID, out=out / "complete.zarr", **ARGS)
    fx.save_dataset(ds, out / "complete.nc")
    (out / "sweep.json").write_text(json.dumps({"config": "paper_2boom", "grid": GRID, "args": ARGS,
                                                "version": fx.__version__}, indent=1) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
