"""The explorer's plotly figures: stability map, eigenvalues, mode shape, the craft, the pass.

Every figure is a plain ``plotly.graph_objects.Figure`` built from numbers the analysis
gives (:mod:`flexaero_sym.explore.analysis`); the raw values ride along in the traces (the
map's ``customdata`` holds max Re λ itself, its colour a compressed copy), so that what the
page shows can be read back exactly.

Examples
--------
>>> import flexaero_sym as fx
>>> from flexaero_sym.explore.analysis import design_point
>>> fig = eigenvalue_figure(design_point(fx.load_config("paper_2boom")))
>>> [trace.name for trace in fig.data]
['eigenvalues', 'least stable']
"""

from __future__ import annotations

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from .geometry import CraftGeometry, segments

__all__ = ["boundary_traces", "craft_figure", "eigenvalue_figure", "map_colour", "map_figure", "mode_figure",
           "timeline_figure"]

# Growth rates span decades on both sides of 0; the colour follows sign(α) log10(1 + |α| / this).
_COLOUR_SCALE = 1e-6
_MARGIN = dict(l=60, r=40, t=50, b=50)
# The tool bar stands at the right edge, clear of the titles.
_MODEBAR = dict(orientation="v")


def map_colour(growth) -> np.ndarray:
    """The colour value of growth rates α (1/s), in [−1, 1], 0 at α = 0.

    ``c = sign(α) log10(1 + |α| / 1e-6)`` scaled by its largest magnitude on each side of 0
    separately, so that the stable and the unstable side each span their half of the colour
    scale (the rates of the two sides differ by decades).

    Parameters
    ----------
    growth : array_like

    Examples
    --------
    >>> map_colour([-1e-6, -0.5e-6, 0.0, 9e-6]).round(6).tolist()
    [-1.0, -0.584963, 0.0, 1.0]
    """
    growth = np.asarray(growth, dtype=float)
    colour = np.sign(growth) * np.log10(1 + np.abs(growth) / _COLOUR_SCALE)
    for side in (colour > 0, colour < 0):
        if side.any():
            colour[side] /= np.abs(colour[side]).max()
    return colour


def _label(path: str) -> str:
    return "pair neutral angle ±θ_o (deg)" if path == "pair.neutral_angle" else path


def map_figure(ds, x, y, design: tuple[float, float] | None = None) -> go.Figure:
    """The stability map: max Re λ over the two axes, its grid contour max Re λ = 0, the design.

    The exact boundary follows in a second step (:func:`boundary_traces`, added to the page's
    figure once traced).

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`flexaero_sym.explore.analysis.stability_map` of the axes ``x``, ``y``.
    x, y : flexaero_sym.explore.axes.MapAxis
    design : (float, float), optional
        The current design's values of the two paths.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> from flexaero_sym.explore.analysis import stability_map
    >>> from flexaero_sym.explore.axes import MapAxis
    >>> axes = MapAxis("pair.neutral_angle", 30, 150, 3), MapAxis("body.area", 1, 10, 2)
    >>> fig = map_figure(stability_map(fx.load_config("paper_2boom"), *axes), *axes)
    >>> np.shape(fig.data[0].customdata)
    (2, 3)
    """
    growth = np.asarray(ds["max_real_eigenvalue"].values, dtype=float).T  # rows: y, columns: x
    finite = growth[np.isfinite(growth)]  # edge-on points have no linear model (NaN, left blank)
    low, high = (finite.min(), finite.max()) if finite.size else (0.0, 0.0)
    xs, ys = x.values(), y.values()
    fig = go.Figure()
    # Only customdata must read back exactly; the colour and the grid contour go to the page as
    # float32 (half the bytes of the figure's largest arrays).
    fig.add_trace(go.Heatmap(
        x=xs, y=ys, z=map_colour(growth).astype(np.float32), customdata=growth, name="max Re λ", zmid=0.0, zmin=-1.0, zmax=1.0,
        colorscale="RdBu_r", colorbar=dict(title="max Re λ (1/s)", tickvals=[-1, 0, 1],
                                           ticktext=[f"{low:.2g}", "0", f"{high:.2g}"]),
        hovertemplate=f"{x.path} = %{{x:.4g}}<br>{y.path} = %{{y:.4g}}<br>max Re λ = %{{customdata:.4e}} 1/s"
                      "<extra></extra>"))
    if low < 0 < high:
        fig.add_trace(go.Contour(x=xs, y=ys, z=growth.astype(np.float32), name="max Re λ = 0 (grid)", showscale=False,
                                 contours=dict(start=0.0, end=0.0, size=1.0, coloring="none"),
                                 line=dict(color="black", width=2), hoverinfo="skip", showlegend=True))
    if design is not None:
        fig.add_trace(go.Scatter(x=[design[0]], y=[design[1]], mode="markers", name="this design",
                                 marker=dict(symbol="x", size=14, color="lime", line=dict(color="black", width=2))))
    fig.update_layout(title="Stability map (blue stable, red unstable)", margin=_MARGIN, modebar=_MODEBAR,
                      legend=dict(orientation="h", y=-0.2), uirevision=f"{x.path}|{y.path}")
    fig.update_xaxes(title=_label(x.path), type="log" if x.log else "linear")
    fig.update_yaxes(title=_label(y.path), type="log" if y.log else "linear")
    return fig


