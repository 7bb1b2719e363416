"""Independent reference of the 3-D model (docs/theory/spatial.md) with ``sympy.physics.mechanics``.

Kane's method on the *full* coordinates ``[X, Y, Z, roll, pitch, yaw, theta_1..theta_N,
psi_1..psi_N]`` (hub centre of mass at ``(X, Y, Z)``), sharing no code with ``derive/``:
frames by ``orientnew`` in the rotation sequences of docs/theory/spatial.md §1-§2, rigid
bodies with inertia dyadics, hinge torques applied as equal and opposite loads on boom and hub. The
translations are eliminated numerically afterwards (Schur complement).

The aerodynamic loads enter Kane's equations as placeholder force vectors (symbols),
and are computed numerically from the spec's formulas (``aero_forces``) from the
kinematics of the same frames: this keeps the symbolic work small while the loads are still
evaluated by an independent route (the paper's ``C_L`` divided by ``cos α``, the hub's wind
axes built by rotations).

Kane's method and the printing of its functions take most of a minute for N = 2, and several
test files need the same reference: the printed functions are kept in the run's cache
(tests/run_cache.py, keyed by this file's text), so a second file reads what the first derived.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp
import sympy.physics.mechanics as me
from run_cache import stored

HUB_PARAMETERS = ("rho", "V_o", "c", "m_b", "J_b", "I_xxb", "I_zzb", "I_xy", "I_xz", "I_yz", "S_b",
                  "C_Dob", "C_Lob", "C_Dab", "C_Lab", "C_Ybb", "x_acb", "y_acb", "z_acb")
BOOM_PARAMETERS = ("m_", "J_", "Ja_", "L_", "S_", "k_", "b_", "kp_", "bp_", "x_b", "y_b", "z_b",
                   "epsilon_", "xi_", "theta_o", "beta_o", "plate_roll_")


def parameter_names(n_booms: int) -> list[str]:
    """Parameter names of the reference (the symbols of the spatial model's parameter table)."""
    return list(HUB_PARAMETERS) + [f"{stem}{i + 1}" for i in range(n_booms) for stem in BOOM_PARAMETERS]


def paper_cd_cl(sin_a, cos_a, V, c, eps, xi):
    """docs/theory/model.md §3 paper model, one face, as written there (numpy)."""
    f = np.abs(sin_a) + c / (4 * V)
    cd = xi * 2 * f * (1 - eps * (cos_a**2 - sin_a**2)) + (1 - xi) * 2 * f * (1 + 2 / 3 * eps * np.abs(sin_a))
    cl = xi * 2 * f * eps * 2 * sin_a * cos_a + (1 - xi) * 2 * f * 2 / 3 * eps * cos_a * np.sign(sin_a)
    return cd, cl


def schaaf_chambre_plate_force(w, normal, V, c, sigma_N, sigma_T, tau_w):
    """Force on a two-sided thin plate per ``½ ρ V² S``, Schaaf & Chambre's free-molecular panel.

    Written from the textbook form (Schaaf & Chambre 1958; Bird, *Molecular Gas Dynamics*):
    for one face at angle θ between stream and surface (``sin θ = −ŵ·n̂_out``, windward > 0),
    speed ratio ``s = 2V/(√π c)`` (docs/theory/model.md §3),

    ``C_p = [((2−σ_N)/√π · s sin θ + σ_N/2 √τ) e^{−s² sin²θ}
             + ((2−σ_N)(s² sin²θ + ½) + σ_N/2 √(πτ) s sin θ)(1 + erf(s sin θ))] / s²``
    along ``−n̂_out`` and ``C_τ = σ_T cos θ/(√π s) [e^{−s² sin²θ} + √π s sin θ (1 + erf(s sin θ))]``
    along the stream's tangential direction; both faces (``n̂_out = ±n̂``) are added."""
    from scipy.special import erf

    s = 2 * V / (np.sqrt(np.pi) * c)
    tangential = w - (w @ normal) * normal  # = cos θ × the unit tangent: C_τ / cos θ multiplies it
    force = np.zeros(3)
    for n_out in (normal, -normal):
        sin_t = -(w @ n_out)
        x = s * sin_t
        decay, grow = np.exp(-x**2), 1 + erf(x)
        cp = (((2 - sigma_N) / np.sqrt(np.pi) * x + sigma_N / 2 * np.sqrt(tau_w)) * decay
              + ((2 - sigma_N) * (x**2 + 0.5) + sigma_N / 2 * np.sqrt(np.pi * tau_w) * x) * grow) / s**2
        ct_over_cos = sigma_T / (np.sqrt(np.pi) * s) * (decay + np.sqrt(np.pi) * x * grow)
        force += -cp * n_out + ct_over_cos * tangential
    return force


@dataclass
class SpatialReference:
    n_booms: int
    names: list  # parameter names, reference order
    mass_matrix_full: Callable  # (q, p) -> (n_full, n_full)
    forcing_full: Callable  # (q, qd, loads, wheel, p) -> (n_full,)
    kinematics: Callable  # (q, qd, p) -> dict of vectors in inertial components
    angular_momentum: Callable  # (q, qd, p) -> H about the system centre of mass, inertial
    body_velocities: Callable  # (q, qd, p) -> (N+1, 3) centre velocities, inertial
    kinetic_energy_full: Callable  # (q, qd, p) -> T

    def parameters(self, values: dict) -> np.ndarray:
        return np.array([values[name] for name in self.names], dtype=float)

    def aero_forces(self, q, qd, p, gas=None):
        """Hub force and boom forces (inertial components), computed from docs/theory/spatial.md §3.

        ``gas``: None (the paper model) or ``{"model": "schaaf_chambre", "sigma_N",
        "sigma_T", "tau_w"}`` (:func:`schaaf_chambre_plate_force` on each boom)."""
        P = dict(zip(self.names, p))
        kin = self.kinematics(q, qd, p)
        stream = np.array([-P["V_o"], 0.0, 0.0])
        forces = []
        for i in range(self.n_booms):
            k = i + 1
            v_air = stream - kin["v_rot"][i]
            V = np.linalg.norm(v_air)
            w = v_air / V
            normal = kin["normal"][i]
            if gas is not None:
                assert gas["model"] == "schaaf_chambre", gas
                coefficient = schaaf_chambre_plate_force(w, normal, V, P["c"], gas["sigma_N"], gas["sigma_T"],
                                                         gas["tau_w"])
                forces.append(0.5 * P["rho"] * V**2 * P[f"S_{k}"] * coefficient)
                continue
            sin_a = w @ normal
            cos_a = np.sqrt(1.0 - sin_a**2)
            cd, cl = paper_cd_cl(sin_a, cos_a, V, P["c"], P[f"epsilon_{k}"], P[f"xi_{k}"])
            forces.append(0.5 * P["rho"] * V**2 * P[f"S_{k}"]
                          * (cd * w + cl / cos_a * (normal - sin_a * w)))
        # Hub: craft velocity through the air in hub axes gives α, β; stability axes turned
        # by α about body y, wind axes by β about stability z; drag −x_W, lift −z_W, side +y_W.
        B = kin["hub_axes"]  # rows: hub x, y, z in inertial components
        v_body = B @ -stream
        alpha = np.arctan2(-v_body[2], v_body[0])
        beta = np.arcsin(v_body[1] / np.linalg.norm(v_body))
        ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
        x_s, y_s, z_s = np.array([ca, 0, -sa]), np.array([0.0, 1, 0]), np.array([sa, 0, ca])
        x_w, y_w, z_w = cb * x_s + sb * y_s, -sb * x_s + cb * y_s, z_s
        cd = P["C_Dob"] + P["C_Dab"] * alpha
        cl = P["C_Lob"] + P["C_Lab"] * alpha
        cy = P["C_Ybb"] * beta
        F_body = 0.5 * P["rho"] * P["V_o"] ** 2 * P["S_b"] * (-cd * x_w - cl * z_w + cy * y_w)
        return B.T @ F_body, np.array(forces)

    def reduced(self, angles, rates, wheel, p, X=(0.0, 0.0, 0.0), X_dot=(0.0, 0.0, 0.0), gas=None):
        """Attitude ``M``, ``f`` with the translations eliminated (Schur complement)."""
        q = np.r_[X, angles]
        qd = np.r_[X_dot, rates]
        F_hub, F_booms = self.aero_forces(q, qd, p, gas)
        loads = np.r_[F_hub, F_booms.ravel()]
        M = np.asarray(self.mass_matrix_full(q, p), float)
        f = np.asarray(self.forcing_full(q, qd, loads, wheel, p), float).ravel()
        S = np.linalg.solve(M[:3, :3], np.column_stack([M[:3, 3:], f[:3]]))
        return M[3:, 3:] - M[3:, :3] @ S[:, :-1], f[3:] - M[3:, :3] @ S[:, -1]

    def relative_kinetic_energy(self, angles, rates, p):
        """T with the system centre of mass at rest: T_full − ½ m_tot |v_cm|² (König)."""
        q, qd = np.r_[0.0, 0.0, 0.0, angles], np.r_[0.0, 0.0, 0.0, rates]
        P = dict(zip(self.names, p))
        masses = np.array([P["m_b"]] + [P[f"m_{i + 1}"] for i in range(self.n_booms)])
        v = np.asarray(self.body_velocities(q, qd, p), float)
        v_cm = masses @ v / masses.sum()
        return float(self.kinetic_energy_full(q, qd, p)) - 0.5 * masses.sum() * v_cm @ v_cm


#: The printed functions of the reference, each a field of :class:`SpatialReference`.
FUNCTIONS = ("mass_matrix_full", "forcing_full", "kinematic_rows", "angular_momentum", "body_velocities",
             "kinetic_energy_full")


def _derive_sources(N: int, wanted: tuple[str, ...] = FUNCTIONS) -> dict[str, str]:
    """Kane's equations and kinematics of the reference, printed as Python functions (lambdify):
    those named in ``wanted`` (of :data:`FUNCTIONS`)."""
    names = parameter_names(N)
    P = dict(zip(names, sp.symbols(names, real=True)))
    coords = ["X", "Y", "Z", "roll", "pitch", "yaw"] + [f"theta{k}" for k in range(1, N + 1)] \
        + [f"psi{k}" for k in range(1, N + 1)]
    qs = list(me.dynamicsymbols(" ".join(coords)))
    us = list(me.dynamicsymbols(" ".join(f"u_{c}" for c in coords)))
    t = me.dynamicsymbols._t
    X, Y, Z, roll, pitch, yaw = qs[:6]

    Nf = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(Nf, 0)
    # R = Rz(yaw) Ry(-pitch) Rx(roll): successive body-fixed turns about z, new y, new x.
    Bf = Nf.orientnew("B", "Body", [yaw, -pitch, roll], "ZYX")
    hub_cm = O.locatenew("Pb", X * Nf.x + Y * Nf.y + Z * Nf.z)
    hub_cm.set_vel(Nf, us[0] * Nf.x + us[1] * Nf.y + us[2] * Nf.z)
    I_hub = me.inertia(Bf, P["I_xxb"], P["J_b"], P["I_zzb"], P["I_xy"], P["I_yz"], P["I_xz"])
    hub = me.RigidBody("hub", hub_cm, Bf, P["m_b"], (I_hub, hub_cm))
    bodies, loads = [hub], []

    wheel = sp.symbols("u_roll u_pitch u_yaw", real=True)
    hub_torque = wheel[0] * Bf.x - wheel[1] * Bf.y + wheel[2] * Bf.z
    hub_force = sp.symbols("Fb_x Fb_y Fb_z", real=True)
    aero_centre = hub_cm.locatenew("A", P["x_acb"] * Bf.x + P["y_acb"] * Bf.y + P["z_acb"] * Bf.z)
    aero_centre.v2pt_theory(hub_cm, Nf, Bf)
    loads.append((aero_centre, hub_force[0] * Nf.x + hub_force[1] * Nf.y + hub_force[2] * Nf.z))
    boom_force_symbols = []
    centres, boom_frames, normals, v_rot = [], [], [], []
    for i in range(N):
        k = i + 1
        theta, psi = qs[6 + i], qs[6 + N + i]
        # Neutral frame (t_o, p, q): turn about -y by theta_o (x -> azimuth, z -> p), about
        # the new z (= p) by beta_o (x -> t_o), then about t_o by 90 deg (y -> p, z -> q).
        F1 = Bf.orientnew(f"F1_{k}", "Axis", [P[f"theta_o{k}"], -Bf.y])
        F2 = F1.orientnew(f"F2_{k}", "Axis", [P[f"beta_o{k}"], F1.z])
        neutral = F2.orientnew(f"O_{k}", "Axis", [sp.pi / 2, F2.x])
        middle = neutral.orientnew(f"C_{k}", "Axis", [theta, neutral.z])  # Rot(q, theta)
        boom_frame = middle.orientnew(f"Bn_{k}", "Axis", [psi, middle.y])  # Rot(p', psi)
        plate = boom_frame.orientnew(f"Pl_{k}", "Axis", [P[f"plate_roll_{k}"], boom_frame.x])
        hinge = hub_cm.locatenew(f"H_{k}", P[f"x_b{k}"] * Bf.x + P[f"y_b{k}"] * Bf.y + P[f"z_b{k}"] * Bf.z)
        hinge.v2pt_theory(hub_cm, Nf, Bf)
        centre = hinge.locatenew(f"G_{k}", P[f"L_{k}"] / 2 * boom_frame.x)
        centre.v2pt_theory(hinge, Nf, boom_frame)
        inertia = me.inertia(boom_frame, P[f"Ja_{k}"], P[f"J_{k}"], P[f"J_{k}"])
        bodies.append(me.RigidBody(f"boom{k}", centre, boom_frame, P[f"m_{k}"], (inertia, centre)))
        # Universal-joint springs/dampers: about q (hub-fixed) and p' (turned), on the boom,
        # the reaction on the hub.
        tau = ((-P[f"k_{k}"] * theta - P[f"b_{k}"] * theta.diff(t)) * neutral.z
               + (-P[f"kp_{k}"] * psi - P[f"bp_{k}"] * psi.diff(t)) * middle.y)
        loads += [(boom_frame, tau)]
        hub_torque -= tau
        force = sp.symbols(f"F{k}_x F{k}_y F{k}_z", real=True)
        boom_force_symbols += list(force)
        loads.append((centre, force[0] * Nf.x + force[1] * Nf.y + force[2] * Nf.z))
        centres.append(centre)
        boom_frames.append(boom_frame)
        normals.append(plate.y)
        v_rot.append(centre.vel(Nf) - hub_cm.vel(Nf))
    loads.append((Bf, hub_torque))

    kane = me.KanesMethod(Nf, q_ind=qs, u_ind=us, kd_eqs=[qq.diff(t) - uu for qq, uu in zip(qs, us)])
    kane.kanes_equations(bodies, loads)

    q_s = sp.symbols(f"q0:{len(qs)}")
    qd_s = sp.symbols(f"qd0:{len(qs)}")
    replace = dict(zip(qs, q_s))
    replace.update(zip(us, qd_s))
    replace.update({qq.diff(t): s for qq, s in zip(qs, qd_s)})
    p_s = [P[n] for n in names]

    def symbolic(expr):
        return me.msubs(expr, replace)

    def components(vec):
        return sp.Matrix([vec.dot(Nf.x), vec.dot(Nf.y), vec.dot(Nf.z)])

    kinematic_rows = sp.Matrix.vstack(
        sp.Matrix([[Bf.x.dot(Nf.x), Bf.x.dot(Nf.y), Bf.x.dot(Nf.z)],
                   [Bf.y.dot(Nf.x), Bf.y.dot(Nf.y), Bf.y.dot(Nf.z)],
                   [Bf.z.dot(Nf.x), Bf.z.dot(Nf.y), Bf.z.dot(Nf.z)]]),
        *[components(v).T for v in v_rot], *[components(n).T for n in normals],
        *[components(bf.x).T for bf in boom_frames], *[components(c.pos_from(hub_cm)).T for c in centres])

    m_tot = P["m_b"] + sum(P[f"m_{k}"] for k in range(1, N + 1))
    cm = O.locatenew("CM", (P["m_b"] * hub_cm.pos_from(O)
                            + sum((P[f"m_{i + 1}"] * c.pos_from(O) for i, c in enumerate(centres)), sp.S.Zero * Nf.x))
                     / m_tot)
    loads_s = list(hub_force) + boom_force_symbols
    state = [q_s, qd_s, p_s]
    # each (arguments, expression) formed only if asked for
    functions = {
        "mass_matrix_full": lambda: ([q_s, p_s], kane.mass_matrix),
        "forcing_full": lambda: ([q_s, qd_s, loads_s, list(wheel), p_s], kane.forcing),
        "kinematic_rows": lambda: (state, kinematic_rows),
        "angular_momentum": lambda: (state, components(me.angular_momentum(cm, Nf, *bodies))),
        "body_velocities": lambda: (state, sp.Matrix.vstack(*[components(b.masscenter.vel(Nf)).T for b in bodies])),
        "kinetic_energy_full": lambda: (state, sum(b.kinetic_energy(Nf) for b in bodies)),
    }
    assert tuple(functions) == FUNCTIONS
    return {name: inspect.getsource(sp.lambdify(args, symbolic(expr), cse=True))
            for name, (args, expr) in ((name, functions[name]()) for name in wanted)}


def build_reference(n_booms: int, functions: tuple[str, ...] = FUNCTIONS) -> SpatialReference:
    """The reference of ``n_booms`` booms with the printed ``functions`` (of :data:`FUNCTIONS`; the
    fields of the others are None): ``M``, ``f`` and the kinematics are what :meth:`SpatialReference.reduced`
    needs, momentum, velocities and energy cost N = 3 another 2 s, for the tests that use them."""
    N = int(n_booms)
    names = tuple(name for name in FUNCTIONS if name in functions)
    key = f"spatial_reference_{N}" + ("" if names == FUNCTIONS else "_" + "-".join(names))
    printed = {name: None for name in FUNCTIONS}
    for name, source in stored(key, [Path(__file__)], lambda: _derive_sources(N, names)).items():
        namespace = dict(sp.lambdify([], 0).__globals__)  # the modules lambdify prints against
        exec(source, namespace)  # noqa: S102 - lambdify's own printing of the reference
        printed[name] = namespace["_lambdifygenerated"]
    kin_fn = printed.pop("kinematic_rows")

    def kinematics(q, qd, p):
        rows = np.asarray(kin_fn(q, qd, p), float)
        return {"hub_axes": rows[:3], "v_rot": rows[3:3 + N], "normal": rows[3 + N:3 + 2 * N],
                "axis": rows[3 + 2 * N:3 + 3 * N], "position": rows[3 + 3 * N:]}

    return SpatialReference(n_booms=N, names=parameter_names(N), kinematics=kinematics, **printed)
