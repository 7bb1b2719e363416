"""Reference pages written from the code at build time, so they cannot drift from it.

When Sphinx loads it, this extension writes into ``docs/_generated/``:

- ``api.rst`` and one page per public module: autosummary over ``flexaero_sym.__all__`` and
  over each public module's own public names (new names appear without editing the docs);
- ``config.md``: every configuration key with its unit, rule and default, from the schema
  of :mod:`flexaero_sym.config.schema`, the parameter table of ``derive/model.py`` (units) and the
  default configuration (defaults);
- ``cli.md``: every sub-command, argument, choice and default, from
  :func:`flexaero_sym.cli.build_parser`;
- ``equations_2.md``: the derived equations for N = 2 as MathJax, from ``derive/latex.py``;
- ``gas_surface_formulas.md``: the plate coefficients, printed from ``derive/aero.py``.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import pkgutil
import tomllib
from pathlib import Path

import flexaero_sym
from flexaero_sym import cli
from flexaero_sym.config import configuration, schema
from flexaero_sym.gas_surface import GAS_SURFACE_MODELS

OUT = Path(__file__).resolve().parents[1] / "_generated"


# --------------------------------------------------------------------------- API


def public_modules() -> list[str]:
    """The runtime's modules and subpackages (``sweeps.sweep``) whose names have no leading
    underscore; the mapped generator and the emitted models are not the runtime's API."""
    return sorted(m.name.removeprefix("flexaero_sym.")
                 for m in pkgutil.walk_packages(flexaero_sym.__path__, "flexaero_sym.")
                  if not any(part.startswith("_") for part in m.name.split("."))
                  and m.name.split(".")[1] not in ("derive", "generated"))


def module_members(module) -> list[str]:
    """Public names defined in ``module`` itself (its ``__all__`` when it has one)."""
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n, obj in vars(module).items()
                 if not n.startswith("_") and (inspect.isfunction(obj) or inspect.isclass(obj))]
    return sorted(n for n in names if getattr(getattr(module, n), "__module__", None) == module.__name__)


def _api_pages() -> dict[str, str]:
    # Modules re-exported in the namespace have their own page below.
    top = "\n".join(f"   {name}" for name in sorted(flexaero_sym.__all__)
                     if not inspect.ismodule(getattr(flexaero_sym, name)))
    modules = "\n".join(f"   api/{name}" for name in public_modules())
    pages = {"api.rst": f"""API reference
=============

.. currentmodule:: flexaero_sym

The package namespace (``import flexaero_sym as fx``): every name of
``flexaero_sym.__all__`` (the modules among them are listed under *Modules*).

.. autosummary::
   :toctree: api/generated

{top}

Modules
-------

Every public module, with the public names it defines.

.. toctree::
   :maxdepth: 1

{modules}
"""}
    for name in public_modules():
        module = importlib.import_module(f"flexaero_sym.{name}")
        members = "\n".join(f"   {m}" for m in module_members(module))
        title = f"``flexaero_sym.{name}``"
        # Not indexed: fx.simulate, fx.sweep and fx.trim are functions named like their module.
        body = (f"{title}\n{'=' * len(title)}\n\n.. automodule:: flexaero_sym.{name}\n"
                "   :no-members:\n   :no-index:\n\n")
        if members:
            body += (f".. currentmodule:: flexaero_sym.{name}\n\n.. autosummary::\n"
                     f"   :toctree: generated\n\n{members}\n")
        pages[f"api/{name}.rst"] = body
    return pages


# --------------------------------------------------------------------------- configuration


def _units() -> dict[str, tuple[str, str]]:
    """``table.key`` -> (unit as configured, description), from the generator's parameter tables
    (the planar one first: a key both models share keeps its planar description)."""
    from derive.model import parameter_table
    from derive.spatial import parameter_table as spatial_table

    units = {}
    rows = [row for gas in GAS_SURFACE_MODELS for row in parameter_table(1, gas)]
    for row in rows + [r for gas in GAS_SURFACE_MODELS for r in spatial_table(1, gas)]:
        path = row["path"].replace("booms[0].", "booms.").split("[")[0]
        if path in units:
            continue
        description = row["description"].replace(" (boom 1)", "")
        for axis in ("body x", "body z", "hub body x", "hub body z"):
            description = description.removesuffix(", " + axis)
        units[path] = (row["config_unit"], description)
    return units


