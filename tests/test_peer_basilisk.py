"""Cross-check against a peer multibody code: Basilisk (the ``peer`` extra, package ``bsk``).

The same craft is set up in Basilisk and in flexaero, in vacuum (no aerodynamics, no
gravity): the planar model as booms on one-axis hinges (``hingedRigidBodyStateEffector`` on
``spacecraft.Spacecraft``), the 3-D model as booms on two-axis hinges
(``spinningBodyTwoDOFStateEffector``: a massless first body turning about the hub-fixed
``q̂``, the boom turning about its own ``p̂``), the springs and dampers as the booms' ``k``
and ``c``. Basilisk integrates with its fixed-step RK4, flexaero with DOP853 at tight
tolerances; compared are the attitude, the boom angles and rates, the energy (Basilisk's
``totRotEnergy``: kinetic energy about the system centre of mass plus spring energy) and the
angular momentum about the system centre of mass, over a short tumble and over a very short
time from random states (the state's change then measures the state derivative; Basilisk's
Python interface does not expose the derivative itself). The mapping of parameters and
angles is docs/theory/peer_basilisk.md.
"""

from __future__ import annotations

from functools import cache
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import flexaero_sym as fx

pytestmark = pytest.mark.requires("Basilisk", "peer")


@cache
def bsk():
    """Basilisk's modules, imported by the first test that runs here: at collection, every xdist
    worker would import them (about 2.5 s of CPU each on a fresh install), run here or not."""
    from Basilisk.simulation import hingedRigidBodyStateEffector, spacecraft, spinningBodyTwoDOFStateEffector
    from Basilisk.utilities import RigidBodyKinematics, SimulationBaseClass, macros

    return SimpleNamespace(hingedRigidBodyStateEffector=hingedRigidBodyStateEffector, spacecraft=spacecraft,
                           spinningBodyTwoDOFStateEffector=spinningBodyTwoDOFStateEffector,
                           RigidBodyKinematics=RigidBodyKinematics, SimulationBaseClass=SimulationBaseClass,
                           macros=macros)


def _rot(axis, angle):
    return Rotation.from_rotvec(angle * np.asarray(axis, float)).as_matrix()


def chart_attitude(angles, rates):
    """``R = Rz(yaw) Ry(−pitch) Rx(roll)`` (hub → reference) and the body rates of the chart
    rates, written from docs/theory/spatial.md §1."""
    roll, pitch, yaw = angles
    x, y, z = np.eye(3)
    R = _rot(z, yaw) @ _rot(y, -pitch) @ _rot(x, roll)
    Rx, Ry = _rot(x, roll), _rot(y, -pitch)
    omega = Rx.T @ Ry.T @ (rates[2] * z) + Rx.T @ (-rates[1] * y) + rates[0] * x
    return R, omega


def _column(v):
    return np.asarray(v, float).reshape(3, 1).tolist()


def _hub(sc, hub, R, omega):
    sc.hub.mHub = hub["mass"]
    sc.hub.r_BcB_B = _column([0.0, 0.0, 0.0])  # body frame origin at the hub centre of mass
    sc.hub.IHubPntBc_B = hub["tensor"].tolist()
    sc.hub.r_CN_NInit = _column([0.0, 0.0, 0.0])  # system centre of mass at rest at the origin
    sc.hub.v_CN_NInit = _column([0.0, 0.0, 0.0])
    sc.hub.sigma_BNInit = _column(bsk().RigidBodyKinematics.C2MRP(R.T))  # dcm_BN = Rᵀ
    sc.hub.omega_BN_BInit = _column(omega)


def _simulate(build, t_end, dt):
    sim = bsk().SimulationBaseClass.SimBaseClass()
    sim.CreateNewProcess("dynamics").addTask(sim.CreateNewTask("task", bsk().macros.sec2nano(dt)))
    sc = bsk().spacecraft.Spacecraft()
    sc.ModelTag = "craft"
    recorders = build(sim, sc)
    sim.AddModelToTask("task", sc)
    state = sc.scStateOutMsg.recorder()
    log = sc.logger(["totRotEnergy", "totRotAngMomPntC_N"])
    for r in [state, log] + [r for pair in recorders for r in pair]:
        sim.AddModelToTask("task", r)
    sim.InitializeSimulation()
    sim.ConfigureStopTime(bsk().macros.sec2nano(t_end))
    sim.ExecuteSimulation()
    R = np.array([bsk().RigidBodyKinematics.MRP2C(s).T for s in np.asarray(state.sigma_BN)])
    return {"t": np.asarray(state.times()) * 1e-9, "R": R, "omega": np.asarray(state.omega_BN_B),
            "energy": np.asarray(log.totRotEnergy), "H": np.asarray(log.totRotAngMomPntC_N),
            "angles": [[np.asarray(r.theta) for r in pair] for pair in recorders],
            "rates": [[np.asarray(r.thetaDot) for r in pair] for pair in recorders]}


