"""The explorer: what its controls do, as plain methods, and :func:`explore`, which serves it.

:func:`explore` builds an :class:`Explorer`, wires it into the Dash app
(:func:`flexaero_sym.explore.app.create_app`) and serves that on 127.0.0.1
(:func:`flexaero_sym.explore.server.serve`). The Dash app only wires the methods. The
methods that draw import :mod:`~flexaero_sym.explore.figures` (plotly, the ``explore`` extra)
when called, so this module, and ``import flexaero_sym`` with it, needs neither plotly nor Dash.

An :class:`Explorer` holds the base configuration; a design is that configuration with the
texts of the parameter fields applied (:func:`flexaero_sym.explore.parameters.apply_fields`).
Every answer is computed from the texts alone and cached, so a page reloaded or two
pages open see the same thing, and a bad value never leaves a half-changed design: the
fields it spoils show the configuration's message and everything else keeps the last
valid design.

Examples
--------
>>> explorer = Explorer("paper_2boom")
>>> errors, valid, status = explorer.check_fields({"body.mass": "-5"})
>>> valid, errors["body.mass"]
(False, 'body.mass: must be > 0, got -5.0')
"""

from __future__ import annotations

import functools
import io
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np

from ..config.configuration import default_config, load_config
from ..toml_text import dumps as toml_dumps
from ..errors import FlexaeroError, OptionalDependencyError
from . import analysis
from .axes import MapAxis
from .geometry import craft_geometry, exaggerate
from .parameters import apply_fields, config_name, field_errors, parameter_fields

__all__ = ["Explorer", "explore"]

# Tables whose values the stability map can sweep (the hardware and the orbit are not in the linear model).
_MAP_TABLES = ("atmosphere", "body", "booms[", "gas_surface", "flight")


def _key(texts: dict) -> tuple:
    return tuple(sorted((str(k), str(v)) for k, v in (texts or {}).items()))


