"""Emit the batched eigen-solver: one C99 unit per matrix size n (needs Jinja2 only, no SymPy).

``generated/eigensolvers/`` holds ``eigen_n{n}.c``, ``eigen_n{n}.h`` and ``eigen_n{n}.json``
(the manifest: symbol, flag bits, thresholds, provenance) for every state size of the
shipped and reported models (:data:`SHIPPED_SIZES`); the runtime
(``flexaero_sym.model.eigen``) generates any other size into the user cache on first use.
The algorithm and its accuracy study: docs/theory/eigensolver.md.

``python -m derive.eigen --size 12 --out DIR`` writes one size; ``--update`` rewrites
``generated/eigensolvers/``; ``derive.check`` compares it byte for byte.
"""

from __future__ import annotations

import argparse
import difflib
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

import jinja2

from . import GENERATOR_VERSION

FOLDER = "eigensolvers"
TEMPLATES = Path(__file__).resolve().parent / "backends" / "c"
TEMPLATE_FILES = ("eigen.c.jinja", "eigen.h.jinja", "eigen_macros.jinja")
GENERATED = Path(__file__).resolve().parents[1] / "generated" / FOLDER
# The state sizes 2 n_q of the planar models N = 1..4 (shipped) and 8 (reported), and of the
# spatial models N = 1, 2, 4, 6 (n_q = 3 + 2N).
SHIPPED_SIZES = (4, 6, 8, 10, 14, 18, 22, 30)
# Why a point goes to the LAPACK fallback: the bits of the solver's flags.
FLAGS = (("NOT_FINITE", 1), ("NO_CONVERGENCE", 2), ("CONDITIONING", 4), ("ORDER", 8), ("TRACE", 16))
# Thresholds of the checks, relative to the Frobenius norm of the balanced matrix (the scale
# of a backward-stable eigenvalue's error); their reasons: docs/theory/eigensolver.md.
PARAMETERS = {
    "max_iterations": 60,      # QR sweeps on one eigenvalue before giving up (exceptional shift every 10)
    "balance_passes": 20,      # passes of the balancing loop (it settles in 2-4)
    "balance_exponent": 100,   # balancing keeps row and column norms within 2^+-100
    "cluster": "1e-3",         # eigenvalues this close count as one cluster in the conditioning estimate
    "conditioning": "1e-11",   # a cluster estimate of the error beyond this: ill-conditioned
    "order_tie": "1e-10",      # real parts closer than this: the sorted order is round-off
    "radius_ratio": "1e-3",    # spectral radius below this: eigenvalues small beside the error
    "trace_tolerance": 100,    # |sum(lambda) - trace| beyond this many n eps ||A||: a failed run
}


def base_name(n: int) -> str:
    """File stem of size ``n``'s unit (``eigen_n6``)."""
    return f"eigen_n{n}"


def c_prefix(n: int) -> str:
    """C symbol prefix of size ``n`` (``flexaero_eig_n6``; the function is ``<prefix>_eigvals``)."""
    return f"flexaero_eig_n{n}"


def _check_size(n) -> int:
    if isinstance(n, bool) or not isinstance(n, int) or n < 3:
        raise ValueError(f"the matrix size n must be an integer >= 3, got {n!r}")
    return n


def input_hash(n: int) -> str:
    """sha256 over the templates, the size and the thresholds: what the emitted bytes depend on."""
    digest = hashlib.sha256(f"n={n};{json.dumps(PARAMETERS, sort_keys=True)}\n".encode())
    for name in TEMPLATE_FILES:
        digest.update((TEMPLATES / name).read_bytes())
    return digest.hexdigest()


def render(n: int) -> dict[str, str]:
    """The files of size ``n``: ``{file name: text}`` (source, header, manifest)."""
    n = _check_size(n)
    stem = base_name(n)
    info = {"n": n, "prefix": c_prefix(n), "header": f"{stem}.h", "generator_version": GENERATOR_VERSION,
            "flags": FLAGS}
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True, undefined=jinja2.StrictUndefined)
    files = {name: env.get_template(template).render(info=info, n=n, **PARAMETERS)
             for name, template in ((f"{stem}.c", "eigen.c.jinja"), (f"{stem}.h", "eigen.h.jinja"))}
    manifest = {
        "kind": "eigensolver", "n": n, "c_source": f"{stem}.c", "c_symbol": f"{c_prefix(n)}_eigvals",
        "c_symbol_abscissa": f"{c_prefix(n)}_abscissa", "c_symbol_lanes": f"{c_prefix(n)}_eigvals_lanes",
        "c_symbol_width": f"{c_prefix(n)}_lanes",
        "flags": dict(FLAGS), "parameters": PARAMETERS,
        "provenance": {"generator_version": GENERATOR_VERSION, "input_hash": input_hash(n)},
    }
    files[f"{stem}.json"] = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    return files


def generate(n: int, out_dir: str | Path) -> Path:
    """Write size ``n``'s files into ``out_dir``; the manifest's path (written last: a reader
    that finds the manifest finds the sources)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = render(n)
    manifest = f"{base_name(n)}.json"
    for name in sorted(files, key=lambda f: f == manifest):
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=out)  # atomic: concurrent writers never clash
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(files[name])
        os.replace(tmp, out / name)
    return out / manifest


def differences(root: Path = GENERATED) -> list[str]:
    """Unified diffs between ``root`` and a fresh rendering of :data:`SHIPPED_SIZES`, and the
    files there that the generator does not produce."""
    expected = {}
    for n in SHIPPED_SIZES:
        expected.update(render(n))
    on_disk = {p.name for p in root.iterdir() if p.is_file() and p.name != "__init__.py"} if root.is_dir() else set()
    problems = [f"{root / extra}: not produced by the generator" for extra in sorted(on_disk - set(expected))]
    for name, text in sorted(expected.items()):
        path = root / name
        old = path.read_text(encoding="utf-8") if path.is_file() else ""
        if old != text:
            diff = difflib.unified_diff(old.splitlines(), text.splitlines(), str(path), "regenerated", lineterm="", n=1)
            problems.append("\n".join(list(diff)[:12]))
    return problems


def update(root: Path = GENERATED) -> None:
    """Rewrite ``root`` with :data:`SHIPPED_SIZES`."""
    for n in SHIPPED_SIZES:
        generate(n, root)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, action="append", help="matrix size n (repeatable)")
    parser.add_argument("--out", default=None, help="output folder (default: generated/eigensolvers)")
    parser.add_argument("--update", action="store_true", help=f"rewrite generated/{FOLDER} (every shipped size)")
    args = parser.parse_args(argv)
    out = Path(args.out) if args.out else GENERATED
    if args.update:
        update(out)
    for n in args.size or ():
        generate(n, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
