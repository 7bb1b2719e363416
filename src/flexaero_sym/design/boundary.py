"""Stability boundaries α(x, y) = 0 in a box, traced by pseudo-arclength continuation.

The plane is mapped to the unit square, each axis linearly or logarithmically. A coarse
scan (one stacked batch of ``nx × ny`` points) brackets α = 0 on the grid's edges; each
bracket not yet crossed by a traced curve is refined to a point on the curve (Newton on
the edge, safeguarded by bisection) and the curve is followed both ways from it:

* predictor: a step ``h`` along the unit tangent (perpendicular to ∇α, oriented as before);
* corrector: Newton on ``[α(u), t·(u − u_pred)] = 0`` with the exact gradient of the
  critical eigenvalue (finite differences of the kernels where no ∂/∂p kernel exists),
  until ``|α| ≤ tolerance × ρ(A)`` (ρ the spectral radius: the local eigenvalue scale);
* step control: halve ``h`` when the corrector does not converge in a few iterations or the
  tangent turns by more than ``MAX_TURN``; grow it after an easy step, up to ``max_step``;
* a step that would leave the box is replaced by the curve's crossing of the box edge
  (Newton along the edge, the point on the edge exactly) and ends the branch; a curve that
  comes back to its start is closed.

α is the maximum over eigenvalues: where another mode becomes critical the curve has a
corner. The tracer reaches it with shrinking steps; a corrected point whose critical
eigenvalue changed kind (real ↔ complex) or frequency (by more than ``SWITCH_JUMP``) from
the previous point is marked a *switch* point. Where the steps cannot round the corner (the
old mode's crossing function stays zero along its own curve, which runs on inside the
unstable region: two divergences crossing), the tracer scans a small circle around the last
point for the crossing of α = 0 that goes on, seeds there and carries on (a switch point; the
polyline cuts the corner by at most the circle's radius, ``CORNER_RADII`` × ``min_step``). Near a divergence the corrector works on a
smooth function of the two smallest eigenvalues instead of α (which has a square-root
branch where the lightly damped pitch pair turns real; ``Critical.crossing_function``).

What the scan can miss: closed curves (islands of stability or instability) inside one
cell that cross no grid edge, two crossings of one edge (curves closer than a cell), and
tangencies (α touching 0 without changing sign). ``BoundaryResult.notes`` says the cell size.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInputError
from ..validation import integer
from .evaluation import Critical, Evaluator
from .roots import refine_crossing

#: The tangent may turn this much (radians) in one accepted step.
MAX_TURN = np.radians(20.0)
#: Corrector iterations before the step is halved.
MAX_CORRECTOR = 6
#: A change of the critical frequency by more than this fraction between neighbouring
#: points means another mode became critical (a switch point).
SWITCH_JUMP = 0.1
#: Points per curve before the tracer gives up (a safeguard, reported).
MAX_POINTS = 4000
#: Past a corner: the radii (in ``min_step``) of the circles scanned around the last point,
#: their samples, and the corners one branch may pass.
CORNER_RADII = (4.0, 16.0)
CORNER_SAMPLES = 32
MAX_SWITCHES = 20


@dataclass
class _Axis:
    path: str
    lo: float
    hi: float
    scale: str

    def value(self, u):
        u = np.asarray(u, dtype=float)
        return self.lo * (self.hi / self.lo) ** u if self.scale == "log" else self.lo + u * (self.hi - self.lo)

    def derivative(self, u):
        """dx/du."""
        return self.value(u) * np.log(self.hi / self.lo) if self.scale == "log" else self.hi - self.lo


def _axis(spec, scale) -> _Axis:
    try:
        path, lo, hi = spec
        lo, hi = float(lo), float(hi)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"an axis is (path, lo, hi), got {spec!r}") from exc
    if not lo < hi:
        raise InvalidInputError(f"{path}: the axis needs lo < hi, got ({lo:g}, {hi:g})")
    if scale is None:
        scale = "log" if lo > 0 and hi / lo >= 100 else "linear"
    if scale not in ("linear", "log"):
        raise InvalidInputError(f"{path}: scale must be 'linear' or 'log', got {scale!r}")
    if scale == "log" and lo <= 0:
        raise InvalidInputError(f"{path}: scale 'log' needs lo > 0, got {lo:g}")
    return _Axis(str(path), lo, hi, scale)


@dataclass
class _Point:
    u: np.ndarray  # unit-square coordinates
    critical: Critical
    chain: np.ndarray  # dx/du per axis
    iterations: int = 0
    switch: bool = False

    @property
    def alpha(self) -> float:
        return self.critical.eigenvalue.real

    @property
    def eigenvalue(self) -> complex:
        return self.critical.eigenvalue

    @property
    def scale(self) -> float:
        return self.critical.scale

    @property
    def kind(self) -> str:
        return self.critical.kind

    def function(self, kind: str):
        """The crossing function of that kind (see ``Critical.crossing_function``) and its u-gradient."""
        value, gradient = self.critical.crossing_function(kind)
        return value, gradient * self.chain

    def tangent(self, kind: str, previous=None) -> np.ndarray:
        g = self.function(kind)[1]
        t = np.array([-g[1], g[0]]) / np.hypot(*g)
        return -t if previous is not None and t @ previous < 0 else t


@dataclass(frozen=True)
class BoundaryResult:
    """The curves α = 0 in a box, point by point, with the cost and what the scan can miss.

    Attributes
    ----------
    x_path, y_path : str
    x_scale, y_scale : str
    curves : list of dict
        Per curve: ``x``, ``y`` (configuration units), ``kind`` (``"divergence"`` /
        ``"flutter"`` per point), ``alpha`` (1/s), ``scale`` (spectral radius, 1/s),
        ``eigenvalue`` (complex), ``switch`` (bool), ``closed``, ``ends`` (why each end stopped).
    evaluations : int
        Model evaluations: scan + seeds + continuation.
    scan : dict
        The coarse scan: ``x``, ``y`` (1-D) and ``alpha`` (ny, nx), ``evaluations``.
    derivative : str
        ``"exact"`` or ``"finite_difference"``.
    tolerance : float
        Every point has ``|α| ≤ tolerance × scale``.
    notes : list of str
    """

    x_path: str
    y_path: str
    x_scale: str
    y_scale: str
    curves: list
    evaluations: int
    scan: dict
    derivative: str
    tolerance: float
    notes: list = field(default_factory=list)

    def to_json(self) -> dict:
        """``curves`` (``x``, ``y``, ``kind`` lists) and ``evaluations``: ``flexaero boundary --json``."""
        return {"curves": [{"x": [float(v) for v in c["x"]], "y": [float(v) for v in c["y"]],
                            "kind": list(c["kind"])} for c in self.curves],
                "evaluations": int(self.evaluations)}

    def to_dataset(self):
        """The points as an :class:`xarray.Dataset` over dimension ``point`` (``curve`` says which curve)."""
        import xarray as xr

        def column(key, dtype=float):
            parts = [np.asarray(c[key], dtype=dtype) for c in self.curves]
            return np.concatenate(parts) if parts else np.array([], dtype=dtype)

        lam = column("eigenvalue", complex)
        curve = np.concatenate([np.full(len(c["x"]), i) for i, c in enumerate(self.curves)]) \
            if self.curves else np.array([], dtype=int)
        data = {
            "x": ("point", column("x"), {"long_name": self.x_path}),
            "y": ("point", column("y"), {"long_name": self.y_path}),
            "curve": ("point", curve, {"long_name": "index of the curve"}),
            "kind": ("point", column("kind", str), {"long_name": "divergence (real eigenvalue) or flutter (pair)"}),
            "switch": ("point", column("switch", bool), {"long_name": "another mode became critical here"}),
            "alpha": ("point", column("alpha"), {"units": "1/s", "long_name": "spectral abscissa at the point"}),
            "eigenvalue_scale": ("point", column("scale"), {"units": "1/s", "long_name": "spectral radius"}),
            "eigenvalue_real": ("point", lam.real, {"units": "1/s"}),
            "eigenvalue_imag": ("point", lam.imag, {"units": "rad/s"}),
        }
        attrs = {"x_path": self.x_path, "y_path": self.y_path, "x_scale": self.x_scale, "y_scale": self.y_scale,
                 "evaluations": int(self.evaluations), "derivative": self.derivative,
                 "tolerance": self.tolerance, "notes": "\n".join(self.notes)}
        return xr.Dataset(data, attrs=attrs)

    def save(self, path):
        """Write the points as NetCDF (``.nc``) or CSV (``.csv``, one row per point).

        Parameters
        ----------
        path : str or pathlib.Path
            Output file.
        """
        from pathlib import Path

        path = Path(path)
        ds = self.to_dataset()
        if path.suffix.lower() == ".nc":
            ds.to_netcdf(path)
        elif path.suffix.lower() == ".csv":
            ds.to_dataframe().to_csv(path)
        else:
            raise InvalidInputError(f"{path}: use .nc (NetCDF) or .csv")
        return path


class _Tracer:
    def __init__(self, ev: Evaluator, axes, tolerance, step, max_step, min_step):
        self.ev, self.axes = ev, axes
        self.tolerance, self.step, self.max_step, self.min_step = tolerance, step, max_step, min_step

    def values(self, u):
        u = np.asarray(u, dtype=float)
        return np.stack([self.axes[0].value(u[..., 0]), self.axes[1].value(u[..., 1])], axis=-1)

    def point(self, u) -> _Point:
        chain = np.array([self.axes[0].derivative(u[0]), self.axes[1].derivative(u[1])])
        return _Point(np.array(u, dtype=float), self.ev.critical(self.values(u)), chain)

    def converged(self, pt: _Point) -> bool:
        return abs(pt.alpha) <= self.tolerance * pt.scale

    def correct(self, u, row, rhs, kind):
        """Newton on [f(u), row·u − rhs] = 0 from u (f the crossing function of ``kind``),
        then the other kind's function if that fails; None when neither converges to α = 0.
        With ``row`` a unit vector (a box edge) the point is on that edge exactly."""
        for attempt in (kind, "flutter" if kind == "divergence" else "divergence"):
            pt = self._newton(u, row, rhs, attempt)
            if pt is not None:
                return pt
        return None

    def _newton(self, u, row, rhs, kind):
        u = np.array(u, dtype=float)
        # on a box edge (row = a unit vector) the iterates sit on it exactly, not to rounding
        edge = int(np.argmax(row)) if np.count_nonzero(row) == 1 and row.max() == 1.0 else None
        for iteration in range(1, MAX_CORRECTOR + 1):
            if np.any(u < -1e-12) or np.any(u > 1 + 1e-12):
                return None
            pt = self.point(np.clip(u, 0.0, 1.0))
            pt.iterations = iteration
            value, gradient = pt.function(kind)
            if self.converged(pt) and abs(row @ pt.u - rhs) <= 1e-12:
                return pt
            jac = np.array([gradient, row])
            if not np.all(np.isfinite(jac)) or abs(np.linalg.det(jac)) < 1e-14 * np.abs(jac).max() ** 2:
                return None
            u = pt.u + np.linalg.solve(jac, [-value, rhs - row @ pt.u])
            if edge is not None:
                u[edge] = rhs
        return None

    def on_edge(self, u_start, t, h, kind):
        """The crossing of the box edge the step u + h t would pass, or None."""
        target = u_start + h * t
        outside = [(k, 0.0 if target[k] < 0 else 1.0) for k in range(2) if target[k] < 0 or target[k] > 1]
        if not outside:
            return None
        # The edge reached first.
        k, e = min(outside, key=lambda ke: (ke[1] - u_start[ke[0]]) / t[ke[0]])
        guess = u_start + (e - u_start[k]) / t[k] * t
        guess[k] = e
        row = np.zeros(2)
        row[k] = 1.0
        return self.correct(np.clip(guess, 0, 1), row, e, kind)

    @staticmethod
    def same_branch(old: _Point, new: _Point) -> bool:
        """Whether new's critical eigenvalue continues old's: the same kind, and a frequency
        within ``SWITCH_JUMP`` (relative) of the previous one."""
        jump = abs(abs(new.eigenvalue.imag) - abs(old.eigenvalue.imag))
        return old.kind == new.kind and jump <= SWITCH_JUMP * max(abs(old.eigenvalue.imag), abs(new.eigenvalue.imag),
                                                                  1e-300)

    def branch(self, start: _Point, direction: float):
        """Points from start along ±tangent until the box edge, a closed loop, or a step underflow."""
        points = [start]
        t = direction * start.tangent(start.kind)
        h = self.step
        switches = 0
        while len(points) < MAX_POINTS:
            last = points[-1]
            edge = self.on_edge(last.u, t, h, last.kind)
            if edge is not None:
                edge.switch = not self.same_branch(last, edge)
                points.append(edge)
                return points, "box edge", False
            target = last.u + h * t
            pt = self.correct(target, t, t @ target, last.kind)
            turn = np.arccos(np.clip(pt.tangent(pt.kind, t) @ t, -1, 1)) if pt is not None else np.inf
            if pt is None or (turn > MAX_TURN and h > 2 * self.min_step):
                h *= 0.5
                if h < self.min_step:
                    corner = self.past_corner(last, t) if switches < MAX_SWITCHES else None
                    if corner is None:
                        return points, f"step below {self.min_step:g} (a cusp or a degenerate point)", False
                    switches += 1
                    pt, t, h = corner, corner.tangent(corner.kind, corner.u - last.u), self.step
                    pt.switch = True
                    points.append(pt)
                continue
            pt.switch = not self.same_branch(last, pt)
            points.append(pt)
            if len(points) > 3 and np.linalg.norm(pt.u - start.u) < h and (start.u - pt.u) @ t > 0:
                points.append(start)
                return points, "closed", True
            t = pt.tangent(pt.kind, t)
            h = min(self.max_step, h * 1.5) if pt.iterations <= 3 else h
        return points, f"{MAX_POINTS} points", False

    def past_corner(self, last: _Point, t: np.ndarray):
        """Where the curve goes on past a corner the steps cannot round, or None.

        At a corner of α = 0 another mode becomes critical: the crossing function of the old
        one stays zero along its own curve, now inside the unstable region, and no step
        converges. A circle of ``CORNER_RADII`` × ``min_step`` around the last point is
        scanned (one stacked batch); α = 0 crosses it where the curve came in (nearest −t)
        and where it goes on, the crossing nearest +t, refined as a seed on its chord. Samples
        outside the box are left out: a corner by the edge ends the curve there.
        """
        angles = np.arctan2(t[1], t[0]) + np.linspace(0.0, 2 * np.pi, CORNER_SAMPLES, endpoint=False)
        ring = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
        for radius in CORNER_RADII:
            u = last.u + radius * self.min_step * ring
            inside = np.all((u >= 0) & (u <= 1), axis=-1)
            alpha = np.full(len(u), np.nan)
            alpha[inside] = self.ev.abscissa(self.values(u[inside]))
            after = np.roll(np.arange(len(u)), -1)
            crossings = [j for j in range(len(u)) if alpha[j] * alpha[after[j]] < 0]
            if len(crossings) < 2:
                continue
            # angle of each crossing from the forward direction, in (−π, π]
            offset = np.angle(np.exp(2j * np.pi * (np.array(crossings) + 0.5) / CORNER_SAMPLES))
            incoming = int(np.argmax(np.abs(offset)))
            j = crossings[min((c for c in range(len(crossings)) if c != incoming), key=lambda c: abs(offset[c]))]
            pt = self.seed(u[j], u[after[j]], alpha[j], alpha[after[j]])
            if pt is not None:
                return pt
        return None

    def seed(self, a, b, fa, fb):
        """The point of the curve on the segment a–b (α changes sign along it), or None."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        stable_s = 1.0 if fa > 0 else 0.0
        unstable = self.point(a if fa > 0 else b)
        for kind in dict.fromkeys((unstable.kind, "flutter")):
            def along(s, kind=kind):
                pt = self.point(a + s * (b - a))
                value, gradient = pt.function(kind)
                return value, gradient @ (b - a), pt

            f_unstable, f_stable = unstable.function(kind)[0], along(stable_s)[0]
            if f_unstable * f_stable < 0:
                fa_s, fb_s = (f_unstable, f_stable) if fa > 0 else (f_stable, f_unstable)
                _, start, _, _ = refine_crossing(along, 0.0, 1.0, fa_s, fb_s, 1e-13)
                if self.converged(start):
                    return start
        return None