class Explorer:
    """The state behind one explorer: its base configuration and caches.

    Parameters
    ----------
    cfg : flexaero_sym.Config, str, pathlib.Path or Mapping
        Anything :func:`flexaero_sym.load_config` takes (one configuration).
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists).
    """

    def __init__(self, cfg, backend=None):
        self.base = load_config(cfg).require_single("the explorer")
        self.backend = backend
        self.fields = parameter_fields(self.base)
        self.is_pass = self.base.orbit is not None
        self._config = functools.lru_cache(maxsize=64)(self._config_uncached)
        self._point = functools.lru_cache(maxsize=64)(self._point_uncached)
        self._map = functools.lru_cache(maxsize=16)(self._map_uncached)
        self._boundary = functools.lru_cache(maxsize=16)(self._boundary_uncached)
        self._pass = functools.lru_cache(maxsize=8)(self._pass_uncached)

    # ------------------------------------------------------------------ the design

    def _config_uncached(self, key: tuple):
        return apply_fields(self.base, dict(key))

    def config(self, texts: dict):
        """The design of the fields' texts (raises ConfigError for a bad one).

        Parameters
        ----------
        texts : dict
            Path -> text of the parameter fields (missing ones keep the base value).
        """
        return self._config(_key(texts))

    def check_fields(self, texts: dict) -> tuple[dict, bool, str]:
        """The configuration's message for every bad field, whether the design is valid, a status line.

        Parameters
        ----------
        texts : dict
            Path -> text of the parameter fields.
        """
        errors = field_errors(self.base, texts)
        if errors:
            return errors, False, (f"{len(errors)} field{'s' if len(errors) > 1 else ''} not valid (see beside "
                                   "them); the pictures show the last valid design")
        return {}, True, "design valid"

    def map_paths(self) -> list[str]:
        """The paths the map can sweep: the linear model's parameters, the booms together, the pair.

        Examples
        --------
        >>> paths = Explorer("paper_2boom").map_paths()
        >>> paths[:2], "pair.neutral_angle" in paths, "boom_defaults.stiffness" in paths
        (['pair.neutral_angle', 'boom_defaults.mass'], True, True)
        """
        fields = parameter_fields(self._map_config(self.base))
        paths = [f.path for f in fields if f.table.startswith(_MAP_TABLES)]
        together = [f"boom_defaults.{f.label}" for f in fields if f.table == "booms[0]"]
        return (["pair.neutral_angle"] if self.base.n_booms % 2 == 0 else []) + together + paths

    def _time(self, time):
        """The cache key of a time: ``None`` off a pass (the slider's value does not matter there)."""
        return None if not self.is_pass or time is None else float(time)

    def _map_config(self, cfg, time=None):
        """The configuration the map sweeps: the design, frozen at ``time`` on a pass."""
        return cfg if cfg.orbit is None else cfg.at_time(0.0 if time is None else float(time), frozen=True)

    def design_value(self, cfg, path: str, time=None) -> float:
        """The design's value of a map path (a pair or all booms: boom 1's).

        Parameters
        ----------
        cfg : flexaero_sym.Config
        path : str
        time : float, optional
            s from perigee (a pass).
        """
        probe = path
        if path.startswith(("pair.", "boom_defaults.")):
            probe = "booms[0]." + path.split(".", 1)[1]
        return float(self._map_config(cfg, time).value(probe))

    # ------------------------------------------------------------------ the pictures

    def _point_uncached(self, key: tuple, time):
        return analysis.design_point(self.config(dict(key)), time, backend=self.backend)

    def point(self, texts: dict, time=None) -> analysis.DesignPoint:
        """The design's eigenvalues and trim (at ``time`` of a pass).

        Parameters
        ----------
        texts : dict
        time : float, optional
        """
        return self._point(_key(texts), self._time(time))

    def _map_uncached(self, key: tuple, x: MapAxis, y: MapAxis, time):
        return analysis.stability_map(self._map_config(self.config(dict(key)), time), x, y, backend=self.backend)

    def map_dataset(self, texts: dict, x: MapAxis, y: MapAxis, time=None):
        """The sweep behind the map (cached).

        Parameters
        ----------
        texts : dict
        x, y : MapAxis
        time : float, optional
        """
        return self._map(_key(texts), x, y, self._time(time))

    def map_figure(self, texts: dict, x: MapAxis, y: MapAxis, time=None):
        """The stability map with the design marked (the exact boundary follows: :meth:`boundary`).

        Parameters
        ----------
        texts : dict
        x, y : MapAxis
        time : float, optional

        Returns
        -------
        (plotly.graph_objects.Figure or None, str)
            The figure (``None`` when the map cannot be computed) and a note (why not, or
            what it shows).
        """
        from . import figures

        try:
            cfg = self.config(texts)
            ds = self.map_dataset(texts, x, y, time)
            design = (self.design_value(cfg, x.path, time), self.design_value(cfg, y.path, time))
        except FlexaeroError as exc:
            return None, f"map: {exc}"
        growth = ds["max_real_eigenvalue"].values
        stable = float(np.mean(growth < 0))
        edge_on = int(np.isnan(growth).sum())
        where = "" if time is None or not self.is_pass else f", frozen at t = {float(time):+.1f} s"
        blank = f", {edge_on} points with a boom edge-on to the flow (no linear model: blank)" if edge_on else ""
        note = (f"{x.points} × {y.points} grid, {100 * stable:.0f} % stable{blank}{where}; eigenvalues about the "
                "neutral point θ = 0 as in the paper; black: the grid's contour max Re λ = 0")
        return figures.map_figure(ds, x, y, design), note

    def _boundary_uncached(self, key: tuple, x: MapAxis, y: MapAxis, time):
        return analysis.boundary_curves(self._map_config(self.config(dict(key)), time), x, y)

    def boundary(self, texts: dict, x: MapAxis, y: MapAxis, time=None) -> tuple[list, str]:
        """The exact boundary in the map's box as traces to add to the map, and a note (cached).

        Parameters
        ----------
        texts : dict
        x, y : MapAxis
        time : float, optional

        Returns
        -------
        (list of dict, str)
            :func:`flexaero_sym.explore.figures.boundary_traces` (empty where none is found or
            it cannot be traced) and what they are (or why not).
        """
        from . import figures

        try:
            curves = self._boundary(_key(texts), x, y, self._time(time))
        except FlexaeroError as exc:
            return [], f"exact boundary: {exc}"
        if not curves:
            return [], "exact boundary: none found in this box"
        return figures.boundary_traces(curves), (f"gold: the exact boundary max Re λ = 0 by continuation "
                                                 f"({len(curves)} curve{'s' if len(curves) > 1 else ''})")

    def design_figures(self, texts: dict, time=None, exaggeration: float = 1.0):
        """The eigenvalue plot, the least-stable line and the craft at its trim.

        Parameters
        ----------
        texts : dict
        time : float, optional
        exaggeration : float, optional
            Factor on the drawn boom deflections.

        Returns
        -------
        (Figure, str, Figure)
        """
        from . import figures

        point = self.point(texts, time)
        cfg = point.config
        angles = exaggerate(point.angles, cfg.n_booms, cfg.kind, float(exaggeration or 1.0))
        geometry = craft_geometry(cfg, angles, flight_path_angle=point.flight_path_angle)
        when = "" if point.time is None else f" at t = {point.time:+.1f} s"
        craft = figures.craft_figure(geometry, f"The craft at its trim{when}, deflections × {float(exaggeration):g}")
        text = point.least_stable["text"] if point.least_stable else ""
        if point.note:
            text = f"{text}  ({point.note})" if text else point.note
        return figures.eigenvalue_figure(point), text, craft

    def mode_figure(self, texts: dict, time=None, eigenvalue=None):
        """The mode shape of the clicked eigenvalue (default: the least stable one).

        Parameters
        ----------
        texts : dict
        time : float, optional
        eigenvalue : complex, optional
        """
        from . import figures

        point = self.point(texts, time)
        if point.linear is None:
            return figures.mode_figure(None)
        if eigenvalue is None:
            eigenvalue = point.least_stable["eigenvalue"]
        return figures.mode_figure(analysis.mode_shape(point.linear, eigenvalue))

    def _pass_uncached(self, key: tuple):
        from ..flight.frozen import flight_pass

        return flight_pass(self.config(dict(key)), points=121, backend=self.backend)

    def timeline_figure(self, texts: dict, time=None):
        """The pass timeline with the cursor at ``time`` (``None`` for a design without a pass).

        Parameters
        ----------
        texts : dict
        time : float, optional
        """
        from . import figures

        if not self.is_pass:
            return None
        return figures.timeline_figure(self._pass(_key(texts)), time)

    # ------------------------------------------------------------------ downloads

    def toml_text(self, texts: dict) -> str:
        """The design as a configuration file (``flexaero explore FILE`` and every command read it back).

        Parameters
        ----------
        texts : dict

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> text = Explorer("paper_2boom").toml_text({"body.area": "7"})
        >>> fx.load_config(__import__("tomllib").loads(text)).value("body.area")
        7.0
        """
        from ..plain_data import json_ready

        return toml_dumps(json_ready(self.config(texts).to_dict()))

    def map_netcdf(self, texts: dict, x: MapAxis, y: MapAxis, time=None) -> bytes:
        """The map's dataset as NetCDF (:func:`flexaero_sym.save_dataset`).

        Parameters
        ----------
        texts : dict
        x, y : MapAxis
        time : float, optional
        """
        from ..sweeps.store import save_dataset

        with tempfile.TemporaryDirectory() as folder:
            path = save_dataset(self.map_dataset(texts, x, y, time), Path(folder) / "map.nc")
            return path.read_bytes()

    def map_png(self, texts: dict, x: MapAxis, y: MapAxis, time=None) -> bytes:
        """The map as a PNG (the figures of ``flexaero reproduce``), the design marked.

        Parameters
        ----------
        texts : dict
        x, y : MapAxis
        time : float, optional
        """
        import matplotlib

        from ..plots import stability_map

        matplotlib.use("Agg")  # as the package's figures: no window, whatever the session's backend
        import matplotlib.pyplot as plt

        ds = self.map_dataset(texts, x, y, time)
        cfg = self.config(texts)
        with _PYPLOT:
            return _map_png(plt, stability_map, ds, x, y, config_name(cfg),
                            (self.design_value(cfg, x.path, time), self.design_value(cfg, y.path, time)))


