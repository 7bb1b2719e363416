"""The shipped 3-D kernels against the independent mechanics reference, and gravity gradient
in roll and yaw against the textbook.

- The installed ``spatial_booms_4`` and ``spatial_booms_6`` kernels (C) against the
  ``sympy.physics.mechanics`` reference (tests/spatial_reference.py) built for N = 3 with
  aerodynamics on, at random states and parameters: each comparison gives three of the
  kernel's boom slots the reference's booms and makes the others massless, springless and
  without area (such a boom adds nothing to the other coordinates' rows of M and f), and
  the slot triples cover every boom and every pair of booms. Building the reference for
  N = 6 (and even N = 4) takes minutes, N = 3 about a minute on one core.
- Roll–yaw libration of a stiff-boom craft on a circular orbit in near-vacuum: the spatial
  model's linearization against the closed form for principal axes (docs/theory/pass.md §3
  gravity gradient; e.g. Hughes, *Spacecraft Attitude Dynamics*, §9.3):
  ``ω⁴ − n² (1 + 3 k₁ + k₁ k₃) ω² + 4 n⁴ k₁ k₃ = 0`` with ``k₁ = (I_y − I_z)/I_x``,
  ``k₃ = (I_y − I_x)/I_z`` and pitch ``ω² = 3 n² (I_x − I_z)/I_y``; then, with products of
  inertia, against the linearized Euler equations of the locked rigid body written here
  (equilibrium attitude and frequencies).
"""

from __future__ import annotations

import math
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from scipy.spatial.transform import Rotation

import flexaero_sym as fx

HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE.parent):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from spatial_reference import BOOM_PARAMETERS, build_reference  # noqa: E402
from test_spatial import random_parameters, rel_err  # noqa: E402

RTOL = 1e-10
EDGE_ON_MIN_SIN = 1e-2
# the spring, damper, mass, inertia and area of a boom that must not be there (an area of
# exactly 0 makes the kernels' aerodynamics 0/0; 1e-200 m² scales its loads to nothing)
DUMMY = {"m_": 0.0, "J_": 0.0, "Ja_": 0.0, "S_": 1e-200, "k_": 0.0, "b_": 0.0, "kp_": 0.0, "bp_": 0.0}
# boom slots of the kernel given the reference's three booms: every slot and every pair
SLOTS = {4: [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)],
         6: [(0, 1, 2), (3, 4, 5), (0, 3, 4), (1, 3, 5), (2, 4, 5), (0, 2, 5), (1, 2, 4), (0, 1, 5)]}


@cache
def reference3():
    return build_reference(3, ("mass_matrix_full", "forcing_full", "kinematic_rows"))  # what .reduced needs


def _sin_alpha(ref, angles, rates, p):
    kin = ref.kinematics(np.r_[0.0, 0.0, 0.0, angles], np.r_[0.0, 0.0, 0.0, rates], p)
    V = dict(zip(ref.names, p))["V_o"]
    sins = []
    for v_rot, normal in zip(kin["v_rot"], kin["normal"]):
        w = np.array([-V, 0.0, 0.0]) - v_rot
        sins.append(w @ normal / np.linalg.norm(w))
    return np.array(sins)


def _kernel_values(values, slots, n_kernel, rng):
    """The reference's parameters (booms 1..3) in the kernel's slots, dummies elsewhere."""
    out = {k: v for k, v in values.items() if not any(k.startswith(s) and k[len(s):].isdigit()
                                                       for s in BOOM_PARAMETERS + ("shape_", "d_"))}
    for slot in range(n_kernel):
        if slot in slots:
            source = slots.index(slot) + 1
        else:
            source = int(rng.integers(1, 4))  # a dummy keeps some boom's geometry
        for stem in BOOM_PARAMETERS + ("shape_", "d_"):
            value = values[f"{stem}{source}"]
            if slot not in slots and stem in DUMMY:
                value = DUMMY[stem]
            out[f"{stem}{slot + 1}"] = value
    return out