def _rule(field) -> str:
    text = schema.RULES[field.rule][0] if field.rule else "finite"
    if field.kind != "vector":
        return text
    count = {2: "two", 3: "three"}[field.size]
    return f"{count} numbers {schema.vector_layout(field)}, each {text}"


def _config_page() -> str:
    units = _units()
    default_file = configuration.shipped_configs()[configuration.DEFAULT_CONFIG_NAME]
    default = tomllib.loads(default_file.read_text(encoding="utf-8"))
    lines = [
        "# Configuration reference", "",
        "Generated from the schema in `flexaero_sym/config/schema.py` (keys and rules), the parameter",
        "table of `derive/model.py` (units) and the default configuration",
        f"`{configuration.DEFAULT_CONFIG_NAME}` (the *default* column: the value a key takes there).",
        "SI units, angles in degrees. A key that is not listed is an error, and every error",
        "names its key and boom.", "",
        f"Top-level tables: {', '.join(f'`[{t}]`' for t in schema.TOP_LEVEL_TABLES)}. "
        "`[gas_surface]` is optional (absent = model `paper`), and so are the hardware tables",
        "`[actuator]` and `[sensors]` (scalars only, never batched); `[boom_defaults]` is optional and",
        "gives any boom key except `neutral_angle` to every `[[booms]]` table that omits it.", "",
    ]

    def table(title, prefix, fields, defaults, unit_prefix=None):
        lines.extend([f"## `{title}`", "", "| key | unit | rule | default | meaning |", "|---|---|---|---|---|"])
        for f in fields:
            unit, meaning = units.get(f"{unit_prefix or prefix}.{f.name}", ("1", ""))
            value = defaults.get(f.name, "—") if defaults is not None else "—"
            lines.append(f"| `{f.name}` | {unit} | {_rule(f)} | `{value}` | {meaning} |")
        lines.append("")

    table("[atmosphere]", "atmosphere", schema.ATMOSPHERE_FIELDS, default["atmosphere"])
    table("[body]", "body", schema.BODY_FIELDS, default["body"])
    table("[boom_defaults] and [[booms]]", "booms", schema.BOOM_FIELDS,
          {**default["boom_defaults"], "neutral_angle": "per boom"})
    lines.append("`neutral_angle` is required in every `[[booms]]` table; the others come from the "
                 "boom's own table or `[boom_defaults]`.\n")
    # The 3-D model (docs/theory/spatial.md): [model] kind and the keys it adds or changes.
    spatial = configuration.load_config("six_boom_example")
    lines.extend(["## `[model]` (optional) and the spatial model's keys", "",
                  "`kind` is one of " + ", ".join(f"`{k}`" for k in schema.MODEL_KINDS)
                  + " (default `planar`: [the planar model](../theory/model.md), every key above). With `kind = \"spatial\"` "
                  "([the 3-D model](../theory/spatial.md)) `aero_center` and `hinge` are `[x, y, z]` in hub body axes (the planar "
                  "`[x, z]` becomes `[x, 0, z]`) and these keys exist, each optional (the *default* "
                  "column: its value when absent):", "",
                  "| key | unit | rule | default | meaning |", "|---|---|---|---|---|"])
    derived = {"inertia_xx": "inertia / 2", "inertia_zz": "inertia / 2",
               "out_of_plane_stiffness": "stiffness", "out_of_plane_damping": "damping"}
    for prefix, fields in (("body", schema.SPATIAL_BODY_EXTRA), ("booms", schema.SPATIAL_BOOM_EXTRA)):
        for f in fields:
            # derive/spatial.py names the elevation neutral_elevation (β_o)
            unit, meaning = units.get(f"{prefix}.{f.name}") or units.get(f"{prefix}.neutral_{f.name}", ("1", ""))
            if f.name in ("elevation", "plate_roll"):
                unit = "deg"
            shown, rule = derived.get(f.name, "0"), _rule(f)
            if f.name == "shape":  # a string, packed as its index in BOOM_SHAPES
                unit, shown = "—", schema.BOOM_SHAPES[0]
                rule = "one of " + ", ".join(f"`{s}`" for s in schema.BOOM_SHAPES) + " (cylinder: paper model only)"
            elif f.name == "diameter":
                rule += " (> 0 for a cylinder)"
            lines.append(f"| `{prefix}.{f.name}` | {unit} | {rule} | `{shown}` | {meaning} |")
    lines.extend(["", "The hub inertia tensor (`inertia_xx`, `inertia` = I_yy, `inertia_zz` and the products, "
                  "tensor entries: `inertia_xy` = −∫xy dm) must be positive definite with principal moments "
                  "obeying the triangle inequality. The shipped example is "
                  f"`six_boom_example` ({spatial.n_booms} booms).", ""])
    lines.extend(["## `[gas_surface]`", "", "`model` is one of "
                  + ", ".join(f"`{m}`" for m in GAS_SURFACE_MODELS)
                  + " (default `paper`); each model requires exactly its own inputs:", "",
                  "| model | key | rule | meaning |", "|---|---|---|---|"])
    for name, model in GAS_SURFACE_MODELS.items():
        if not model.inputs:
            lines.append(f"| `{name}` | (none) | | {model.description} |")
        for i in model.inputs:
            lines.append(f"| `{name}` | `{i.key}` | {schema.RULES[i.rule][0]} | {i.description} |")
    lines.append("")
    # Hardware tables (optional): defaults and units from the schema itself.
    hardware_rules = {"seed": "integer >= 0 (absent: unseeded)",
                      "initial_momentum": "finite, within ±max_momentum"}
    for name, fields in schema.HARDWARE_FIELDS.items():
        lines.extend([f"## `[{name}]` (optional)", "", "| key | unit | rule | default |", "|---|---|---|---|"])
        for f, default in fields:
            rule = hardware_rules.get(f.name, _rule(f))
            shown = "unlimited" if default == float("inf") else ("unseeded" if default is None else default)
            lines.append(f"| `{f.name}` | {f.unit} | {rule} | `{shown}` |")
        lines.append("")
    # A perigee pass (docs/theory/pass.md): [orbit], the altitude-dependent [atmosphere] models, [flight].
    kinds = {"bool": "true or false", "text": "a file path (relative to the TOML file)",
             "date": "ISO 8601 date/time"}

    def pass_rule(f):
        return kinds.get(f.kind) or _rule(f)

    lines.extend(["## `[orbit]` (optional: a perigee pass)", "",
                  "Altitudes in km, `window` in s from perigee. With `[orbit]`, `[atmosphere]` needs a `model` "
                  "other than `constant`; `cfg.at_time(t)` gives the flight condition.", "",
                  "| key | rule | default |", "|---|---|---|"])
    for f in schema.ORBIT_FIELDS:
        lines.append(f"| `{f.name}` | {pass_rule(f)} | `{schema.ORBIT_DEFAULTS.get(f.name, 'required')}` |")
    lines.extend(["", "`[atmosphere] model` (default `constant`, the keys above) and the keys each model requires "
                  "(altitudes and scale heights in km):", "", "| model | key | rule |", "|---|---|---|"])
    for name, fields in schema.ATMOSPHERE_MODELS.items():
        if name != "constant":
            lines.extend(f"| `{name}` | `{f.name}` | {pass_rule(f)} |" for f in fields)
    lines.extend(["", "`[atmosphere.perturbation]` (optional, a pass only): the density "
                  "`ρ = ρ̄(h) exp(δ − σ²/2)` with `δ` an Ornstein–Uhlenbeck process (the mission guide).", "",
                  "| key | unit | rule | default |", "|---|---|---|---|"])
    for f, default in schema.PERTURBATION_FIELDS:
        rule = ("one of " + ", ".join(f"`{m}`" for m in schema.PERTURBATION_MODELS) if f.name == "model"
                else "integer >= 0" if f.name == "seed" else _rule(f))
        lines.append(f"| `{f.name}` | {f.unit or '—'} | {rule} | `{'required' if default is None else default}` |")
    for name, fields in schema.MISSION_FIELDS.items():
        lines.extend(["", f"## `[{name}]` (optional)", "", "| key | unit | rule | default |", "|---|---|---|---|"])
        for f, default in fields:
            rule = "must be > 1" if f.name == "heat_capacity_ratio" else _rule(f)
            shown = "no limit" if default == float("inf") else default
            lines.append(f"| `{f.name}` | {f.unit} | {rule} | `{shown}` |")
    lines.extend(["", "## `[dispersions]` (optional, a pass)", "",
                  "`[dispersions.parameters]` maps a configuration path (quoted: `\"booms[0].stiffness\"`) to "
                  "a distribution, `[dispersions.initial_state]` a state name (`theta_b`, `theta_dot_1`, ...; deg "
                  "and deg/s from the trim) to one. Each distribution is a table with these keys:", "",
                  "| key | rule | default |", "|---|---|---|"])
    for f, default in schema.DISPERSION_FIELDS:
        rule = ("one of " + ", ".join(f"`{d}`" for d in schema.DISPERSION_DISTRIBUTIONS)
                if f.name == "distribution" else "true or false" if f.kind == "bool" else _rule(f))
        lines.append(f"| `{f.name}` | {rule} | `{'—' if default is None else default}` |")
    lines.extend(["", "`normal` and `lognormal` take `std` (lognormal: of the log, median = nominal), `uniform` "
                  "takes `half_width`; `relative = true` scales the spread by the nominal value. Draws outside "
                  "the valid range (and `min`/`max`) are clipped, with a warning."])
    lines.extend(["", "## `[flight]` (optional, without `[orbit]`)", "",
                  "The frozen flight condition of [flying the pass](../theory/pass.md) §3, all 0 by default (the inertial frame of [the model](../theory/model.md)); "
                  "units as in the parameter table.", "", "| key | unit | rule |", "|---|---|---|"])
    for f in schema.FLIGHT_FIELDS:
        lines.append(f"| `{f.name}` | {units.get(f'flight.{f.name}', ('1', ''))[0]} | {_rule(f)} |")
    lines.append("")
    documented = {"model", "atmosphere", "body", "boom_defaults", "booms", "gas_surface", "orbit", "flight",
                  "dispersions", *schema.HARDWARE_FIELDS, *schema.MISSION_FIELDS}
    if set(schema.TOP_LEVEL_TABLES) - documented:
        raise RuntimeError(f"configuration tables missing from the reference: "
                           f"{sorted(set(schema.TOP_LEVEL_TABLES) - documented)}")
    missing = [k for k in units if k.split(".")[0] not in schema.TOP_LEVEL_TABLES]
    if missing:
        raise RuntimeError(f"parameter paths outside the configuration schema: {missing}")
    return "\n".join(lines)


