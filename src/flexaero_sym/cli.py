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

from .config import configuration as config_module
from ._version import __version__
from .errors import CommandError, ControllerError, FlexaeroError
from .flight.commands import add_commands as add_flight_commands
from .gas_surface import gas_surface_names
from .model.kernels import BACKENDS
from .model.models import find_model_dir, model_for

TEX_ENGINES = ("latexmk", "pdflatex", "lualatex", "xelatex", "tectonic")


# The command handlers are dispatched by the parser: the public surface is these two.
__all__ = ["build_parser", "main"]


def cmd_config(args) -> int:
    """``flexaero config NAME``: a shipped configuration as commented TOML, to start from."""
    from .config.schema import key_comment
    from .toml_text import dumps

    cfg = config_module.load_config(args.name)
    text = (f"# flexaero-sym configuration, from the shipped {args.name!r} (docs/theory/model.md §7).\n"
            "# Each key: its unit, then its meaning.  SI units, angles in degrees.\n"
            + dumps(cfg.to_dict(), comments=key_comment))
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    else:
        print(text, end="")
    return 0


def cmd_generate(args) -> int:
    from .model.generation import generate

    for n in args.booms:
        report = generate(n, args.out, gas_surface=args.gas_surface, sensitivities=args.sensitivities,
                          spatial=args.spatial)
        print(f"{Path(report['path']).name}: derived and emitted in {report['total_s']:.2f} s, "
              f"{report['total_ops']} operations -> {report['path']}")
    return 0


def _time_grid(text, flag="--schedule-times"):
    """``START:STOP:N`` (evenly spaced) or ``T1,T2,...``: times from perigee, s, of a pass option."""
    try:
        if ":" in text:
            start, stop, n = text.split(":")
            if int(n) < 1:
                raise ValueError
            return np.linspace(float(start), float(stop), int(n)).tolist()
        return [float(t) for t in text.split(",")]
    except ValueError:
        raise CommandError(f"{flag}: expected START:STOP:N or T1,T2,... (s from perigee), got {text!r}") from None


def _frozen_at(cfg, time, frozen):
    """``--time``: the condition of a pass at T (``frozen``: held constant, ω̇_o = 0)."""
    if cfg.orbit is None:
        if time is not None:
            raise CommandError("--time: needs a configuration with an [orbit] section (a pass)")
        return cfg
    if time is None:
        raise CommandError("this configuration flies a pass ([orbit]): give --time T (s from perigee)")
    if not np.isfinite(time):
        raise CommandError(f"--time must be a finite number, got {time!r}")
    return cfg.at_time(time, frozen=frozen)


def cmd_linearize(args) -> int:
    cfg = _frozen_at(config_module.load_config(args.config), args.time, frozen=args.point == "trim")
    if cfg.batch_shape:
        raise CommandError("linearize takes one configuration (no array values); use `flexaero sweep`")
    lin = model_for(cfg, args.backend).linearize(cfg, point=args.point)
    if args.inputs is not None:
        lin = lin.with_inputs(_input_list(args.inputs))
    report = lin.to_json(cfg.n_booms)
    if args.json:
        print(json.dumps(report))
        return 0
    np.set_printoptions(linewidth=140, precision=6)
    print(f"{cfg.n_booms}-boom configuration {cfg.source or ''}, operating point {args.point}")
    print("state:", ", ".join(lin.state_names))
    if lin.B.shape[1] == 1:
        print("A =\n", lin.A, "\nB =", lin.B[:, 0], "\nF0 =", lin.F0)
    else:
        print("A =\n", lin.A, f"\nB (columns {', '.join(lin.input_names)}) =\n", lin.B, "\nF0 =", lin.F0)
    print("eigenvalues (sorted by real part):")
    for re, im in report["eigenvalues"]:
        print(f"  {re: .10e} {im:+.10e}j")
    verdict = "stable" if report["max_real_eigenvalue"] < 0 else "NOT stable"
    neutral = ", without the neutral roll about the free stream (eigenvalue 0)" if lin.held else ""
    print(f"max Re(lambda) = {report['max_real_eigenvalue']:.6e} ({verdict}{neutral})")
    deflection = report["static_deflection_deg"]
    print("static deflection (deg):", "A is singular (free hub)" if deflection is None
          else ", ".join(f"{name}={v:.6f}" for name, v in zip(lin.state_names, deflection)))
    return 0


def _input_list(text: str) -> tuple[str, ...]:
    """``--inputs u_pitch,u_yaw``: the wheel names (checked against the model by the library)."""
    names = tuple(part.strip() for part in text.split(",") if part.strip())
    if not names:
        raise CommandError(f"--inputs: expected comma-separated wheel names such as u_pitch, got {text!r}")
    return names


