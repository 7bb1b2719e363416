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
(``|a| < u_max``) the term ``θ̇_b (a − sat_{u_max}(a + k_d θ̇_b))`` is ``≤ 0`` because sat
is monotone and ``sat(a) = a``; it vanishes only at ``θ̇_b = 0``.  So ``V̇ ≤ 0``, and by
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

Analyses live in their own modules: :mod:`flexaero_sym.closed_loop` (closed-loop matrix and
eigenvalues, one configuration or a batch), :mod:`flexaero_sym.margins` (gain/phase/disk
margins with the loop broken at the wheel torque), :mod:`flexaero_sym.robustness` (the
uncertain plants of CONTROL.md §3) and :mod:`flexaero_sym.closed_loop_pass` (the nonlinear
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
import numbers
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.linalg

from .config import Config, json_ready, load_config
from .errors import InvalidInputError
from .models import model_for

__all__ = [
    "BRYSON_DEFAULTS",
    "CONTROLLER_FORMAT",
    "METHODS",
    "Controller",
    "ControllerError",
    "design_controller",
    "design_schedule",
    "dynamic_pressure",
    "load_controller",
    "saturate",
]

#: Laws of :func:`design_controller`.
METHODS = ("pd", "lqr", "lqg", "saturating")
#: ``format`` key of a saved controller.
CONTROLLER_FORMAT = "flexaero-controller/1"
#: Allowed excursions behind the default Bryson weights (deg, deg/s, N m).
BRYSON_DEFAULTS = {"hub_angle_deg": 1.0, "boom_angle_deg": 5.0, "hub_rate_deg_s": 0.1,
                   "boom_rate_deg_s": 1.0, "torque": 1.0}
_PD_DEFAULTS = {"bandwidth": 0.05, "damping_ratio": 0.7}
_LQG_DEFAULTS = {"process_noise": 1e-6, "sample_time": 0.1,
                 "attitude_noise_floor_deg": 0.01, "rate_noise_floor_deg_s": 0.001}
_HUB = ("theta_b", "theta_dot_b")


class ControllerError(InvalidInputError):
    """A bad design input or a controller that does not fit the model.

    Attributes
    ----------
    argument : str or None
        The offending argument (``"method"``, ``"q_diag"``, ``"r"``, ...).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> try:
    ...     fx.design_controller(fx.default_config(), method="hinf")
    ... except fx.ControllerError as err:
    ...     print(err.argument)
    method
    """

    def __init__(self, message: str, argument: str | None = None):
        super().__init__(message)
        self.argument = argument

    def __reduce__(self):
        return (type(self), (str(self), self.argument))


# --------------------------------------------------------------------------- helpers


def dynamic_pressure(cfg: Config) -> np.ndarray | float:
    """Free-stream dynamic pressure ``q̄ = ½ ρ V_o²`` (Pa) of a configuration (or batch).

    Parameters
    ----------
    cfg : Config
        A configuration (or batch).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> round(float(fx.dynamic_pressure(fx.default_config())), 6)
    0.230781
    """
    rho = np.asarray(cfg.value("atmosphere.density"), dtype=float)
    speed = np.asarray(cfg.value("atmosphere.speed"), dtype=float)
    value = 0.5 * rho * speed**2
    return float(value) if value.ndim == 0 else value


def saturate(u_cmd, h_w=0.0, max_torque=math.inf, max_momentum=math.inf, dt=None):
    """The wheel torque actually applied: CONTROL.md §1 limits on a commanded torque.

    ``|u| ≤ max_torque``; the wheel takes ``ḣ_w = −u``, so a torque that would push
    ``|h_w|`` past ``max_momentum`` is cut to zero in that direction (``u > 0`` is refused
    at ``h_w ≤ −h_max``, ``u < 0`` at ``h_w ≥ h_max``).

    Parameters
    ----------
    u_cmd, h_w : float or array_like
        Commanded torque (N m) and stored wheel momentum (N m s); broadcast together.
    max_torque, max_momentum : float, optional
        Limits (default unlimited).
    dt : float, optional
        For a sampled wheel (torque held for ``dt`` seconds): also limit ``u`` so that
        ``h_w − u dt`` stays within ``±max_momentum``.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> saturate(3.0, max_torque=1.0), saturate(-3.0, max_torque=1.0)
    (1.0, -1.0)
    >>> saturate(0.5, h_w=-2.0, max_momentum=2.0), saturate(-0.5, h_w=-2.0, max_momentum=2.0)
    (0.0, -0.5)
    """
    u = np.clip(np.asarray(u_cmd, dtype=float), -max_torque, max_torque)
    h = np.asarray(h_w, dtype=float)
    u = np.where(((h <= -max_momentum) & (u > 0)) | ((h >= max_momentum) & (u < 0)), 0.0, u)
    if dt is not None and math.isfinite(max_momentum):
        low = np.minimum((h - max_momentum) / dt, 0.0)   # u below this would push h_w past +h_max
        high = np.maximum((h + max_momentum) / dt, 0.0)  # u above this would push h_w past −h_max
        u = np.clip(u, low, high)
    return float(u) if u.ndim == 0 else u


def _sat(value, limit):
    return np.clip(value, -limit, limit)


def _argument(name, value, *, kind="number", rule=None, length=None):
    """Validate one design argument (ControllerError naming it)."""
    if kind == "vector":
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ControllerError(f"{name}: must be a sequence of numbers, got {value!r}", name) from None
        if arr.ndim != 1 or (length is not None and arr.size != length):
            raise ControllerError(f"{name}: expected {length} numbers, got {arr.size if arr.ndim == 1 else arr.shape}"
                                  f" ({value!r})", name)
    elif kind == "matrix":
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ControllerError(f"{name}: must be a matrix of numbers, got {value!r}", name) from None
        if arr.shape != (length, length):
            raise ControllerError(f"{name}: expected a {length} x {length} matrix, got shape {arr.shape}", name)
    else:
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise ControllerError(f"{name}: must be a number, got {value!r}", name)
        arr = np.asarray(float(value))
    if not np.isfinite(arr).all():
        raise ControllerError(f"{name}: must be finite, got {value!r}", name)
    if rule == "positive" and not (arr > 0).all():
        raise ControllerError(f"{name}: must be > 0, got {value!r}", name)
    if rule == "nonnegative" and not (arr >= 0).all():
        raise ControllerError(f"{name}: must be >= 0 (no negative weights), got {value!r}", name)
    return arr if kind != "number" else float(arr)


def _take(weights: dict, allowed: dict, method: str) -> dict:
    unknown = sorted(set(weights) - set(allowed))
    if unknown:
        raise ControllerError(f"{unknown[0]}: not an input of method {method!r}; it takes "
                              f"{', '.join(sorted(allowed)) or 'nothing'}", unknown[0])
    out = dict(allowed)
    out.update({k: v for k, v in weights.items() if v is not None})
    return out


def _hub_rows(state_names) -> np.ndarray:
    names = list(state_names)
    n = len(names)
    C = np.zeros((2, n))
    C[0, names.index("theta_b")] = 1.0
    C[1, names.index("theta_dot_b")] = 1.0
    return C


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
        mats = self._matrices_at(np.asarray(float(qbar)))
        return replace(self, K=mats["K"], L=mats.get("L"),
                       compensator={k: mats[k] for k in "ABCD"}, schedule=(),
                       design_point={**self.design_point, "dynamic_pressure": float(qbar),
                                     "interpolated": True})

    def _matrices_at(self, qbar) -> dict:
        """Interpolated ``K``, ``L``, ``A``..``D`` with batch shape ``qbar.shape``."""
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
            mats = self._matrices_at(np.asarray(qbar, dtype=float))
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
            inner = _sat(g["k_p"] * e, g["proportional_limit"] or math.inf) + g["k_d"] * rate
            inner = inner + g["k_i"] * (0.0 if xi is None else float(xi))
            u_cmd = g["u_ff"] - _sat(inner, u_max)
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
        v = _sat(g["k_p"] * e, g["proportional_limit"]) + g["k_d"] * x[names.index("theta_dot_b")] + \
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
        flexaero_sym.controllers.ControllerError: controller: designed for states theta_b, theta_1, theta_2, \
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
            path.write_text(toml_dumps(self.to_dict()), encoding="utf-8")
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


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else json.dumps(key)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a valid TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")


def toml_dumps(data: Mapping) -> str:
    """A small TOML writer for nested tables, arrays of tables and arrays of numbers.

    ``None`` values are left out (TOML has no null). Saved designs and the explorer's
    configuration download are written with it.

    Parameters
    ----------
    data : Mapping
        Tables, arrays of tables (lists of mappings), numbers, strings, booleans and lists.

    Examples
    --------
    >>> print(toml_dumps({"body": {"area": 3.0}, "booms": [{"neutral_angle": 135.0}]}))
    <BLANKLINE>
    [body]
    area = 3.0
    <BLANKLINE>
    [[booms]]
    neutral_angle = 135.0
    <BLANKLINE>
    """
    lines: list[str] = []

    def is_tables(v):
        return isinstance(v, list) and v and all(isinstance(e, Mapping) for e in v)

    def emit(table: Mapping, prefix: str):
        for key, value in table.items():
            if value is None or isinstance(value, Mapping) or is_tables(value):
                continue
            lines.append(f"{_toml_key(key)} = {_toml_value(value)}")
        for key, value in table.items():
            name = f"{prefix}.{_toml_key(key)}" if prefix else _toml_key(key)
            if isinstance(value, Mapping):
                lines.extend(["", f"[{name}]"])
                emit(value, name)
            elif is_tables(value):
                for entry in value:
                    lines.extend(["", f"[[{name}]]"])
                    emit(entry, name)

    emit(data, "")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- design


def _as_config(cfg) -> Config:
    return require_planar(load_config(cfg).require_single("a controller design"), "a controller design")


def require_planar(cfg: Config, what: str) -> Config:
    """``cfg`` unless it is a spatial configuration, for which the controllers (one wheel
    torque, CONTROL.md) are not designed yet: a ConfigError naming ``model.kind``.

    Parameters
    ----------
    cfg : Config
        A loaded configuration.
    what : str
        The analysis asking, for the message (``"a controller design"``).

    Returns
    -------
    Config
        ``cfg`` itself.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> require_planar(fx.load_config("six_boom_example"), "a controller design")
    Traceback (most recent call last):
    ...
    flexaero_sym.errors.ConfigError: model.kind: a controller design takes a planar configuration (one wheel, CONTROL.md); the spatial model's three wheels are analysed by linearize, sweep (per-wheel controllability with inputs=) and simulate, but no controller is designed for them yet
    """
    if cfg.kind == "spatial":
        from .errors import ConfigError

        raise ConfigError(f"model.kind: {what} takes a planar configuration (one wheel, CONTROL.md); the spatial "
                          "model's three wheels are analysed by linearize, sweep (per-wheel controllability with "
                          "inputs=) and simulate, but no controller is designed for them yet", "model.kind")
    return cfg


def _design_point(cfg: Config, lin, point, backend, values=None) -> dict:
    return {"config_source": cfg.source or "", "operating_point": point, "values": dict(values or {}),
            "x_op": lin.x_op.tolist(), "density": float(cfg.value("atmosphere.density")),
            "speed": float(cfg.value("atmosphere.speed")),
            "dynamic_pressure": float(dynamic_pressure(cfg)), "backend": backend,
            "config": json_ready(cfg.to_dict())}


def _care_residual(A, B, Q, R, P) -> float:
    """Residual of ``AᵀP + PA − PBR⁻¹BᵀP + Q = 0`` relative to its largest term."""
    quad = P @ B @ np.linalg.solve(R, B.T @ P)
    terms = max(np.abs(A.T @ P).max(), np.abs(quad).max(), np.abs(Q).max())
    return float(np.abs(A.T @ P + P @ A - quad + Q).max() / terms) if terms > 0 else 0.0


def _care(A, B, Q, R, steps=6):
    """Stabilizing solution of the continuous algebraic Riccati equation.

    :func:`scipy.linalg.solve_continuous_are`, then Newton–Kleinman refinement (each step
    the Lyapunov equation ``(A − BK)ᵀP + P(A − BK) = −(Q + KᵀRK)``), kept while the
    relative residual falls.  The refinement matters for the Kalman filter on the hub
    measurements, whose data span ~10 decades (B ~ 1e-4, V ~ 1e-8..1e-10): there the
    Schur-method solution alone leaves relative residuals ~1e-5.
    """
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    P = (P + P.T) / 2
    best = _care_residual(A, B, Q, R, P)
    for _ in range(steps):
        if best < 1e-14:
            break
        K = np.linalg.solve(R, B.T @ P)
        Acl = A - B @ K
        candidate = scipy.linalg.solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))
        candidate = (candidate + candidate.T) / 2
        residual = _care_residual(A, B, Q, R, candidate)
        if not residual < best or np.linalg.eigvals(A - B @ np.linalg.solve(R, B.T @ candidate)).real.max() >= 0:
            break
        P, best = candidate, residual
    return P