def neutral_frame(theta_o_deg, elevation_deg=0.0):
    """Rows t̂_o, p̂, q̂ in hub axes (docs/theory/spatial.md §2)."""
    to, be = np.radians(theta_o_deg), np.radians(elevation_deg)
    t_hat = np.cos(be) * np.array([np.cos(to), 0.0, np.sin(to)]) + np.sin(be) * np.array([0.0, 1.0, 0.0])
    p_hat = np.array([-np.sin(to), 0.0, np.cos(to)])
    return np.array([t_hat, p_hat, np.cross(t_hat, p_hat)])


# ------------------------------------------------------------------ crafts


def random_craft(rng, n_booms, spatial):
    """An asymmetric craft: every boom its own values, hinges off the axes, products of inertia."""
    inertia = rng.uniform(3000.0, 12000.0)
    ixx, izz = rng.uniform(0.6, 1.0) * inertia, rng.uniform(0.6, 1.0) * inertia  # triangle inequality
    tensor = np.diag([ixx, inertia, izz])
    if spatial:
        off = rng.uniform(-0.03, 0.03, 3) * inertia
        tensor[0, 1] = tensor[1, 0] = off[0]
        tensor[0, 2] = tensor[2, 0] = off[1]
        tensor[1, 2] = tensor[2, 1] = off[2]
    booms = []
    for _ in range(n_booms):
        length, mass = rng.uniform(4.0, 12.0), rng.uniform(0.5, 3.0)
        booms.append({
            "mass": mass, "length": length, "inertia": mass * length**2 / 12 * rng.uniform(0.8, 1.2),
            "axial_inertia": rng.uniform(0.01, 0.05), "stiffness": rng.uniform(1.0, 8.0),
            "damping": rng.uniform(0.1, 1.5), "out_of_plane_stiffness": rng.uniform(1.0, 8.0),
            "out_of_plane_damping": rng.uniform(0.1, 1.5),
            "hinge": [rng.uniform(-2.5, 2.5), rng.uniform(-0.5, 0.5) if spatial else 0.0, rng.uniform(-1.0, 1.0)],
            "neutral_angle": rng.uniform(20.0, 160.0) * rng.choice([-1.0, 1.0]),
            "elevation": rng.uniform(-40.0, 40.0) if spatial else 0.0,
        })
    return {"mass": rng.uniform(200.0, 800.0), "tensor": tensor}, booms


def flexaero_config(hub, booms, spatial):
    """The same craft in flexaero, in vacuum."""
    data = fx.load_config("paper_2boom").to_dict()
    data["atmosphere"]["density"] = 0.0
    T = hub["tensor"]
    data["body"].update(mass=hub["mass"], inertia=T[1, 1])
    keys = ["mass", "inertia", "length", "stiffness", "damping", "neutral_angle"]
    if spatial:
        data["model"] = {"kind": "spatial"}
        data["body"].update(inertia_xx=T[0, 0], inertia_zz=T[2, 2], inertia_xy=T[0, 1], inertia_xz=T[0, 2],
                            inertia_yz=T[1, 2], aero_center=[0.0, 0.0, 0.0])
        keys += ["axial_inertia", "out_of_plane_stiffness", "out_of_plane_damping", "elevation"]
    rows = []
    for b in booms:
        row = {k: float(b[k]) for k in keys}
        row["hinge"] = [float(v) for v in (b["hinge"] if spatial else (b["hinge"][0], b["hinge"][2]))]
        row.update(area=0.2, rebound=0.5, specular_fraction=0.2)
        rows.append(row)
    data["booms"] = rows
    return fx.load_config(data)


