"""The craft animated through a simulated flight: matplotlib frames to a GIF (Pillow) or MP4 (ffmpeg).

The flight is :func:`flexaero_sym.simulate` (any configuration; a pass from its frozen trim
at the window start) or, with ``closed_loop=True``, the closed-loop pass
:func:`flexaero_sym.simulate_pass` with a saved design or, by default, an LQR designed at
the perigee condition. Each frame draws the craft to scale (:mod:`~flexaero_sym.explore.geometry`;
the 3-D model in perspective) in the reference frame with the free stream, and beside it
the hub attitude and the wheel torque over time with a cursor, the time and ``q̄``.

Examples
--------
>>> import flexaero_sym as fx
>>> flight = fly(fx.load_config("paper_2boom"), t_end=2.0, frames=3)
>>> flight.t.tolist(), flight.angles.shape
([0.0, 1.0, 2.0], (3, 3))
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError, OptionalDependencyError
from .geometry import craft_geometry, exaggerate, segments
from .parameters import config_name

__all__ = ["Flight", "animate", "fly"]

#: Frames of an animation unless asked otherwise (6 s at the default 20 frames per second).
DEFAULT_FRAMES = 120
SUFFIXES = (".gif", ".mp4")


@dataclass(frozen=True)
class Flight:
    """What an animation shows, frame by frame.

    Attributes
    ----------
    config : flexaero_sym.Config
    t : ndarray, shape (F,)
        s (from perigee on a pass).
    angles : ndarray, shape (F, n_q)
        The model's angles in state order, rad.
    flight_path_angle : ndarray, shape (F,)
        γ, rad.
    dynamic_pressure : ndarray, shape (F,)
        q̄, Pa.
    torque : ndarray, shape (F, m)
        Wheel torque, N m (zeros for an open-loop simulation).
    title : str
    """

    config: object
    t: np.ndarray
    angles: np.ndarray
    flight_path_angle: np.ndarray
    dynamic_pressure: np.ndarray
    torque: np.ndarray
    title: str


def _condition(cfg, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """γ (rad) and q̄ (Pa) at the times ``t``."""
    from ..environment.condition import dynamic_pressure

    if cfg.orbit is None:
        return np.zeros_like(t), np.full_like(t, dynamic_pressure(cfg))
    frozen = cfg.at_time(t, frozen=True)
    return (np.broadcast_to(frozen.value("flight.flight_path_angle"), t.shape).astype(float),
            np.broadcast_to(dynamic_pressure(frozen), t.shape).astype(float))


def fly(cfg, *, t_end=None, closed_loop: bool = False, controller=None, frames: int = DEFAULT_FRAMES,
        x0=None, seed=None, backend=None) -> Flight:
    """Simulate the flight an animation shows.

    Parameters
    ----------
    cfg : flexaero_sym.Config, str, pathlib.Path or Mapping
        One configuration.
    t_end : float, optional
        Final time, s (required without ``[orbit]``; a pass: from perigee, default the window end).
    closed_loop : bool, optional
        Fly the pass with a design in the loop (:func:`flexaero_sym.simulate_pass`; needs ``[orbit]``).
    controller : Controller or path, optional
        The design for ``closed_loop`` (default: LQR at the perigee condition,
        ``design_controller(cfg.at_time(0.0, frozen=True), "lqr")``).
    frames : int, optional
        Frames, evenly spaced in time.
    x0 : array_like, optional
        Initial state of an open-loop simulation (:func:`flexaero_sym.simulate`).
    seed : int, optional
        Sensor-noise seed of the closed-loop pass.
    backend : {"c", "numpy"}, optional

    Returns
    -------
    Flight

    Raises
    ------
    InvalidInputError
        For fewer than 2 frames, or no ``t_end`` without ``[orbit]``.
    flexaero_sym.ConfigError
        For ``closed_loop`` without ``[orbit]``.
    """
    from ..config.configuration import load_config

    cfg = load_config(cfg).require_single("an animation")
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 2:
        raise InvalidInputError(f"frames must be an integer >= 2, got {frames!r}")
    if closed_loop:
        from ..flight.closed_loop import simulate_pass
        from ..control.controllers import load_controller
        from ..control.design import design_controller

        if cfg.orbit is None:
            from ..errors import ConfigError

            raise ConfigError("orbit: the closed-loop pass needs a configuration with an [orbit] section", "orbit")
        design = design_controller(cfg.at_time(0.0, frozen=True), "lqr") if controller is None \
            else load_controller(controller)
        run = simulate_pass(cfg, design, seed=seed, t_end=t_end, backend=backend)
        pick = np.unique(np.round(np.linspace(0, run.t.size - 1, frames)).astype(int))
        t, angles, torque = run.t[pick], run.theta[pick], np.asarray(run.u, dtype=float)[pick, None]
        title = f"closed-loop pass, {design.method.upper()} in the loop"
    else:
        from ..simulation.planar import simulate

        t_start = cfg.orbit["window"][0] if cfg.orbit is not None else 0.0
        if t_end is None:
            if cfg.orbit is None:
                raise InvalidInputError("t_end: required for a configuration without [orbit] (s)")
            t_end = cfg.orbit["window"][1]
        t = np.linspace(t_start, float(t_end), frames)
        result = simulate(cfg, float(t_end), x0=x0, t_eval=t, backend=backend, linear_point=None)
        if cfg.kind == "spatial":
            angles = np.hstack([result.euler_321, result.theta, result.psi])
            torque = np.zeros((t.size, 3))
        else:
            angles, torque = result.theta, np.zeros((t.size, 1))
        title = "open loop (no wheel torque)" + (", the pass" if cfg.orbit is not None else "")
    gamma, pressure = _condition(cfg, t)
    return Flight(config=cfg, t=t, angles=angles, flight_path_angle=gamma, dynamic_pressure=pressure,
                  torque=torque, title=f"{config_name(cfg)}: {title}")


def _writer(out: Path, fps: int):
    from matplotlib import animation

    if out.suffix.lower() == ".gif":
        return animation.PillowWriter(fps=fps)
    if not animation.writers.is_available("ffmpeg"):
        raise OptionalDependencyError(f"{out}: writing .mp4 needs ffmpeg on the PATH, which is not there; "
                                      "install ffmpeg or write a .gif (Pillow) instead")
    return animation.FFMpegWriter(fps=fps)


def _hub_attitude(flight: Flight) -> tuple[np.ndarray, list[str]]:
    """Hub angles to plot over time, deg, and their names."""
    if flight.config.kind == "spatial":
        return np.degrees(flight.angles[:, :3]), ["roll", "pitch", "yaw"]
    return np.degrees(flight.angles[:, :1]), ["θ_b (pitch)"]


def animate(cfg, out, *, t_end=None, closed_loop: bool = False, controller=None, frames: int = DEFAULT_FRAMES,
            fps: int = 20, exaggeration: float = 1.0, x0=None, seed=None, dpi: int = 100, backend=None) -> Path:
    """Write an animation of the craft to scale through its simulated flight.

    Parameters
    ----------
    cfg : flexaero_sym.Config, str, pathlib.Path or Mapping
        One configuration (the 3-D model is drawn in perspective).
    out : str or pathlib.Path
        ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg on the PATH).
    t_end : float, optional
        Final time, s (required without ``[orbit]``).
    closed_loop : bool, optional
        The closed-loop pass (:func:`fly`).
    controller : Controller or path, optional
        Its design (default: LQR at perigee).
    frames : int, optional
        Frames (default 120).
    fps : int, optional
        Frames per second of the file.
    exaggeration : float, optional
        Factor on the drawn boom deflections (1: to scale).
    x0 : array_like, optional
        Initial state of an open-loop run.
    seed : int, optional
        Sensor-noise seed of the closed-loop pass.
    dpi : int, optional
        Pixels per inch of the 8 × 4.5 inch frames.
    backend : {"c", "numpy"}, optional

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    InvalidInputError
        For another file type, or a bad ``fps``, ``frames`` or ``t_end``.
    flexaero_sym.OptionalDependencyError
        For ``.mp4`` without ffmpeg.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> path = fx.animate("paper_2boom", "swing.gif", t_end=20.0, frames=4, dpi=30)
    >>> path.name, path.stat().st_size > 0
    ('swing.gif', True)
    """
    out = Path(out)
    if out.suffix.lower() not in SUFFIXES:
        raise InvalidInputError(f"{out}: an animation is written as .gif or .mp4, got {out.suffix or 'no suffix'!r}")
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or fps < 1:
        raise InvalidInputError(f"fps must be an integer >= 1, got {fps!r}")
    writer = _writer(out, fps)
    flight = fly(cfg, t_end=t_end, closed_loop=closed_loop, controller=controller, frames=frames, x0=x0,
                 seed=seed, backend=backend)
    _render(flight, out, writer, float(exaggeration), dpi)
    return out


def _geometries(flight: Flight, exaggeration: float):
    cfg = flight.config
    return [craft_geometry(cfg, exaggerate(a, cfg.n_booms, cfg.kind, exaggeration), flight_path_angle=g)
            for a, g in zip(flight.angles, flight.flight_path_angle)]


def _render(flight: Flight, out: Path, writer, exaggeration: float, dpi: int) -> None:
    import matplotlib

    matplotlib.use("Agg")  # files only, whatever the session's backend
    import matplotlib.pyplot as plt
    from matplotlib import animation

    geometries = _geometries(flight, exaggeration)
    spatial = flight.config.kind == "spatial"
    reach = 1.1 * max(g.extent for g in geometries)
    fig = plt.figure(figsize=(8, 4.5), dpi=dpi)
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1), left=0.08, right=0.98, bottom=0.12, top=0.9, hspace=0.35,
                            wspace=0.35 if spatial else 0.25)
    craft = fig.add_subplot(grid[:, 0], **({"projection": "3d", "proj_type": "persp"} if spatial else {}))
    attitude, wheel = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    hub_deg, names = _hub_attitude(flight)
    for k, name in enumerate(names):
        attitude.plot(flight.t, hub_deg[:, k], label=name)
    attitude.set_ylabel("hub (deg)")
    attitude.legend(fontsize=7, loc="upper right")
    wheel.plot(flight.t, flight.torque, color="darkorange")
    wheel.set_ylabel("wheel torque (N m)")
    wheel.set_xlabel("t from perigee (s)" if flight.config.orbit is not None else "t (s)")
    cursors = [ax.axvline(flight.t[0], color="crimson") for ax in (attitude, wheel)]
    fig.suptitle(flight.title + (f", deflections × {exaggeration:g}" if exaggeration != 1 else ""), fontsize=10)
    artists = _craft_artists(craft, spatial, reach)
    label = craft.text2D(0.02, 0.95, "", transform=craft.transAxes, fontsize=8) if spatial else \
        craft.text(0.02, 0.95, "", transform=craft.transAxes, fontsize=8, va="top")

    def frame(k):
        _update_craft(artists, geometries[k], spatial, reach)
        _flow_arrows(craft, artists, geometries[k], spatial, reach)
        for cursor in cursors:
            cursor.set_xdata([flight.t[k], flight.t[k]])
        label.set_text(f"t = {flight.t[k]:+.1f} s   q̄ = {flight.dynamic_pressure[k]:.3g} Pa\n"
                       f"{', '.join(f'{n} {v:+.3g}°' for n, v in zip(names, hub_deg[k]))}   "
                       f"u = {', '.join(f'{u:+.3g}' for u in flight.torque[k])} N m")
        return []

    movie = animation.FuncAnimation(fig, frame, frames=len(geometries), blit=False)
    try:
        movie.save(out, writer=writer, dpi=dpi)
    finally:
        plt.close(fig)


def _craft_artists(ax, spatial: bool, reach: float) -> dict:
    """Empty lines for the parts of the craft, the axes set up to scale."""
    style = {"hub": dict(color="dimgray", lw=2.5), "struts": dict(color="gray", lw=1, ls=":"),
             "booms": dict(color="royalblue", lw=3), "hinges": dict(color="black", marker="o", ls="", ms=4),
             "aero": dict(color="crimson", marker="D", ls="", ms=5)}
    if spatial:
        artists = {name: ax.plot([], [], [], **s)[0] for name, s in style.items()}
        for setter, name in ((ax.set_xlim, "x"), (ax.set_ylim, "y"), (ax.set_zlim, "z")):
            setter(-reach, reach)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
        ax.view_init(elev=20, azim=-60)
    else:
        artists = {name: ax.plot([], [], **s)[0] for name, s in style.items()}
        ax.set_xlim(-reach, reach), ax.set_ylim(-reach, reach)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m), direction of flight →"), ax.set_ylabel("z (m)")
        ax.plot([0], [0], "g+", ms=8)
    return artists


def _update_craft(artists: dict, g, spatial: bool, reach: float) -> None:
    parts = {"hub": g.hub_outline, "struts": segments(np.zeros_like(g.hinges), g.hinges),
             "booms": segments(g.hinges, g.tips), "hinges": g.hinges, "aero": g.aero_center[None]}
    for name, points in parts.items():
        if spatial:
            artists[name].set_data_3d(points[:, 0], points[:, 1], points[:, 2])
        else:
            artists[name].set_data(points[:, 0], points[:, 2])


def _flow_arrows(ax, artists: dict, g, spatial: bool, reach: float) -> None:
    """Two arrows of the free stream upstream of the craft (drawn anew: on a pass γ turns them)."""
    for arrow in artists.pop("flow", []):
        arrow.remove()
    upstream = -g.flow * reach * 0.9
    across = np.array([0.0, 0.0, 0.3 * reach])
    starts = np.array([upstream + across, upstream - across])
    if spatial:
        artists["flow"] = [ax.quiver(*starts.T, *(0.3 * reach * g.flow[:, None] * np.ones((3, 2))), color="skyblue",
                                     linewidth=2, arrow_length_ratio=0.4)]
    else:
        artists["flow"] = [ax.annotate("", xy=(s[0] + 0.3 * reach * g.flow[0], s[2] + 0.3 * reach * g.flow[2]),
                                       xytext=(s[0], s[2]), arrowprops=dict(arrowstyle="-|>", color="skyblue", lw=2))
                           for s in starts]