@pytest.mark.parametrize("n_kernel", [4, 6])
def test_shipped_spatial_kernels_match_the_reference(n_kernel):
    ref = reference3()
    model = fx.load_model(n_kernel, kind="spatial")
    rng = np.random.default_rng(700 + n_kernel)
    compared = 0
    for slots in SLOTS[n_kernel]:
        done = 0
        while done < 2:
            values = random_parameters(rng, 3)
            p_ref = ref.parameters(values)
            angles = np.deg2rad(rng.uniform(-40.0, 40.0, 9))
            rates = rng.uniform(-0.5, 0.5, 9)
            if np.abs(_sin_alpha(ref, angles, rates, p_ref)).min() < EDGE_ON_MIN_SIN:
                continue
            wheel = rng.uniform(-5.0, 5.0, 3)
            M_ref, f_ref = ref.reduced(angles, rates, wheel, p_ref)
            kv = _kernel_values(values, list(slots), n_kernel, rng)
            p = np.array([kv[name] for name in model.parameter_names])
            n_q = 3 + 2 * n_kernel
            q, qd = np.zeros(n_q), np.zeros(n_q)
            q[:3], qd[:3] = angles[:3], rates[:3]
            # dummies at random angles and rates: they must not matter
            dummies = [s for s in range(n_kernel) if s not in slots]
            for j, slot in enumerate(slots):
                q[3 + slot], q[3 + n_kernel + slot] = angles[3 + j], angles[6 + j]
                qd[3 + slot], qd[3 + n_kernel + slot] = rates[3 + j], rates[6 + j]
            for slot in dummies:
                q[3 + slot], q[3 + n_kernel + slot] = np.deg2rad(rng.uniform(-40, 40, 2))
                qd[3 + slot], qd[3 + n_kernel + slot] = rng.uniform(-0.5, 0.5, 2)
            rows = [0, 1, 2] + [3 + s for s in slots] + [3 + n_kernel + s for s in slots]
            M = model.mass_matrix(q, p)[np.ix_(rows, rows)]
            f = model.forcing(q, qd, wheel, p)[rows]
            assert rel_err(M, M_ref) < RTOL
            assert rel_err(f, f_ref) < RTOL
            # the aerodynamic part is not negligible in f
            _, f_vac = ref.reduced(angles, rates, wheel, p_ref * np.array([n != "rho" for n in ref.names]))
            assert rel_err(f_vac, f_ref) > 1e-3
            done += 1
            compared += 1
    assert compared == 2 * len(SLOTS[n_kernel])


# ---------------------------------------------------------------------------------- libration

MU = 3.986004418e14
R_EARTH = 6378137.0
ALTITUDE_KM = 400.0
STIFF = 1e6  # N m/rad: the booms locked (their modes near 300 rad/s, libration 1e-3 rad/s)


def libration_config(products=(0.0, 0.0, 0.0)):
    """Hub and four stiff booms on a circular 400 km orbit, density negligible."""
    data = fx.load_config("paper_2boom_pass").to_dict()
    data["model"] = {"kind": "spatial"}
    data["orbit"].update(perigee_altitude=ALTITUDE_KM, apogee_altitude=ALTITUDE_KM, window=[0.0, 10.0])
    data["atmosphere"] = {"model": "exponential", "ref_altitude": ALTITUDE_KM, "ref_density": 1e-30,
                          "scale_height": 50.0, "thermal_speed": 640.0}
    data["body"].update(mass=400.0, inertia=4000.0, inertia_xx=3000.0, inertia_zz=1800.0,
                        inertia_xy=products[0], inertia_xz=products[1], inertia_yz=products[2],
                        aero_center=[0.0, 0.0, 0.0], cd0=0.0)
    # along ±z (the local vertical) and along ±y: principal axes stay the body axes
    layout = [([0.0, 0.0, 0.6], 90.0, 0.0, 10.0), ([0.0, 0.0, -0.6], -90.0, 0.0, 10.0),
              ([0.0, 0.5, 0.0], 0.0, 90.0, 4.0), ([0.0, -0.5, 0.0], 0.0, -90.0, 4.0)]
    data["booms"] = [{"mass": 1.5, "inertia": 1.5 * L**2 / 12, "axial_inertia": 0.01, "length": L, "area": 0.2,
                      "stiffness": STIFF, "damping": 10.0, "out_of_plane_stiffness": STIFF,
                      "out_of_plane_damping": 10.0, "hinge": hinge, "rebound": 0.5, "specular_fraction": 0.2,
                      "neutral_angle": theta_o, "elevation": elevation}
                     for hinge, theta_o, elevation, L in layout]
    return fx.load_config(data)