def basilisk_planar(hub, booms, x0, t_end, dt):
    """Planar booms as hinged rigid bodies; ``x0 = [θ_b, θ_n.., θ̇_b, θ̇_n..]``."""
    n = len(booms)
    R, omega = chart_attitude([0.0, x0[0], 0.0], [0.0, x0[n + 1], 0.0])

    def build(sim, sc):
        _hub(sc, hub, R, omega)
        recorders = []
        for i, b in enumerate(booms):
            panel = bsk().hingedRigidBodyStateEffector.HingedRigidBodyStateEffector()
            panel.ModelTag = f"boom{i + 1}"
            panel.mass = b["mass"]
            # panel frame: s₁ from the centre toward the hinge, s₂ the hinge axis
            panel.IPntS_S = np.diag([b["axial_inertia"], b["inertia"], b["inertia"]]).tolist()
            panel.d = b["length"] / 2
            panel.k, panel.c = b["stiffness"], b["damping"]
            panel.r_HB_B = _column(b["hinge"])
            # hinge frame: h₁ = −t̂_o (the centre sits at −d h₁), h₂ = −y (docs/theory/model.md's positive
            # sense), h₃ = h₁ × h₂
            t_hat, _, q_hat = neutral_frame(b["neutral_angle"])
            h1 = -t_hat
            panel.dcm_HB = np.array([h1, q_hat, np.cross(h1, q_hat)]).tolist()
            panel.thetaInit, panel.thetaDotInit = x0[1 + i], x0[n + 2 + i]
            panel.nameOfThetaState, panel.nameOfThetaDotState = f"theta{i + 1}", f"thetaDot{i + 1}"
            sc.addStateEffector(panel)
            sim.AddModelToTask("task", panel)
            recorders.append([panel.hingedRigidBodyOutMsg.recorder()])
        return recorders

    return _simulate(build, t_end, dt)


def basilisk_spatial(hub, booms, x0, t_end, dt):
    """Two-axis booms; ``x0`` the chart state ``[roll, pitch, yaw, θ.., ψ.., rates]``."""
    n = len(booms)
    m = 3 + 2 * n
    R, omega = chart_attitude(x0[:3], x0[m:m + 3])

    def build(sim, sc):
        _hub(sc, hub, R, omega)
        recorders = []
        for i, b in enumerate(booms):
            boom = bsk().spinningBodyTwoDOFStateEffector.SpinningBodyTwoDOFStateEffector()
            boom.ModelTag = f"boom{i + 1}"
            # S1 at θ₁ = 0 is the neutral frame (t̂_o, p̂, q̂); θ₁ about its q̂, then θ₂ about
            # the turned p̂: hub · neutral · Rot(q̂, θ) · Rot(p̂, ψ)
            boom.dcm_S10B = neutral_frame(b["neutral_angle"], b["elevation"]).tolist()
            boom.dcm_S20S1 = np.eye(3).tolist()
            boom.s1Hat_S1 = _column([0.0, 0.0, 1.0])
            boom.s2Hat_S2 = _column([0.0, 1.0, 0.0])
            boom.r_S1B_B = _column(b["hinge"])
            boom.r_S2S1_S1 = _column([0.0, 0.0, 0.0])  # both axes through the hinge point
            boom.mass1 = 0.0  # the universal joint's cross carries nothing
            boom.IS1PntSc1_S1 = np.zeros((3, 3)).tolist()
            boom.r_Sc1S1_S1 = _column([0.0, 0.0, 0.0])
            boom.mass2 = b["mass"]
            boom.IS2PntSc2_S2 = np.diag([b["axial_inertia"], b["inertia"], b["inertia"]]).tolist()
            boom.r_Sc2S2_S2 = _column([b["length"] / 2, 0.0, 0.0])
            boom.k1, boom.c1 = b["stiffness"], b["damping"]
            boom.k2, boom.c2 = b["out_of_plane_stiffness"], b["out_of_plane_damping"]
            boom.theta1Init, boom.theta2Init = x0[3 + i], x0[3 + n + i]
            boom.theta1DotInit, boom.theta2DotInit = x0[m + 3 + i], x0[m + 3 + n + i]
            sc.addStateEffector(boom)
            sim.AddModelToTask("task", boom)
            recorders.append([boom.spinningBodyOutMsgs[0].recorder(), boom.spinningBodyOutMsgs[1].recorder()])
        return recorders

    return _simulate(build, t_end, dt)