def _lqr_gain(A, B, Q, R):
    P = _care(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P), P


def _bryson(state_names, opts, u_max):
    n_q = len(state_names) // 2
    hub, boom = np.radians(opts["hub_angle_deg"]), np.radians(opts["boom_angle_deg"])
    hub_rate, boom_rate = np.radians(opts["hub_rate_deg_s"]), np.radians(opts["boom_rate_deg_s"])
    excursion = np.array([hub] + [boom] * (n_q - 1) + [hub_rate] + [boom_rate] * (n_q - 1))
    torque = opts["torque"] if opts["torque"] is not None else (u_max if math.isfinite(u_max) else 1.0)
    return 1.0 / excursion**2, 1.0 / torque**2


def _state_feedback_weights(lin, cfg, opts) -> tuple[np.ndarray, np.ndarray, dict]:
    n = lin.n_states
    u_max = cfg.actuator["max_torque"]
    for key in BRYSON_DEFAULTS:
        if opts.get(key) is not None:
            _argument(key, opts[key], rule="positive")
    q_bryson, r_bryson = _bryson(lin.state_names, opts, u_max)
    if opts.get("Q") is not None and opts.get("q_diag") is not None:
        raise ControllerError("Q: give Q or q_diag, not both", "Q")
    if opts.get("Q") is not None:
        Q = _argument("Q", opts["Q"], kind="matrix", length=n)
        if not np.allclose(Q, Q.T) or np.linalg.eigvalsh((Q + Q.T) / 2).min() < -1e-12 * max(np.abs(Q).max(), 1):
            raise ControllerError("Q: must be symmetric positive semidefinite", "Q")
        source = "given Q"
    elif opts.get("q_diag") is not None:
        Q = np.diag(_argument("q_diag", opts["q_diag"], kind="vector", rule="nonnegative", length=n))
        source = "given q_diag"
    else:
        Q = np.diag(q_bryson)
        source = "Bryson"
    if opts.get("r") is not None:
        R = np.array([[_argument("r", opts["r"], rule="positive")]])
    else:
        R = np.array([[r_bryson]])
    weights = {"Q": Q.tolist(), "R": R.tolist(), "weights_source": source}
    if source == "Bryson" or opts.get("r") is None:
        weights["bryson"] = {**{k: opts[k] for k in BRYSON_DEFAULTS}, "torque": float(1 / math.sqrt(r_bryson))}
    return Q, R, weights