# --------------------------------------------------------------------------- command line


def _argument_row(action: argparse.Action) -> str:
    name = ", ".join(f"`{s}`" for s in action.option_strings) or f"`{action.metavar or action.dest}`"
    values = ""
    if action.choices:
        values = " \\| ".join(f"`{c}`" for c in action.choices)
    elif action.nargs != 0 and action.option_strings:
        values = f"`{action.metavar or action.dest.upper()}`"
    notes = []
    if action.required and action.option_strings:
        notes.append("required")
    if action.nargs in ("+", "*"):
        notes.append("one or more")
    if isinstance(action, argparse._AppendAction):
        notes.append("repeatable")
    if action.default not in (None, False, argparse.SUPPRESS) and action.option_strings:
        notes.append(f"default `{action.default}`")
    help_text = (action.help or "").replace("|", "\\|").replace("<", "&lt;")
    return f"| {name} | {values} | {', '.join(notes)} | {help_text} |"


def _cli_page() -> str:
    parser = cli.build_parser()
    lines = ["# Command-line reference", "",
             "Generated from `flexaero_sym.cli.build_parser()`. Every sub-command prints its own",
             "`--help`; errors in the input are one line on stderr and exit status 2.", "",
             "```text", parser.format_usage().strip(), "```", ""]
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in subparsers._choices_actions}
    for name, sub in subparsers.choices.items():
        lines.extend([f"## `flexaero {name}`", "", f"{helps.get(name, '')}.", "", "```text",
                      sub.format_usage().strip(), "```", "",
                      "| argument | values | notes | meaning |", "|---|---|---|---|"])
        lines.extend(_argument_row(a) for a in sub._actions if not isinstance(a, argparse._HelpAction))
        lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------- build hook


