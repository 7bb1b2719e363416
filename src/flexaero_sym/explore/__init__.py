"""See the craft: the explorer in the browser and the animation of a simulated flight.

- :func:`explore`: a local web app (Dash, on 127.0.0.1) with every parameter of a
  configuration as an input, the stability map over two parameters, the eigenvalues and
  mode shapes, the craft drawn to scale at its trim and, for a pass, its timeline.
- :func:`animate`: the craft to scale through :func:`flexaero_sym.simulate` or the
  closed-loop pass :func:`flexaero_sym.simulate_pass`, as a GIF or an MP4.

The modules: :mod:`~flexaero_sym.explore.geometry` (where every part of the craft is),
:mod:`~flexaero_sym.explore.parameters` (the schema as input fields),
:mod:`~flexaero_sym.explore.analysis` (map, eigenvalues, modes),
:mod:`~flexaero_sym.explore.figures` (plotly figures), :mod:`~flexaero_sym.explore.callbacks`
(what the controls do), :mod:`~flexaero_sym.explore.app` (the Dash layout),
:mod:`~flexaero_sym.explore.server` (serving it), :mod:`~flexaero_sym.explore.animation`
(matplotlib frames) and :mod:`~flexaero_sym.explore.commands` (``flexaero explore`` and
``flexaero animate``). Only ``app`` and ``server`` need Dash (the ``explore`` extra).

Examples
--------
>>> import flexaero_sym as fx
>>> server = fx.explore("paper_2boom", port=0, background=True, open_browser=False)
>>> server.url.startswith("http://127.0.0.1:")
True
>>> server.stop()
"""

from __future__ import annotations

import sys

from .animation import animate

__all__ = ["animate", "explore"]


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
    from .server import serve

    if background is None:
        background = "ipykernel" in sys.modules
    return serve(cfg, port=port, open_browser=open_browser, background=background, backend=backend)
