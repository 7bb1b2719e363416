"""Controllers for the wheel torque: designs as values, saved to and loaded from files.

A :class:`Controller` is a plain value — the law, its gains, the design point (the
configuration, the values that were changed, the operating point, the dynamic pressure)
and the units — that is saved to and loaded from TOML or JSON (:meth:`Controller.save`,
:func:`load_controller`), so analyses run on a design made earlier.  Every law is also
written as one linear compensator on the measurements ``y = C_m x``::

    ξ̇ = A_c ξ + B_c y,      u = C_c ξ + D_c y,

which is what the closed-loop eigenvalues, the loop transfer and the sweeps use.

Laws (``design_controller(cfg, method=...)``)

``"pd"``
    Collocated hub law ``u = −k_p (θ_b − θ_ref) − k_d θ̇_b`` on ``y = [θ_b, θ̇_b]``; from
    ``k_p, k_d`` or from a ``bandwidth`` ω (rad/s) and ``damping_ratio`` ζ with the
    rigid-body inertia ``J = M(θ_op)[0, 0]`` (the whole craft, booms locked, about the
    system centre of mass): ``k_p = J ω²``, ``k_d = 2 ζ ω J``.
``"lqr"``
    Full-state ``u = −K (x − x_op)`` with ``K = R⁻¹ Bᵀ P`` and ``P`` from
    :func:`scipy.linalg.solve_continuous_are` refined by Newton–Kleinman steps
    (:func:`scipy.linalg.solve_continuous_lyapunov`); ``q_diag``/``Q`` and ``r`` in SI units
    (rad, rad/s, N m), default Bryson weights ``Q_ii = 1/x_max,i²``, ``R = 1/u_max²``
    from the allowed excursions (:data:`BRYSON_DEFAULTS`).
``"lqg"``
    The LQR gain plus a steady-state Kalman filter on the hub measurements only
    (``y = [θ_b, θ̇_b]``): process noise of intensity ``process_noise`` ((N m)² s) entering
    with the wheel torque (``G = B``), measurement noise intensities
    ``measurement_noise = (V_θ, V_θ̇)`` (rad² s, rad² s⁻¹; default from ``[sensors]``
    standard deviations times ``sample_time``).  ``L = P_e C_mᵀ V⁻¹``.
``"saturating"``
    Nonlinear passivity-based hub law for the saturating wheel (below); its linearization
    inside the limits is the PD law (plus an integrator when ``k_i > 0``).

*The saturating law.*  With ``e = θ_b − θ_ref``, proportional limit ``u_p < u_max``
(default ``u_p = ½ u_max``), the feedforward ``u_ff`` (the wheel torque that holds the hub
at ``θ_ref`` against the aerodynamic torque at the nonlinear trim of the booms, Newton's
method on the generated kernels) and an optional integrator ``ξ`` with back-calculation
anti-windup::

    v     = sat_{u_p}(k_p e) + k_d θ̇_b + k_i ξ,
    u     = wheel_limits(u_ff − sat_{u_max}(v), h_w),
    ξ̇    = e − (v − (u_ff − u)) / (k_i T_aw)

(:func:`saturate`: ``|u| ≤ u_max`` and no torque that drives ``|h_w|`` past ``h_max``).
Stability argument (free space, ``u_ff = 0``, ``k_i = 0``, wheel momentum limit not
reached): take ``V = T + Σ ½ k_n θ_n² + ∫₀^e sat_{u_p}(k_p s) ds`` (kinetic plus spring
energy plus a radially unbounded potential in ``e``).  The dampers and the wheel give
``V̇ = −Σ b_n θ̇_n² + θ̇_b (u + sat_{u_p}(k_p e))``, and with ``a = sat_{u_p}(k_p e)``
(``|a| < u_max``) the term ``θ̇_b (a − sat_{u_max}(a + k_d θ̇_b))`` is ``≤ 0`` because symmetric_clip
is monotone and ``symmetric_clip(a) = a``; it vanishes only at ``θ̇_b = 0``.  So ``V̇ ≤ 0``, and by
LaSalle (``b_n > 0``: on ``V̇ ≡ 0`` all rates vanish, so the springs are relaxed and
``u = −a = 0``) the motion ends at rest with ``e = 0``: global asymptotic stability
whatever the torque limit (``V`` grows linearly in ``|e|``, so it is radially unbounded).  The wheel output ``θ̇_b`` is the
passive (collocated) port of the structure, which is why no boom model enters the law.
In the aeroassist the argument holds locally (aero torques are small, smooth, and
``u_ff`` moves the equilibrium to ``θ_ref``), checked by the closed-loop eigenvalues of
its linearization.  With ``k_p, k_d > 0`` and no saturation this is the PD law, and
``E + ½ k_p θ_b²`` never increases (a test checks it with :func:`flexaero_sym.simulate`).

*Schedules.*  :func:`design_schedule` designs one law on a grid of flight conditions
(e.g. ``atmosphere.density`` values); the gains and compensator matrices are interpolated
element by element, linearly in ``log q̄`` (``q̄ = ½ ρ V²``), and held at the nearest
design outside the grid.  Closed-loop analyses of a batch evaluate each point with the
gains at its own ``q̄``.

Analyses live in their own modules: :mod:`flexaero_sym.control.closed_loop` (closed-loop matrix and
eigenvalues, one configuration or a batch), :mod:`flexaero_sym.control.margins` (gain/phase/disk
margins with the loop broken at the wheel torque), :mod:`flexaero_sym.control.robustness` (the
uncertain plants of docs/theory/control.md §3) and :mod:`flexaero_sym.flight.closed_loop` (the nonlinear
pass with the controller in the loop).

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config()
>>> ctrl = fx.design_controller(cfg, method="lqr")
>>> ctrl.K.shape
(1, 6)
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..plain_data import json_ready
from .. import toml_text
from ..errors import ControllerError
from .actuator import symmetric_clip, saturate

__all__ = [
    "BRYSON_DEFAULTS",
    "CONTROLLER_FORMAT",
    "METHODS",
    "Controller",
    "load_controller",
]

#: Laws of :func:`design_controller`.
METHODS = ("pd", "lqr", "lqg", "saturating")
#: ``format`` key of a saved controller.
CONTROLLER_FORMAT = "flexaero-controller/1"
#: Allowed excursions behind the default Bryson weights (deg, deg/s, N m).
BRYSON_DEFAULTS = {"hub_angle_deg": 1.0, "boom_angle_deg": 5.0, "hub_rate_deg_s": 0.1,
                   "boom_rate_deg_s": 1.0, "torque": 1.0}


# --------------------------------------------------------------------------- helpers


# --------------------------------------------------------------------------- the value


@dataclass(frozen=True, eq=False)
class Controller:
    """A controller design: law, gains, compensator, design point, units (and schedule).

    Attributes
    ----------
    method : str
        ``"pd"``, ``"lqr"``, ``"lqg"`` or ``"saturating"``.
    state_names : tuple of str
        The plant state the design is for (``theta_b, theta_1.., theta_dot_b, ..``).
    measurements : tuple of str
        Names of ``y``: the full state, or ``("theta_b", "theta_dot_b")``.
    K : ndarray, shape (1, n)
        State-feedback gain (``u = −K x``; for PD/saturating ``[k_p, 0.., k_d, 0..]``).
    L : ndarray, shape (n, 2) or None
        Kalman gain (LQG only).
    compensator : dict
        ``A`` (n_c, n_c), ``B`` (n_c, n_y), ``C`` (1, n_c), ``D`` (1, n_y) of the linear
        compensator on ``y = measurement_matrix @ x`` (deviations from the operating point).
    measurement_matrix : ndarray, shape (n_y, n)
    gains : dict
        Law-specific scalars (``k_p``, ``k_d``, ``k_i``, ``theta_ref``, ``max_torque``, ...).
    weights : dict
        The design inputs actually used (``Q``, ``R``, noise intensities, ...).
    design_point : dict
        ``config`` (plain TOML layout), ``config_source``, ``values`` (paths changed for
        this design), ``operating_point``, ``x_op``, ``density``, ``speed``,
        ``dynamic_pressure``, ``backend``.
    units : dict
        Units of the gains.
    schedule : tuple of Controller
        Designs at flight conditions sorted by dynamic pressure (empty: not scheduled).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> ctrl = fx.design_controller(fx.default_config(), method="pd", k_p=30.0, k_d=800.0)
    >>> ctrl.compensator["D"].tolist(), ctrl.measurements
    ([[-30.0, -800.0]], ('theta_b', 'theta_dot_b'))
    """

    method: str
    state_names: tuple
    measurements: tuple
    K: np.ndarray
    L: np.ndarray | None
    compensator: dict
    measurement_matrix: np.ndarray
    gains: dict = field(default_factory=dict)
    weights: dict = field(default_factory=dict)
    design_point: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    schedule: tuple = ()

    # ------------------------------------------------------------- properties

    @property
    def n_states(self) -> int:
        """Plant states ``n`` the design is for.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> fx.design_controller(fx.load_config("paper_4boom"), "pd").n_states
        10
        """
        return len(self.state_names)

    @property
    def n_compensator_states(self) -> int:
        """States of the compensator (0 for static laws, ``n`` for LQG).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.default_config()
        >>> fx.design_controller(cfg, "lqr").n_compensator_states, fx.design_controller(cfg, "lqg").n_compensator_states
        (0, 6)
        """
        return int(self.compensator["A"].shape[0])

    @property
    def scheduled(self) -> bool:
        """Whether the gains are scheduled over flight conditions.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> fx.design_controller(fx.default_config(), "lqr").scheduled
        False
        """
        return bool(self.schedule)

    # ------------------------------------------------------------- schedule

    def at(self, qbar: float) -> Controller:
        """The (unscheduled) design at dynamic pressure ``qbar`` (Pa).

        Interpolates ``K``, ``L`` and the compensator matrices element by element,
        linearly in ``log q̄``; nearest design outside the grid.  An unscheduled controller
        returns itself.

        Parameters
        ----------
        qbar : float
            Dynamic pressure q̄, Pa.

        Examples
        --------
        >>> import numpy as np
        >>> import flexaero_sym as fx
        >>> sched = fx.design_schedule(fx.default_config(), "atmosphere.density",
        ...                            [1e-9, 1e-8], method="lqr")
        >>> lo, hi = sched.schedule
        >>> mid = sched.at(np.sqrt(lo.design_point["dynamic_pressure"] * hi.design_point["dynamic_pressure"]))
        >>> bool(np.allclose(mid.K, (lo.K + hi.K) / 2))
        True
        """
        if not self.schedule:
            return self
        mats = self._interpolated(np.asarray(float(qbar)))
        return replace(self, K=mats["K"], L=mats.get("L"),
                       compensator={k: mats[k] for k in "ABCD"}, schedule=(),
                       design_point={**self.design_point, "dynamic_pressure": float(qbar),
                                     "interpolated": True})

    def gains_at(self, qbar) -> dict:
        """The gains at dynamic pressure(s) ``qbar``: ``K``, ``L`` (LQG only) and the
        compensator ``A``..``D``, each with batch shape ``np.shape(qbar)`` in front.

        A schedule interpolates in log q̄ (nearest design outside its range); a fixed design
        gives its own matrices at every ``qbar``, so a caller need not ask which it holds.

        Parameters
        ----------
        qbar : float or array_like
            Dynamic pressure(s), Pa.

        Returns
        -------
        dict of str to numpy.ndarray

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> ctrl = fx.design_controller(fx.default_config(), "lqr")
        >>> ctrl.gains_at([0.1, 0.2])["K"].shape == (2,) + ctrl.K.shape
        True
        """
        qbar = np.asarray(qbar, dtype=float)
        if not self.schedule:
            fixed = {"K": self.K, **({"L": self.L} if self.L is not None else {}),
                     **{k: np.asarray(self.compensator[k]) for k in "ABCD"}}
            return {k: np.broadcast_to(v, qbar.shape + v.shape) for k, v in fixed.items()}
        return self._interpolated(qbar)

    def _interpolated(self, qbar) -> dict:
        """A schedule's ``K``, ``L``, ``A``..``D`` with batch shape ``qbar.shape``."""
        grid = np.log([s.design_point["dynamic_pressure"] for s in self.schedule])
        with np.errstate(divide="ignore"):
            x = np.log(np.asarray(qbar, dtype=float))
        x = np.clip(x, grid[0], grid[-1])  # nearest outside (also q̄ = 0: the lowest design)
        hi = np.clip(np.searchsorted(grid, x, side="right"), 1, len(grid) - 1) if len(grid) > 1 \
            else np.zeros(x.shape, dtype=int)
        lo = np.maximum(hi - 1, 0)
        span = grid[hi] - grid[lo]
        w = np.where(span > 0, (x - grid[lo]) / np.where(span > 0, span, 1.0), 0.0)
        out = {}
        names = ["K"] + (["L"] if self.schedule[0].L is not None else []) + list("ABCD")
        for name in names:
            stack = np.stack([s.K if name == "K" else s.L if name == "L" else s.compensator[name]
                              for s in self.schedule])
            ww = w[(...,) + (None,) * (stack.ndim - 1)]
            out[name] = (1 - ww) * stack[lo] + ww * stack[hi]
        return out

    def matrices(self, qbar=None) -> tuple:
        """``(A_c, B_c, C_c, D_c, C_m)``; batched over ``qbar`` for a schedule.

        Parameters
        ----------
        qbar : float or array_like or None
            Dynamic pressure q̄, Pa, at which a schedule is evaluated (None: an unscheduled design).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> Ac, Bc, Cc, Dc, Cm = fx.design_controller(fx.default_config(), "lqr").matrices()
        >>> Ac.shape, Dc.shape, Cm.shape
        ((0, 0), (1, 6), (6, 6))
        """
        if self.schedule and qbar is not None:
            mats = self._interpolated(np.asarray(qbar, dtype=float))
            return mats["A"], mats["B"], mats["C"], mats["D"], self.measurement_matrix
        c = self.compensator
        return c["A"], c["B"], c["C"], c["D"], self.measurement_matrix

    # ------------------------------------------------------------- the law itself

    def torque(self, x, h_w=0.0, xi=None):
        """Wheel torque of a static law at plant state ``x`` (rad, rad/s), limits applied.

        ``pd`` and ``lqr``: the linear law on ``x − x_op`` (and ``θ_ref``), then
        :func:`saturate` with the ``[actuator]`` limits of the design configuration;
        ``saturating``: the nested
        saturated law of the module docstring with integrator state ``xi`` (default 0).
        LQG needs its estimator state and is not a static law.

        Parameters
        ----------
        x : array_like, shape (n,)
            Plant state, rad and rad/s.
        h_w : float
            Stored wheel momentum, N m s (for the momentum limit).
        xi : float or None
            Integrator state of the saturating law (None: 0).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> ctrl = fx.design_controller(fx.default_config(), "pd", k_p=10.0, k_d=100.0)
        >>> ctrl.torque([0.01, 0, 0, 0.001, 0, 0])
        -0.2
        """
        x = np.asarray(x, dtype=float)
        if self.method == "lqg":
            raise ControllerError("torque(): an LQG law needs its estimator state; use the compensator "
                                  "matrices, or fly it with fx.simulate_pass", "method")
        g = self.gains
        limits = self.design_point.get("config", {}).get("actuator", {})  # left out = unlimited
        u_max = g.get("max_torque", limits.get("max_torque", math.inf))
        h_max = g.get("max_momentum", limits.get("max_momentum", math.inf))
        x_op = np.asarray(self.design_point.get("x_op", np.zeros(self.n_states)))
        if self.method == "saturating":
            names = list(self.state_names)
            e = x[names.index("theta_b")] - g["theta_ref"]
            rate = x[names.index("theta_dot_b")]
            inner = symmetric_clip(g["k_p"] * e, g["proportional_limit"] or math.inf) + g["k_d"] * rate
            inner = inner + g["k_i"] * (0.0 if xi is None else float(xi))
            u_cmd = g["u_ff"] - symmetric_clip(inner, u_max)
        else:
            dx = x - x_op
            if "theta_ref" in g:
                dx = dx.copy()
                dx[list(self.state_names).index("theta_b")] -= g["theta_ref"]
            u_cmd = float(-(self.K @ dx)[0]) + g.get("u_ff", 0.0)
        return saturate(u_cmd, h_w, u_max, h_max)

    def integrator_rate(self, x, xi=0.0, h_w=0.0) -> float:
        """``ξ̇`` of the saturating law's integrator, with back-calculation anti-windup.

        ``ξ̇ = e − (v − (u_ff − u)) / (k_i T_aw)``: the part of the inner command ``v`` that
        the torque and momentum limits did not deliver bleeds the integrator with time
        constant ``T_aw``, so ``ξ`` stays bounded while the wheel saturates.

        Parameters
        ----------
        x : array_like, shape (n,)
            Plant state, rad and rad/s.
        xi : float
            Integrator state.
        h_w : float
            Stored wheel momentum, N m s (for the momentum limit).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.default_config().with_values({"actuator.max_torque": 0.5})
        >>> law = fx.design_controller(cfg, "saturating", k_p=30.0, k_d=800.0, k_i=0.1)
        >>> law.integrator_rate([0.001, 0, 0, 0, 0, 0])     # unsaturated: ξ̇ = e
        0.001
        """
        if self.method != "saturating":
            raise ControllerError(f"integrator_rate(): only the saturating law has one, not {self.method!r}",
                                  "method")
        g = self.gains
        x = np.asarray(x, dtype=float)
        names = list(self.state_names)
        e = x[names.index("theta_b")] - g["theta_ref"]
        if g["k_i"] == 0:
            return 0.0
        v = symmetric_clip(g["k_p"] * e, g["proportional_limit"]) + g["k_d"] * x[names.index("theta_dot_b")] + \
            g["k_i"] * float(xi)
        u = self.torque(x, h_w=h_w, xi=xi)
        return float(e - (v - (g["u_ff"] - u)) / (g["k_i"] * g["antiwindup_time"]))

    # ------------------------------------------------------------- files

    def check_states(self, state_names) -> None:
        """A :class:`ControllerError` unless the plant has the states this design was made for.

        Parameters
        ----------
        state_names : sequence of str
            The plant's state names (``Model.state_names``).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> ctrl = fx.design_controller(fx.default_config(), "pd")
        >>> ctrl.check_states(fx.load_model(2).state_names)
        >>> ctrl.check_states(fx.load_model(1).state_names)
        Traceback (most recent call last):
        ...
        flexaero_sym.errors.ControllerError: controller: designed for states theta_b, theta_1, theta_2, \
theta_dot_b, theta_dot_1, theta_dot_2, but this model has theta_b, theta_1, theta_dot_b, theta_dot_1
        """
        if tuple(state_names) != tuple(self.state_names):
            raise ControllerError(
                f"controller: designed for states {', '.join(self.state_names)}, but this model has "
                f"{', '.join(state_names)}", "controller")

    def to_dict(self) -> dict:
        """Plain data (lists, floats, strings; ``None`` for unlimited) for TOML/JSON.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> d = fx.design_controller(fx.default_config(), "lqr").to_dict()
        >>> d["format"], d["method"], len(d["K"][0])
        ('flexaero-controller/1', 'lqr', 6)
        """
        def finite_or_none(mapping):  # unlimited (inf) limits are left out: JSON has no inf
            return {k: v for k, v in mapping.items() if not (isinstance(v, float) and math.isinf(v))}

        out = {
            "format": CONTROLLER_FORMAT,
            "method": self.method,
            "state_names": list(self.state_names),
            "measurements": list(self.measurements),
            "K": json_ready(self.K),
        }
        if self.L is not None:
            out["L"] = json_ready(self.L)
        out["gains"] = json_ready(finite_or_none(self.gains))
        out["compensator"] = {"n_states": self.n_compensator_states,
                              **{k: json_ready(self.compensator[k]) for k in "ABCD"},
                              "measurement_matrix": json_ready(self.measurement_matrix)}
        out["weights"] = json_ready(self.weights)
        out["design_point"] = json_ready(finite_or_none(self.design_point))
        out["units"] = dict(self.units)
        if self.schedule:
            entries = []
            for s in self.schedule:
                d = s.to_dict()
                d["design_point"].pop("config", None)
                for key in ("format", "state_names", "measurements", "units"):
                    d.pop(key, None)
                entries.append(d)
            out["schedule"] = {"variable": "log_dynamic_pressure",
                               "interpolation": "linear in log q, nearest outside", "entries": entries}
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> Controller:
        """Inverse of :meth:`to_dict` (also accepts what :func:`load_controller` read).

        Examples
        --------
        >>> import numpy as np
        >>> import flexaero_sym as fx
        >>> ctrl = fx.design_controller(fx.default_config(), "lqg")
        >>> back = fx.Controller.from_dict(ctrl.to_dict())
        >>> bool(np.array_equal(back.L, ctrl.L) and np.array_equal(back.compensator["A"], ctrl.compensator["A"]))
        True
        """
        if not isinstance(data, Mapping):
            raise ControllerError(f"a controller must be a table, got {type(data).__name__}", "controller")
        if data.get("format") != CONTROLLER_FORMAT:
            raise ControllerError(f"format: expected {CONTROLLER_FORMAT!r}, got {data.get('format')!r}", "format")
        try:
            return cls._from_dict(data, data["state_names"], data["measurements"], data.get("units", {}))
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, ControllerError):
                raise
            raise ControllerError(f"not a valid controller file: {type(exc).__name__}: {exc}", "controller") from None

    @classmethod
    def _from_dict(cls, data, state_names, measurements, units):
        n = len(state_names)
        comp = data["compensator"]
        nc, ny = int(comp["n_states"]), len(measurements)

        def mat(value, shape):
            return np.array(value, dtype=float).reshape(shape)

        gains = dict(data.get("gains", {}))
        method = data["method"]
        if method == "saturating":  # unlimited values are left out of the files
            for key in ("max_torque", "max_momentum", "proportional_limit"):
                gains[key] = math.inf if gains.get(key) is None else gains[key]
        if method not in METHODS:
            raise ControllerError(f"method: must be one of {', '.join(METHODS)}, got {method!r}", "method")
        schedule = ()
        if "schedule" in data:
            schedule = tuple(cls._from_dict(e, state_names, measurements, units)
                             for e in data["schedule"]["entries"])
        return cls(method=method, state_names=tuple(state_names), measurements=tuple(measurements),
                   K=mat(data["K"], (1, n)), L=mat(data["L"], (n, ny)) if "L" in data else None,
                   compensator={"A": mat(comp["A"], (nc, nc)), "B": mat(comp["B"], (nc, ny)),
                                "C": mat(comp["C"], (1, nc)), "D": mat(comp["D"], (1, ny))},
                   measurement_matrix=mat(comp["measurement_matrix"], (ny, n)), gains=gains,
                   weights=dict(data.get("weights", {})), design_point=dict(data.get("design_point", {})),
                   units=dict(units), schedule=schedule)

    def save(self, path) -> Path:
        """Write the design to ``.toml`` or ``.json`` (by extension).

        Parameters
        ----------
        path : str or pathlib.Path
            Output file; its extension (``.toml`` or ``.json``) selects the format.

        Examples
        --------
        >>> import tempfile, pathlib, numpy as np
        >>> import flexaero_sym as fx
        >>> ctrl = fx.design_controller(fx.default_config(), "lqr")
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> back = fx.load_controller(ctrl.save(folder / "ctrl.toml"))
        >>> bool(np.array_equal(back.K, ctrl.K)), back.method
        (True, 'lqr')
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".toml":
            path.write_text(toml_text.dumps(self.to_dict()), encoding="utf-8")
        elif suffix == ".json":
            path.write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False), encoding="utf-8")
        else:
            raise ControllerError(f"{path}: a controller file ends in .toml or .json", "path")
        return path


def load_controller(source) -> Controller:
    """Read a controller written by :meth:`Controller.save` (TOML or JSON), or pass one through.

    Parameters
    ----------
    source : str, pathlib.Path, Mapping or Controller

    Returns
    -------
    Controller

    Raises
    ------
    ControllerError
        For a missing file, another extension, a syntax error or a file that is no
        controller (``argument`` is ``"controller"`` or the bad key).

    Examples
    --------
    See :meth:`Controller.save`.
    """
    if isinstance(source, Controller):
        return source
    if isinstance(source, Mapping):
        return Controller.from_dict(source)
    path = Path(source)
    if not path.is_file():
        raise ControllerError(f"{path}: controller file not found", "controller")
    text = path.read_text(encoding="utf-8")
    try:
        if path.suffix.lower() == ".toml":
            data = tomllib.loads(text)
        elif path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            raise ControllerError(f"{path}: a controller file ends in .toml or .json", "controller")
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ControllerError(f"{path}: invalid {path.suffix[1:].upper()}: {exc}", "controller") from None
    return Controller.from_dict(data)