def _equations_page() -> str:
    from derive import latex

    return latex.markdown(2)


def _gas_surface_page() -> str:
    """The coefficient formulas of ``derive/aero.py``, printed from the functions themselves."""
    import sympy as sp
    from derive import aero

    a, sign, V, c, eps, xi, gamma = sp.symbols(r"alpha sigma V c varepsilon xi gamma", real=True)
    s = sp.Symbol("s", positive=True)
    flow = aero.PlateFlow(sp.sin(a), sp.cos(a), sign, V, c)
    drag, lift = aero.paper_coefficients(flow, {"rebound": eps, "specular_fraction": xi}, {})
    lines = ["# Gas-surface formulas", "",
             "Printed at build time from the coefficient functions of `derive/aero.py` (the same",
             "expressions the generator differentiates). $\\alpha$ is the signed flow angle of the",
             "plate, $\\sigma = \\operatorname{sgn}(\\sin\\alpha)$ (locally constant), $V$ the",
             "local speed, $c$ the mean molecular thermal speed; coefficients are per unit plate area",
             "and $\\tfrac12\\rho V^2$, drag along the wind and lift along its perpendicular.", "",
             "## `paper`: Schultz & Pines eqs 21–24", "",
             "Rebound coefficient $\\varepsilon$ and specular fraction $\\xi$ of each boom:", "",
             f"$$\nC_D = {sp.latex(drag)}\n$$", "", f"$$\nC_L = {sp.latex(lift)}\n$$", "",
             "## Exact two-sided plates", "",
             "Each face with inward incidence cosine $\\gamma$ ($\\gamma = \\pm\\sin\\alpha$ for the two",
             "faces) and speed ratio $s = 2V/(\\sqrt{\\pi}\\,c)$ gets a pressure $p$ and a shear",
             "$p_t$ (divided by $\\sqrt{1-\\gamma^2}$); the plate's coefficients are the two faces'",
             "sum resolved along and across the wind.", ""]
    for name, face, title in (("sentman", aero.sentman_face, "`sentman`: Sentman"),
                              ("schaaf_chambre", aero.schaaf_chambre_face, "`schaaf_chambre`: Schaaf & Chambre")):
        model = GAS_SURFACE_MODELS[name]
        gas = {i.key: sp.Symbol(i.symbol, positive=True) for i in model.inputs}
        pressure, shear = face(gamma, s, gas)
        inputs = ", ".join(f"`{i.key}` (${sp.latex(gas[i.key])}$)" for i in model.inputs)
        lines += [f"### {title}", "", f"Inputs: {inputs}.", "",
                  f"$$\np = {sp.latex(pressure)}\n$$", "", f"$$\np_t = {sp.latex(shear)}\n$$", ""]
    return "\n".join(lines)