def _rigid_inertia(model, cfg, lin) -> float:
    p = model.parameter_array(cfg)
    return float(model.mass_matrix(lin.x_op[: model.n_q], p)[0, 0])


def _trim_feedforward(model, cfg, theta_ref, iterations=50):
    """Wheel torque and boom angles of the static equilibrium with the hub held at ``theta_ref``.

    Newton's method on ``f(θ, 0, u) = 0`` (the generated forcing; ``∂f/∂θ`` and ``∂f/∂u``
    from the generated Jacobians) with unknowns ``θ_1..θ_N`` and ``u``.
    """
    p = model.parameter_array(cfg)
    n_q = model.n_q
    q = np.zeros(n_q)
    q[0] = theta_ref
    u = 0.0
    zero = np.zeros(n_q)
    for _ in range(iterations):
        f = model.forcing(q, zero, np.float64(u), p)
        if np.abs(f).max() < 1e-13 * max(1.0, float(np.abs(model.jacobian_u(q, p)).max())):
            break
        J = np.concatenate([model.jacobian_q(q, zero, zero, np.float64(u), p)[:, 1:],
                            model.jacobian_u(q, p)[:, None]], axis=1)
        step = np.linalg.solve(J, -f)
        q[1:] += step[:-1]
        u += step[-1]
    else:  # pragma: no cover - smooth, nearly linear problem
        raise ControllerError("saturating: the trim feedforward did not converge", "theta_ref")
    return float(u), q