# ------------------------------------------------------------------ comparisons

def _compare_planar(peer, run, n, tol):
    """Attitude, boom angles/rates, energy, angular momentum (planar: H along −y)."""
    theta_b = np.arctan2(peer["R"][:, 2, 0], peer["R"][:, 0, 0])  # body x = (cos θ_b, 0, sin θ_b)
    np.testing.assert_allclose(theta_b, run.theta[:, 0], rtol=0, atol=tol["angle"])
    np.testing.assert_allclose(-peer["omega"][:, 1], run.theta_dot[:, 0], rtol=0, atol=tol["rate"])
    for i in range(n):
        np.testing.assert_allclose(peer["angles"][i][0], run.theta[:, 1 + i], rtol=0, atol=tol["angle"])
        np.testing.assert_allclose(peer["rates"][i][0], run.theta_dot[:, 1 + i], rtol=0, atol=tol["rate"])
    np.testing.assert_allclose(peer["energy"], run.energy, rtol=tol["energy"])
    np.testing.assert_allclose(-peer["H"][:, 1], run.angular_momentum, rtol=tol["energy"])
    np.testing.assert_allclose(peer["H"][:, [0, 2]], 0.0, atol=1e-12 * np.abs(peer["H"]).max())


def _compare_spatial(peer, run, n, tol):
    q = run.quaternion
    R = Rotation.from_quat(np.column_stack([q[:, 1:], q[:, 0]])).as_matrix()
    np.testing.assert_allclose(peer["R"], R, rtol=0, atol=tol["angle"])
    np.testing.assert_allclose(peer["omega"], run.omega, rtol=0, atol=tol["rate"])
    for i in range(n):
        np.testing.assert_allclose(peer["angles"][i][0], run.theta[:, i], rtol=0, atol=tol["angle"])
        np.testing.assert_allclose(peer["angles"][i][1], run.psi[:, i], rtol=0, atol=tol["angle"])
        np.testing.assert_allclose(peer["rates"][i][0], run.theta_dot[:, i], rtol=0, atol=tol["rate"])
        np.testing.assert_allclose(peer["rates"][i][1], run.psi_dot[:, i], rtol=0, atol=tol["rate"])
    np.testing.assert_allclose(peer["energy"], run.energy, rtol=tol["energy"])
    H = np.linalg.norm(peer["H"], axis=1).max()
    np.testing.assert_allclose(peer["H"], run.angular_momentum, rtol=0, atol=tol["energy"] * H)


# Basilisk's RK4 at 5 ms on modes below 1 rad/s: local error ~(ω dt)⁵/120 ≈ 1e-15, so a
# 10 s tumble agrees to ~1e-12; the tolerances leave two decades for the integrators.
TUMBLE_TOL = {"angle": 1e-10, "rate": 1e-11, "energy": 1e-10}
TUMBLE_TIME, TUMBLE_STEP = 10.0, 0.005


@pytest.mark.parametrize("seed", [1, 2])
def test_planar_tumble_equals_basilisk(seed):
    rng = np.random.default_rng(seed)
    n = 2 + seed  # 3 and 4 booms
    hub, booms = random_craft(rng, n, spatial=False)
    x0 = np.r_[rng.uniform(-0.5, 0.5, n + 1), rng.uniform(-0.05, 0.05, n + 1)]
    peer = basilisk_planar(hub, booms, x0, TUMBLE_TIME, TUMBLE_STEP)
    run = fx.simulate(flexaero_config(hub, booms, False), t_end=TUMBLE_TIME, x0=x0, t_eval=peer["t"],
                      rtol=1e-12, atol=1e-14, linear_point=None)
    _compare_planar(peer, run, n, TUMBLE_TOL)
    # not a trivial check: the booms swung, the hub turned and the dampers took energy
    assert np.ptp(run.theta[:, 1:], axis=0).min() > 0.05 and np.ptp(run.theta[:, 0]) > 0.01
    assert run.energy[-1] < 0.995 * run.energy[0]


