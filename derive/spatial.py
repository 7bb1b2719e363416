"""The 3-D model (docs/theory/spatial.md): a hub with N booms on two-axis hinges, in named intermediates.

Coordinates ``q = [roll φ, pitch θ_b, yaw ψ, θ_1..θ_N, ψ_1..ψ_N]``; the hub-to-reference
rotation is ``R = Rz(ψ) Ry(−θ_b) Rx(φ)`` (so pitch is the ``θ_b`` of docs/theory/model.md), boom n's frame
is hub · neutral frame ``(t̂_o, p̂, q̂)`` · ``Rot(q̂, θ_n) Rot(p̂, ψ_n)``.

Formulation: Kane's method with the system centre of mass as the translational
coordinate (König), every vector in **hub body axes**. With ``v_i = Σ_j V_ij q̇_j`` the
velocity of body i's centre relative to the hub centre and ``ω_i = Σ_j Ω_ij q̇_j`` its
angular velocity,

    M_jk = Σ_i m_i V_ij·V_ik − G_j·G_k / m_tot + Σ_i Ω_ijᵀ I_i Ω_ik,   G_j = Σ_i m_i V_ij,
    f_j  = Σ_i V_ij·F_i − G_j·F_tot / m_tot + Σ_i Ω_ij·τ_i + (hinge springs and dampers)
           − [Σ_i m_i V_ij·a_i − G_j·A / m_tot + Σ_i Ω_ij·ḣ_i],
    E    = f − M q̈,

where ``a_i``, ``ḣ_i`` are the velocity-quadratic parts (``q̈ = 0``) of the inertial
acceleration and of the rate of the angular momentum about the centre of mass, both in
hub axes: ``a = d/dt(v) + ω_b × v`` and ``ḣ = d/dt(h) + ω_b × h`` (transport theorem), the
time derivatives of the components taken through the graph (``Σ_l ∂/∂q_l q̇_l``).

Quaternion form. The mass matrix depends on the hub attitude only through the rate map
``ω_b = W(φ, θ_b) q̇_hub`` (``hub_angular_velocity``), and the forcing only through it and the
free stream in hub axes ``Rᵀ(−x̂)``. With body rates ``ν = (ω_b, θ̇_n, ψ̇_n) = S q̇``,
``S = diag(W, I)``, the equations ``M_ν ν̇ = f_ν`` have ``M_ν = S⁻ᵀ M S⁻¹`` (a function of the
boom angles only) and ``f_ν = S⁻ᵀ f + M_ν Ṡ q̇`` (of the boom angles, ν and the free stream in
hub axes only); a nonlinear runtime on a quaternion ``𝐪`` adds ``𝐪̇ = ½ 𝐪 ⊗ (0, ω_b)``. The
3-2-1 chart is singular at pitch ±90°; the linear model uses it as docs/theory/spatial.md §1 requires.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import aero, spatial_aero
from .graph import Graph, sgn

GLOBAL_PARAMETERS = (
    # symbol, configuration path, unit, description
    ("rho", "atmosphere.density", "kg/m^3", "atmospheric density"),
    ("V_o", "atmosphere.speed", "m/s", "free-stream speed"),
    ("c", "atmosphere.thermal_speed", "m/s", "mean molecular thermal speed"),
    ("m_b", "body.mass", "kg", "hub mass"),
    ("J_b", "body.inertia", "kg m^2", "hub pitch inertia I_yy about its centre of mass"),
    ("I_xxb", "body.inertia_xx", "kg m^2", "hub roll inertia I_xx"),
    ("I_zzb", "body.inertia_zz", "kg m^2", "hub yaw inertia I_zz"),
    ("I_xy", "body.inertia_xy", "kg m^2", "hub inertia tensor entry xy"),
    ("I_xz", "body.inertia_xz", "kg m^2", "hub inertia tensor entry xz"),
    ("I_yz", "body.inertia_yz", "kg m^2", "hub inertia tensor entry yz"),
    ("S_b", "body.area", "m^2", "hub reference area"),
    ("C_Dob", "body.cd0", "1", "hub drag coefficient at zero angle of attack"),
    ("C_Lob", "body.cl0", "1", "hub lift coefficient at zero angle of attack"),
    ("C_Dab", "body.cd_alpha", "1/rad", "hub drag slope"),
    ("C_Lab", "body.cl_alpha", "1/rad", "hub lift slope"),
    ("C_Ybb", "body.cy_beta", "1/rad", "hub side-force slope in sideslip"),
    ("x_acb", "body.aero_center[0]", "m", "hub aero centre, body x"),
    ("y_acb", "body.aero_center[1]", "m", "hub aero centre, body y"),
    ("z_acb", "body.aero_center[2]", "m", "hub aero centre, body z"),
    # The flight condition of an orbital pass (docs/theory/pass.md §3), as in derive.model; all zero:
    # an inertial reference frame.
    ("gamma", "flight.flight_path_angle", "rad", "flight-path angle of the free stream"),
    ("omega_o", "flight.orbit_rate", "rad/s", "rate of the orbital frame (= -true-anomaly rate)"),
    ("omega_o_dot", "flight.orbit_acceleration", "rad/s^2", "angular acceleration of the orbital frame"),
    ("mu_r3", "flight.gravity_gradient", "1/s^2", "gravity-gradient strength mu/r^3"),
)

BOOM_PARAMETERS = (
    # symbol stem, key in booms[i], unit, description
    ("m_", "mass", "kg", "boom mass"),
    ("J_", "inertia", "kg m^2", "boom transverse inertia about its own centre of mass"),
    ("Ja_", "axial_inertia", "kg m^2", "boom axial inertia"),
    ("L_", "length", "m", "boom length"),
    ("S_", "area", "m^2", "boom plate area"),
    ("k_", "stiffness", "N m/rad", "hinge spring constant, in plane (theta)"),
    ("b_", "damping", "N m s/rad", "hinge damping constant, in plane (theta)"),
    ("kp_", "out_of_plane_stiffness", "N m/rad", "hinge spring constant, out of plane (psi)"),
    ("bp_", "out_of_plane_damping", "N m s/rad", "hinge damping constant, out of plane (psi)"),
    ("x_b", "hinge[0]", "m", "hinge location, hub body x"),
    ("y_b", "hinge[1]", "m", "hinge location, hub body y"),
    ("z_b", "hinge[2]", "m", "hinge location, hub body z"),
    ("epsilon_", "rebound", "1", "momentum rebound coefficient"),
    ("xi_", "specular_fraction", "1", "specular fraction"),
    ("theta_o", "neutral_angle", "rad", "neutral boom azimuth from hub +x toward +z"),
    ("beta_o", "elevation", "rad", "neutral boom elevation out of the x-z plane, toward +y"),
    ("plate_roll_", "plate_roll", "rad", "plate normal turned about the neutral boom axis"),
)
# The cylinder booms of the paper model (its one closed form, spatial_aero.paper_cylinder):
# booms[i].shape "plate" | "cylinder" is packed as 0 | 1 (config_unit "shape").
CYLINDER_PARAMETERS = (
    ("shape_", "shape", "1", "shape", "boom shape: 0 = \"plate\" (flat plate), 1 = \"cylinder\""),
    ("d_", "diameter", "m", "m", "cylinder diameter"),
)


def parameter_table(n_booms: int, gas_surface: str = "paper") -> tuple[dict, ...]:
    """The parameter-vector layout (docs/CONTRACT.md rows); gas-surface inputs come last."""
    rows = [
        {"symbol": s, "path": path, "unit": unit, "config_unit": unit, "description": d}
        for s, path, unit, d in GLOBAL_PARAMETERS
    ]
    for i in range(n_booms):
        for stem, key, unit, d in BOOM_PARAMETERS:
            rows.append({
                "symbol": f"{stem}{i + 1}",
                "path": f"booms[{i}].{key}",
                "unit": unit,
                "config_unit": "deg" if unit == "rad" else unit,
                "description": f"{d} (boom {i + 1})",
            })
        if gas_surface == "paper":
            rows.extend({"symbol": f"{stem}{i + 1}", "path": f"booms[{i}].{key}", "unit": unit,
                         "config_unit": config_unit, "description": f"{d} (boom {i + 1})"}
                        for stem, key, unit, config_unit, d in CYLINDER_PARAMETERS)
    for key, symbol, d in aero.MODEL_PARAMETERS[gas_surface]:
        rows.append({"symbol": symbol, "path": f"gas_surface.{key}", "unit": "1", "config_unit": "1",
                     "description": d})
    return tuple(rows)


@dataclass
class SpatialBoomModel:
    """The derived 3-D model: the graph and the named outputs, as ``derive.model.BoomModel``.

    Vectors of the diagnostics (``boom_force``, ``hub_force``, ``body_positions``) are in
    reference axes; ``boom_coefficients`` rows are ``[C_D, C_L / cos α]`` (a cylinder boom's:
    ``[a, b]`` of ``spatial_aero.paper_cylinder``).
    """

    n_booms: int
    graph: Graph
    q: tuple
    qd: tuple
    qdd: tuple
    u: tuple  # wheel torques (u_roll, u_pitch, u_yaw), each signed like its angle
    parameters: tuple
    parameter_table: tuple
    state_names: tuple
    mass_matrix: list  # n x n, n = 3 + 2N
    forcing: list  # n
    residual: list  # n, E = f − M q̈
    # N: atan2(ŵ·n̂, ŵ·t̂), the α of docs/theory/model.md in the plane; a cylinder's: atan2(|ŵ_⊥|, ŵ·t̂)
    boom_flow_angle: list
    boom_coefficients: list  # N x 2: [C_D, C_L / cos α]; a cylinder's [a, b]
    boom_force: list  # N x 3, reference axes
    hub_force: list  # 3, reference axes
    body_positions: list  # (N + 1) x 3, relative to the hub centre, reference axes
    hub_angular_velocity: list  # 3, hub body axes: ω_b = W(φ, θ_b) q̇_hub
    rotation: list  # 3 x 3 hub-to-reference rotation R
    # The state x of the integrator: [q, q̇] in the chart; with body_rates,
    # [quaternion (w, x, y, z), θ_n, ψ_n, ω_b, θ̇_n, ψ̇_n] (4 + 2N + 3 + 2N entries).
    state: tuple
    quaternion: tuple  # (w, x, y, z) hub to reference with body_rates, else ()
    quaternion_rate: list  # ½ 𝐪 ⊗ (0, ω_b) with body_rates, else []
    energy: sp.Expr  # ½ q̇ᵀ M q̇ (König, relative to the system centre of mass) + hinge springs
    angular_momentum: list  # 3, about the system centre of mass, reference axes (wheels excluded)


def _symbol(name):
    return sp.Symbol(name, real=True)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def add(*vectors):
    return tuple(sum(v[k] for v in vectors) for k in range(3))


def scale(s, v):
    return tuple(s * x for x in v)


def matvec(m, v):
    return tuple(dot(row, v) for row in m)


def along(partials: dict, qd) -> tuple:
    """``Σ_j q̇_j partials[j]``: a (angular) velocity from its partials keyed by coordinate."""
    return add(*(scale(qd[j], v) for j, v in partials.items()))


def named(g: Graph, name: str, vector) -> tuple:
    """Name each component ``name_x``, ``name_y``, ``name_z`` of a 3-vector."""
    return tuple(g.define(f"{name}_{axis}", x) for axis, x in zip("xyz", vector))


def _quaternion_kinematics(g: Graph, quaternion, qd):
    """Body-rate form: R of the unit quaternion (polynomial), ``W_j = ê_j`` and ``ω_b``.

    The hub's generalized speeds are ``ω_b`` itself, so its partial angular velocities are
    the unit vectors; R is the rotation of ``𝐪 ⊗ v ⊗ 𝐪*`` (hub to reference), written for
    a unit quaternion.
    """
    w, x, y, z = quaternion
    product = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
               (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
               (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
    R = [[g.define(f"R_{i}{j}", product[i][j]) for j in range(3)] for i in range(3)]
    W = [(1, 0, 0), (0, 1, 0), (0, 0, 1)]
    return R, W, named(g, "omega_b", tuple(qd[:3]))


def quaternion_rate(quaternion, omega) -> list:
    """``½ 𝐪 ⊗ (0, ω)``: the rate of the hub-to-reference quaternion for body rates ω."""
    w, v = quaternion[0], quaternion[1:]
    return [-dot(v, omega) / 2] + [x / 2 for x in add(scale(w, omega), cross(v, omega))]


def _hub_kinematics(g: Graph, q, qd):
    """Rotation R, partial angular velocities ``W_j = ∂ω_b/∂q̇_j`` and ``ω_b`` (hub axes).

    ``ω_b = φ̇ x̂ + Rx(φ)ᵀ(−θ̇_b ŷ) + Rx(φ)ᵀ Ry(−θ_b)ᵀ ψ̇ ẑ``, the hub's rate relative to the
    reference frame.
    """
    roll, pitch, yaw = q[:3]
    cr, sr = g.define("cos_roll", sp.cos(roll)), g.define("sin_roll", sp.sin(roll))
    cp, spch = g.define("cos_pitch", sp.cos(pitch)), g.define("sin_pitch", sp.sin(pitch))
    cy, sy = g.define("cos_yaw", sp.cos(yaw)), g.define("sin_yaw", sp.sin(yaw))
    Rz = ((cy, -sy, 0), (sy, cy, 0), (0, 0, 1))
    Ry = ((cp, 0, -spch), (0, 1, 0), (spch, 0, cp))  # Ry(−θ_b)
    Rx = ((1, 0, 0), (0, cr, -sr), (0, sr, cr))

    def mul(a, b):
        return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3))

    product = mul(mul(Rz, Ry), Rx)
    R = [[g.define(f"R_{i}{j}", product[i][j]) for j in range(3)] for i in range(3)]
    W = [
        (1, 0, 0),
        (0, -cr, sr),
        (g.define("W_yaw_x", spch), g.define("W_yaw_y", sr * cp), g.define("W_yaw_z", cr * cp)),
    ]
    return R, W, named(g, "omega_b", along(dict(enumerate(W)), qd))


def _neutral_frame(g: Graph, P, k):
    """Boom k's neutral frame ``(t̂_o, p̂, q̂)`` in hub axes, from azimuth and elevation."""
    ca, sa = g.define(f"cos_theta_o{k}", sp.cos(P[f"theta_o{k}"])), g.define(f"sin_theta_o{k}", sp.sin(P[f"theta_o{k}"]))
    ce, se = g.define(f"cos_beta_o{k}", sp.cos(P[f"beta_o{k}"])), g.define(f"sin_beta_o{k}", sp.sin(P[f"beta_o{k}"]))
    t_o = named(g, f"t_o{k}", (ce * ca, se, ce * sa))
    p = (-sa, 0, ca)
    return t_o, p, named(g, f"q_o{k}", cross(t_o, p))