def locked_inertia(cfg):
    """Inertia tensor of hub + booms about the system centre of mass, hub axes (by hand)."""
    hub = np.array([[cfg.value("body.inertia_xx"), cfg.value("body.inertia_xy"), cfg.value("body.inertia_xz")],
                    [cfg.value("body.inertia_xy"), cfg.value("body.inertia"), cfg.value("body.inertia_yz")],
                    [cfg.value("body.inertia_xz"), cfg.value("body.inertia_yz"), cfg.value("body.inertia_zz")]])
    masses, centres, own = [cfg.value("body.mass")], [np.zeros(3)], [hub]
    for i in range(cfg.n_booms):
        v = lambda key: cfg.value(f"booms[{i}].{key}")  # noqa: E731
        to, be = math.radians(v("neutral_angle")), math.radians(v("elevation"))
        t = math.cos(be) * np.array([math.cos(to), 0.0, math.sin(to)]) + math.sin(be) * np.array([0, 1.0, 0])
        centres.append(np.array([v(f"hinge[{k}]") for k in range(3)]) + v("length") / 2 * t)
        masses.append(v("mass"))
        own.append(v("inertia") * (np.eye(3) - np.outer(t, t)) + v("axial_inertia") * np.outer(t, t))
    masses, centres = np.array(masses), np.array(centres)
    rel = centres - masses @ centres / masses.sum()
    return sum(own) + sum(m * (r @ r * np.eye(3) - np.outer(r, r)) for m, r in zip(masses, rel))


def _orbit_rate():
    r = R_EARTH + 1e3 * ALTITUDE_KM
    return math.sqrt(MU / r**3)


def _slow_frequencies(cfg, point):
    frozen = cfg.at_time(0.0, frozen=True)
    lin = fx.model_for(frozen).linearize(frozen, point=point)
    lam = lin.eigenvalues()
    slow = lam[np.abs(lam) < 0.1]
    assert slow.size == 6 and np.abs(lam[np.abs(lam) >= 0.1]).min() > 100.0
    return np.sort(np.abs(slow.imag))[::2], lin


def test_roll_yaw_libration_equals_the_closed_form_for_principal_axes():
    cfg = libration_config()
    n = _orbit_rate()
    I = locked_inertia(cfg)
    assert np.abs(I - np.diag(np.diag(I))).max() < 1e-9 * I.max()  # principal: the closed form applies
    Ix, Iy, Iz = np.diag(I)
    assert Iy > Ix > Iz  # the Lagrange region: roll, pitch and yaw all stable
    k1, k3 = (Iy - Iz) / Ix, (Iy - Ix) / Iz
    b = 1 + 3 * k1 + k1 * k3
    roll_yaw = np.sqrt(n**2 * (b + np.array([-1.0, 1.0]) * math.sqrt(b**2 - 16 * k1 * k3)) / 2)
    pitch = n * math.sqrt(3 * (Ix - Iz) / Iy)
    expected = np.sort(np.r_[roll_yaw, pitch])
    got, lin = _slow_frequencies(cfg, "neutral")
    # locked-boom error ~(ω/ω_boom)² ~ 1e-11; the rest is round-off of 1e-3 rad/s frequencies
    np.testing.assert_allclose(got, expected, rtol=1e-7)
    # the closed form with roll and yaw axes exchanged (a convention error) is told apart
    k1s, k3s = (Iy - Ix) / Iz, (Iy - Iz) / Ix
    bs = 1 + 3 * k1s + k1s * k3s
    swapped = np.sqrt(n**2 * (bs + np.array([-1.0, 1.0]) * math.sqrt(bs**2 - 16 * k1s * k3s)) / 2)
    assert np.abs(np.sort(np.r_[swapped, pitch]) / expected - 1).max() > 1e-2
    # the neutral point is the equilibrium there (booms along the local vertical and orbit normal)
    assert np.abs(lin.F0).max() < 1e-12