def _parse_x0(text, state_names) -> np.ndarray:
    """``--x0`` (comma-separated, degrees and deg/s, state order) to a state in rad, rad/s."""
    n = len(state_names)
    expected = f"{n} comma-separated numbers ({', '.join(state_names)}; deg and deg/s)"
    if text is None:
        return np.zeros(n)
    parts = [part.strip() for part in text.split(",")]
    if len(parts) != n:
        raise CommandError(f"--x0: expected {expected}, got {len(parts)} value(s): {text!r}")
    values = []
    for part in parts:
        try:
            value = float(part)
        except ValueError:
            raise CommandError(f"--x0: {part!r} is not a number (expected {expected})") from None
        if not np.isfinite(value):
            raise CommandError(f"--x0: {part!r} is not finite (expected {expected})")
        values.append(value)
    return np.radians(values)


def cmd_simulate(args) -> int:
    from .simulation.planar import simulate

    cfg = config_module.load_config(args.config)
    if cfg.batch_shape:
        raise CommandError("simulate takes one configuration (no array values)")
    if cfg.orbit is None and args.t_end is None:
        raise CommandError("--t-end is required (without [orbit])")
    t_start = cfg.orbit["window"][0] if cfg.orbit is not None else 0.0
    t_end = cfg.orbit["window"][1] if args.t_end is None else args.t_end
    if not (np.isfinite(t_end) and t_end > t_start):
        raise CommandError(f"--t-end must be a finite number > {t_start:g}, got {t_end!r}")
    if args.samples < 2:
        raise CommandError(f"--samples must be >= 2, got {args.samples}")
    state_names = model_for(cfg, "numpy").state_names
    # A pass starts from the frozen trim at the window start unless --x0 is given.
    x0 = None if cfg.orbit is not None and args.x0 is None else _parse_x0(args.x0, state_names)
    result = simulate(cfg, t_end, x0=x0, backend=args.backend,
                      t_eval=np.linspace(t_start, t_end, args.samples))
    if args.csv:
        result.write_csv(args.csv)
    if args.plot:
        result.plot(args.plot)
    if args.json:
        print(json.dumps(result.to_json()))
        return 0
    if cfg.kind == "spatial":
        _print_spatial_simulation(cfg, result, t_start, t_end)
    else:
        _print_planar_simulation(cfg, result, state_names, t_start, t_end)
    for label, path in (("csv", args.csv), ("plot", args.plot)):
        if path:
            print(f"{label}: {path}")
    return 0


def _print_spatial_simulation(cfg, result, t_start, t_end) -> None:
    """The quaternion-form run: final 3-2-1 angles, energy, the momentum vector, quaternion drift."""
    print(f"{cfg.n_booms}-boom spatial configuration {cfg.source or ''}: simulated {t_start:g}..{t_end:g} s "
          f"({result.nfev} right-hand sides, backend {result.backend})")
    print("final hub angles (deg, 3-2-1 from the quaternion):", ", ".join(
        f"{name}={v:.6f}" for name, v in zip(("roll", "pitch", "yaw"), np.degrees(result.euler_321[-1]))))
    print(f"energy {result.energy[0]:.9e} -> {result.energy[-1]:.9e} J; angular momentum (reference axes) "
          f"{np.array2string(result.angular_momentum[0], precision=9)} -> "
          f"{np.array2string(result.angular_momentum[-1], precision=9)} kg m^2/s (wheels not modelled)")
    print(f"quaternion norm drift {result.info['quaternion_norm_drift']:.3e} (output renormalized)")


def _print_planar_simulation(cfg, result, state_names, t_start, t_end) -> None:
    n_q = len(state_names) // 2
    print(f"{cfg.n_booms}-boom configuration {cfg.source or ''}: simulated {t_start:g}..{t_end:g} s "
          f"({result.nfev} right-hand sides, backend {result.backend})")
    print("final angles (deg):", ", ".join(
        f"{name}={v:.6f}" for name, v in zip(state_names[:n_q], np.degrees(result.theta[-1]))))
    print(f"energy {result.energy[0]:.9e} -> {result.energy[-1]:.9e} J, angular momentum "
          f"{result.angular_momentum[0]:.9e} -> {result.angular_momentum[-1]:.9e} kg m^2/s")
    if result.jacobi_integral is not None:
        print(f"Jacobi integral {result.jacobi_integral[0]:.9e} -> {result.jacobi_integral[-1]:.9e} J")