def _boom_kinematics(g: Graph, P, k, theta_index, psi_index, q, W):
    """Direction, plate normal, centre and partial (angular) velocities of boom k.

    Local rotation ``Rz(θ) Ry(ψ)`` in the neutral basis: axis ``τ = (cθcψ, sθcψ, −sψ)``,
    relative angular velocity ``θ̇ q̂ + ψ̇ p̂'`` with ``p̂' = −sθ t̂_o + cθ p̂`` (the turned p̂).
    Partials ``V`` (velocity of the centre relative to the hub centre) and ``Omega`` are
    dicts keyed by coordinate index: the hub's three and the boom's own two.
    """
    t_o, p, q_axis = _neutral_frame(g, P, k)
    theta, psi = q[theta_index], q[psi_index]
    ct, st = g.define(f"cos_theta_{k}", sp.cos(theta)), g.define(f"sin_theta_{k}", sp.sin(theta))
    cs, ss = g.define(f"cos_psi_{k}", sp.cos(psi)), g.define(f"sin_psi_{k}", sp.sin(psi))
    cr, sr = (g.define(f"cos_plate_roll_{k}", sp.cos(P[f"plate_roll_{k}"])),
              g.define(f"sin_plate_roll_{k}", sp.sin(P[f"plate_roll_{k}"])))

    def in_hub(v):  # neutral-basis components -> hub axes
        return add(scale(v[0], t_o), scale(v[1], p), scale(v[2], q_axis))

    t = named(g, f"t_{k}", in_hub((ct * cs, st * cs, -ss)))
    # Plate normal: p̂ turned about t̂_o by plate_roll, then Rz(θ) Ry(ψ).
    n_hat = named(g, f"n_{k}", in_hub((ct * ss * sr - st * cr, st * ss * sr + ct * cr, cs * sr)))
    p_turned = named(g, f"p_turned_{k}", in_hub((-st, ct, 0)))
    half = P[f"L_{k}"] / 2
    hinge = (P[f"x_b{k}"], P[f"y_b{k}"], P[f"z_b{k}"])
    r = named(g, f"r_{k}", add(hinge, scale(half, t)))
    velocity = {j: named(g, f"V_{k}_{q[j].name}", cross(W[j], r)) for j in range(3)}
    velocity[theta_index] = named(g, f"V_{k}_{theta.name}", scale(half, cross(q_axis, t)))
    velocity[psi_index] = named(g, f"V_{k}_{psi.name}", scale(half, cross(p_turned, t)))
    angular = {j: W[j] for j in range(3)}
    angular[theta_index], angular[psi_index] = q_axis, p_turned
    return {"t": t, "n": n_hat, "r": r, "V": velocity, "Omega": angular}