@pytest.mark.parametrize("seed", [3, 4])
def test_spatial_tumble_equals_basilisk(seed):
    rng = np.random.default_rng(seed)
    n = 2
    hub, booms = random_craft(rng, n, spatial=True)
    m = 3 + 2 * n
    x0 = np.r_[rng.uniform(-0.5, 0.5, m), rng.uniform(-0.05, 0.05, m)]
    peer = basilisk_spatial(hub, booms, x0, TUMBLE_TIME, TUMBLE_STEP)
    run = fx.simulate(flexaero_config(hub, booms, True), t_end=TUMBLE_TIME, x0=x0, t_eval=peer["t"],
                      rtol=1e-12, atol=1e-14, linear_point=None)
    _compare_spatial(peer, run, n, TUMBLE_TOL)
    assert np.ptp(run.psi, axis=0).min() > 0.02 and np.ptp(run.theta, axis=0).min() > 0.02
    assert np.ptp(run.euler_321, axis=0).min() > 0.01


def test_spatial_undamped_tumble_conserves_what_basilisk_conserves():
    """Dampers off: both codes hold energy and the angular momentum vector, and agree."""
    rng = np.random.default_rng(5)
    hub, booms = random_craft(rng, 2, spatial=True)
    for b in booms:
        b["damping"] = b["out_of_plane_damping"] = 0.0
    x0 = np.r_[rng.uniform(-0.5, 0.5, 7), rng.uniform(-0.1, 0.1, 7)]
    peer = basilisk_spatial(hub, booms, x0, TUMBLE_TIME, TUMBLE_STEP)
    run = fx.simulate(flexaero_config(hub, booms, True), t_end=TUMBLE_TIME, x0=x0, t_eval=peer["t"],
                      rtol=1e-12, atol=1e-14, linear_point=None)
    _compare_spatial(peer, run, 2, TUMBLE_TOL)
    for energy in (peer["energy"], run.energy):
        assert np.ptp(energy) < 1e-10 * energy[0]
    for H in (peer["H"], run.angular_momentum):
        assert np.abs(H - H[0]).max() < 1e-10 * np.linalg.norm(H[0])


# From random states (large angles and rates) the state after h = 20 ms: x(h) − x(0) =
# h ẋ + O(h²), so agreement of the change to 1e-9 of its size checks the state derivative
# (and its first time derivative) at that state. Basilisk at 0.5 ms steps: RK4 error ~1e-16.
SHORT_TIME, SHORT_STEP = 0.02, 0.0005


@pytest.mark.parametrize("spatial", [False, True], ids=["planar", "spatial"])
def test_state_change_from_random_states_equals_basilisk(spatial):
    rng = np.random.default_rng(11 + spatial)
    compared = 0
    for n in (1, 2, 3) if not spatial else (1, 2):
        hub, booms = random_craft(rng, n, spatial)
        cfg = flexaero_config(hub, booms, spatial)
        for _ in range(3):
            m = n + 1 if not spatial else 3 + 2 * n
            x0 = np.r_[rng.uniform(-1.2, 1.2, m), rng.uniform(-0.5, 0.5, m)]
            if spatial:
                x0[1] = rng.uniform(-1.0, 1.0)  # away from the chart's pitch ±90°
            peer = (basilisk_spatial if spatial else basilisk_planar)(hub, booms, x0, SHORT_TIME, SHORT_STEP)
            run = fx.simulate(cfg, t_end=SHORT_TIME, x0=x0, t_eval=peer["t"], rtol=1e-13, atol=1e-15,
                              linear_point=None)
            if spatial:
                got = np.c_[run.omega, run.theta_dot, run.psi_dot]
                want = np.c_[peer["omega"], *[r for pair in peer["rates"] for r in pair]]
                order = [0, 1, 2] + [3 + 2 * i for i in range(n)] + [4 + 2 * i for i in range(n)]
                want = want[:, order]
            else:
                got = run.theta_dot
                want = np.c_[-peer["omega"][:, 1], *[pair[0] for pair in peer["rates"]]]
            change = want[-1] - want[0]
            np.testing.assert_allclose(got[-1] - got[0], change, rtol=0, atol=1e-9 * np.abs(change).max())
            assert np.abs(change).max() > 1e-4  # the accelerations were not negligible
            compared += 1
    assert compared == (9 if not spatial else 6)
