"""Command line: argument parsing only; every command calls the library."""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import config as config_module
from .linear import EdgeOnError
from .models import BackendUnavailableError, ModelNotFoundError, find_model_dir, load_model

TEX_ENGINES = ("latexmk", "pdflatex", "lualatex", "xelatex", "tectonic")


class CommandError(Exception):
    """A user-facing failure: printed without a traceback, exit status 2."""


def _linear_report(lin) -> dict:
    """The ``linearize --json`` object (exact key set documented in the README)."""
    eig = lin.eigenvalues()
    deflection = lin.static_deflection(degrees=True)
    return {
        "n_booms": lin.n_states // 2 - 1,
        "state_names": list(lin.state_names),
        "A": lin.A.tolist(),
        "B": lin.B.tolist(),
        "F0": lin.F0.tolist(),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
        "max_real_eigenvalue": float(eig.real.max()),
        "static_deflection_deg": None if np.isnan(deflection).any() else deflection.tolist(),
    }


def cmd_generate(args) -> int:
    from .generation import generate

    for n in args.booms:
        report = generate(n, args.out)
        print(f"booms_{n}: derived and emitted in {report['total_s']:.2f} s, "
              f"{report['total_ops']} operations -> {report['path']}")
    return 0


def cmd_linearize(args) -> int:
    cfg = config_module.load_config(args.config)
    if cfg.batch_shape:
        raise CommandError("linearize takes one configuration (no array values); use `flexaero sweep`")
    lin = load_model(cfg.n_booms, backend=args.backend).linearize(cfg, point=args.point)
    report = _linear_report(lin)
    if args.json:
        print(json.dumps(report))
        return 0
    np.set_printoptions(linewidth=140, precision=6)
    print(f"{cfg.n_booms}-boom configuration {cfg.source or ''}, operating point {args.point}")
    print("state:", ", ".join(lin.state_names))
    print("A =\n", lin.A, "\nB =", lin.B[:, 0], "\nF0 =", lin.F0)
    print("eigenvalues (sorted by real part):")
    for re, im in report["eigenvalues"]:
        print(f"  {re: .10e} {im:+.10e}j")
    verdict = "stable" if report["max_real_eigenvalue"] < 0 else "NOT stable"
    print(f"max Re(lambda) = {report['max_real_eigenvalue']:.6e} ({verdict})")
    deflection = report["static_deflection_deg"]
    print("static deflection (deg):", "A is singular (free hub)" if deflection is None
          else ", ".join(f"{name}={v:.6f}" for name, v in zip(lin.state_names, deflection)))
    return 0


def cmd_latex(args) -> int:
    source = find_model_dir(args.booms) / "equations.tex"
    if not args.pdf:
        sys.stdout.write(source.read_text())
        return 0
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"booms_{args.booms}_equations"
    engine = next((e for e in TEX_ENGINES if shutil.which(e)), None)
    if engine is None:
        target = out_dir / f"{stem}.tex"
        shutil.copyfile(source, target)
        print(f"no TeX engine found (looked for {', '.join(TEX_ENGINES)}): saved the LaTeX source "
              f"to {target} instead of a PDF; compile it with any LaTeX (needs amsmath and breqn)")
        return 0
    with tempfile.TemporaryDirectory() as work:
        tex = Path(work) / f"{stem}.tex"
        shutil.copyfile(source, tex)
        command = {"latexmk": ["latexmk", "-pdf", "-interaction=nonstopmode", tex.name],
                   "tectonic": ["tectonic", tex.name]}.get(engine, [engine, "-interaction=nonstopmode", tex.name])
        result = subprocess.run(command, cwd=work, capture_output=True, text=True)
        pdf = tex.with_suffix(".pdf")
        if result.returncode != 0 or not pdf.exists():
            target = out_dir / f"{stem}.tex"
            shutil.copyfile(source, target)
            tail = "\n".join(result.stdout.splitlines()[-15:])
            raise CommandError(f"{engine} failed; the LaTeX source is saved at {target}\n{tail}")
        shutil.copyfile(pdf, out_dir / pdf.name)
    print(f"compiled with {engine}: {out_dir / (stem + '.pdf')}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="flexaero", description="Flexible spacecraft in a shallow aeroassist: derive, linearize, analyse.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("generate", help="derive and emit the model for N booms")
    p.add_argument("--booms", type=int, nargs="+", required=True, metavar="N")
    p.add_argument("--out", default=None, help="folder receiving booms_N/ (default: the user cache)")
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("linearize", help="linear model A, B, F0 of a configuration")
    p.add_argument("config", help="TOML file or the name of a shipped configuration (paper_2boom, paper_4boom)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--backend", choices=("numpy", "c"), default="numpy")
    p.add_argument("--point", choices=("neutral", "trim"), default="neutral")
    p.set_defaults(func=cmd_linearize)

    p = sub.add_parser("latex", help="the derived equations as LaTeX (or a PDF with --pdf)")
    p.add_argument("booms", type=int, metavar="N")
    p.add_argument("--pdf", action="store_true", help="compile to PDF when a TeX engine is installed")
    p.add_argument("--out", default=".", help="folder for the PDF or .tex (default: current folder)")
    p.set_defaults(func=cmd_latex)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (config_module.ConfigError, ModelNotFoundError, EdgeOnError, BackendUnavailableError,
            CommandError, NotImplementedError, RuntimeError, ValueError) as exc:
        print(f"flexaero {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