def _hub_aero(g: Graph, P, stream):
    """Hub force (hub axes) from its coefficient model in angle of attack and sideslip.

    Wind ``d`` (free stream in hub axes): ``α = atan2(d_z, −d_x)``, ``β = atan2(−d_y, cos β)``.
    Drag along ``d``, lift along ``ℓ̂ = d × ŷ / cos β`` (the ``perp(ŵ₀)`` of docs/theory/model.md
    in the plane), side force ``C_Yβ β`` along ``ŝ = ℓ̂ × d`` (``+ŷ`` at zero sideslip).
    """
    cos_beta = g.define("cos_beta_b", sp.sqrt(stream[0] ** 2 + stream[2] ** 2))
    alpha = g.define("alpha_b", sp.atan2(stream[2], -stream[0]))
    beta = g.define("beta_b", sp.atan2(-stream[1], cos_beta))
    lift_dir = (-stream[2] / cos_beta, 0, stream[0] / cos_beta)
    side_dir = cross(lift_dir, stream)
    qS = g.define("qS_b", P["rho"] * P["V_o"] ** 2 * P["S_b"] / 2)
    cd = P["C_Dob"] + P["C_Dab"] * alpha
    cl = P["C_Lob"] + P["C_Lab"] * alpha
    cy = P["C_Ybb"] * beta
    return named(g, "F_b", scale(qS, add(scale(cd, stream), scale(cl, lift_dir), scale(cy, side_dir))))