def boundary_traces(curves) -> list[dict]:
    """The exact boundary as plotly line traces (plain dicts: they go into a figure patch).

    Parameters
    ----------
    curves : sequence of (ndarray, ndarray)
        :func:`flexaero_sym.explore.analysis.boundary_curves`.

    Examples
    --------
    >>> traces = boundary_traces([(np.array([1.0, 2.0]), np.array([3.0, 4.0]))])
    >>> traces[0]["name"], traces[0]["x"].tolist()
    ('exact boundary', [1.0, 2.0])
    """
    return [go.Scatter(x=cx, y=cy, mode="lines", line=dict(color="gold", width=2), name="exact boundary",
                       showlegend=k == 0, hoverinfo="skip").to_plotly_json() for k, (cx, cy) in enumerate(curves)]


def eigenvalue_figure(point) -> go.Figure:
    """The design's eigenvalues in the complex plane, the least stable one marked.

    Parameters
    ----------
    point : flexaero_sym.explore.analysis.DesignPoint

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> from flexaero_sym.explore.analysis import design_point
    >>> fig = eigenvalue_figure(design_point(fx.load_config("paper_2boom")))
    >>> len(fig.data[0].x)
    6
    """
    eig = np.asarray(point.eigenvalues)
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=eig.real, y=eig.imag, mode="markers", name="eigenvalues",
                             marker=dict(size=10, color="steelblue"),
                             hovertemplate="Re λ = %{x:.6g}<br>Im λ = %{y:.6g} 1/s<extra>click: mode shape</extra>"))
    if point.least_stable is not None:
        lam = point.least_stable["eigenvalue"]
        fig.add_trace(go.Scatter(x=[lam.real], y=[lam.imag], mode="markers", name="least stable",
                                 marker=dict(size=16, symbol="circle-open", color="crimson", line=dict(width=3)),
                                 hovertemplate=f"{point.least_stable['kind']}<extra>least stable</extra>"))
    fig.add_vline(x=0.0, line=dict(color="grey", dash="dash"))
    where = "" if point.time is None else f" at t = {point.time:+.1f} s (frozen trim)"
    fig.update_layout(title=f"Eigenvalues{where} (click one for its mode)", margin=_MARGIN, modebar=_MODEBAR,
                      showlegend=False)
    fig.update_xaxes(title="Re λ (1/s)", exponentformat="e")
    fig.update_yaxes(title="Im λ (1/s)", exponentformat="e")
    return fig


