"""Common-subexpression elimination, printing and rendering of one boom count.

``generate(n_booms, out_dir)`` derives the model, lowers each emitted function to a list of
assignments (named intermediates + CSE temporaries, in dependency order), prints it with
each backend's printer and renders the backend templates, the manifest and the LaTeX.
Output is deterministic: the same inputs give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import jinja2
import sympy as sp

from . import GENERATOR_VERSION, latex, linearize, model as model_module
from .backends.c.printer import ModelCPrinter
from .backends.python.printer import ModelNumPyPrinter

DERIVE_DIR = Path(__file__).resolve().parent
BACKENDS_DIR = DERIVE_DIR / "backends"


@dataclass(frozen=True)
class FunctionSpec:
    name: str
    summary: str
    args: tuple[str, ...]


FUNCTIONS = (
    FunctionSpec("mass_matrix", "Mass matrix M(theta) of the attitude equations M theta_ddot = f.", ("q", "p")),
    FunctionSpec("forcing", "Forcing f(theta, theta_dot, u): aero, springs, dampers, wheel, velocity-quadratic terms.",
                 ("q", "qd", "u", "p")),
    FunctionSpec("jacobian_q", "d(f - M theta_ddot)/d(theta) with theta_ddot held at the given value.",
                 ("q", "qd", "qdd", "u", "p")),
    FunctionSpec("jacobian_qd", "df/d(theta_dot).", ("q", "qd", "p")),
    FunctionSpec("jacobian_u", "df/du (u = wheel torque on the hub).", ("q", "p")),
    FunctionSpec("boom_flow_angle", "Signed flow angle alpha of each boom, rad.", ("q", "qd", "p")),
    FunctionSpec("boom_coefficients", "Drag and lift coefficients [C_D, C_L] of each boom.", ("q", "qd", "p")),
    FunctionSpec("boom_force", "Aerodynamic force [F_x, F_z] on each boom, inertial axes, N.", ("q", "qd", "p")),
    FunctionSpec("hub_force", "Aerodynamic force [F_x, F_z] on the hub, inertial axes, N.", ("q", "p")),
    FunctionSpec("body_positions", "Centres of mass of hub (row 0) and booms relative to the hub centre, m.",
                 ("q", "p")),
)

ARGUMENT_TEXT = {
    "q": "sequence of N_Q angles (theta_b, theta_1..theta_N), rad",
    "qd": "sequence of N_Q angular rates, rad/s",
    "qdd": "sequence of N_Q angular accelerations, rad/s^2",
    "u": "wheel torque on the hub, N m",
    "p": "sequence of N_PARAMS parameters in PARAMETERS order",
}


def input_hash(n_booms: int, gas_surface: str) -> str:
    """sha256 over every derive/ source and template, the boom count and the gas model."""
    digest = hashlib.sha256(f"n_booms={n_booms};gas_surface={gas_surface}\n".encode())
    for path in sorted(DERIVE_DIR.rglob("*")):
        if path.is_file() and path.suffix in {".py", ".jinja"} and "__pycache__" not in path.parts:
            digest.update(path.relative_to(DERIVE_DIR).as_posix().encode() + b"\0")
            digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def _outputs(model, jac, name):
    """The nested output list of one emitted function."""
    return {
        "mass_matrix": model.mass_matrix,
        "forcing": model.forcing,
        "jacobian_q": jac["jacobian_q"],
        "jacobian_qd": jac["jacobian_qd"],
        "jacobian_u": jac["jacobian_u"],
        "boom_flow_angle": model.boom_flow_angle,
        "boom_coefficients": model.boom_coefficients,
        "boom_force": model.boom_force,
        "hub_force": model.hub_force,
        "body_positions": model.body_positions,
    }[name]


def _flatten(nested):
    """Flatten a nested list, returning (entries, shape)."""
    if not isinstance(nested, (list, tuple)):
        return [sp.sympify(nested)], ()
    parts = [_flatten(x) for x in nested]
    shape = (len(nested),) + parts[0][1]
    return [e for p, _ in parts for e in p], shape


def _postorder(roots, rhs_of):
    """Dependency-first order of the assignments reachable from ``roots`` (iterative DFS)."""
    order, done = [], set()
    for root in roots:
        if root in done:
            continue
        stack = [(root, False)]
        while stack:
            s, expanded = stack.pop()
            if expanded:
                order.append(s)
                continue
            if s in done:
                continue
            done.add(s)
            stack.append((s, True))
            deps = sorted(rhs_of[s].free_symbols & rhs_of.keys(), key=lambda t: t.name, reverse=True)
            stack.extend((t, False) for t in deps if t not in done)
    return order


def lower(model, outputs):
    """Assignments (symbol, expr) in dependency order and the reduced outputs."""
    g = model.graph
    named = g.closure(outputs)
    exprs = [g.definitions[s] for s in named] + list(outputs)
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("x"), order="canonical")
    rhs_of = dict(replacements)
    rhs_of.update(zip(named, reduced[: len(named)]))
    out = reduced[len(named):]
    roots = named + sorted({s for e in out for s in e.free_symbols if s in rhs_of}, key=lambda t: t.name)
    order = _postorder(roots, rhs_of)
    return [(s, rhs_of[s]) for s in order], out


def _lowered_functions(model):
    jac = linearize.jacobians(model)
    arg_symbols = {"q": model.q, "qd": model.qd, "qdd": model.qdd, "u": (model.u,), "p": model.parameters}
    lowered = []
    for spec in FUNCTIONS:
        entries, shape = _flatten(_outputs(model, jac, spec.name))
        assignments, out = lower(model, entries)
        ops = sum(sp.count_ops(rhs) for _, rhs in assignments) + sum(sp.count_ops(e) for e in out)
        used = set().union(*(rhs.free_symbols for _, rhs in assignments), *(e.free_symbols for e in out))
        loads = [(a, i, s.name) for a in spec.args for i, s in enumerate(arg_symbols[a]) if s in used]
        lowered.append({
            "spec": spec, "shape": shape, "assignments": assignments, "outputs": out,
            "op_count": int(ops), "loads": loads, "arg_symbols": arg_symbols,
        })
    return lowered


def _render_functions(lowered, printer, n_q, n_params):
    strides = {"q": n_q, "qd": n_q, "qdd": n_q, "u": 1, "p": n_params}
    rendered = []
    for fn in lowered:
        spec, shape = fn["spec"], fn["shape"]
        size = 1
        for d in shape:
            size *= d
        indices = [tuple(int(i) for i in idx) for idx in _ndindex(shape)]
        rendered.append({
            "name": spec.name,
            "summary": spec.summary,
            "args": [{
                "name": a,
                "describe": ARGUMENT_TEXT[a],
                "size": None if a == "u" else len(fn["arg_symbols"][a]),
                "names": [s.name for s in fn["arg_symbols"][a]],
            } for a in spec.args],
            "shape": shape,
            "size": size,
            "strides": strides,
            "loads": fn["loads"],
            "assignments": [(s.name, printer.doprint(rhs)) for s, rhs in fn["assignments"]],
            "outputs": [(idx, printer.doprint(e)) for idx, e in zip(indices, fn["outputs"]) if e != 0],
            "flat_outputs": [(k, printer.doprint(e)) for k, e in enumerate(fn["outputs"])],
            "op_count": fn["op_count"],
        })
    return rendered


def _ndindex(shape):
    if not shape:
        return [()]
    return [(i,) + rest for i in range(shape[0]) for rest in _ndindex(shape[1:])]


def _environment(backend: str) -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader([str(BACKENDS_DIR / backend), str(BACKENDS_DIR)]),
        trim_blocks=True, lstrip_blocks=True, keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )


def render(n_booms: int, gas_surface: str = "paper") -> tuple[dict[str, str], dict]:
    """All files of ``generated/booms_N`` as ``{file name: text}``, plus timing figures."""
    t0 = time.perf_counter()
    model = model_module.build(n_booms, gas_surface)
    lowered = _lowered_functions(model)
    t_derive = time.perf_counter() - t0
    n_q, n_params = n_booms + 1, len(model.parameters)
    prefix = f"flexaero_b{n_booms}"
    info = {
        "n_booms": n_booms, "n_q": n_q, "n_params": n_params, "gas_surface": gas_surface,
        "generator_version": GENERATOR_VERSION, "sympy_version": sp.__version__,
        "input_hash": input_hash(n_booms, gas_surface), "prefix": prefix,
        "parameters": [row["symbol"] for row in model.parameter_table],
        "state_names": list(model.state_names),
        "functions": [{"name": fn["spec"].name, "op_count": fn["op_count"]} for fn in lowered],
        "total_ops": sum(fn["op_count"] for fn in lowered),
    }
    files = {}
    for backend, printer, templates in (
        ("python", ModelNumPyPrinter(), {"__init__.py": "module.py.jinja"}),
        ("c", ModelCPrinter(), {f"{prefix}.c": "source.c.jinja", f"{prefix}.h": "header.h.jinja"}),
    ):
        env = _environment(backend)
        functions = _render_functions(lowered, printer, n_q, n_params)
        for filename, template in templates.items():
            files[filename] = env.get_template(template).render(info=info, functions=functions)
    manifest = {
        "n_booms": n_booms,
        "n_q": n_q,
        "n_states": 2 * n_q,
        "gas_surface": gas_surface,
        "state_names": list(model.state_names),
        "input_name": "u",
        "parameters": list(model.parameter_table),
        "functions": [{
            "name": fn["spec"].name, "args": list(fn["spec"].args), "shape": list(fn["shape"]),
            "op_count": fn["op_count"], "c_symbol": f"{prefix}_{fn['spec'].name}",
        } for fn in lowered],
        "c_source": f"{prefix}.c",
        "provenance": {
            "generator_version": GENERATOR_VERSION, "sympy_version": sp.__version__,
            "input_hash": info["input_hash"], "total_ops": info["total_ops"],
        },
    }
    files["manifest.json"] = json.dumps(manifest, indent=2) + "\n"
    files["equations.tex"] = latex.document(model, info)
    timing = {"derive_and_lower_s": t_derive, "total_s": time.perf_counter() - t0}
    return files, timing


def write_atomically(directory: Path, files: dict[str, str]) -> None:
    """Replace ``directory`` by exactly ``files``; a failure leaves the old one intact."""
    directory = Path(directory)
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
    try:
        for name, text in files.items():
            (staging / name).write_text(text, encoding="utf-8")
        if directory.exists():
            old = directory.with_name(f".{directory.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(directory, old)
            os.replace(staging, directory)
            shutil.rmtree(old)
        else:
            os.replace(staging, directory)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


PACKAGE_INIT = '''"""Generated models, one package per boom count (never edited by hand: see derive/)."""
'''


def generate(n_booms: int, out_dir, gas_surface: str = "paper") -> dict:
    """Derive and write ``out_dir/booms_N``; returns timing and op-count figures."""
    files, timing = render(n_booms, gas_surface)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    init = out_dir / "__init__.py"
    if not init.exists():
        init.write_text(PACKAGE_INIT, encoding="utf-8")
    write_atomically(out_dir / f"booms_{n_booms}", files)
    manifest = json.loads(files["manifest.json"])
    return {"n_booms": n_booms, **timing, "total_ops": manifest["provenance"]["total_ops"],
            "op_counts": {f["name"]: f["op_count"] for f in manifest["functions"]},
            "path": str(out_dir / f"booms_{n_booms}")}