def _boom_aero(g: Graph, P, k, boom, velocity, stream, coefficients, gas):
    """Wind at boom k's centre (hub centre held fixed), flow angle, coefficients and force.

    In the paper model the force is ``(1 − shape) F_plate + shape F_cylinder`` (``shape_k`` is
    0 or 1, see ``_cylinder_aero``); the flow angle and the coefficients switch the same way.
    """
    v_air = named(g, f"v_air_{k}", add(scale(P["V_o"], stream), scale(-1, velocity)))
    speed = g.define(f"V_{k}", sp.sqrt(dot(v_air, v_air)))
    w = named(g, f"w_{k}", scale(1 / speed, v_air))
    sin_a = g.define(f"sin_alpha_{k}", dot(w, boom["n"]))
    cos_a = g.define(f"cos_alpha_{k}", dot(w, boom["t"]))
    sign = g.define(f"sigma_{k}", sgn(sin_a))
    flow = aero.PlateFlow(sin_a, cos_a, sign, speed, P["c"])
    boom_gas = {"rebound": P[f"epsilon_{k}"], "specular_fraction": P[f"xi_{k}"]}
    cd, k_lift = coefficients(flow, boom_gas, gas)
    cd = g.define(f"C_D_{k}", cd)
    k_lift = g.define(f"K_{k}", k_lift)
    qS = g.define(f"qS_{k}", P["rho"] * speed**2 * P[f"S_{k}"] / 2)
    lift_dir = add(boom["n"], scale(-sin_a, w))
    alpha = sp.atan2(sin_a, cos_a)
    if f"shape_{k}" not in P:
        force = named(g, f"F_{k}", scale(qS, add(scale(cd, w), scale(k_lift, lift_dir))))
        return force, alpha, [cd, k_lift]
    plate = named(g, f"F_plate_{k}", scale(qS, add(scale(cd, w), scale(k_lift, lift_dir))))
    cylinder, cross_angle, cylinder_coefficients = _cylinder_aero(g, P, k, boom, w, cos_a, speed, qS, boom_gas)
    shape = P[f"shape_{k}"]
    force = named(g, f"F_{k}", add(scale(1 - shape, plate), scale(shape, cylinder)))
    coefficients_k = [(1 - shape) * plate_c + shape * cyl_c
                      for plate_c, cyl_c in zip([cd, k_lift], cylinder_coefficients)]
    return force, (1 - shape) * alpha + shape * cross_angle, coefficients_k