def mode_figure(shape: dict | None) -> go.Figure:
    """Bars of a mode's amplitude per angle (largest 1), the phase in the labels.

    Parameters
    ----------
    shape : dict or None
        :func:`flexaero_sym.explore.analysis.mode_shape` (``None``: an empty figure asking for a click).

    Examples
    --------
    >>> mode_figure(None).layout.title.text
    'Mode shape: click an eigenvalue'
    """
    fig = go.Figure()
    if shape is None:
        fig.update_layout(title="Mode shape: click an eigenvalue", margin=_MARGIN, modebar=_MODEBAR)
        return fig
    lam = shape["eigenvalue"]
    fig.add_trace(go.Bar(x=shape["names"], y=shape["amplitude"], name="amplitude",
                         text=[f"{p:+.0f}°" for p in shape["phase_deg"]], textposition="outside",
                         marker_color="darkorange"))
    fig.update_layout(title=f"Mode shape of λ = {lam.real:.4g} {'+' if lam.imag >= 0 else '-'} {abs(lam.imag):.4g}j"
                            " (amplitude, phase)", margin=_MARGIN, modebar=_MODEBAR)
    fig.update_yaxes(title="|angle| (largest = 1)", range=[0, 1.25])
    return fig


def craft_figure(geometry: CraftGeometry, title: str = "") -> go.Figure:
    """The craft to scale: hub, struts to the hinges, booms, hinge points, aero centre, the flow.

    Planar: the x–z plane (z up), equal axes. Spatial: a 3-D view in perspective.

    Parameters
    ----------
    geometry : flexaero_sym.explore.geometry.CraftGeometry
    title : str, optional

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> from flexaero_sym.explore.geometry import craft_geometry
    >>> fig = craft_figure(craft_geometry(fx.load_config("paper_2boom"), [0.0, 0.0, 0.0]))
    >>> [trace.name for trace in fig.data]
    ['hub', 'struts', 'booms', 'hinges', 'aero centre', 'centre of mass', 'free stream']
    """
    g = geometry
    origin = np.zeros((len(g.hinges), 3))
    reach = 1.15 * g.extent
    # Free-stream arrows upstream of the craft, pointing along the flow.
    across = [np.array([0, 0, s]) if g.kind == "planar" else np.array([0, s, s]) for s in (-0.5 * reach, 0.5 * reach)]
    starts = np.array([-g.flow * reach * 0.95 + offset for offset in across])
    ends = starts + g.flow * 0.35 * reach
    hub = g.hub_outline
    parts = [
        ("hub", hub[:, 0], hub[:, 1], hub[:, 2], dict(mode="lines", line=dict(color="dimgray", width=4))),
        ("struts", *segments(origin, g.hinges).T, dict(mode="lines", line=dict(color="gray", width=2, dash="dot"))),
        ("booms", *segments(g.hinges, g.tips).T, dict(mode="lines", line=dict(color="royalblue", width=6))),
        ("hinges", g.hinges[:, 0], g.hinges[:, 1], g.hinges[:, 2],
         dict(mode="markers", marker=dict(size=8, color="black"))),
        ("aero centre", [g.aero_center[0]], [g.aero_center[1]], [g.aero_center[2]],
         dict(mode="markers", marker=dict(size=10, color="crimson", symbol="diamond"))),
        ("centre of mass", [0.0], [0.0], [0.0],
         dict(mode="markers", marker=dict(size=8, color="green", symbol="cross"))),
        ("free stream", *segments(starts, ends).T, dict(mode="lines", line=dict(color="skyblue", width=3))),
    ]
    fig = go.Figure()
    for name, px, py, pz, style in parts:
        if g.kind == "planar":
            fig.add_trace(go.Scatter(x=px, y=pz, name=name, **style))
        else:
            if "marker" in style:  # a 3-D marker of the same size looks twice as large
                style["marker"] = {**style["marker"], "size": style["marker"]["size"] // 2}
            fig.add_trace(go.Scatter3d(x=px, y=py, z=pz, name=name, **style))
    if g.kind == "spatial":  # arrow heads of the free stream
        fig.add_trace(go.Cone(x=ends[:, 0], y=ends[:, 1], z=ends[:, 2], u=np.full(2, g.flow[0]),
                              v=np.full(2, g.flow[1]), w=np.full(2, g.flow[2]), sizemode="absolute",
                              sizeref=0.08 * reach, anchor="tip",
                              showscale=False, colorscale=[[0, "skyblue"], [1, "skyblue"]], name="free stream",
                              hoverinfo="skip"))
    if g.kind == "planar":
        for start, end in zip(starts, ends):
            fig.add_annotation(x=end[0], y=end[2], ax=start[0], ay=start[2], xref="x", yref="y", axref="x",
                               ayref="y", showarrow=True, arrowhead=3, arrowsize=1.5, arrowcolor="skyblue", text="")
        fig.update_xaxes(title="x (m), direction of flight →", range=[-reach, reach], zeroline=False)
        fig.update_yaxes(title="z (m)", range=[-reach, reach], scaleanchor="x", scaleratio=1, zeroline=False)
    else:
        axis = dict(range=[-reach, reach])
        fig.update_layout(scene=dict(xaxis=dict(title="x (m)", **axis), yaxis=dict(title="y (m)", **axis),
                                     zaxis=dict(title="z (m)", **axis), aspectmode="cube",
                                     camera=dict(projection=dict(type="perspective"),
                                                 eye=dict(x=1.4, y=-1.6, z=0.9))))
    fig.update_layout(title=title or "The craft to scale", margin=_MARGIN, modebar=_MODEBAR,
                      legend=dict(orientation="h", y=-0.15), uirevision="craft")
    return fig


def timeline_figure(ds, time: float | None = None) -> go.Figure:
    """The pass over time: q̄, altitude, max Re λ and the deflections, a cursor at ``time``.

    Parameters
    ----------
    ds : xarray.Dataset
        :func:`flexaero_sym.flight_pass`.
    time : float, optional
        s from perigee.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass").with_values({"orbit.window": [-60.0, 60.0]})
    >>> fig = timeline_figure(fx.flight_pass(cfg, points=5), 0.0)
    >>> [trace.name for trace in fig.data][:3]
    ['q̄ (Pa)', 'altitude (km)', 'max Re λ (1/s)']
    """
    t = ds["t"].values
    fig = make_subplots(rows=4, cols=1, shared_xaxes=True, vertical_spacing=0.04,
                        subplot_titles=("dynamic pressure q̄ (Pa)", "altitude (km)", "max Re λ (1/s), frozen trim",
                                        "deflection at trim (deg)"))
    fig.add_trace(go.Scatter(x=t, y=ds["dynamic_pressure"].values, name="q̄ (Pa)"), row=1, col=1)
    fig.add_trace(go.Scatter(x=t, y=ds["altitude"].values, name="altitude (km)"), row=2, col=1)
    fig.add_trace(go.Scatter(x=t, y=ds["max_real_eigenvalue"].values, name="max Re λ (1/s)"), row=3, col=1)
    for name in ds["state"].values:
        fig.add_trace(go.Scatter(x=t, y=ds["static_deflection"].sel(state=name).values, name=str(name)), row=4, col=1)
    fig.update_yaxes(type="log", row=1, col=1)
    if time is not None:
        fig.add_vline(x=time, line=dict(color="crimson", width=2))
    fig.update_xaxes(title="t from perigee (s)", row=4, col=1)
    fig.update_layout(height=620, margin=_MARGIN, modebar=_MODEBAR, legend=dict(orientation="h", y=-0.1),
                      title="The pass")
    return fig
