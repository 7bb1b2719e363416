"""The quaternion (body-rate) kernels of ``generated/spatial_booms_N/`` by independent routes.

- ``rhs_quaternion`` equals the chart-form ``rhs`` mapped through ``ν = S q̇`` (the same
  physics in other coordinates), at random states away from pitch ±90°: the quaternion
  from the chart's R by SciPy, ``ω̇_b = W q̈_hub + Ṡ q̇``; its quaternion rate moves R
  as the chart's angles do (central differences of both rotations);
- ``energy`` and ``angular_momentum`` equal the chart's ``½ q̇ᵀ M q̇ + springs`` and the
  ``sympy.physics.mechanics`` reference's angular momentum about the system centre of mass;
- in vacuum, undamped, wheels off, a tumbling motion from pitch = 90° (where the chart
  is singular) keeps both to ~1e-10 (SciPy ``solve_ivp``, DOP853, rtol 1e-13);
- a wheel torque changes ``H`` at the rate of the hub torque it applies (``R τ``): the
  wheels' own momentum is not in ``H``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE.parent):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from test_spatial import random_cases, random_parameters, random_state, reference, rel_err, spatial_kernels, vector  # noqa: E402
from test_spatial_generated import numpy_module  # noqa: E402

RTOL = 1e-10


def quaternion_of(R):
    """(w, x, y, z) of a rotation matrix (SciPy's scalar-last quaternion reordered)."""
    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def rotation_of(quaternion):
    w, x, y, z = quaternion
    return Rotation.from_quat([x, y, z, w]).as_matrix()


def body_state(kernels, q, qd, p):
    """The quaternion-form state of the chart state (q, q̇)."""
    omega = kernels("hub_angular_velocity", q, qd, p=p)
    return np.r_[quaternion_of(kernels("rotation", q, p=p)), q[3:], omega, qd[3:]], omega


@pytest.mark.parametrize("n_booms", [1, 2])
def test_rhs_quaternion_is_the_chart_rhs_in_body_rates(n_booms):
    module, kernels = numpy_module(n_booms), spatial_kernels(n_booms)
    N, n = n_booms, 3 + 2 * n_booms
    h = 1e-6
    for angles, rates, wheel, values in random_cases(n_booms, 1200 + n_booms, 4):
        p = vector(kernels.model, values)
        x_body, omega = body_state(kernels, angles, rates, p)
        xdot = module.rhs_quaternion(x_body, wheel, p)
        assert xdot.shape == (2 * n + 1,)
        qdd = module.rhs(np.r_[angles, rates], wheel, p)[n:]
        omega_dot = kernels("hub_angular_velocity", angles, qdd, p=p) + kernels("hub_angular_velocity_rate",
                                                                                angles, rates, p=p)
        assert rel_err(xdot[4:4 + 2 * N], rates[3:]) == 0.0
        assert rel_err(xdot[4 + 2 * N:], np.r_[omega_dot, qdd[3:]]) < RTOL
        # the quaternion rate turns R as the chart's angle rates do
        quaternion, quaternion_dot = x_body[:4], xdot[:4]
        R_dot = (rotation_of(quaternion + h * quaternion_dot) - rotation_of(quaternion - h * quaternion_dot)) / (2 * h)
        R_dot_chart = (kernels("rotation", angles + h * rates, p=p) - kernels("rotation", angles - h * rates, p=p)) / (2 * h)
        assert rel_err(R_dot, R_dot_chart) < 1e-8  # central differences: truncation ~h², round-off ~1e-10
        assert abs(quaternion @ quaternion_dot) < 1e-14 * np.linalg.norm(omega)


@pytest.mark.parametrize("n_booms", [1, 2])
def test_energy_and_angular_momentum_match_independent_routes(n_booms):
    module, kernels, ref = numpy_module(n_booms), spatial_kernels(n_booms), reference(n_booms)
    N = n_booms
    for angles, rates, _, values in random_cases(n_booms, 1300 + n_booms, 3):
        p = vector(kernels.model, values)
        x_body, _ = body_state(kernels, angles, rates, p)
        springs = sum(values[f"k_{k}"] * angles[2 + k] ** 2 + values[f"kp_{k}"] * angles[2 + N + k] ** 2
                      for k in range(1, N + 1))
        chart_energy = 0.5 * rates @ kernels("mass_matrix", angles, p=p) @ rates + 0.5 * springs
        assert module.energy(x_body, p) == pytest.approx(chart_energy, rel=RTOL)
        H_ref = np.ravel(ref.angular_momentum(np.r_[0, 0, 0, angles], np.r_[0, 0, 0, rates], ref.parameters(values)))
        assert rel_err(module.angular_momentum(x_body, p), H_ref) < RTOL


def test_tumbling_in_vacuum_conserves_energy_and_angular_momentum():
    """An asymmetric N = 2 craft starting at pitch = 90° (the chart's singularity) and
    tumbling keeps T + V and H (reference axes)."""
    N = 2
    module, kernels = numpy_module(N), spatial_kernels(N)
    rng = np.random.default_rng(61)
    values = random_parameters(rng, N)
    values["rho"] = 0.0
    for k in range(1, N + 1):
        values[f"b_{k}"] = values[f"bp_{k}"] = 0.0
    p = vector(kernels.model, values)
    angles, rates = random_state(rng, N, rate_scale=0.3, angle_deg=20.0)
    angles[:3] = (0.3, np.pi / 2, -0.4)  # start at pitch = 90°, where the chart form is singular
    x0, _ = body_state(kernels, angles, rates, p)
    x0[4 + 2 * N:7 + 2 * N] = (0.3, -1.5, 0.2)  # ω_b: tumbling, mostly nose-up pitch (−ŷ)
    wheels = np.zeros(3)
    sol = solve_ivp(lambda _t, x: module.rhs_quaternion(x, wheels, p), (0.0, 8.0), x0, method="DOP853",
                    rtol=1e-13, atol=1e-13, t_eval=np.linspace(0.0, 8.0, 801))
    assert sol.success
    trajectory = sol.y.T
    sin_pitch = np.array([rotation_of(x[:4] / np.linalg.norm(x[:4]))[2, 0] for x in trajectory])
    assert sin_pitch[0] == pytest.approx(1.0, abs=1e-12) and np.min(sin_pitch) < -0.5  # tumbles from there
    norms = np.linalg.norm(trajectory[:, :4], axis=1)
    assert np.max(np.abs(norms - 1.0)) < 1e-10
    E = np.array([module.energy(x, p) for x in trajectory])
    H = np.array([module.angular_momentum(x, p) for x in trajectory])
    assert np.ptp(E) < 1e-10 * np.max(np.abs(E))
    assert np.max(np.ptp(H, axis=0)) < 1e-10 * np.max(np.linalg.norm(H, axis=1))
    assert np.max(np.linalg.norm(H, axis=1)) > 1.0  # a real, non-trivial momentum


def test_wheel_torque_changes_angular_momentum_by_the_hub_torque():
    """dH/dt along the motion (central difference of H along ẋ) = R (u_roll, −u_pitch, u_yaw)
    in vacuum: H is the craft's momentum without the wheels, which the wheel torque acts on."""
    N = 2
    module, kernels = numpy_module(N), spatial_kernels(N)
    h = 1e-6
    for angles, rates, wheel, values in random_cases(N, 1400, 3):
        values["rho"] = 0.0
        p = vector(kernels.model, values)
        x, _ = body_state(kernels, angles, rates, p)
        xdot = module.rhs_quaternion(x, wheel, p)
        H_dot = (module.angular_momentum(x + h * xdot, p) - module.angular_momentum(x - h * xdot, p)) / (2 * h)
        torque = kernels("rotation", angles, p=p) @ (wheel * np.array([1.0, -1.0, 1.0]))
        assert rel_err(H_dot, torque) < 1e-7  # central differences of values ~1e2: round-off ~1e-9