def _cylinder_aero(g: Graph, P, k, boom, w, cos_a, speed, qS, boom_gas):
    """Boom k as a cylinder of diameter ``d_k``: ``½ρV² d L [a ŵ + b ŵ_⊥]`` (spatial_aero.paper_cylinder).

    Returns the force, the angle between the wind and the axis (``sin = |ŵ_⊥|``, the axial-flow
    test of the runtime) and ``[a, b]``. ``|ŵ_⊥|`` is taken as ``sqrt(ŵ_⊥·ŵ_⊥ + 1 − shape)``:
    exact for a cylinder, and at least 1 for a plate boom, whose unused cylinder force must
    stay finite where ŵ ∥ t̂ (it is multiplied by 0, and NaN·0 = NaN).
    """
    w_perp = named(g, f"w_perp_{k}", add(w, scale(-cos_a, boom["t"])))
    cross_flow = g.define(f"sigma_perp_{k}", sp.sqrt(dot(w_perp, w_perp) + 1 - P[f"shape_{k}"]))
    a, b = spatial_aero.paper_cylinder(cross_flow, speed, P["c"], boom_gas)
    a, b = g.define(f"a_cyl_{k}", a), g.define(f"b_cyl_{k}", b)
    # ½ρV² d L through the plate's ½ρV² S (S > 0): sharing ρV² with the plate's expression
    # would let CSE re-associate the plate's product, and a plate boom must keep its bits.
    qdL = g.define(f"qdL_{k}", qS * P[f"d_{k}"] * P[f"L_{k}"] / P[f"S_{k}"])
    force = named(g, f"F_cyl_{k}", scale(qdL, add(scale(a, w), scale(b, w_perp))))
    return force, sp.atan2(cross_flow, cos_a), [a, b]


def _coordinates(n_booms: int, body_rates: bool = False):
    """Names of ``q`` (docs/theory/spatial.md §4) and of the rates, in the planar model's convention.

    With ``body_rates`` the hub's speeds are ``omega_x, omega_y, omega_z`` (ω_b in hub axes);
    the hub's three angles then stay in ``q`` as placeholders nothing depends on.
    """
    names = (["roll", "pitch", "yaw"] + [f"theta_{k}" for k in range(1, n_booms + 1)]
             + [f"psi_{k}" for k in range(1, n_booms + 1)])
    rate_names = [name.replace("_", "_dot_", 1) if "_" in name else f"{name}_dot" for name in names]
    if body_rates:
        rate_names[:3] = ["omega_x", "omega_y", "omega_z"]
    accel_names = [name.replace("_dot", "_ddot", 1) if "_dot" in name else name.replace("_", "_dot_", 1)
                   for name in rate_names]
    return names, rate_names, accel_names


