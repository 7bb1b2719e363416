"""The explorer as a Dash app: its layout, and its controls wired to the methods of
:class:`~flexaero_sym.explore.explorer.Explorer`.

Dash because its callbacks are "recompute on change" by construction, it serves its own
JavaScript (nothing comes from a CDN: the explorer works off-line), it runs in a notebook
as well as in a browser tab, and a real browser can drive it in the tests. The server is
Werkzeug's on 127.0.0.1 only, threaded, so a long map never blocks the other panels (each
figure shows a loading indicator while it computes).

Examples
--------
>>> from flexaero_sym.explore.explorer import Explorer
>>> app = create_app(Explorer("paper_2boom"))
>>> app.config.serve_locally
True
"""

from __future__ import annotations

import dash
from dash import ALL, Input, Output, State, dcc, html

from ..errors import FlexaeroError, InvalidInputError
from .axes import DEFAULT_POINTS, MapAxis, default_axes, default_axis
from .parameters import TABLE_TITLES, config_name

__all__ = ["create_app"]

_EXAGGERATION = [1, 2, 5, 10, 20, 50, 100]
_BOX = {"border": "1px solid #ddd", "borderRadius": "6px", "padding": "8px", "margin": "6px"}
_ERROR = {"color": "crimson", "fontSize": "0.85em"}
_SHORT = {"width": "80px", "display": "inline-block"}


def _field_row(field) -> html.Div:
    """One parameter: label, input, unit and range, and the place for its error."""
    # repr: the text reads back as exactly the configuration's value (NaN: the unseeded run)
    value = "" if field.value != field.value else repr(float(field.value))
    return html.Div([
        html.Label(field.label, htmlFor=field.path, title=field.description or field.path,
                   style={"display": "inline-block", "width": "45%", "fontFamily": "monospace"}),
        dcc.Input(id={"type": "param", "path": field.path}, name=field.path, value=value, type="text",
                  debounce=True, style={"width": "30%"}),
        html.Span(f" {field.unit}", style={"fontSize": "0.8em"}),
        html.Div(f"valid: {field.valid}", style={"fontSize": "0.7em", "color": "#777"}),
        html.Div(id={"type": "param-error", "path": field.path}, className="param-error", style=_ERROR),
    ], style={"marginBottom": "4px"})


def _parameter_panel(explorer) -> html.Div:
    groups: dict[str, list] = {}
    for field in explorer.fields:
        groups.setdefault(field.table, []).append(field)
    sections = []
    for table, fields in groups.items():
        title = TABLE_TITLES.get(table) or f"Boom {int(table[6:-1]) + 1} [[booms]]"
        sections.append(html.Details([html.Summary(title, style={"fontWeight": "bold"}),
                                      *[_field_row(f) for f in fields]], open=table in ("body", "booms[0]")))
    return html.Div(sections, style={"width": "24%", "height": "94vh", "overflowY": "auto", **_BOX})


def _axis_controls(name: str, axis: MapAxis, paths: list[str]) -> html.Div:
    return html.Div([
        html.B(f"{name}: "),
        dcc.Dropdown(id=f"{name}-path", options=paths, value=axis.path, clearable=False,
                     style={"width": "260px", "display": "inline-block", "verticalAlign": "middle"}),
        " from ", dcc.Input(id=f"{name}-start", value=f"{axis.start:g}", type="text", debounce=True, style=_SHORT),
        " to ", dcc.Input(id=f"{name}-stop", value=f"{axis.stop:g}", type="text", debounce=True, style=_SHORT),
        dcc.Checklist(id=f"{name}-log", options=["log"], value=["log"] if axis.log else [], inline=True,
                      style={"display": "inline-block", "marginLeft": "8px"}),
    ], style={"margin": "2px"})


