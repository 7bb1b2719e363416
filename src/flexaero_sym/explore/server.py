"""Serving a Dash app on 127.0.0.1: in the foreground (the command line) or in a thread (a notebook).

Which app is served is the caller's: :func:`flexaero_sym.explore` serves the explorer's.

Examples
--------
>>> import dash
>>> server = serve(dash.Dash("example"), port=0, background=True, open_browser=False)
>>> server.url.startswith("http://127.0.0.1:")
True
>>> server.stop()
"""

from __future__ import annotations

import threading
import webbrowser
from dataclasses import dataclass

from ..errors import OptionalDependencyError

__all__ = ["EXPLORE_HINT", "ExplorerServer", "HOST", "serve"]

#: The explorer listens on the loopback interface only: it runs computations on request.
HOST = "127.0.0.1"
#: What to install for the explorer.
EXPLORE_HINT = "pip install 'flexaero-sym[explore]'"


@dataclass
class ExplorerServer:
    """A running server of an app (the explorer's, from :func:`flexaero_sym.explore`).

    Attributes
    ----------
    url : str
        Where the page is, ``http://127.0.0.1:PORT/``.
    app : dash.Dash
        The app served (the explorer's: ``app.explorer`` holds its state).
    thread : threading.Thread or None
        The thread serving it (``None`` after :meth:`stop`, or when served in the foreground).
    """

    url: str
    app: object
    thread: threading.Thread | None
    _server: object = None

    def stop(self) -> None:
        """Stop serving (a background server; the port is free again afterwards).

        Examples
        --------
        >>> import dash
        >>> server = serve(dash.Dash("example"), port=0, background=True, open_browser=False)
        >>> server.stop(); server.thread is None
        True
        """
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
        if self.thread is not None:
            self.thread.join()
            self.thread = None


def _quiet_handler():
    """Werkzeug's request handler without its line per request (the page makes many)."""
    from werkzeug.serving import WSGIRequestHandler

    class QuietHandler(WSGIRequestHandler):
        def log_request(self, code="-", size="-"):
            pass

    return QuietHandler


def serve(app, *, port: int = 8050, open_browser: bool = True, background: bool = False) -> ExplorerServer:
    """Serve a Dash app on ``http://127.0.0.1:port/``.

    Parameters
    ----------
    app : dash.Dash
        The app (its Flask server ``app.server`` is the WSGI application served).
    port : int, optional
        TCP port (0: any free one; the URL says which).
    open_browser : bool, optional
        Open the page in the default web browser.
    background : bool, optional
        Serve from a daemon thread and return at once (a notebook: the page keeps working
        while the kernel runs other cells; :meth:`ExplorerServer.stop` ends it). Otherwise
        serve until interrupted (Ctrl-C), then return.

    Returns
    -------
    ExplorerServer

    Raises
    ------
    flexaero_sym.OptionalDependencyError
        Without Werkzeug (it comes with Dash, the ``explore`` extra).

    Examples
    --------
    >>> import dash
    >>> server = serve(dash.Dash("example"), port=0, background=True, open_browser=False)
    >>> server.app.title
    'Dash'
    >>> server.stop()
    """
    try:
        from werkzeug.serving import make_server
    except ImportError as exc:
        raise OptionalDependencyError(f"the explorer needs Dash and plotly: {EXPLORE_HINT} ({exc})") from exc

    server = make_server(HOST, port, app.server, threaded=True, request_handler=_quiet_handler())
    running = ExplorerServer(url=f"http://{HOST}:{server.server_port}/", app=app, thread=None, _server=server)
    if open_browser:
        threading.Timer(0.5, webbrowser.open, args=(running.url,)).start()
    if background:
        running.thread = threading.Thread(target=server.serve_forever, name="flexaero-explore", daemon=True)
        running.thread.start()
        return running
    print(f"flexaero explore: serving {running.url} (Ctrl-C stops)", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        running.stop()
    return running