def _mass_matrix(g: Graph, P, booms, W, G, m_tot, I_b):
    """``M_jk = Σ m V_j·V_k − G_j·G_k/m_tot + Σ Ω_jᵀ I Ω_k`` (symmetric by construction).

    Boom inertia ``J (E − t̂t̂ᵀ) + J_a t̂t̂ᵀ`` needs ``Ω_j·Ω_k`` and the axial parts ``t̂·Ω_j``.
    """
    n = len(G)
    axial = [{j: g.define(f"t_{k}_Omega_{j}", dot(b["t"], w)) for j, w in b["Omega"].items()}
             for k, b in enumerate(booms, 1)]
    M = [[None] * n for _ in range(n)]
    for j in range(n):
        for l in range(j, n):
            entry = -dot(G[j], G[l]) / m_tot
            for k, (b, ax) in enumerate(zip(booms, axial), 1):
                if j in b["V"] and l in b["V"]:
                    J, Ja = P[f"J_{k}"], P[f"Ja_{k}"]
                    entry += P[f"m_{k}"] * dot(b["V"][j], b["V"][l])
                    entry += J * dot(b["Omega"][j], b["Omega"][l]) + (Ja - J) * ax[j] * ax[l]
            if j < 3 and l < 3:
                entry += dot(W[j], matvec(I_b, W[l]))
            M[j][l] = M[l][j] = g.define(f"M_{j}_{l}", entry)
    return M


def _quadratic_inertia(g: Graph, P, booms, velocities, omega_b, omega_f, I_b, rate, qd):
    """Velocity-quadratic parts (q̈ = 0) of each boom's acceleration and angular-momentum rate
    and of the hub's: ``a = d/dt(v) + ω_b × v``, ``ḣ = d/dt(h) + ω_b × h`` in hub axes, with
    ``ω_b`` the hub's absolute rate and ``ω_f`` the reference frame's (in every body's ω).

    Returns those and the angular momenta ``h`` of the booms and of the hub about their centres."""
    acc, hdot, spins = [], [], []
    for k, (b, v) in enumerate(zip(booms, velocities), 1):
        acc.append(named(g, f"aq_{k}", add(tuple(rate(x) for x in v), cross(omega_b, v))))
        w = named(g, f"omega_{k}", add(along(b["Omega"], qd), omega_f))
        J, Ja = P[f"J_{k}"], P[f"Ja_{k}"]
        h = named(g, f"h_{k}", add(scale(J, w), scale((Ja - J) * dot(b["t"], w), b["t"])))
        spins.append(h)
        hdot.append(named(g, f"hq_{k}", add(tuple(rate(x) for x in h), cross(omega_b, h))))
    h_b = named(g, "h_b", matvec(I_b, omega_b))
    hdot_b = named(g, "hq_b", add(tuple(rate(x) for x in h_b), cross(omega_b, h_b)))
    return acc, hdot, hdot_b, spins + [h_b]


def _angular_momentum(g: Graph, P, booms, velocities, m_tot, R, spins):
    """``H = Σ m r × v − m_tot r_c × v_c + Σ h`` about the system centre of mass, reference axes.

    ``r``, ``v`` of the boom centres relative to the hub centre (the hub's own are zero),
    ``spins`` the bodies' own angular momenta about their centres; the wheels' momentum is not included (their torque on the hub is internal to the craft).
    """
    masses = [P[f"m_{k}"] for k in range(1, len(booms) + 1)]
    moment = add(*(scale(m, b["r"]) for m, b in zip(masses, booms)))
    momentum = add(*(scale(m, v) for m, v in zip(masses, velocities)))
    H = add(*(scale(m, cross(b["r"], v)) for m, b, v in zip(masses, booms, velocities)),
            scale(-1 / m_tot, cross(moment, momentum)), *spins)
    return list(named(g, "H_ref", matvec(R, named(g, "H", H))))


def _system_inertia(g: Graph, P, booms, m_tot, I_b):
    """The craft's inertia tensor about its centre of mass, hub axes (6 named entries).

    ``Σ m (|r|² E − r rᵀ) − m_tot (|r_c|² E − r_c r_cᵀ) + Σ [J (E − t̂t̂ᵀ) + J_a t̂t̂ᵀ] + I_b``
    with ``r`` the boom centres relative to the hub centre.
    """
    masses = [P[f"m_{k}"] for k in range(1, len(booms) + 1)]
    r_c = named(g, "r_c", scale(1 / m_tot, add(*(scale(m, b["r"]) for m, b in zip(masses, booms)))))

    def point(m, r, i, j):
        return m * ((dot(r, r) if i == j else 0) - r[i] * r[j])

    entries = {}
    for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)):
        value = I_b[i][j] - point(m_tot, r_c, i, j)
        for k, (m, b) in enumerate(zip(masses, booms), 1):
            t = b["t"]
            value += point(m, b["r"], i, j) + P[f"J_{k}"] * ((1 if i == j else 0) - t[i] * t[j])
            value += P[f"Ja_{k}"] * t[i] * t[j]
        entries[i, j] = entries[j, i] = g.define(f"I_sys_{'xyz'[i]}{'xyz'[j]}", value)
    return [[entries[i, j] for j in range(3)] for i in range(3)]


