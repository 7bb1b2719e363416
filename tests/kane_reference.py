"""Independent reference formulation of the hub + N hinged booms model (docs/theory/model.md §1-3).

Built directly with ``sympy.physics.mechanics`` (Kane's method) on the *full* set of
generalized coordinates ``q = [X, Z, theta_b, theta_1..theta_N]`` (hub centre of mass at
``(X, Z)``), deliberately without sharing any code with ``derive/``.  The translations
are eliminated numerically afterwards (Schur complement), which must reproduce the
attitude-only model ``M(theta) theta_dd = f(theta, theta_d, u)`` of ``generated/booms_N``.

Conventions (docs/theory/model.md §1): inertial frame ``N`` with x along ``N.x`` and z along ``N.z``;
angles go from +x toward +z.  A rotation about ``+N.y`` by ``+theta`` takes x toward -z in
the right-handed frame, so every body is rotated about ``-N.y``: the body x axis is then
``(cos theta, sin theta)`` and the body z axis ``(-sin theta, cos theta)`` in (x, z),
i.e. the columns of ``rot(theta)``.  A planar torque ``tau`` (positive from +x toward +z)
is the vector ``tau * (-N.y)``.

Parameter vector: CONTRACT.md order, neutral angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp
import sympy.physics.mechanics as me

HUB_PARAMETERS = ("rho", "V_o", "c", "m_b", "J_b", "S_b", "C_Dob", "C_Lob", "C_Dab",
                  "C_Lab", "x_acb", "z_acb")
BOOM_PARAMETERS = ("m", "J", "L", "S", "k", "b", "x_b", "z_b", "epsilon", "xi", "theta_o")


def parameter_names(n_booms: int) -> list[str]:
    names = list(HUB_PARAMETERS)
    for i in range(n_booms):
        names += [f"{s}_{i + 1}" for s in BOOM_PARAMETERS]
    return names


def paper_coefficients(sin_a, cos_a, V, c, eps, xi):
    """Paper gas-surface model (docs/theory/model.md §3), one face, written from the spec.

    Works for sympy expressions (Abs/sign) and numpy arrays (abs/sign) alike."""
    if isinstance(sin_a, sp.Basic):
        absf, sgn, two_thirds = sp.Abs, sp.sign, sp.Rational(2, 3)
    else:
        absf, sgn, two_thirds = np.abs, np.sign, 2.0 / 3.0
    f = absf(sin_a) + c / (4 * V)
    sin2a = 2 * sin_a * cos_a
    cos2a = cos_a**2 - sin_a**2
    cd_spec = 2 * f * (1 - eps * cos2a)
    cl_spec = 2 * f * eps * sin2a
    cd_diff = 2 * f * (1 + two_thirds * eps * absf(sin_a))
    cl_diff = 2 * f * two_thirds * eps * cos_a * sgn(sin_a)
    cd = xi * cd_spec + (1 - xi) * cd_diff
    cl = xi * cl_spec + (1 - xi) * cl_diff
    return cd, cl


@dataclass
class KaneModel:
    n_booms: int
    n_q: int                      # N + 3
    params: list                  # sympy symbols, CONTRACT order
    mass_matrix_full: Callable    # (q, qd, u, p) -> (n_q, n_q)
    forcing_full: Callable        # (q, qd, u, p) -> (n_q,)
    boom_aero: Callable           # (q, qd, u, p) -> (N, 4): sin_a, cos_a, Fx, Fz
    hub_force: Callable           # (q, qd, u, p) -> (2,)
    angular_momentum: Callable    # (q, qd, u, p) -> H about the system CM (planar, +x->+z)
    linear_momentum: Callable     # (q, qd, u, p) -> (2,)
    energy: Callable              # (q, qd, u, p) -> kinetic + spring potential
    momentum_rates: Callable      # (q, qd, qdd, u, p) -> [dH/dt, dPx/dt, dPz/dt]
    boom_kinematics: Callable     # (q, qd, qdd, u, p) -> (N, 5): a_Gx, a_Gz, alpha, rx, rz
    kane: me.KanesMethod

    # ---- numeric helpers -------------------------------------------------------------
    def full(self, q, qd, u, p):
        M = np.asarray(self.mass_matrix_full(q, qd, u, p), dtype=float)
        f = np.asarray(self.forcing_full(q, qd, u, p), dtype=float).reshape(-1)
        return M, f

    def reduced(self, theta, theta_d, u, p, X=0.0, Z=0.0, Xd=0.0, Zd=0.0):
        """Schur-complement elimination of (X, Z): attitude M_red, f_red."""
        q = np.concatenate([[X, Z], np.asarray(theta, float)])
        qd = np.concatenate([[Xd, Zd], np.asarray(theta_d, float)])
        M, f = self.full(q, qd, u, p)
        Mtt, Mta = M[:2, :2], M[:2, 2:]
        Mat, Maa = M[2:, :2], M[2:, 2:]
        S = np.linalg.solve(Mtt, np.column_stack([Mta, f[:2]]))
        M_red = Maa - Mat @ S[:, :-1]
        f_red = f[2:] - Mat @ S[:, -1]
        return M_red, f_red

    def accelerations(self, q, qd, u, p):
        M, f = self.full(q, qd, u, p)
        return np.linalg.solve(M, f)


def build_kane(n_booms: int) -> KaneModel:
    N_b = int(n_booms)
    t = me.dynamicsymbols._t
    qs = me.dynamicsymbols(f"X Z theta_b {' '.join(f'theta_{i + 1}' for i in range(N_b))}")
    us = me.dynamicsymbols(f"uX uZ u_b {' '.join(f'u_{i + 1}' for i in range(N_b))}")
    qs, us = list(qs), list(us)
    u_w = sp.Symbol("u_w")  # wheel torque M_W

    names = parameter_names(N_b)
    psym = sp.symbols(" ".join(names), real=True)
    P = dict(zip(names, psym))
    rho, V_o, c = P["rho"], P["V_o"], P["c"]

    Nf = me.ReferenceFrame("N")
    axis = -Nf.y                     # rotation axis: angles from +x toward +z
    O = me.Point("O")
    O.set_vel(Nf, 0)

    X, Z, th_b = qs[0], qs[1], qs[2]
    uX, uZ, u_b = us[0], us[1], us[2]

    Bf = Nf.orientnew("B", "Axis", [th_b, axis])
    Bf.set_ang_vel(Nf, u_b * axis)
    Pb = O.locatenew("Pb", X * Nf.x + Z * Nf.z)
    Pb.set_vel(Nf, uX * Nf.x + uZ * Nf.z)

    qd_to_u = {qq.diff(t): uu for qq, uu in zip(qs, us)}

    hub = me.RigidBody("hub", Pb, Bf, P["m_b"], (me.inertia(Bf, 0, P["J_b"], 0), Pb))
    bodies = [hub]
    loads = []

    def xz(vec):
        return sp.Matrix([vec.dot(Nf.x), vec.dot(Nf.z)])

    # ---- hub aerodynamics (docs/theory/model.md §3, linear coefficient model) ---------------------
    qdyn0 = sp.Rational(1, 2) * rho * V_o**2
    CDb = P["C_Dob"] + P["C_Dab"] * th_b
    CLb = P["C_Lob"] + P["C_Lab"] * th_b
    w0 = sp.Matrix([-1, 0])
    perp_w0 = sp.Matrix([-w0[1], w0[0]])
    Fb = qdyn0 * P["S_b"] * (CDb * w0 + CLb * perp_w0)
    A = Pb.locatenew("Acb", P["x_acb"] * Bf.x + P["z_acb"] * Bf.z)
    A.v2pt_theory(Pb, Nf, Bf)
    Fb_vec = Fb[0] * Nf.x + Fb[1] * Nf.z
    loads.append((A, Fb_vec))

    hub_torque = u_w * axis
    boom_aero_rows = []
    boom_cms = []
    spring_pe = 0
    for i in range(N_b):
        s = f"_{i + 1}"
        th_n, u_n = qs[3 + i], us[3 + i]
        th_o = P["theta_o" + s]
        Lb = P["L" + s]
        Bn = Nf.orientnew(f"B{i + 1}", "Axis", [th_b + th_o + th_n, axis])
        Bn.set_ang_vel(Nf, (u_b + u_n) * axis)
        H = Pb.locatenew(f"H{i + 1}", P["x_b" + s] * Bf.x + P["z_b" + s] * Bf.z)
        H.v2pt_theory(Pb, Nf, Bf)
        G = H.locatenew(f"G{i + 1}", Lb / 2 * Bn.x)
        G.v2pt_theory(H, Nf, Bn)
        boom = me.RigidBody(f"boom{i + 1}", G, Bn, P["m" + s],
                            (me.inertia(Bn, 0, P["J" + s], 0), G))
        bodies.append(boom)
        boom_cms.append((G, Bn, P["m" + s], P["J" + s]))

        # hinge spring-damper: -k th - b thd on the boom, opposite on the hub
        tau = -P["k" + s] * th_n - P["b" + s] * u_n
        loads.append((Bn, tau * axis))
        hub_torque = hub_torque - tau * axis
        spring_pe = spring_pe + sp.Rational(1, 2) * P["k" + s] * th_n**2

        # boom aerodynamics: local wind with the hub CM held fixed
        v_rot = xz(G.vel(Nf) - Pb.vel(Nf))
        v_rot = v_rot.subs(qd_to_u)
        assert not v_rot.has(uX) and not v_rot.has(uZ)
        v_air = sp.Matrix([-V_o, 0]) - v_rot
        V = sp.sqrt(v_air[0]**2 + v_air[1]**2)
        w = v_air / V
        phi = th_b + th_o + th_n
        tx, tz = sp.cos(phi), sp.sin(phi)
        sin_a = tx * w[1] - tz * w[0]
        cos_a = tx * w[0] + tz * w[1]
        CD, CL = paper_coefficients(sin_a, cos_a, V, c, P["epsilon" + s], P["xi" + s])
        perp_w = sp.Matrix([-w[1], w[0]])
        Fn = sp.Rational(1, 2) * rho * V**2 * P["S" + s] * (CD * w + CL * perp_w)
        loads.append((G, Fn[0] * Nf.x + Fn[1] * Nf.z))
        boom_aero_rows.append([sin_a, cos_a, Fn[0], Fn[1]])

    loads.append((Bf, hub_torque))

    kd = [qq.diff(t) - uu for qq, uu in zip(qs, us)]
    km = me.KanesMethod(Nf, q_ind=qs, u_ind=us, kd_eqs=kd)
    km.kanes_equations(bodies, loads)
    M = km.mass_matrix
    F = km.forcing

    # ---- momenta and energy (for self-checks) -----------------------------------------
    m_tot = P["m_b"] + sum(m for (_, _, m, _) in boom_cms)
    r_cm = (P["m_b"] * xz(Pb.pos_from(O))
            + sum((m * xz(G.pos_from(O)) for (G, _, m, _) in boom_cms), sp.zeros(2, 1))) / m_tot
    pts = [(Pb, P["m_b"], P["J_b"], u_b)] + [
        (G, m, J, u_b + us[3 + i]) for i, (G, _, m, J) in enumerate(boom_cms)]
    Hcm = 0
    Lin = sp.zeros(2, 1)
    T = 0
    for (pt, m, J, om) in pts:
        r = xz(pt.pos_from(O)) - r_cm
        v = xz(pt.vel(Nf)).subs(qd_to_u)
        Hcm += m * (r[0] * v[1] - r[1] * v[0]) + J * om   # planar, +x -> +z
        Lin += m * v
        T += sp.Rational(1, 2) * m * (v[0]**2 + v[1]**2) + sp.Rational(1, 2) * J * om**2

    # ---- lambdify ---------------------------------------------------------------------
    qsym = sp.symbols(f"q0:{len(qs)}")
    usym = sp.symbols(f"qd0:{len(us)}")
    to_sym = dict(zip(us, usym))
    to_sym.update(dict(zip(qs, qsym)))

    def sym(expr):
        return me.msubs(expr, to_sym) if isinstance(expr, sp.MatrixBase) else \
            sp.sympify(expr).xreplace(to_sym)

    args = [list(qsym), list(usym), u_w, list(psym)]

    def lam(expr):
        return sp.lambdify(args, sym(expr), modules="numpy", cse=True)

    # exact time derivatives of H_cm and P along (q, qd, qdd)
    qddsym = sp.symbols(f"qdd0:{len(us)}")
    mom = sym(sp.Matrix([Hcm, Lin[0], Lin[1]]))
    mom_rate = (mom.jacobian(qsym) * sp.Matrix(usym)
                + mom.jacobian(usym) * sp.Matrix(qddsym))
    momentum_rates = sp.lambdify([list(qsym), list(usym), list(qddsym), u_w, list(psym)],
                                 mom_rate, modules="numpy", cse=True)

    # boom CM accelerations, angular accelerations, hinge-to-CM vectors (Euler checks)
    ud_to_sym = {uu.diff(t): qq for uu, qq in zip(us, qddsym)}
    rows = []
    for i, (G, Bn, _m, _J) in enumerate(boom_cms):
        a = xz(G.acc(Nf)).subs(qd_to_u).xreplace(ud_to_sym)
        hinge = Pb.locatenew("h", P[f"x_b_{i + 1}"] * Bf.x + P[f"z_b_{i + 1}"] * Bf.z)
        r = xz(G.pos_from(hinge))
        rows.append([a[0], a[1], qddsym[2] + qddsym[3 + i], r[0], r[1]])
    boom_kinematics = sp.lambdify([list(qsym), list(usym), list(qddsym), u_w, list(psym)],
                                  sym(sp.Matrix(rows)), modules="numpy", cse=True)

    boom_aero_M = sp.Matrix(boom_aero_rows) if N_b else sp.zeros(0, 4)
    return KaneModel(
        n_booms=N_b,
        n_q=len(qs),
        params=list(psym),
        mass_matrix_full=lam(M),
        forcing_full=lam(F),
        boom_aero=lam(boom_aero_M),
        hub_force=lam(Fb),
        angular_momentum=lam(Hcm),
        linear_momentum=lam(Lin),
        energy=lam(T + spring_pe),
        momentum_rates=momentum_rates,
        boom_kinematics=boom_kinematics,
        kane=km,
    )


def nominal_parameters(n_booms: int) -> np.ndarray:
    """docs/theory/model.md §5 nominal values (booms alternate 135, -135, 45, -45 degrees)."""
    hub = [6.7e-9, 8300.0, 640.0, 500.0, 11080.0, 3.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    angles = [135.0, -135.0, 45.0, -45.0]
    p = list(hub)
    for i in range(n_booms):
        p += [1.0, 100.0 / 12.0, 10.0, 0.2, 4.0, 1.0, -2.5, 0.0, 0.5, 0.2,
              np.deg2rad(angles[i % 4])]
    return np.array(p, dtype=float)
