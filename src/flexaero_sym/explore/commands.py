"""``flexaero explore`` and ``flexaero animate``: their arguments, and the calls they make.

Examples
--------
>>> import argparse
>>> parser = argparse.ArgumentParser()
>>> add_commands(parser.add_subparsers(dest="command"), lambda p: None)
>>> parser.parse_args(["animate", "paper_2boom_pass", "--pass", "--out", "pass.gif"]).closed_loop
True
"""

from __future__ import annotations

__all__ = ["add_commands", "cmd_animate", "cmd_explore"]


def cmd_explore(args) -> int:
    """Serve the explorer until Ctrl-C.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``port``, ``no_browser``, ``backend``.
    """
    from .server import serve

    serve(args.config, port=args.port, open_browser=not args.no_browser, background=False, backend=args.backend)
    return 0


def cmd_animate(args) -> int:
    """Write the animation and say where.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``out``, ``t_end``, ``closed_loop``, ``controller``, ``frames``, ``fps``,
        ``exaggerate``, ``seed``, ``backend``.
    """
    from .animation import animate

    path = animate(args.config, args.out, t_end=args.t_end, closed_loop=args.closed_loop, controller=args.controller,
                   frames=args.frames, fps=args.fps, exaggeration=args.exaggerate, seed=args.seed,
                   backend=args.backend)
    print(f"animation: {path}")
    return 0


def add_commands(sub, add_backend) -> None:
    """Add ``explore`` and ``animate`` to the ``flexaero`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The command line's subparsers.
    add_backend : callable
        Adds the common ``--backend`` option to a parser.
    """
    p = sub.add_parser("explore", help="the interactive explorer in the browser (needs the explore extra)")
    p.add_argument("config", nargs="?", default=None,
                   help="TOML file or a shipped configuration (default paper_2boom)")
    p.add_argument("--port", type=int, default=8050, help="port on 127.0.0.1 (default 8050; 0: any free port)")
    p.add_argument("--no-browser", action="store_true", help="do not open the page in the web browser")
    add_backend(p)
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
    add_backend(p)
    p.set_defaults(func=cmd_animate)