def design_controller(cfg, method="lqr", *, backend=None, point="neutral", **weights) -> Controller:
    """Design a wheel-torque controller at a configuration (the design point).

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        One configuration; its ``[actuator]`` limits are used by ``saturating`` (and as
        the Bryson torque scale when ``torque`` is not given).
    method : {"pd", "lqr", "lqg", "saturating"}
    backend : {"c", "numpy"} or None, optional
        Kernel backend of the linearization (default: the package default).
    point : {"neutral", "trim"}, optional
        Operating point of the linear model (:meth:`Model.linearize`).
    **weights
        ``pd``: ``k_p`` (N m/rad), ``k_d`` (N m s/rad), or ``bandwidth`` (rad/s, default
        0.05) and ``damping_ratio`` (default 0.7); ``theta_ref`` (rad).
        ``lqr``: ``q_diag`` (n entries, SI) or ``Q`` (n x n), ``r`` (1/(N m)²), Bryson
        excursions ``hub_angle_deg``, ``boom_angle_deg``, ``hub_rate_deg_s``,
        ``boom_rate_deg_s``, ``torque`` (:data:`BRYSON_DEFAULTS`).
        ``lqg``: as ``lqr`` plus ``process_noise`` ((N m)² s, default 1e-6),
        ``measurement_noise`` (2 intensities: rad² s, rad² s⁻¹) or ``sample_time`` (s,
        default 0.1; the intensities are the ``[sensors]`` variances times it, with
        floors of 0.01 deg and 0.001 deg/s where the sensors say 0).
        ``saturating``: as ``pd`` plus ``k_i`` (N m/(rad s), default 0),
        ``proportional_limit`` (N m, default ``max_torque / 2``), ``antiwindup_time``
        (s, default ``k_p / k_i`` when ``k_i > 0``), ``feedforward`` (bool, default True).

    Returns
    -------
    Controller

    Raises
    ------
    ControllerError
        For an unknown method, an unknown input, a wrong length (``q_diag``), a negative
        weight or a non-positive ``r`` (``.argument`` names it).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> pd = fx.design_controller(cfg, "pd", bandwidth=0.05, damping_ratio=0.7)
    >>> round(pd.gains["k_p"], 3), round(pd.gains["inertia"], 1)
    (27.986, 11194.2)
    >>> fx.design_controller(cfg, "lqg").L.shape
    (6, 2)
    """
    if method not in METHODS:
        raise ControllerError(f"method: must be one of {', '.join(map(repr, METHODS))}, got {method!r}", "method")
    if point not in ("neutral", "trim"):
        raise ControllerError(f"point: must be 'neutral' or 'trim', got {point!r}", "point")
    cfg = _as_config(cfg)
    model = model_for(cfg, backend)
    backend = model.backend
    lin = model.linearize(cfg, point=point)
    A, B = lin.A, lin.B
    n = lin.n_states
    names = tuple(lin.state_names)
    dp = _design_point(cfg, lin, point, backend, weights.pop("_values", None))
    empty = {"A": np.zeros((0, 0)), "C": np.zeros((1, 0))}
    if method in ("pd", "saturating"):
        allowed = {"k_p": None, "k_d": None, "bandwidth": None, "damping_ratio": None, "theta_ref": 0.0}
        if method == "saturating":
            allowed.update(k_i=0.0, proportional_limit=None, antiwindup_time=None, feedforward=True)
        opts = _take(weights, allowed, method)
        inertia = _rigid_inertia(model, cfg, lin)
        if opts["k_p"] is not None or opts["k_d"] is not None:
            if opts["bandwidth"] is not None or opts["damping_ratio"] is not None:
                raise ControllerError("bandwidth: give k_p, k_d or bandwidth, damping_ratio, not both", "bandwidth")
            k_p = _argument("k_p", opts["k_p"] if opts["k_p"] is not None else 0.0, rule="nonnegative")
            k_d = _argument("k_d", opts["k_d"] if opts["k_d"] is not None else 0.0, rule="nonnegative")
            source = "given k_p, k_d"
        else:
            omega = _argument("bandwidth", opts["bandwidth"] or _PD_DEFAULTS["bandwidth"], rule="positive")
            zeta = _argument("damping_ratio", opts["damping_ratio"] or _PD_DEFAULTS["damping_ratio"],
                             rule="positive")
            k_p, k_d = inertia * omega**2, 2 * zeta * omega * inertia
            source = f"bandwidth {omega:g} rad/s, damping ratio {zeta:g}, J = M[0,0] = {inertia:.6g} kg m^2"
        theta_ref = _argument("theta_ref", opts["theta_ref"])
        Cm = _hub_rows(names)
        K = k_p * Cm[:1] + k_d * Cm[1:]
        gains = {"k_p": k_p, "k_d": k_d, "theta_ref": theta_ref, "inertia": inertia}
        units = {"k_p": "N m/rad", "k_d": "N m s/rad", "theta_ref": "rad", "inertia": "kg m^2", "K": "N m per SI state"}
        comp = {**empty, "B": np.zeros((0, 2)), "D": -np.array([[k_p, k_d]])}
        if method == "saturating":
            k_i = _argument("k_i", opts["k_i"], rule="nonnegative")
            u_max, h_max = cfg.actuator["max_torque"], cfg.actuator["max_momentum"]
            u_p = opts["proportional_limit"]
            u_p = (u_max / 2 if math.isfinite(u_max) else math.inf) if u_p is None else \
                _argument("proportional_limit", u_p, rule="positive")
            if math.isfinite(u_max) and u_p >= u_max:
                raise ControllerError(f"proportional_limit: must be < max_torque = {u_max:g} (the stability "
                                      f"argument needs room for the rate term), got {u_p:g}", "proportional_limit")
            t_aw = opts["antiwindup_time"]
            t_aw = (k_p / k_i if k_i > 0 and k_p > 0 else 1.0) if t_aw is None else \
                _argument("antiwindup_time", t_aw, rule="positive")
            if not isinstance(opts["feedforward"], bool):
                raise ControllerError(f"feedforward: must be true or false, got {opts['feedforward']!r}", "feedforward")
            u_ff = _trim_feedforward(model, cfg, theta_ref)[0] if opts["feedforward"] else 0.0
            gains.update(k_i=k_i, proportional_limit=u_p, antiwindup_time=t_aw, u_ff=u_ff,
                         max_torque=u_max, max_momentum=h_max)
            units.update(k_i="N m/(rad s)", proportional_limit="N m", antiwindup_time="s", u_ff="N m",
                         max_torque="N m", max_momentum="N m s")
            if k_i > 0:  # ξ̇ = e (= θ_b − θ_ref in deviations), u = −k_i ξ − k_p e − k_d θ̇_b
                comp = {"A": np.zeros((1, 1)), "B": np.array([[1.0, 0.0]]), "C": np.array([[-k_i]]),
                        "D": -np.array([[k_p, k_d]])}
        return Controller(method, names, _HUB, K, None, comp, Cm, gains=gains,
                          weights={"source": source}, design_point=dp, units=units)

    allowed = {k: v for k, v in BRYSON_DEFAULTS.items()}
    allowed.update(q_diag=None, Q=None, r=None)
    if method == "lqg":
        allowed.update(process_noise=_LQG_DEFAULTS["process_noise"], measurement_noise=None,
                       sample_time=_LQG_DEFAULTS["sample_time"])
    opts = _take(weights, allowed, method)
    if opts["torque"] == BRYSON_DEFAULTS["torque"] and "torque" not in weights:
        opts["torque"] = None  # the actuator limit when finite, else BRYSON_DEFAULTS
    Q, R, used = _state_feedback_weights(lin, cfg, opts)
    try:
        K, _ = _lqr_gain(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ControllerError(f"q_diag: no stabilizing LQR solution for these weights ({exc})", "q_diag") from None
    units = {"K": "N m per SI state (rad, rad/s)", "Q": "1/SI state^2", "R": "1/(N m)^2"}
    if method == "lqr":
        comp = {**empty, "B": np.zeros((0, n)), "D": -K}
        return Controller("lqr", names, names, K, None, comp, np.eye(n), weights=used, design_point=dp,
                          units=units)
    # LQG: Kalman filter on θ_b, θ̇_b with process noise through B.
    w = _argument("process_noise", opts["process_noise"], rule="positive")
    dt = _argument("sample_time", opts["sample_time"], rule="positive")
    if opts["measurement_noise"] is not None:
        V = np.diag(_argument("measurement_noise", opts["measurement_noise"], kind="vector", rule="positive",
                              length=2))
        noise_source = "given"
    else:
        att = np.radians(cfg.sensors["attitude_noise"] or _LQG_DEFAULTS["attitude_noise_floor_deg"])
        rate = np.radians(cfg.sensors["rate_noise"] or _LQG_DEFAULTS["rate_noise_floor_deg_s"])
        V = np.diag([att**2 * dt, rate**2 * dt])
        noise_source = f"[sensors] standard deviations (floors 0.01 deg, 0.001 deg/s) x sample_time {dt:g} s"
    Cm = _hub_rows(names)
    W = w * (B @ B.T)
    try:
        Pe = _care(A.T, Cm.T, W, V)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ControllerError(f"process_noise: no steady-state Kalman filter for these intensities ({exc})",
                              "process_noise") from None
    L = Pe @ Cm.T @ np.linalg.inv(V)
    comp = {"A": A - B @ K - L @ Cm, "B": L, "C": -K, "D": np.zeros((1, 2))}
    used.update(process_noise=w, process_noise_input="wheel torque (G = B)", sample_time=dt,
                measurement_noise=np.diag(V).tolist(), measurement_noise_source=noise_source)
    units.update(L="1/s (per measurement unit)", process_noise="(N m)^2 s", sample_time="s",
                 measurement_noise="rad^2 s, rad^2/s")
    return Controller("lqg", names, _HUB, K, L, comp, Cm, weights=used, design_point=dp, units=units)


def design_schedule(cfg, path=None, values=None, method="lqr", *, times=None, **weights) -> Controller:
    """One design per flight condition, gains interpolated in log dynamic pressure.

    The flight conditions are either the values of one configuration path, or (``times``)
    the frozen conditions of a pass: at each time T the design is made on
    ``cfg.at_time(T, frozen=True)`` (PASS.md §4: the condition held constant at T, ω̇_o = 0),
    exactly as :func:`design_controller` would make it there.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        The base configuration (with ``times``: one with an ``[orbit]`` section).
    path : str, optional
        A configuration path that sets the flight condition (``"atmosphere.density"``,
        ``"atmosphere.speed"``, ...); not with ``times``.
    values : sequence of float, optional
        Its values; each must give a distinct ``q̄ > 0``.
    method : str, optional
        As for :func:`design_controller` (the same inputs at every grid point).
    times : sequence of float, optional
        Times from perigee, s, of the pass's frozen conditions to design on.  Each must
        give a distinct ``q̄``: the pass is symmetric about perigee (ρ and V are even in
        t), so take the times of one side, e.g. ``np.linspace(-600, 0, 13)``; the schedule
        then serves both sides through ``q̄(t)``.
    **weights
        As for :func:`design_controller` (``backend``, ``point`` and the law's inputs).

    Returns
    -------
    Controller
        ``schedule`` holds the designs sorted by ``q̄``; the controller's own matrices are
        those interpolated at the base configuration's ``q̄`` (with ``times``: the design of
        the largest ``q̄``).  ``design_point["schedule_path"]`` is the path, or ``"time"``
        with ``design_point["schedule_times"]``.

    Raises
    ------
    ControllerError
        For no or non-numeric values/times, both or neither of ``path`` and ``times``, a
        grid point with ``q̄ = 0``, or two grid points with the same ``q̄``.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> sched = fx.design_schedule(fx.default_config(), "atmosphere.density", [1e-9, 3e-9, 1e-8])
    >>> sched.scheduled, len(sched.schedule)
    (True, 3)
    >>> over = fx.design_schedule(fx.load_config("paper_2boom_pass"), method="lqr",
    ...                           times=np.linspace(-600.0, 0.0, 5))
    >>> len(over.schedule), over.design_point["schedule_path"], over.design_point["schedule_times"][-1]
    (5, 'time', 0.0)
    """
    if (path is None) == (times is None):
        raise ControllerError("times: give either a configuration path and its values, or the times of a pass",
                              "times" if times is not None else "path")
    name = "values" if times is None else "times"
    grid = values if times is None else times
    try:
        grid = [float(v) for v in grid]
    except (TypeError, ValueError):
        raise ControllerError(f"{name}: must be numbers, got {grid!r}", name) from None
    if not grid or not all(math.isfinite(v) for v in grid):
        raise ControllerError(f"{name}: give at least one finite flight condition, got {grid!r}", name)
    if times is None:
        cfg = _as_config(cfg)
        points = [(cfg.with_values({path: value}), {path: value}) for value in grid]
    else:
        cfg = load_config(cfg).require_single("a schedule over a pass")
        points = [(cfg.at_time(value, frozen=True), {"time": value}) for value in grid]
    designs = []
    for (point_cfg, changed), value in zip(points, grid):
        if not dynamic_pressure(point_cfg) > 0:
            where = f"{path} = {value:g}" if times is None else f"t = {value:g} s"
            raise ControllerError(f"{name}: {where} gives q = 0; a schedule in log q needs q > 0", name)
        designs.append(design_controller(point_cfg, method, _values=changed, **weights))
    designs.sort(key=lambda d: d.design_point["dynamic_pressure"])
    q = np.array([d.design_point["dynamic_pressure"] for d in designs])
    same = np.flatnonzero(np.diff(q) <= 1e-12 * q[1:])
    if same.size:
        a, b = designs[same[0]].design_point["values"], designs[same[0] + 1].design_point["values"]
        hint = " (the pass is symmetric about perigee: take the times of one side)" if times is not None else ""
        raise ControllerError(f"{name}: two designs at the same dynamic pressure {q[same[0]]:.6g} Pa "
                              f"({a} and {b}){hint}", name)
    if times is not None:
        top = designs[-1]
        dp = {**top.design_point, "schedule_path": "time",
              "schedule_times": sorted(d.design_point["values"]["time"] for d in designs)}
        return replace(top, schedule=tuple(designs), design_point=dp)
    point = weights.get("point", "neutral")
    model = model_for(cfg, weights.get("backend"))
    backend = model.backend
    lin = model.linearize(cfg, point=point)
    base = replace(designs[0], schedule=tuple(designs),
                   design_point={**_design_point(cfg, lin, point, backend), "schedule_path": path})
    here = base.at(dynamic_pressure(cfg))
    return replace(base, K=here.K, L=here.L, compensator=here.compensator)
