"""See the craft: the explorer in the browser and the animation of a simulated flight.

- :func:`explore`: a local web app (Dash, on 127.0.0.1) with every parameter of a
  configuration as an input, the stability map over two parameters, the eigenvalues and
  mode shapes, the craft drawn to scale at its trim and, for a pass, its timeline.
- :func:`animate`: the craft to scale through :func:`flexaero_sym.simulate` or the
  closed-loop pass :func:`flexaero_sym.simulate_pass`, as a GIF or an MP4.

The modules: :mod:`~flexaero_sym.explore.geometry` (where every part of the craft is),
:mod:`~flexaero_sym.explore.parameters` (the schema as input fields),
:mod:`~flexaero_sym.explore.axes` (the map's axes), :mod:`~flexaero_sym.explore.analysis`
(map, eigenvalues, modes), :mod:`~flexaero_sym.explore.figures` (plotly figures),
:mod:`~flexaero_sym.explore.explorer` (what the controls do, and :func:`explore`, which
serves them), :mod:`~flexaero_sym.explore.app` (the Dash layout wired to the explorer),
:mod:`~flexaero_sym.explore.server` (serving a Dash app) and
:mod:`~flexaero_sym.explore.animation` (matplotlib frames). Only ``figures``, ``app`` and
``server`` need plotly and Dash (the ``explore`` extra), and only when called.

Examples
--------
>>> import flexaero_sym as fx
>>> server = fx.explore("paper_2boom", port=0, background=True, open_browser=False)
>>> server.url.startswith("http://127.0.0.1:")
True
>>> server.stop()
"""

from __future__ import annotations

from .animation import animate
from .explorer import explore

__all__ = ["animate", "explore"]