def cmd_sweep(args) -> int:
    import time

    from .sweeps.measures import DEFAULT_MEASURES
    from .sweeps.sweep import parse_grid_spec, sweep
    from .sweeps.store import SAVE_FORMATS, STORE_SUFFIX, save_dataset

    store = Path(args.out).suffix.lower() == STORE_SUFFIX
    if Path(args.out).suffix.lower() not in SAVE_FORMATS and not store:
        raise CommandError(f"--out {args.out}: unsupported file type; use "
                           f"{' or '.join(SAVE_FORMATS + (STORE_SUFFIX,))}")
    grid = {}
    for item in args.grid:
        path, sep, spec = item.partition("=")
        try:
            if not sep or not path.strip():
                raise ValueError("expected PATH=SPEC, e.g. body.area=geomspace:0.1:300:60")
            if path.strip() in grid:
                raise ValueError(f"{path.strip()} is given twice")
            grid[path.strip()] = parse_grid_spec(spec)
        except ValueError as exc:
            raise CommandError(f"--grid {item!r}: {exc}") from None
    measures = DEFAULT_MEASURES if args.measures is None else tuple(m.strip() for m in args.measures.split(","))
    cfg = config_module.load_config(args.config)
    start = time.perf_counter()
    ds = sweep(cfg, grid, backend=args.backend, chunk_size=args.chunk_size, measures=measures,
               progress=False if args.no_progress else None, horizon=args.horizon,
               executor=args.executor, scheduler=args.scheduler, workers=args.workers,
               out=args.out if store else None, controller=args.controller,
               inputs=None if args.inputs is None else _input_list(args.inputs))
    seconds = time.perf_counter() - start
    if not store:
        save_dataset(ds, args.out)
    n, edge_on = ds.attrs["n_points"], ds.attrs["n_edge_on"]
    shape = " x ".join(f"{p} ({ds.sizes[p]})" for p in grid)
    summary = f"{n - edge_on} evaluated"
    if "max_real_eigenvalue" in ds:  # not when --measures leaves stability out
        stable = float((ds["max_real_eigenvalue"] < 0).sum()) / max(n - edge_on, 1)
        summary = f"stable (max Re(lambda) < 0): {100 * stable:.1f} % of {summary}"
    print(f"sweep of {n} points [{shape}] in {seconds:.2f} s ({n / max(seconds, 1e-9):.0f} points/s); "
          f"{summary}" + (f", {edge_on} edge-on points NaN" if edge_on else "") + f" -> {args.out}")
    if args.controller:
        closed = float((ds["closed_loop_max_real_eigenvalue"] < 0).sum()) / max(n - edge_on, 1)
        print(f"closed loop with {args.controller}: stable at {100 * closed:.1f} % of the evaluated points")
    return 0


def cmd_control(args) -> int:
    """``flexaero control``: design a controller, report gains, eigenvalues and margins."""
    from .control import design
    from .environment.condition import dynamic_pressure
    from .control.closed_loop import linear_closed_loop_eigenvalues
    from .control.margins import margins

    def numbers(flag, text):
        try:
            return [float(t) for t in text.split(",")]
        except ValueError:
            raise CommandError(f"{flag}: expected comma-separated numbers, got {text!r}") from None

    weights = {"q_diag": None if args.q_diag is None else numbers("--q-diag", args.q_diag), "r": args.r,
               "k_p": args.kp, "k_d": args.kd, "bandwidth": args.bandwidth, "damping_ratio": args.damping_ratio,
               "process_noise": args.process_noise,
               "measurement_noise": None if args.measurement_noise is None
               else numbers("--measurement-noise", args.measurement_noise)}
    weights = {k: v for k, v in weights.items() if v is not None}
    base = config_module.load_config(args.config)
    try:
        if args.schedule_times is not None:  # designs on the pass's frozen conditions, one side of perigee
            times = _time_grid(args.schedule_times)
            if base.orbit is None:
                raise CommandError("--schedule-times: needs a configuration with an [orbit] section (a pass)")
            ctrl = design.design_schedule(base, method=args.method, times=times, backend=args.backend,
                                       point=args.point, **weights)
            when = args.time if args.time is not None else ctrl.design_point["values"]["time"]
            cfg = _frozen_at(base, when, frozen=True)  # the report: the schedule at q̄(T)
        else:
            # A design along a pass holds the condition at T (docs/theory/pass.md §4: a frozen condition).
            cfg = _frozen_at(base, args.time, frozen=True)
            ctrl = design.design_controller(cfg, args.method, backend=args.backend, point=args.point, **weights)
    except ControllerError as exc:
        flag = {"q_diag": "--q-diag", "r": "--r", "k_p": "--kp", "k_d": "--kd", "bandwidth": "--bandwidth",
                "damping_ratio": "--damping-ratio", "process_noise": "--process-noise",
                "measurement_noise": "--measurement-noise", "times": "--schedule-times"}.get(exc.argument)
        if flag is None:
            raise CommandError(str(exc)) from None
        text = f"not an input of --method {exc.not_input_of}" if exc.not_input_of else exc.reason
        raise CommandError(f"{flag}: {text}") from None
    lin = model_for(cfg, args.backend).linearize(cfg, point=args.point)
    here = ctrl.at(dynamic_pressure(cfg))  # a schedule's gains at this condition (a design: itself)
    closed = linear_closed_loop_eigenvalues(lin, here)
    margin = margins(lin, here).to_json()
    report = {"method": ctrl.method, "state_names": list(ctrl.state_names), "K": here.K.tolist()}
    if here.L is not None:
        report["L"] = here.L.tolist()
    report["closed_loop_eigenvalues"] = [[float(z.real), float(z.imag)] for z in closed]
    report["open_loop_eigenvalues"] = [[float(z.real), float(z.imag)] for z in lin.eigenvalues()]
    report.update({k: margin[k] for k in ("gain_margin_db", "phase_margin_deg", "disk_margin")})
    if args.out:
        ctrl.save(args.out)
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{ctrl.method} design for {cfg.n_booms}-boom configuration {cfg.source or ''} "
          f"(q = {ctrl.design_point['dynamic_pressure']:.6g} Pa, operating point {args.point})")
    print("K =", ", ".join(f"{n}: {k:.6g}" for n, k in zip(ctrl.state_names, ctrl.K[0])))
    print(f"max Re(lambda): open loop {lin.eigenvalues().real.max():.6e}, closed loop {closed.real.max():.6e}")

    def fmt(v, unit):
        return "inf" if v is None else f"{v:.4g} {unit}"

    print(f"margins at the wheel torque: gain {fmt(margin['gain_margin_db'], 'dB')}, phase "
          f"{fmt(margin['phase_margin_deg'], 'deg')}, disk {margin['disk_margin']:.4g}")
    if args.out:
        print(f"controller: {args.out}")
    return 0