def write_pages() -> list[str]:
    """Write every generated page (unchanged files are left alone, so rebuilds stay cheap),
    remove the pages of modules and names that no longer exist, and return the pages that
    carry autosummary tables (source-relative paths)."""
    api = _api_pages()
    pages = {**api, "config.md": _config_page(), "cli.md": _cli_page(),
             "equations_2.md": _equations_page(), "gas_surface_formulas.md": _gas_surface_page()}
    for name, text in pages.items():
        path = OUT / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
    for stale in (OUT / "api").glob("*.rst"):
        if f"api/{stale.name}" not in pages:
            stale.unlink()
    # Autosummary's stubs of a renamed or removed name would be orphans (a warning, so an
    # error under -W); autosummary writes the current ones again from the tables.
    expected = _stub_names(api)
    for stub in (OUT / "api" / "generated").glob("*.rst"):
        if stub.stem not in expected:
            stub.unlink()
    return [f"{OUT.name}/{name}" for name in api]


def _stub_names(api: dict[str, str]) -> set[str]:
    """Qualified names autosummary writes a stub for, from the tables of the API pages."""
    names = set()
    for text in api.values():
        module = "flexaero_sym"
        for line in text.splitlines():
            if line.startswith(".. currentmodule:: "):
                module = line.split()[-1]
            elif line.startswith("   ") and not line.strip().startswith((":", "api/")):
                names.add(f"{module}.{line.strip()}")
    return names


def setup(app):
    # Now, before Sphinx lists the source files. Autosummary is given the pages explicitly:
    # by default it scans the documents of the *previous* build's environment, which on an
    # incremental build does not yet know a page written here for a new module.
    autosummary_pages = write_pages()
    app.connect("config-inited", lambda app, config: setattr(config, "autosummary_generate", autosummary_pages))
    return {"parallel_read_safe": True, "parallel_write_safe": True}
