"""Symbols, kinematics, mass matrix and forcing of the hub with N hinged booms.

Formulation (docs/theory/model.md §2): König's theorem with the system centre of mass as the
translational coordinate. Positions ``r_n`` are taken relative to the hub centre of mass;
for the attitude coordinates ``θ = [θ_b, θ_1..θ_N]``

    M_jk = Σ_n m_n g_nj·g_nk − G_j·G_k / m_tot + Σ J (rotation rates)
    E_j  = Q_j − I_j(θ̈),     E = f − M θ̈

with ``g_nj = ∂r_n/∂θ_j`` and ``G_j = Σ_n m_n g_nj = m_tot ∂r_cm/∂θ_j``. The ``− G_j·(…)/m_tot``
terms are where the deceleration of the whole craft enters: the applied-force part
``G_j·F_tot/m_tot`` is the inertial load of the common deceleration on each boom (the
paper's buckling-like mode), kept exactly here and in every Jacobian.

Orbital frame (docs/theory/pass.md §3): the angles are relative to a frame turning at ``ω_o``; every
rate in the kinetic energy and in the rotation-induced wind is the absolute one
(``θ̇_b + ω_o`` for the hub), the frame's angular acceleration enters as ``−M e_b ω̇_o``, the
free stream comes from the flight-path angle ``γ`` and gravity gradient adds
``Q_gg = −∂U_gg/∂θ``. With ``γ = ω_o = ω̇_o = μ/r³ = 0`` this is the model of docs/theory/model.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import aero
from .graph import Graph, sgn

GLOBAL_PARAMETERS = (
    # symbol, configuration path, unit, description
    ("rho", "atmosphere.density", "kg/m^3", "atmospheric density"),
    ("V_o", "atmosphere.speed", "m/s", "free-stream speed"),
    ("c", "atmosphere.thermal_speed", "m/s", "mean molecular thermal speed"),
    ("m_b", "body.mass", "kg", "hub mass"),
    ("J_b", "body.inertia", "kg m^2", "hub moment of inertia about its centre of mass"),
    ("S_b", "body.area", "m^2", "hub reference area"),
    ("C_Dob", "body.cd0", "1", "hub drag coefficient at zero pitch"),
    ("C_Lob", "body.cl0", "1", "hub lift coefficient at zero pitch"),
    ("C_Dab", "body.cd_alpha", "1/rad", "hub drag slope"),
    ("C_Lab", "body.cl_alpha", "1/rad", "hub lift slope"),
    ("x_acb", "body.aero_center[0]", "m", "hub aero centre, body x"),
    ("z_acb", "body.aero_center[1]", "m", "hub aero centre, body z"),
    ("I_xxb", "body.inertia_xx", "kg m^2", "hub second-moment inertia about body x (gravity gradient)"),
    ("I_zzb", "body.inertia_zz", "kg m^2", "hub second-moment inertia about body z (gravity gradient)"),
    # The flight condition of an orbital pass (docs/theory/pass.md §3); all zero: the inertial
    # frame of docs/theory/model.md.
    ("gamma", "flight.flight_path_angle", "rad", "flight-path angle of the free stream"),
    ("omega_o", "flight.orbit_rate", "rad/s", "rate of the orbital frame (= -true-anomaly rate)"),
    ("omega_o_dot", "flight.orbit_acceleration", "rad/s^2", "angular acceleration of the orbital frame"),
    ("mu_r3", "flight.gravity_gradient", "1/s^2", "gravity-gradient strength mu/r^3"),
)

# Inputs that set the flight condition rather than the craft: left out of the ∂/∂p kernels
# (whose size grows with the number of differentiated parameters) — see parameter_jacobians.
FLIGHT_CONDITION = ("gamma", "omega_o", "omega_o_dot", "mu_r3")

BOOM_PARAMETERS = (
    # symbol stem, key in booms[i], unit, description
    ("m_", "mass", "kg", "boom mass"),
    ("J_", "inertia", "kg m^2", "boom inertia about its own centre of mass"),
    ("L_", "length", "m", "boom length"),
    ("S_", "area", "m^2", "boom plate area"),
    ("k_", "stiffness", "N m/rad", "hinge spring constant"),
    ("b_", "damping", "N m s/rad", "hinge damping constant"),
    ("x_b", "hinge[0]", "m", "hinge location, hub body x"),
    ("z_b", "hinge[1]", "m", "hinge location, hub body z"),
    ("epsilon_", "rebound", "1", "momentum rebound coefficient"),
    ("xi_", "specular_fraction", "1", "specular fraction"),
    ("theta_o", "neutral_angle", "rad", "neutral boom angle from hub +x toward +z"),
)


def _symbol(name):
    return sp.Symbol(name, real=True)


def perp(v):
    """``perp(a) = (−a_z, a_x)``: rotation by +90° in the x–z plane."""
    return (-v[1], v[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


@dataclass
class BoomModel:
    """Everything derived for one N: the graph and the named outputs the emitter needs."""

    n_booms: int
    graph: Graph
    q: tuple
    qd: tuple
    qdd: tuple
    u: sp.Symbol
    parameters: tuple  # sympy symbols in parameter-vector order
    parameter_table: tuple  # dicts: symbol, path, unit, config_unit, description
    state_names: tuple
    mass_matrix: list  # n x n
    forcing: list  # n, f(θ, θ̇, u) at θ̈ = 0
    residual: list  # n, E = f − M θ̈
    boom_flow_angle: list  # N
    boom_coefficients: list  # N x 2
    boom_force: list  # N x 2
    hub_force: list  # 2
    body_positions: list  # (N + 1) x 2


def parameter_table(n_booms: int, gas_surface: str = "paper") -> tuple[dict, ...]:
    """The parameter-vector layout of the manifest (docs/CONTRACT.md).

    The gas-surface model's own inputs, if any, come last.
    """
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
    for key, symbol, d in aero.MODEL_PARAMETERS[gas_surface]:
        rows.append({"symbol": symbol, "path": f"gas_surface.{key}", "unit": "1", "config_unit": "1",
                     "description": d})
    return tuple(rows)


def gravity_gradient_forces(g: Graph, q, P, r, t, m_tot) -> list:
    """``Q_gg = −∂U_gg/∂θ`` of docs/theory/pass.md §3 (local vertical ``ê_R = +z`` of the orbital frame).

    ``U_gg = −(μ/2r³) Σ_i (3 S_i,zz − tr S_i)`` with the second moments ``S_i`` about the
    system centre of mass; in the x–z plane ``3 S_zz − tr S = 2 S_zz − S_xx`` (the
    out-of-plane moment is a constant and drops out). The point-mass parts sum to
    ``Σ m_i r_i r_iᵀ − m r_cm r_cmᵀ`` (positions relative to the hub centre); each boom adds
    ``J_n t̂ t̂ᵀ`` and the hub ``rot(θ_b) diag(δ/2, −δ/2) rot(θ_b)ᵀ``, δ = I_zz − I_xx (its
    isotropic part is constant).
    """
    N = len(r)
    masses = [P[f"m_{i + 1}"] for i in range(N)]
    cm = [g.define(f"r_cm_{a}", sum(m * ri[k] for m, ri in zip(masses, r)) / m_tot, rf"r_{{cm,{a}}}")
          for k, a in enumerate("xz")]

    def vertical_moment(axis_x, axis_z):
        """2 S_zz − S_xx of a unit-weight direction or position (axis_x, axis_z)."""
        return 2 * axis_z**2 - axis_x**2

    potential = sum(m * vertical_moment(*ri) for m, ri in zip(masses, r)) - m_tot * vertical_moment(*cm)
    potential += sum(P[f"J_{i + 1}"] * vertical_moment(*t[i]) for i in range(N))
    # rot diag(δ/2, −δ/2) rotᵀ: S_xx = (δ/2) cos 2θ_b, S_zz = −(δ/2) cos 2θ_b.
    delta = P["I_zzb"] - P["I_xxb"]
    potential += -3 * (delta / 2) * sp.cos(2 * q[0])
    U = g.define("U_gg", -P["mu_r3"] / 2 * potential, r"U_{gg}")
    return [g.define(f"Q_gg_{j}", -g.diff(U, v), rf"Q_{{gg,{j}}}") for j, v in enumerate(q)]


def build(n_booms: int, gas_surface: str = "paper") -> BoomModel:
    """Derive the model of docs/theory/model.md §1–3 for ``n_booms`` booms.

    Every physical parameter, neutral angle and hinge stays a symbol; only ``n_booms`` is
    structural.
    """
    if not isinstance(n_booms, int) or n_booms < 1:
        raise ValueError(f"n_booms must be an integer >= 1, got {n_booms!r}")
    if gas_surface not in aero.MODELS:
        raise ValueError(f"gas_surface must be one of {sorted(aero.MODELS)}, got {gas_surface!r}")
    coefficients = aero.MODELS[gas_surface]
    N = n_booms
    tags = ["b"] + [str(i) for i in range(1, N + 1)]
    q = tuple(_symbol(f"theta_{t}") for t in tags)
    qd = tuple(_symbol(f"theta_dot_{t}") for t in tags)
    qdd = tuple(_symbol(f"theta_ddot_{t}") for t in tags)
    u = _symbol("u")
    table = parameter_table(N, gas_surface)
    params = tuple(_symbol(row["symbol"]) for row in table)
    P = {row["symbol"]: s for row, s in zip(table, params)}
    gas = {key: P[symbol] for key, symbol, _ in aero.MODEL_PARAMETERS[gas_surface]}
    # Parameters are differentiation variables too (eigenvalue sensitivities, ∂/∂p).
    g = Graph(variables=q + qd + qdd + (u,) + params)
    n = N + 1

    rho, V_o, c = P["rho"], P["V_o"], P["c"]
    gamma, omega_o = P["gamma"], P["omega_o"]
    # Absolute (inertial) hub rate: the orbital frame turns at ω_o under the relative θ̇_b.
    w_b = g.define("w_b", qd[0] + omega_o, r"\omega_b")
    cos_g = g.define("cos_gamma", sp.cos(gamma), r"\cos\gamma")
    sin_g = g.define("sin_gamma", sp.sin(gamma), r"\sin\gamma")
    cos_b = g.define("cos_b", sp.cos(q[0]), r"\cos\theta_b")
    sin_b = g.define("sin_b", sp.sin(q[0]), r"\sin\theta_b")
    m_tot = g.define("m_tot", P["m_b"] + sum(P[f"m_{i}"] for i in range(1, N + 1)), r"m")

    def rotate(x, z):
        return (cos_b * x - sin_b * z, sin_b * x + cos_b * z)

    # Kinematics of each boom: direction t_n, centre of mass r_n, partials g_nj = ∂r_n/∂θ_j
    # (only j = 0 and j = n are nonzero: g_n0 = perp(r_n), g_nn = (L_n/2) perp(t_n)).
    t, r, g_hub, g_own, phi_dot = [], [], [], [], []
    for i in range(1, N + 1):
        phi = q[0] + P[f"theta_o{i}"] + q[i]
        tx = g.define(f"t_{i}_x", sp.cos(phi), rf"t_{{{i}x}}")
        tz = g.define(f"t_{i}_z", sp.sin(phi), rf"t_{{{i}z}}")
        half = P[f"L_{i}"] / 2
        hinge = rotate(P[f"x_b{i}"], P[f"z_b{i}"])
        rx = g.define(f"r_{i}_x", hinge[0] + half * tx, rf"r_{{{i}x}}")
        rz = g.define(f"r_{i}_z", hinge[1] + half * tz, rf"r_{{{i}z}}")
        t.append((tx, tz))
        r.append((rx, rz))
        g_hub.append(perp((rx, rz)))
        g_own.append((-half * tz, half * tx))
        phi_dot.append(w_b + qd[i])

    def g_of(i, j):
        """∂r_i/∂θ_j for boom index i (0-based) and coordinate j."""
        if j == 0:
            return g_hub[i]
        if j == i + 1:
            return g_own[i]
        return None

    # G_j = m_tot ∂r_cm/∂θ_j
    G = [(g.define("G_b_x", sum(P[f"m_{i + 1}"] * g_hub[i][0] for i in range(N)), r"G_{bx}"),
          g.define("G_b_z", sum(P[f"m_{i + 1}"] * g_hub[i][1] for i in range(N)), r"G_{bz}"))]
    G += [(P[f"m_{i + 1}"] * g_own[i][0], P[f"m_{i + 1}"] * g_own[i][1]) for i in range(N)]

    def rotational_rate(i, j):
        """∂φ of body i (−1 = hub) with respect to θ_j."""
        if i < 0:
            return 1 if j == 0 else 0
        return 1 if j in (0, i + 1) else 0

    # Mass matrix, symmetric by construction.
    M = [[None] * n for _ in range(n)]
    for j in range(n):
        for k in range(j, n):
            entry = -dot(G[j], G[k]) / m_tot
            for i in range(N):
                gj, gk = g_of(i, j), g_of(i, k)
                if gj is not None and gk is not None:
                    entry += P[f"m_{i + 1}"] * dot(gj, gk)
                entry += P[f"J_{i + 1}"] * rotational_rate(i, j) * rotational_rate(i, k)
            entry += P["J_b"] * rotational_rate(-1, j) * rotational_rate(-1, k)
            M[j][k] = M[k][j] = g.define(f"M_{j}_{k}", entry, rf"M_{{{j}{k}}}")

    # Accelerations of the boom centres relative to the hub centre:
    # r̈_n = g_n0 θ̈_b + g_nn θ̈_n + (velocity-quadratic part).
    quadratic, linear = [], []
    for i in range(N):
        hx = r[i][0] - (P[f"L_{i + 1}"] / 2) * t[i][0]
        hz = r[i][1] - (P[f"L_{i + 1}"] / 2) * t[i][1]
        half = P[f"L_{i + 1}"] / 2
        quadratic.append((
            g.define(f"aq_{i + 1}_x", -hx * w_b ** 2 - half * t[i][0] * phi_dot[i] ** 2),
            g.define(f"aq_{i + 1}_z", -hz * w_b ** 2 - half * t[i][1] * phi_dot[i] ** 2),
        ))
        linear.append((
            g.define(f"al_{i + 1}_x", g_hub[i][0] * qdd[0] + g_own[i][0] * qdd[i + 1]),
            g.define(f"al_{i + 1}_z", g_hub[i][1] * qdd[0] + g_own[i][1] * qdd[i + 1]),
        ))

    def inertia_force(acc, with_rotation):
        """Generalized inertia force Σ m ∂ρ/∂θ_j · ρ̈ for boom accelerations ``acc``."""
        total = [sum(P[f"m_{i + 1}"] * acc[i][a] for i in range(N)) for a in range(2)]
        out = []
        for j in range(n):
            value = -dot(G[j], total) / m_tot
            for i in range(N):
                gj = g_of(i, j)
                if gj is not None:
                    value += P[f"m_{i + 1}"] * dot(gj, acc[i])
            if with_rotation:
                if j == 0:
                    value += P["J_b"] * qdd[0]
                    value += sum(P[f"J_{i + 1}"] * (qdd[0] + qdd[i + 1]) for i in range(N))
                else:
                    value += P[f"J_{j}"] * (qdd[0] + qdd[j])
            out.append(value)
        return out

    # Aerodynamics of each boom (docs/theory/model.md §3): wind at the boom centre from the free stream
    # −V_o (cos γ, sin γ) and the absolute rotation rates with the hub centre held fixed.
    flow_angle, coeffs, force = [], [], []
    for i in range(N):
        k = i + 1
        v_rot = (g_hub[i][0] * w_b + g_own[i][0] * qd[k], g_hub[i][1] * w_b + g_own[i][1] * qd[k])
        vx = g.define(f"v_{k}_x", -V_o * cos_g - v_rot[0], rf"v_{{{k}x}}")
        vz = g.define(f"v_{k}_z", -V_o * sin_g - v_rot[1], rf"v_{{{k}z}}")
        speed = g.define(f"V_{k}", sp.sqrt(vx**2 + vz**2), rf"V_{{{k}}}")
        wx = g.define(f"w_{k}_x", vx / speed, rf"\hat w_{{{k}x}}")
        wz = g.define(f"w_{k}_z", vz / speed, rf"\hat w_{{{k}z}}")
        sin_a = g.define(f"sin_alpha_{k}", t[i][0] * wz - t[i][1] * wx, rf"\sin\alpha_{{{k}}}")
        cos_a = g.define(f"cos_alpha_{k}", t[i][0] * wx + t[i][1] * wz, rf"\cos\alpha_{{{k}}}")
        sign = g.define(f"sigma_{k}", sgn(sin_a), rf"\sigma_{{{k}}}")
        flow = aero.PlateFlow(sin_a, cos_a, sign, speed, c)
        boom = {"rebound": P[f"epsilon_{k}"], "specular_fraction": P[f"xi_{k}"]}
        cd, cl = coefficients(flow, boom, gas)
        cd = g.define(f"C_D_{k}", cd, rf"C_{{D{k}}}")
        cl = g.define(f"C_L_{k}", cl, rf"C_{{L{k}}}")
        pressure_area = g.define(f"qS_{k}", rho * speed**2 * P[f"S_{k}"] / 2, rf"\bar q_{{{k}}} S_{{{k}}}")
        fx = g.define(f"F_{k}_x", pressure_area * (cd * wx - cl * wz), rf"F_{{{k}x}}")
        fz = g.define(f"F_{k}_z", pressure_area * (cd * wz + cl * wx), rf"F_{{{k}z}}")
        flow_angle.append(sp.atan2(sin_a, cos_a))
        coeffs.append([cd, cl])
        force.append((fx, fz))

    # Hub: linear coefficients in the angle of attack θ_b − γ, wind ŵ0 = −(cos γ, sin γ),
    # applied at the rotating aero centre.
    hub_q = g.define("qS_b", rho * V_o**2 * P["S_b"] / 2, r"\bar q_b S_b")
    hub_cd = g.define("C_D_b", P["C_Dob"] + P["C_Dab"] * (q[0] - gamma), r"C_{Db}")
    hub_cl = g.define("C_L_b", P["C_Lob"] + P["C_Lab"] * (q[0] - gamma), r"C_{Lb}")
    w0 = (-cos_g, -sin_g)
    Fb = (g.define("F_b_x", hub_q * (hub_cd * w0[0] - hub_cl * w0[1]), r"F_{bx}"),
          g.define("F_b_z", hub_q * (hub_cd * w0[1] + hub_cl * w0[0]), r"F_{bz}"))
    r_ac = rotate(P["x_acb"], P["z_acb"])
    F_tot = (g.define("F_tot_x", Fb[0] + sum(f[0] for f in force), r"F_{x}"),
             g.define("F_tot_z", Fb[1] + sum(f[1] for f in force), r"F_{z}"))

    applied = []
    for j in range(n):
        value = -dot(G[j], F_tot) / m_tot
        for i in range(N):
            gj = g_of(i, j)
            if gj is not None:
                value += dot(gj, force[i])
        if j == 0:
            value += dot(perp(r_ac), Fb) + u
        else:
            value += -P[f"k_{j}"] * q[j] - P[f"b_{j}"] * qd[j]
        applied.append(value)

    gravity = gravity_gradient_forces(g, q, P, r, t, m_tot)
    quad_force = inertia_force(quadratic, with_rotation=False)
    lin_force = inertia_force(linear, with_rotation=True)
    # The frame's angular acceleration: M (θ̈ + ω̇_o e_b) = …, so −M e_b ω̇_o moves into f.
    forcing = [g.define(f"f_{j}", applied[j] + gravity[j] - quad_force[j] - M[j][0] * P["omega_o_dot"],
                        rf"f_{{{j}}}") for j in range(n)]
    residual = [g.define(f"E_{j}", forcing[j] - lin_force[j]) for j in range(n)]

    positions = [[sp.S.Zero, sp.S.Zero]] + [[rx, rz] for rx, rz in r]
    state_names = tuple(f"theta_{t_}" for t_ in tags) + tuple(f"theta_dot_{t_}" for t_ in tags)
    return BoomModel(
        n_booms=N, graph=g, q=q, qd=qd, qdd=qdd, u=u, parameters=params,
        parameter_table=table, state_names=state_names, mass_matrix=M, forcing=forcing,
        residual=residual, boom_flow_angle=flow_angle, boom_coefficients=coeffs,
        boom_force=[list(f) for f in force], hub_force=list(Fb), body_positions=positions,
    )