def _crosses(polyline: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether the polyline (m, 2) crosses the segment a–b."""
    if len(polyline) < 2:
        return False
    p, q = polyline[:-1], polyline[1:]

    def side(o, s, e):
        return (e[..., 0] - s[..., 0]) * (o[..., 1] - s[..., 1]) - (e[..., 1] - s[..., 1]) * (o[..., 0] - s[..., 0])

    d1, d2 = side(p, a, b), side(q, a, b)
    d3, d4 = side(a, p, q), side(b, p, q)
    return bool(np.any((d1 * d2 <= 0) & (d3 * d4 <= 0)))


def stability_boundary(cfg, x, y, scale=(None, None), *, resolution=(12, 12), tolerance: float = 1e-10,
                       step: float = 0.02, max_step: float = 0.08, min_step: float = 1e-4,
                       backend: str | None = None) -> BoundaryResult:
    """Every curve α = 0 (spectral abscissa) crossing a box, by pseudo-arclength continuation.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration (planar or spatial; a pass: ``cfg.at_time(t, frozen=True)``).
    x, y : tuple
        ``(path, lo, hi)`` of each axis, configuration units.
    scale : tuple of {"linear", "log", None}
        Each axis' scaling of the continuation (None: log for 0 < lo, hi/lo ≥ 100).
    resolution : tuple of int
        ``(nx, ny)`` points of the coarse scan that finds the starting points.
    tolerance : float
        Every returned point has ``|α| ≤ tolerance × ρ(A)`` (spectral radius); the default is
        ten times below 1e-9, so another model's round-off does not tip a point's sign.
    step, max_step, min_step : float
        Initial, largest and smallest continuation step in the unit square.
    backend : {"c", "numpy"}, optional
        Kernel backend.

    Returns
    -------
    BoundaryResult

    Raises
    ------
    InvalidInputError
        For a bad axis, scale or resolution.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_4boom")
    >>> result = fx.stability_boundary(cfg, x=("boom_defaults.hinge[0]", -3.0, -0.5),
    ...                                y=("body.aero_center[0]", -0.2, 0.8), resolution=(5, 5))
    >>> len(result.curves) >= 1
    True
    """
    scale = (scale, scale) if isinstance(scale, str) or scale is None else tuple(scale)
    axes = (_axis(x, scale[0]), _axis(y, scale[1]))
    nx, ny = (integer(n, "resolution", minimum=2) for n in resolution)
    ev = Evaluator(cfg, [axes[0].path, axes[1].path], backend,
                   widths=[axes[0].hi - axes[0].lo, axes[1].hi - axes[1].lo])
    tracer = _Tracer(ev, axes, tolerance, step, max_step, min_step)
    gu, gv = np.linspace(0, 1, nx), np.linspace(0, 1, ny)
    U = np.stack(np.meshgrid(gu, gv), axis=-1)  # (ny, nx, 2)
    alpha = ev.abscissa(tracer.values(U).reshape(-1, 2)).reshape(ny, nx)
    scan = {"x": axes[0].value(gu), "y": axes[1].value(gv), "alpha": alpha, "evaluations": ev.evaluations}
    seeds = []  # grid edges with a sign change: (a, b, alpha_a, alpha_b)
    for j in range(ny):
        for i in range(nx):
            for dj, di in ((0, 1), (1, 0)):
                if j + dj < ny and i + di < nx and alpha[j, i] * alpha[j + dj, i + di] < 0:
                    seeds.append((U[j, i], U[j + dj, i + di], alpha[j, i], alpha[j + dj, i + di]))
    notes = [f"coarse scan {nx} x {ny} (cell {1 / (nx - 1):.3g} x {1 / (ny - 1):.3g} of the unit square): "
             "closed curves inside one cell, two crossings of one cell edge and tangencies can be missed"]
    if np.isnan(alpha).any():
        notes.append(f"{int(np.isnan(alpha).sum())} scan points are edge-on (not linearized)")
    curves = []
    for a, b, fa, fb in seeds:
        if any(_crosses(c["_u"], a, b) for c in curves):
            continue

        start = tracer.seed(a, b, fa, fb)
        if start is None:
            notes.append(f"no point of α = 0 converged on the grid edge {tracer.values(a)}–{tracer.values(b)}")
            continue
        forward, end_f, closed = tracer.branch(start, +1.0)
        ends = [end_f]
        points = forward
        if not closed:
            backward, end_b, _ = tracer.branch(start, -1.0)
            points = backward[::-1] + forward[1:]
            ends = [end_b, end_f]
        curves.append(_curve(points, tracer, ends, closed))
    bad = [c for c in curves if np.any(np.abs(c["alpha"]) > tolerance * np.asarray(c["scale"]))]
    if bad:
        notes.append(f"{len(bad)} curve(s) hold points above the tolerance (starting points on a degenerate edge)")
    for c in curves:
        c.pop("_u")
    return BoundaryResult(axes[0].path, axes[1].path, axes[0].scale, axes[1].scale, curves, ev.evaluations, scan,
                          ev.derivative, tolerance, notes)


def _curve(points, tracer, ends, closed) -> dict:
    u = np.array([p.u for p in points])
    xy = tracer.values(u)
    return {"x": xy[:, 0].tolist(), "y": xy[:, 1].tolist(), "kind": [p.kind for p in points],
            "alpha": [p.alpha for p in points], "scale": [p.scale for p in points],
            "eigenvalue": [p.eigenvalue for p in points], "switch": [bool(p.switch) for p in points],
            "closed": closed, "ends": ends, "_u": u}


__all__ = ["BoundaryResult", "stability_boundary"]