def _rigid_body_rhs(I, n):
    """Euler's equations of the locked craft in the orbital frame (+x flight, +z zenith, +y
    the orbit normal: the frame turns at n about +y); attitude a small rotation δ on R₀."""
    I_inv = np.linalg.inv(I)
    y, z = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])

    def rhs(R0, state):
        delta, omega = state[:3], state[3:]
        R = R0 @ Rotation.from_rotvec(delta).as_matrix()  # body → orbital
        c = R.T @ z  # zenith in body axes
        torque = 3 * n**2 * np.cross(c, I @ c)
        omega_dot = I_inv @ (torque - np.cross(omega, I @ omega))
        return np.r_[omega - R.T @ (n * y), omega_dot]  # δ̇ to first order

    return rhs


def test_libration_with_products_of_inertia_equals_the_rigid_body_by_hand():
    """Products of inertia turn the equilibrium attitude away from the orbital frame and couple
    pitch with roll and yaw: the trim attitude and the three frequencies against Euler's
    equations of the locked body linearized here by central differences."""
    cfg = libration_config(products=(60.0, -90.0, 45.0))
    n = _orbit_rate()
    I = locked_inertia(cfg)
    rhs = _rigid_body_rhs(I, n)

    def equilibrium_residual(rotvec):
        R0 = Rotation.from_rotvec(rotvec).as_matrix()
        omega0 = R0.T @ np.array([0.0, n, 0.0])
        return rhs(R0, np.r_[np.zeros(3), omega0])[3:] / n**2

    sol = scipy.optimize.root(equilibrium_residual, np.zeros(3), tol=1e-14)
    assert np.abs(equilibrium_residual(sol.x)).max() < 1e-12
    R0 = Rotation.from_rotvec(sol.x).as_matrix()
    x0 = np.r_[np.zeros(3), R0.T @ np.array([0.0, n, 0.0])]
    h = 1e-6 * np.r_[np.ones(3), n * np.ones(3)]
    A = np.column_stack([(rhs(R0, x0 + h[k] * e) - rhs(R0, x0 - h[k] * e)) / (2 * h[k])
                         for k, e in enumerate(np.eye(6))])
    expected = np.sort(np.abs(scipy.linalg.eigvals(A).imag))[::2]
    got, lin = _slow_frequencies(cfg, "trim")
    np.testing.assert_allclose(got, expected, rtol=1e-6)
    # the trim attitude (3-2-1 chart, R = Rz(yaw) Ry(−pitch) Rx(roll)) is the rigid body's
    roll, pitch, yaw = lin.x_op[:3]
    R_trim = (Rotation.from_rotvec([0, 0, yaw]) * Rotation.from_rotvec([0, -pitch, 0])
              * Rotation.from_rotvec([roll, 0, 0])).as_matrix()
    # the hub is turned by the products; the booms barely bend (stiff)
    assert np.abs(R_trim - R0).max() < 1e-7 and np.abs(sol.x).max() > 1e-3
    # and the frequencies moved away from the principal-axis ones
    principal, _ = _slow_frequencies(libration_config(), "neutral")
    assert np.abs(got / principal - 1).max() > 1e-4