def _layout(explorer) -> html.Div:
    x, y = default_axes(explorer.base)
    paths = explorer.map_paths()
    window = explorer.base.orbit["window"] if explorer.is_pass else (0.0, 1.0)
    pass_panel = html.Div([
        html.B("time from perigee (s): "),
        dcc.Slider(id="time", min=window[0], max=window[1], value=0.0 if explorer.is_pass else None,
                   step=(window[1] - window[0]) / 240, marks=None,
                   tooltip={"placement": "bottom", "always_visible": True}),
        dcc.Loading(dcc.Graph(id="timeline")),
    ], style={**_BOX, "display": "block" if explorer.is_pass else "none"})
    return html.Div([
        html.H3(f"flexaero explore — {config_name(explorer.base)}", style={"margin": "4px"}),
        html.Div(id="status", children="design valid", style={"margin": "4px"}),
        dcc.Store(id="design", data={}),
        html.Div([
            _parameter_panel(explorer),
            html.Div([
                html.Div([
                    _axis_controls("x", x, paths), _axis_controls("y", y, paths),
                    html.Span("points per axis: "),
                    dcc.Input(id="points", value=str(DEFAULT_POINTS), type="text", debounce=True, style=_SHORT),
                    html.Button("configuration (TOML)", id="get-toml", style={"marginLeft": "20px"}),
                    html.Button("map (NetCDF)", id="get-netcdf"), html.Button("map (PNG)", id="get-png"),
                    dcc.Download(id="download"),
                    # The spinner covers the map while it is swept, not while the boundary is added to it.
                    dcc.Loading([dcc.Graph(id="map", style={"height": "520px"}), dcc.Store(id="map-drawn")],
                                target_components={"map-drawn": "data"}),
                    html.Div(id="map-note", style={"fontSize": "0.85em"}),
                    dcc.Loading([html.Div(id="boundary-note", style={"fontSize": "0.85em", "minHeight": "1.2em"}),
                                 dcc.Store(id="boundary")], type="dot"),
                ], style=_BOX),
                html.Div([
                    html.Div([dcc.Loading(dcc.Graph(id="eigenvalues")),
                              html.Div(id="least-stable", style={"fontWeight": "bold", "fontSize": "0.9em"})],
                             style={"width": "50%", "display": "inline-block", "verticalAlign": "top"}),
                    html.Div([dcc.Graph(id="mode")],
                             style={"width": "50%", "display": "inline-block", "verticalAlign": "top"}),
                ], style=_BOX),
                html.Div([
                    html.B("deflection exaggeration ×"),
                    dcc.RadioItems(id="exaggeration", options=_EXAGGERATION, value=1, inline=True,
                                   style={"display": "inline-block", "marginLeft": "8px"}),
                    dcc.Loading(dcc.Graph(id="craft", style={"height": "560px"})),
                ], style=_BOX),
                pass_panel,
            ], style={"width": "74%"}),
        ], style={"display": "flex"}),
    ], style={"fontFamily": "sans-serif"})


def _axis(path, start, stop, log, points) -> MapAxis:
    try:
        return MapAxis(path, float(start), float(stop), int(points), log=bool(log))
    except (TypeError, ValueError):
        raise InvalidInputError(f"{path}: the map's range and points must be numbers, got {start!r}..{stop!r}, "
                                f"{points!r} points") from None