# pyplot keeps one current figure per process: the server's threads take turns.
_PYPLOT = threading.Lock()


def _map_png(plt, stability_map, ds, x, y, title, design) -> bytes:
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    try:
        stability_map(ax, x.values(), y.values(), ds["max_real_eigenvalue"].values.T, x.path, y.path,
                      f"max Re λ: {title}", log_y=y.log)
        if x.log:
            ax.set_xscale("log")
        ax.plot(*design, "x", color="lime", markersize=12, markeredgewidth=3, label="this design")
        ax.legend(loc="upper right")
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=120)
        return buffer.getvalue()
    finally:
        plt.close(fig)


def explore(cfg=None, *, port: int = 8050, open_browser: bool = True, background: bool | None = None,
            backend=None):
    """Open the interactive explorer of a configuration in the browser.

    In a Jupyter notebook the server runs in a background thread (the call returns, the page
    keeps answering while other cells run; ``server.stop()`` ends it); in a script or at the
    command line it serves until Ctrl-C.

    Parameters
    ----------
    cfg : flexaero_sym.Config, str, pathlib.Path or Mapping, optional
        The design to start from (default: the paper's two-boom craft).
    port : int, optional
        TCP port on 127.0.0.1 (default 8050; 0: any free port).
    open_browser : bool, optional
        Open the page in the default web browser.
    background : bool, optional
        Serve from a thread and return at once (default: only inside a Jupyter kernel).
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists).

    Returns
    -------
    flexaero_sym.explore.server.ExplorerServer
        ``url``, ``app`` and ``stop()``.

    Raises
    ------
    flexaero_sym.OptionalDependencyError
        Without Dash: ``pip install 'flexaero-sym[explore]'``.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> server = fx.explore("paper_2boom_pass", port=0, background=True, open_browser=False)
    >>> server.app.explorer.is_pass
    True
    >>> server.stop()
    """
    from .server import EXPLORE_HINT, serve

    try:
        from .app import create_app
    except ImportError as exc:
        raise OptionalDependencyError(f"the explorer needs Dash and plotly: {EXPLORE_HINT} ({exc})") from exc
    if background is None:
        background = "ipykernel" in sys.modules
    app = create_app(Explorer(default_config() if cfg is None else cfg, backend=backend))
    return serve(app, port=port, open_browser=open_browser, background=background)