def cmd_robustness(args) -> int:
    """``flexaero robustness``: Monte Carlo of a saved design over the uncertain parameters."""
    from .control.controllers import load_controller
    from .control.robustness import robustness

    cfg = config_module.load_config(args.config)
    ctrl = load_controller(args.controller)
    times = None if args.times is None else _time_grid(args.times, "--times")
    result = robustness(cfg, ctrl, draws=args.draws, seed=args.seed, executor=args.executor,
                        workers=args.workers, scheduler=args.scheduler, backend=args.backend, times=times)
    if args.json:
        print(json.dumps(result.to_json()))
        return 0
    at = f" at {len(result.times)} frozen pass times" if result.times else ""
    print(f"{result.draws} draws (seed {result.seed}){at}: closed loop stable in {100 * result.stable_fraction:.2f} %, "
          f"worst max Re(lambda) = {result.worst_max_real_eigenvalue:.6e}")
    for row in result.worst:
        print(f"  draw {row['index']}: {row['max_real_eigenvalue']:.6e}  " +
              ", ".join(f"{k}={v:.4g}" for k, v in row["parameters"].items()))
    return 0


def cmd_reproduce(args) -> int:
    from .studies.reproduce import Resolution, reproduce

    if not args.scale > 0:
        raise CommandError(f"--scale must be > 0, got {args.scale}")
    resolution = Resolution().scaled(args.scale) if args.scale != 1 else Resolution()
    reproduce(args.out, backend=args.backend, resolution=resolution, gas_surface=args.gas_surface,
              control=args.control)
    print(f"results in {args.out}/: report.md, summary.json, fig*.png and the data (*.nc)")
    return 0


def cmd_sensitivity(args) -> int:
    from .analysis.sensitivity import eigenvalue_sensitivities

    if args.top < 1:
        raise CommandError(f"--top must be >= 1, got {args.top}")
    cfg = config_module.load_config(args.config)
    result = eigenvalue_sensitivities(cfg, backend=args.backend)
    report = result.to_json()
    if args.json:
        print(json.dumps(report))
    else:
        re, im = report["eigenvalue"]
        print(f"least-stable eigenvalue: {re:.6e} {im:+.6e}j" + ("  (repeated: sensitivity undefined)"
                                                               if report["repeated"] else ""))
        print(f"{'parameter':32s} {'value':>12s} {'unit':>9s} {'dRe/dp':>13s} {'dIm/dp':>13s} {'dRe x scale':>13s}")
        for row in report["parameters"][:args.top]:
            print(f"{row['path']:32s} {row['value']:12.5g} {row['unit']:>9s} {row['d_real']:13.4e} "
                  f"{row['d_imag']:13.4e} {row['scaled_real']:13.4e}")
        print("scale = max(|value|, 1 unit): the change of Re(lambda) for a 100 % change of the parameter")
    if args.plot:
        from .plots import sensitivity_bars

        sensitivity_bars(report, args.plot, top=args.top)
        if not args.json:
            print(f"bar chart: {args.plot}")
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