def _register(app: dash.Dash, explorer) -> None:
    param = {"type": "param", "path": ALL}
    axes_inputs = [Input(f"{a}-{part}", "value") for a in ("x", "y") for part in ("path", "start", "stop", "log")]

    def texts_of(values, ids):
        return {i["path"]: v for i, v in zip(ids, values)}

    @app.callback(Output({"type": "param-error", "path": ALL}, "children"), Output("design", "data"),
                  Output("status", "children"), Input(param, "value"), State(param, "id"))
    def on_fields(values, ids):
        texts = texts_of(values, ids)
        errors, valid, status = explorer.check_fields(texts)
        return [errors.get(i["path"], "") for i in ids], (texts if valid else dash.no_update), status

    for name in ("x", "y"):
        @app.callback(Output(f"{name}-start", "value"), Output(f"{name}-stop", "value"), Output(f"{name}-log", "value"),
                      Input(f"{name}-path", "value"), prevent_initial_call=True)
        def on_path(path):
            axis = default_axis(explorer.base, path)
            return f"{axis.start:g}", f"{axis.stop:g}", ["log"] if axis.log else []

    def axes(values, points):
        (xp, xa, xb, xl), (yp, ya, yb, yl) = values[:4], values[4:]
        return _axis(xp, xa, xb, xl, points), _axis(yp, ya, yb, yl, points)

    @app.callback(Output("map", "figure"), Output("map-note", "children"), Output("map-drawn", "data"),
                  Input("design", "data"), *axes_inputs, Input("points", "value"), Input("time", "value"))
    def on_map(texts, *rest):
        *values, points, time = rest
        try:
            figure, note = explorer.map_figure(texts, *axes(values, points), time)
        except FlexaeroError as exc:
            return dash.no_update, f"map: {exc}", dash.no_update
        if figure is None:
            return dash.no_update, note, dash.no_update
        return figure, note, {"texts": texts, "axes": values, "points": points, "time": time}

    # The exact boundary takes seconds: it follows the map drawn (what that map was made of rides
    # in map-drawn) and comes back with the map it belongs to. The browser adds it to the figure
    # only if that map is still the one shown: by then another map may have been drawn, and a
    # boundary of the old design must not land on the new map.
    @app.callback(Output("boundary", "data"), Input("map-drawn", "data"), prevent_initial_call=True)
    def on_boundary(drawn):
        try:
            traces, note = explorer.boundary(drawn["texts"], *axes(drawn["axes"], drawn["points"]), drawn["time"])
        except FlexaeroError as exc:
            traces, note = [], f"exact boundary: {exc}"
        return {"drawn": drawn, "traces": traces, "note": note}

    app.clientside_callback(
        """function(boundary, figure, drawn) {
            const skip = window.dash_clientside.no_update;
            if (!boundary || !figure || JSON.stringify(boundary.drawn) !== JSON.stringify(drawn)) {
                return [skip, skip];
            }
            if (!boundary.traces.length) { return [skip, boundary.note]; }
            return [Object.assign({}, figure, {data: figure.data.concat(boundary.traces)}), boundary.note];
        }""",
        Output("map", "figure", allow_duplicate=True), Output("boundary-note", "children"),
        Input("boundary", "data"), State("map", "figure"), State("map-drawn", "data"), prevent_initial_call=True)

    @app.callback(Output("eigenvalues", "figure"), Output("least-stable", "children"), Output("craft", "figure"),
                  Input("design", "data"), Input("time", "value"), Input("exaggeration", "value"))
    def on_design(texts, time, exaggeration):
        return explorer.design_figures(texts, time, exaggeration or 1)

    @app.callback(Output("mode", "figure"), Input("eigenvalues", "clickData"), Input("design", "data"),
                  Input("time", "value"))
    def on_mode(click, texts, time):
        eigenvalue = None
        if click and dash.ctx.triggered_id == "eigenvalues":
            point = click["points"][0]
            eigenvalue = complex(point["x"], point["y"])
        return explorer.mode_figure(texts, time, eigenvalue)

    @app.callback(Output("time", "min"), Output("time", "max"), Output("time", "step"), Input("design", "data"),
                  prevent_initial_call=True)
    def on_window(texts):
        if not explorer.is_pass:
            return dash.no_update, dash.no_update, dash.no_update
        start, end = explorer.config(texts).orbit["window"]
        return start, end, (end - start) / 240

    @app.callback(Output("timeline", "figure"), Input("design", "data"), Input("time", "value"))
    def on_timeline(texts, time):
        figure = explorer.timeline_figure(texts, time)
        return figure if figure is not None else {}

    @app.callback(Output("download", "data"), Input("get-toml", "n_clicks"), Input("get-netcdf", "n_clicks"),
                  Input("get-png", "n_clicks"), State("design", "data"), *[State(i.component_id, "value")
                                                                          for i in axes_inputs],
                  State("points", "value"), State("time", "value"), prevent_initial_call=True)
    def on_download(_toml, _netcdf, _png, texts, *rest):
        *values, points, time = rest
        stem = config_name(explorer.base)
        if dash.ctx.triggered_id == "get-toml":
            return dcc.send_string(explorer.toml_text(texts), f"{stem}_explored.toml")
        x, y = axes(values, points)
        if dash.ctx.triggered_id == "get-netcdf":
            return dcc.send_bytes(explorer.map_netcdf(texts, x, y, time), f"{stem}_map.nc")
        return dcc.send_bytes(explorer.map_png(texts, x, y, time), f"{stem}_map.png")


def create_app(explorer) -> dash.Dash:
    """The Dash app of an explorer's state: its layout, its controls wired to the explorer's methods.

    Serve it with :func:`flexaero_sym.explore`.

    Parameters
    ----------
    explorer : flexaero_sym.explore.explorer.Explorer
        The design to start from and the caches behind the page.

    Returns
    -------
    dash.Dash
        Its Flask server is ``app.server``.
    """
    app = dash.Dash(__name__, title="flexaero explore", serve_locally=True, update_title=None)
    app.layout = _layout(explorer)
    app.explorer = explorer  # the state behind the page, for a notebook or a test to inspect
    _register(app, explorer)
    return app