def build(n_booms: int, gas_surface: str = "paper", body_rates: bool = False) -> SpatialBoomModel:
    """Derive the 3-D model of docs/theory/spatial.md §1–4 for ``n_booms`` booms (plates; in the paper
    model also cylinders, by the parameter ``shape_k``).

    Every parameter stays a symbol; only ``n_booms`` is structural. The reference frame is
    The orbital frame of docs/theory/pass.md §3: it turns at ``ω_o`` about ``−ŷ`` (so ``ω_f = −ω_o Rᵀŷ`` in
    hub axes adds to every body's rate, ``ω̇_o`` enters through the rates' time
    derivatives), the free stream comes from ``−(cos γ, 0, sin γ)`` and gravity gradient
    adds ``−∂U_gg/∂q`` with ``U_gg = (μ/2r³)(3 êᵀ I ê − tr I)``, ``ê = Rᵀẑ``, I the craft's
    inertia tensor about its centre of mass. With ``γ = ω_o = ω̇_o = μ/r³ = 0`` the frame
    is inertial.

    ``body_rates=True`` derives the quaternion form directly: the hub's generalized speeds
    are the body rates ``ω_b`` (``qd[:3]`` = ``omega_x, omega_y, omega_z``), its attitude the
    quaternion ``model.quaternion`` (R polynomial in it, no trigonometry), so the equations
    ``M_ν ν̇ = f_ν`` hold at every attitude (no chart singularity); ``model.state`` is
    the integrator's ``[𝐪, θ_n, ψ_n, ω_b, θ̇_n, ψ̇_n]`` and ``model.quaternion_rate`` its
    kinematics. The hub angles in ``q`` are then placeholders nothing depends on.
    """
    if not isinstance(n_booms, int) or n_booms < 1:
        raise ValueError(f"n_booms must be an integer >= 1, got {n_booms!r}")
    if gas_surface not in spatial_aero.MODELS:
        raise ValueError(f"gas_surface must be one of {sorted(spatial_aero.MODELS)}, got {gas_surface!r}")
    N = n_booms
    names, rate_names, accel_names = _coordinates(N, body_rates)
    q = tuple(_symbol(s) for s in names)
    qd = tuple(_symbol(s) for s in rate_names)
    qdd = tuple(_symbol(s) for s in accel_names)
    u = (_symbol("u_roll"), _symbol("u_pitch"), _symbol("u_yaw"))
    quaternion = tuple(_symbol(f"quat_{c}") for c in "wxyz") if body_rates else ()
    table = parameter_table(N, gas_surface)
    params = tuple(_symbol(row["symbol"]) for row in table)
    P = {row["symbol"]: s for row, s in zip(table, params)}
    gas = {key: P[symbol] for key, symbol, _ in aero.MODEL_PARAMETERS[gas_surface]}
    g = Graph(variables=q + qd + qdd + u + params + quaternion)
    n = len(q)

    R, W, omega_b = _quaternion_kinematics(g, quaternion, qd) if body_rates else _hub_kinematics(g, q, qd)
    rates = quaternion_rate(quaternion, omega_b) if body_rates else []
    # Free stream from the flight-path angle and the orbital frame's rate, in hub axes.
    cos_g, sin_g = g.define("cos_gamma", sp.cos(P["gamma"])), g.define("sin_gamma", sp.sin(P["gamma"]))
    stream = named(g, "d", tuple(-(cos_g * R[0][k] + sin_g * R[2][k]) for k in range(3)))
    omega_f = named(g, "omega_f", tuple(-P["omega_o"] * R[1][k] for k in range(3)))
    omega_abs = named(g, "omega_a", add(omega_b, omega_f))

    def rate(expr):
        """d/dt of ``expr(q, q̇, ω_o)`` along the motion at q̈ = 0, through the graph (the
        attitude's share through the quaternion's rate in the body-rate form)."""
        total = sum(g.diff(expr, qj) * qdj for qj, qdj in zip(q + quaternion, qd + tuple(rates)))
        return total + g.diff(expr, P["omega_o"]) * P["omega_o_dot"]

    m_tot = g.define("m_tot", P["m_b"] + sum(P[f"m_{k}"] for k in range(1, N + 1)))
    I_b = ((P["I_xxb"], P["I_xy"], P["I_xz"]), (P["I_xy"], P["J_b"], P["I_yz"]), (P["I_xz"], P["I_yz"], P["I_zzb"]))
    booms = [_boom_kinematics(g, P, k, 2 + k, 2 + N + k, q, W) for k in range(1, N + 1)]
    mass = [P[f"m_{k}"] for k in range(1, N + 1)]
    # G_j = Σ m_i V_ij = m_tot ∂v_cm/∂q̇_j: the hub's three are sums, a boom's own are one term.
    G = {j: named(g, f"G_hub{j}", add(*(scale(m, b["V"][j]) for m, b in zip(mass, booms)))) for j in range(3)}
    for m, b in zip(mass, booms):
        G.update({j: scale(m, v) for j, v in b["V"].items() if j >= 3})
    M = _mass_matrix(g, P, booms, W, G, m_tot, I_b)

    # Absolute velocities relative to the hub centre: the frame's rotation carries every boom.
    velocities = [named(g, f"v_{k}", add(along(b["V"], qd), cross(omega_f, b["r"])))
                  for k, b in enumerate(booms, 1)]
    acc, hdot, hdot_b, spins = _quadratic_inertia(g, P, booms, velocities, omega_abs, omega_f, I_b, rate, qd)
    A = add(*(scale(m, a) for m, a in zip(mass, acc)))

    # Loads: aero forces at the boom centres (no moment about them), hub force at its aero
    # centre, wheel torques on the hub, hinge springs and dampers on the hinge coordinates.
    coefficients = spatial_aero.MODELS[gas_surface]
    aero_terms = [_boom_aero(g, P, k, b, v, stream, coefficients, gas)
                  for k, (b, v) in enumerate(zip(booms, velocities), 1)]
    forces = [force for force, _, _ in aero_terms]
    F_b = _hub_aero(g, P, stream)
    F_tot = named(g, "F_tot", add(F_b, *forces))
    r_ac = (P["x_acb"], P["y_acb"], P["z_acb"])
    hub_torque = named(g, "tau_b", add(cross(r_ac, F_b), (u[0], -u[1], u[2])))
    hinge = ([(P[f"k_{k}"], P[f"b_{k}"]) for k in range(1, N + 1)]
             + [(P[f"kp_{k}"], P[f"bp_{k}"]) for k in range(1, N + 1)])
    inertia_sys = _system_inertia(g, P, booms, m_tot, I_b)
    vertical = tuple(R[2][k] for k in range(3))  # the local vertical ê_R = Rᵀẑ in hub axes
    trace = sum(inertia_sys[i][i] for i in range(3))
    U_gg = g.define("U_gg", P["mu_r3"] / 2 * (3 * dot(vertical, matvec(inertia_sys, vertical)) - trace))
    if body_rates:
        # Generalized force of a body rate: −dU/dt along the quaternion's motion for ω_b = ê_j.
        gravity = [-sum(g.diff(U_gg, c) * sp.diff(r, qd[j]) for c, r in zip(quaternion, rates)) for j in range(3)]
        gravity += [-g.diff(U_gg, q[j]) for j in range(3, n)]
    else:
        gravity = [-g.diff(U_gg, q[j]) for j in range(n)]

    forcing, residual = [], []
    for j in range(n):
        applied = -dot(G[j], F_tot) / m_tot
        inertia = -dot(G[j], A) / m_tot
        for m, b, force, a, h in zip(mass, booms, forces, acc, hdot):
            if j in b["V"]:
                applied += dot(b["V"][j], force)
                inertia += m * dot(b["V"][j], a) + dot(b["Omega"][j], h)
        if j < 3:
            applied += dot(W[j], hub_torque)
            inertia += dot(W[j], hdot_b)
        else:
            stiffness, damping = hinge[j - 3]
            applied += -stiffness * q[j] - damping * qd[j]
        f = g.define(f"f_{j}", applied + gravity[j] - inertia)
        forcing.append(f)
        residual.append(g.define(f"E_{j}", f - sum(M[j][l] * qdd[l] for l in range(n))))

    def to_reference(name, vector):
        return list(named(g, name, matvec(R, vector)))

    springs = sum(stiffness * coordinate**2 for (stiffness, _), coordinate in zip(hinge, q[3:])) / 2
    kinetic = sum(qd[j] * M[j][l] * qd[l] for j in range(n) for l in range(n)) / 2
    # Jacobi's integral: relative kinetic energy + potentials − ½ ω_fᵀ I ω_f (the frame's
    # centrifugal potential); T + V in an inertial frame.
    centrifugal = dot(omega_f, matvec(inertia_sys, omega_f)) / 2
    energy = g.define("energy", kinetic + springs + U_gg - centrifugal)
    H_ref = _angular_momentum(g, P, booms, velocities, m_tot, R, spins)
    state = quaternion + q[3:] + qd if body_rates else q + qd

    return SpatialBoomModel(
        n_booms=N, graph=g, q=q, qd=qd, qdd=qdd, u=u, parameters=params, parameter_table=table,
        state_names=tuple(names) + tuple(rate_names), mass_matrix=M, forcing=forcing,
        residual=residual, boom_flow_angle=[alpha for _, alpha, _ in aero_terms],
        boom_coefficients=[c for _, _, c in aero_terms],
        boom_force=[to_reference(f"F_ref_{k}", f) for k, f in enumerate(forces, 1)],
        hub_force=to_reference("F_ref_b", F_b),
        body_positions=[[sp.S.Zero] * 3] + [to_reference(f"r_ref_{k}", b["r"]) for k, b in enumerate(booms, 1)],
        hub_angular_velocity=list(omega_b), rotation=R, state=state, quaternion=quaternion,
        quaternion_rate=rates, energy=energy, angular_momentum=H_ref,
    )