def _overrides(cfg, items):
    """``--set PATH=VALUE`` (repeatable): the configuration with those values (numbers where they parse)."""
    values = {}
    for item in items or ():
        path, sep, text = item.partition("=")
        if not sep or not path.strip():
            raise CommandError(f"--set {item!r}: expected PATH=VALUE, e.g. body.area=50")
        try:
            values[path.strip()] = float(text)
        except ValueError:
            values[path.strip()] = text.strip()
    return cfg.with_values(values) if values else cfg


def _range(text, flag, scaled=False):
    """``LO:HI`` (``scaled``: ``LO:HI[:log|:linear]``) → (lo, hi[, scale])."""
    parts = text.split(":")
    try:
        if len(parts) not in ((2, 3) if scaled else (2,)) or (len(parts) == 3 and parts[2] not in ("log", "linear")):
            raise ValueError
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise CommandError(f"{flag}: expected LO:HI{'[:log]' if scaled else ''}, got {text!r}") from None
    return (lo, hi, parts[2] if len(parts) == 3 else None) if scaled else (lo, hi)


def _path_range(item, flag, scaled=False):
    path, sep, text = item.partition("=")
    if not sep or not path.strip():
        raise CommandError(f"{flag} {item!r}: expected PATH=LO:HI")
    return path.strip(), _range(text, flag, scaled)


def cmd_onset(args) -> int:
    from .design import onset

    cfg = _overrides(config_module.load_config(args.config), args.set)
    result = onset(cfg, args.param, _range(args.bracket, "--bracket"), measure=args.measure,
                   resolution=args.resolution, backend=args.backend)
    print(json.dumps(result.to_json()) if args.json else result.summary())
    return 0


def cmd_boundary(args) -> int:
    from .design import stability_boundary

    cfg = _overrides(config_module.load_config(args.config), args.set)
    (x_path, (x_lo, x_hi, x_scale)), (y_path, (y_lo, y_hi, y_scale)) = (
        _path_range(args.x, "--x", scaled=True), _path_range(args.y, "--y", scaled=True))
    try:
        resolution = tuple(int(n) for n in args.resolution.split(","))
        if len(resolution) != 2:
            raise ValueError
    except ValueError:
        raise CommandError(f"--resolution: expected NX,NY, got {args.resolution!r}") from None
    result = stability_boundary(cfg, (x_path, x_lo, x_hi), (y_path, y_lo, y_hi), (x_scale, y_scale),
                                resolution=resolution, backend=args.backend)
    if args.out:
        result.save(args.out)
    if args.plot:
        from .plots import boundary_figure

        boundary_figure(result, args.plot)
    if args.json:
        print(json.dumps(result.to_json()))
    else:
        print(f"{len(result.curves)} curve(s), {sum(len(c['x']) for c in result.curves)} points, "
              f"{result.evaluations} evaluations (scan {result.scan['evaluations']}); derivative: "
              f"{result.derivative}")
        print("\n".join(result.notes))
    return 0


def cmd_optimize(args) -> int:
    from .design import optimize_design

    cfg = _overrides(config_module.load_config(args.config), args.set)
    vary = dict(_path_range(item, "--vary") for item in args.vary)
    times = None if args.times is None else _time_grid(args.times, "--times")
    weights = None
    if args.weights is not None:
        try:
            weights = tuple(float(w) for w in args.weights.split(","))
        except ValueError:
            raise CommandError(f"--weights: expected W_DECAY,W_DAMPING (numbers), got {args.weights!r}") from None
    result = optimize_design(cfg, vary, args.objective, times=times, constraints=args.constraint or (),
                             weights=weights, starts=args.starts, backend=args.backend)
    print(json.dumps(result.to_json()) if args.json else result.summary())
    return 0


def cmd_explore(args) -> int:
    from .explore.explorer import explore

    explore(args.config, port=args.port, open_browser=not args.no_browser, background=False, backend=args.backend)
    return 0


def cmd_animate(args) -> int:
    from .explore.animation import animate

    path = animate(args.config, args.out, t_end=args.t_end, closed_loop=args.closed_loop, controller=args.controller,
                   frames=args.frames, fps=args.fps, exaggeration=args.exaggerate, seed=args.seed,
                   backend=args.backend)
    print(f"animation: {path}")
    return 0


def _add_backend(parser) -> None:
    parser.add_argument("--backend", choices=BACKENDS, default=None,
                        help="kernel backend (default: c where a C compiler exists, else numpy)")


def _add_design_common(parser) -> None:
    parser.add_argument("--set", action="append", metavar="PATH=VALUE", help="override a configuration value")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    _add_backend(parser)


