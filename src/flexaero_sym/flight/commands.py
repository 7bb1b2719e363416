"""``flexaero pass`` and ``flexaero montecarlo``: their arguments, and the calls they make.

Examples
--------
>>> import argparse
>>> parser = argparse.ArgumentParser()
>>> add_commands(parser.add_subparsers(dest="command"), lambda p: None)
>>> parser.parse_args(["montecarlo", "paper_2boom_mission", "--draws", "10"]).draws
10
"""

from __future__ import annotations

import json

import numpy as np

from ..config.configuration import load_config
from ..errors import InvalidInputError
from ..parallel import EXECUTORS

__all__ = ["add_commands", "cmd_montecarlo", "cmd_pass"]


def cmd_pass(args) -> int:
    """``flexaero pass``: the frozen-time analysis of a pass, optionally its closed-loop flight.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``points``, ``plot``, ``out``, ``json``, ``controllability``, ``controller``,
        ``simulate``, ``seed``, ``backend``.
    """
    from .frozen import flight_pass, pass_to_json, plot_pass

    cfg = load_config(args.config)
    if args.points < 2:
        raise InvalidInputError(f"--points must be >= 2, got {args.points}")
    if args.seed is not None:
        from ..environment.perturbation import with_perturbation_seed

        cfg = with_perturbation_seed(cfg, args.seed)
    if args.simulate and not args.controller:
        raise InvalidInputError("--simulate: give the design to fly with --controller CTRL.toml")
    ctrl = None
    if args.controller:
        from ..control.controllers import load_controller

        ctrl = load_controller(args.controller)
    ds = flight_pass(cfg, points=args.points, backend=args.backend, controllability=args.controllability,
                     controller=ctrl)
    run = None
    if args.simulate:
        from .closed_loop import simulate_pass

        run = simulate_pass(cfg, ctrl, seed=args.seed, backend=args.backend)
    if args.out:
        from ..sweeps.store import save_dataset

        save_dataset(ds, args.out)
    if args.plot:
        if run is not None:  # the closed-loop run's figure: pointing, booms, torque, momentum
            run.plot(args.plot)
        else:
            plot_pass(ds, args.plot)
    if args.json:
        report = pass_to_json(ds)
        if run is not None:
            report["simulation"] = run.to_json()
        print(json.dumps(report))
        return 0
    print(f"pass of {cfg.source or 'the configuration'}: {ds.sizes['t']} frozen times "
          f"{ds['t'].values[0]:+g}..{ds['t'].values[-1]:+g} s from perigee")
    print(f"{'t (s)':>8s} {'h (km)':>9s} {'q (Pa)':>10s} {'gamma (deg)':>11s} {'max Re(lambda)':>15s}  deflection (deg)")
    step = max(1, ds.sizes["t"] // 12)
    for k in range(0, ds.sizes["t"], step):
        row = ds.isel(t=k)
        print(f"{float(row['t']):8.1f} {float(row['altitude']):9.3f} {float(row['dynamic_pressure']):10.4g} "
              f"{float(row['flight_path_angle']):11.5f} {float(row['max_real_eigenvalue']):15.6e}  "
              + ", ".join(f"{v:.4f}" for v in row["static_deflection"].values))
    print(ds.attrs["notes"])
    print(f"heat load (J/m^2): {', '.join(f'{n} {v:.4g}' for n, v in zip(ds['surface'].values, ds['heat_load'].values))}; "
          f"drag delta-v {ds.attrs['delta_v']:.4g} m/s: orbit after {ds.attrs['perigee_after_km']:.6g} x "
          f"{ds.attrs['apogee_after_km']:.6g} km")
    if ctrl is not None:
        gm, pm, dm = (ds[k].values for k in ("gain_margin_db", "phase_margin_deg", "disk_margin"))
        print(f"with {args.controller} ({ctrl.method}{', scheduled' if ctrl.scheduled else ''}): closed-loop max "
              f"Re(lambda) <= {np.nanmax(ds['closed_loop_max_real_eigenvalue'].values):.4e}; margins over the "
              f"pass: gain >= {np.nanmin(gm):.3g} dB, phase >= {np.nanmin(pm):.3g} deg, disk >= {np.nanmin(dm):.3g}")
    if run is not None:
        summary = run.summary()
        print(f"closed-loop pass ({summary['sample_time']:g} s samples, seed {run.seed}): pointing error max "
              f"{summary['pointing_error_max_deg']:.4g} deg (rms {summary['pointing_error_rms_deg']:.3g}), boom "
              f"deflection max {', '.join(f'{v:.3g}' for v in summary['boom_deflection_max_deg'])} deg, |u| <= "
              f"{summary['max_abs_torque']:.4g} N m, |h_w| <= {summary['max_abs_momentum']:.4g} N m s, "
              f"saturated {summary['saturated_time_s']:g} s")
    for label, path in (("dataset", args.out), ("plot", args.plot)):
        if path:
            print(f"{label}: {path}")
    return 0


def cmd_montecarlo(args) -> int:
    """``flexaero montecarlo``: dispersed nonlinear passes in bulk, and the odds that one fails.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``controller``, ``draws``, ``seed``, ``out``, ``plot``, ``executor``,
        ``workers``, ``scheduler``, ``backend``, ``json``.
    """
    from .monte_carlo import monte_carlo

    ctrl = None
    if args.controller:
        from ..control.controllers import load_controller

        ctrl = load_controller(args.controller)
    result = monte_carlo(load_config(args.config), ctrl, draws=args.draws, seed=args.seed,
                         executor=args.executor, workers=args.workers, scheduler=args.scheduler, backend=args.backend)
    if args.out:
        result.save(args.out)
    if args.plot:
        result.plot(args.plot)
    report = result.to_json()
    if args.json:
        print(json.dumps(report))
        return 0
    failures = report["failures"]
    print(f"{report['draws']} dispersed passes (seed {report['seed']}, {result.dataset.attrs['controller']}): "
          f"{failures['count']} failed, P = {failures['probability']:.4g} "
          f"(95 % CI {failures['ci95'][0]:.4g}..{failures['ci95'][1]:.4g})")
    for key in ("peak_pointing_error_deg", "peak_deflection_deg", "delta_v", "heat_load"):
        row = report[key]
        print(f"  {key}: p50 {row['p50']:.4g}, p95 {row['p95']:.4g}, p99 {row['p99']:.4g}, max {row['max']:.4g}")
    for label, path in (("dataset", args.out), ("plot", args.plot)):
        if path:
            print(f"{label}: {path}")
    return 0


def add_commands(sub, add_backend) -> None:
    """Register ``pass`` and ``montecarlo`` on the ``flexaero`` subcommand parser.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The parser's subcommands.
    add_backend : callable
        Adds the common ``--backend`` option to a subcommand's parser.
    """
    p = sub.add_parser("pass", help="frozen-time analysis of a perigee pass ([orbit]): condition, trim, modes")
    p.add_argument("config", help="TOML file with [orbit] or a shipped configuration (paper_2boom_pass)")
    p.add_argument("--points", type=int, default=241, metavar="N", help="times over orbit.window (default 241)")
    p.add_argument("--plot", default=None, metavar="FILE", help="save the pass figure")
    p.add_argument("--out", default=None, metavar="FILE.nc", help="save the dataset (.nc or .csv)")
    p.add_argument("--json", action="store_true", help="print one JSON object (lists over time)")
    p.add_argument("--controllability", action="store_true", help="add the controllability measures")
    p.add_argument("--controller", default=None, metavar="CTRL.toml",
                   help="a saved design or schedule: adds its margins at every frozen time (JSON key margins)")
    p.add_argument("--simulate", action="store_true",
                   help="with --controller: fly the nonlinear pass closed loop (noise, estimator, wheel limits); "
                        "JSON key simulation, --plot draws it")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the density perturbation (atmosphere.perturbation.seed) and, with --simulate, "
                        "of the sensor noise (default sensors.seed)")
    add_backend(p)
    p.set_defaults(func=cmd_pass)

    p = sub.add_parser("montecarlo", help="dispersed nonlinear passes ([dispersions], density perturbation): "
                                          "failure odds, Δv, heat load")
    p.add_argument("config", help="TOML file with [orbit] or a shipped configuration (paper_2boom_mission)")
    p.add_argument("--controller", default=None, metavar="CTRL.toml", help="a saved design or schedule (default: open loop)")
    p.add_argument("--draws", type=int, default=1000, help="dispersed passes to fly")
    p.add_argument("--seed", type=int, default=0, help="root seed: draw i uses the stream of (seed, i)")
    p.add_argument("--out", default=None, metavar="FILE.nc", help="save the dataset (.nc or .zarr)")
    p.add_argument("--plot", default=None, metavar="FILE", help="save the histograms and percentile bands")
    p.add_argument("--executor", choices=EXECUTORS, default="local")
    p.add_argument("--workers", type=int, default=None, metavar="N")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT")
    add_backend(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (failures and percentiles)")
    p.set_defaults(func=cmd_montecarlo)