def build_parser() -> argparse.ArgumentParser:
    """The ``flexaero`` argument parser: one sub-command per action."""
    parser = argparse.ArgumentParser(
        prog="flexaero", description="Flexible spacecraft in a shallow aeroassist: derive, linearize, analyse.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("config", help="write a shipped configuration as commented TOML (to start from)")
    p.add_argument("name", choices=sorted(config_module.shipped_configs()), help="a shipped configuration")
    p.add_argument("--out", default=None, metavar="FILE", help="write to FILE instead of printing")
    p.set_defaults(func=cmd_config)

    p = sub.add_parser("generate", help="derive and emit the model for N booms")
    p.add_argument("--booms", type=int, nargs="+", required=True, metavar="N")
    p.add_argument("--out", default=None, help="folder receiving booms_N/ (default: the user cache)")
    p.add_argument("--gas-surface", choices=gas_surface_names(), default="paper",
                   help="gas-surface model of the boom plates (default: paper); others go to booms_N_<model>/")
    p.add_argument("--sensitivities", action=argparse.BooleanOptionalAction, default=None,
                   help="emit the d/dp kernels for eigenvalue sensitivities (default: only for planar N <= 4)")
    p.add_argument("--spatial", action="store_true",
                   help="the 3-D model (docs/theory/spatial.md) into spatial_booms_N[_<model>]/ instead of the planar one")
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("linearize", help="linear model A, B, F0 of a configuration")
    p.add_argument("config", help="TOML file or the name of a shipped configuration (paper_2boom, paper_4boom)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    _add_backend(p)
    p.add_argument("--point", choices=("neutral", "trim"), default="neutral")
    p.add_argument("--inputs", default=None, metavar="U[,U...]",
                   help="keep only these wheels' columns of B (spatial model: u_roll, u_pitch, u_yaw)")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="with [orbit]: the flight condition at T s from perigee (frozen, omega_o_dot = 0, "
                        "for --point trim)")
    p.set_defaults(func=cmd_linearize)

    p = sub.add_parser("simulate", help="integrate the nonlinear equations (with the linear response)")
    p.add_argument("config", help="TOML file or the name of a shipped configuration (paper_2boom, paper_4boom)")
    p.add_argument("--t-end", type=float, default=None, metavar="T",
                   help="final time, s (required without [orbit]; with [orbit]: s from perigee, "
                        "default the end of orbit.window)")
    p.add_argument("--x0", default=None, metavar="X0",
                   help="initial state, comma-separated in state order (theta_b, theta_1..theta_N in deg, "
                        "then their rates in deg/s; default zeros); write --x0=-5,... for a leading minus")
    p.add_argument("--samples", type=int, default=1001, metavar="K",
                   help="number of evenly spaced output times (default 1001)")
    p.add_argument("--csv", default=None, metavar="FILE", help="write one row per time sample")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="save a figure (nonlinear vs linear)")
    p.add_argument("--json", action="store_true",
                   help="print {t, theta_deg, theta_dot_deg_s, energy, angular_momentum}")
    _add_backend(p)
    p.set_defaults(func=cmd_simulate)

    add_flight_commands(sub, _add_backend)  # pass, montecarlo

    p = sub.add_parser("sweep", help="stability and static deflection (controllability on request) over a grid")
    p.add_argument("config", help="TOML file or the name of a shipped configuration")
    p.add_argument("--grid", action="append", required=True, metavar="PATH=SPEC",
                   help="a swept configuration path and its values: linspace:a:b:n, geomspace:a:b:n, "
                        "arange:a:b:step or values:v1,v2,... (repeat for more dimensions)")
    p.add_argument("--out", required=True, help="result file: .nc (NetCDF), .csv (one row per point) or "
                                                "a .zarr store, written chunk by chunk and resumed when run again")
    _add_backend(p)
    p.add_argument("--measures", default=None, metavar="M[,M...]",
                   help="comma-separated: stability, deflection, controllability (= doc,pbh,gramian) or "
                        "doc, pbh, gramian (default: stability,deflection)")
    p.add_argument("--executor", choices=("local", "processes", "dask"), default="local",
                   help="where chunks run: threads of this process (default), a process pool, or dask "
                        "(docs/DASK.md)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="dask scheduler address (default with --executor dask: a local 2-worker cluster)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="threads of --executor local (default: the usable CPUs, at most 8), processes of "
                        "--executor processes or of the local dask cluster (default 2)")
    p.add_argument("--chunk-size", type=int, default=None, help="points evaluated together (default: from N)")
    p.add_argument("--horizon", type=float, default=None, help="Gramian horizon, s (default: from the base)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--controller", default=None, metavar="CTRL.toml",
                   help="a saved design (flexaero control --out): adds the closed-loop eigenvalues")
    p.add_argument("--inputs", default=None, metavar="U[,U...]",
                   help="the wheels the controllability measures see (spatial model: u_roll, u_pitch, u_yaw; "
                        "default all, then log10_doc_per_input gives each alone)")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("control", help="design a wheel controller: gains, closed-loop eigenvalues, margins")
    p.add_argument("config", help="TOML file or the name of a shipped configuration")
    p.add_argument("--method", choices=("pd", "lqr", "lqg", "saturating"), default="lqr")
    p.add_argument("--q-diag", default=None, metavar="Q1,..,Qn", help="LQR state weights (SI: rad, rad/s); "
                                                                      "default Bryson")
    p.add_argument("--r", type=float, default=None, help="LQR torque weight, 1/(N m)^2 (default Bryson)")
    p.add_argument("--kp", type=float, default=None, help="pd/saturating: N m/rad")
    p.add_argument("--kd", type=float, default=None, help="pd/saturating: N m s/rad")
    p.add_argument("--bandwidth", type=float, default=None, help="pd/saturating: rad/s (default 0.05)")
    p.add_argument("--damping-ratio", type=float, default=None, help="pd/saturating (default 0.7)")
    p.add_argument("--process-noise", type=float, default=None, help="lqg: torque noise intensity, (N m)^2 s")
    p.add_argument("--measurement-noise", default=None, metavar="V_THETA,V_RATE",
                   help="lqg: intensities of theta_b and its rate (rad^2 s, rad^2/s)")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="design at time T (s from perigee) of a pass, its condition held frozen (configurations with [orbit])")
    p.add_argument("--schedule-times", default=None, metavar="START:STOP:N",
                   help="a schedule over a pass: one design per frozen time (START:STOP:N or T1,T2,...; one side "
                        "of perigee), gains interpolated in log q; the report is at --time (default: the largest q)")
    p.add_argument("--point", choices=("neutral", "trim"), default="neutral")
    _add_backend(p)
    p.add_argument("--out", default=None, metavar="CTRL.toml", help="save the design (.toml or .json)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_control)

    p = sub.add_parser("robustness", help="Monte Carlo of a saved design over the uncertain parameters")
    p.add_argument("config", help="TOML file or the name of a shipped configuration (the nominal plant)")
    p.add_argument("--controller", required=True, metavar="CTRL.toml", help="a saved design")
    p.add_argument("--draws", type=int, default=10000)
    p.add_argument("--times", default=None, metavar="START:STOP:N",
                   help="a pass ([orbit]): every draw at these frozen times (START:STOP:N or T1,T2,...)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--executor", choices=("local", "processes", "dask"), default="local")
    p.add_argument("--workers", type=int, default=None, metavar="N")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT")
    _add_backend(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (summary and worst draws)")
    p.set_defaults(func=cmd_robustness)

    p = sub.add_parser("reproduce", help="the paper's Figs 6-11, their data, report.md and summary.json")
    p.add_argument("--out", default="results", help="output folder (default: results)")
    _add_backend(p)
    p.add_argument("--scale", type=float, default=1.0,
                   help="multiply every grid size by this factor (default 1: the documented resolution)")
    p.add_argument("--gas-surface", choices=gas_surface_names(), default="paper",
                   help="gas-surface model of the studies (default: paper, as in the paper)")
    p.add_argument("--control", action="store_true",
                   help="add the closed-loop section: Fig 7 with one nominal LQR, the Fig 9 uncontrollable mode "
                        "under feedback, the pass with and without control")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("sensitivity", help="rank parameters by their effect on the least-stable eigenvalue")
    p.add_argument("config", help="TOML file or the name of a shipped configuration")
    p.add_argument("--json", action="store_true", help="print one JSON object (all parameters)")
    p.add_argument("--plot", metavar="FILE.png", help="bar chart of the ranked sensitivities")
    p.add_argument("--top", type=int, default=15, help="rows in the table and bars in the chart (default 15)")
    _add_backend(p)
    p.set_defaults(func=cmd_sensitivity)

    p = sub.add_parser("onset", help="exact onsets of stability, controllability or deflection along a path")
    p.add_argument("config", help="TOML file or the name of a shipped configuration")
    p.add_argument("--param", required=True, metavar="PATH", help="the configuration path varied")
    p.add_argument("--bracket", required=True, metavar="LO:HI", help="the interval searched")
    p.add_argument("--measure", choices=("stability", "controllability", "deflection"), default="stability")
    p.add_argument("--resolution", type=int, default=64, help="points of the coarse scan (default 64)")
    _add_design_common(p)
    p.set_defaults(func=cmd_onset)

    p = sub.add_parser("boundary", help="stability boundaries in a plane by continuation")
    p.add_argument("config", help="TOML file or the name of a shipped configuration")
    p.add_argument("--x", required=True, metavar="PATH=LO:HI[:log]", help="the horizontal axis")
    p.add_argument("--y", required=True, metavar="PATH=LO:HI[:log]", help="the vertical axis")
    p.add_argument("--resolution", default="12,12", metavar="NX,NY",
                   help="the coarse scan that finds starting points (default 12,12)")
    p.add_argument("--plot", metavar="FILE.png", help="the scan's map with the traced curves")
    p.add_argument("--out", metavar="FILE", help="the points as .nc (NetCDF) or .csv")
    _add_design_common(p)
    p.set_defaults(func=cmd_boundary)

    p = sub.add_parser("optimize", help="the most stable design in a box (SLSQP, exact gradients)")
    p.add_argument("config", help="TOML file or the name of a shipped configuration")
    p.add_argument("--vary", action="append", required=True, metavar="PATH=LO:HI",
                   help="a design variable and its box (repeat)")
    p.add_argument("--objective", choices=("spectral_abscissa", "damping_ratio", "weighted_margin"),
                   default="spectral_abscissa",
                   help="minimise max Re λ, maximise the least damping ratio, or maximise "
                        "W_DECAY·(−max Re λ) + W_DAMPING·ζ_min (default spectral_abscissa)")
    p.add_argument("--weights", default=None, metavar="W_DECAY,W_DAMPING",
                   help="weighted_margin: the decay rate's weight (s) and the damping ratio's (default: each "
                        "margin's reciprocal value at the start)")
    p.add_argument("--times", default=None, metavar="START:STOP:N|T1,T2,...",
                   help="worst case over these frozen times of a pass ([orbit]), s from perigee")
    p.add_argument("--constraint", action="append", metavar="NAME<=|>=VALUE",
                   help="log10_doc>=F (controllability floor) or deflection<=D (deg); repeat")
    p.add_argument("--starts", type=int, default=4, help="SLSQP starts (default 4)")
    _add_design_common(p)
    p.set_defaults(func=cmd_optimize)

    p = sub.add_parser("latex", help="the derived equations as LaTeX (or a PDF with --pdf)")
    p.add_argument("booms", type=int, metavar="N")
    p.add_argument("--pdf", action="store_true", help="compile to PDF when a TeX engine is installed")
    p.add_argument("--out", default=".", help="folder for the PDF or .tex (default: current folder)")
    p.set_defaults(func=cmd_latex)

    p = sub.add_parser("explore", help="the interactive explorer in the browser (needs the explore extra)")
    p.add_argument("config", nargs="?", default=None,
                   help="TOML file or a shipped configuration (default paper_2boom)")
    p.add_argument("--port", type=int, default=8050, help="port on 127.0.0.1 (default 8050; 0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open the page in the web browser")
    _add_backend(p)
    p.set_defaults(func=cmd_explore)

    p = sub.add_parser("animate", help="the craft to scale through a simulation or the closed-loop pass, as GIF/MP4")
    p.add_argument("config", help="TOML file or a shipped configuration")
    when = p.add_mutually_exclusive_group()
    when.add_argument("--t-end", type=float, default=None, metavar="T",
                      help="final time, s (required without [orbit]; a pass: from perigee, default the window end)")
    when.add_argument("--pass", dest="closed_loop", action="store_true",
                      help="fly the pass closed loop (needs [orbit]): the --controller design, default LQR at perigee")
    p.add_argument("--out", required=True, metavar="FILE", help=".gif (Pillow) or .mp4 (needs ffmpeg)")
    p.add_argument("--controller", default=None, metavar="CTRL.toml", help="--pass: a saved design or schedule")
    p.add_argument("--frames", type=int, default=120, metavar="N", help="frames, evenly spaced in time (default 120)")
    p.add_argument("--fps", type=int, default=20, help="frames per second of the file (default 20)")
    p.add_argument("--exaggerate", type=float, default=1.0, metavar="X",
                   help="factor on the drawn boom deflections (default 1: to scale)")
    p.add_argument("--seed", type=int, default=None, help="--pass: sensor-noise seed (default sensors.seed)")
    _add_backend(p)
    p.set_defaults(func=cmd_animate)

    return parser


def main(argv=None) -> int:
    """Run the ``flexaero`` command line; returns the exit status (2: an error in the input).

    Parameters
    ----------
    argv : list of str or None
        Command-line arguments (None: ``sys.argv[1:]``).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (FlexaeroError, OSError) as exc:
        # Bad input, a missing model or extra, a failed computation or a file problem: one
        # line for the user. Anything else is a bug and keeps its traceback.
        print(f"flexaero {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
