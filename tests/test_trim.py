"""Validation of ``flexaero_sym.model.trim`` (static equilibrium of the nonlinear model).

Validation test description
---------------------------
The trim θ* solves f(θ*, θ̇ = 0, u = 0) = 0. Each test checks a physical or mathematical
property through a route that does not reuse the code under test:

* the generalized forces at θ* vanish (evaluated directly from the generated kernels);
* the analytic Jacobian used by Newton equals central finite differences of f;
* for small aerodynamic loads the trim equals the linear model's static deflection, with a
  difference that is second order in the load (first order agrees by construction);
* free space: the unloaded springs (θ_n = 0) with the hub angle pinned, because the hub
  is free to rotate (f does not depend on θ_b at all);
* a batch converges point by point to the same answers as one-at-a-time solves;
* ``linearize(point="trim")`` linearizes about θ*: F0 = 0 and the info dict carries the
  Newton statistics;
* with the hub held at an angle (``hub_angle``: the saturating controller's feed-forward),
  the wheel torque and boom angles solve f(θ_ref, θ_1..θ_N, 0, u) = 0, as
  ``scipy.optimize.fsolve`` on the forcing kernel finds them, point by point in a batch;
* non-convergence raises ``TrimError`` carrying the iterations and residual, and a boom
  edge-on at the trim stops the linearization with ``EdgeOnError``.

Test parameters
---------------
paper_2boom (booms ±135°, S_b = 3 m²), a far-back heavy-hub case (S_b = 300 m², ±165°,
statically unstable), far-forward booms (±60°), and the four-boom configuration.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import fsolve

import flexaero_sym as fx
from flexaero_sym import TrimError, trim
from flexaero_sym.errors import InvalidInputError
from flexaero_sym.model.equilibrium import solve_equilibrium
from flexaero_sym.model.linear import EdgeOnError

CASES = {
    "paper_2boom": {},
    "heavy_hub_far_back": {"body.area": 300.0, "pair.neutral_angle": 165.0},
    "far_forward": {"pair.neutral_angle": 60.0},
    "asymmetric": {"booms[1].area": 0.3, "booms[1].neutral_angle": -120.0},
}


@pytest.fixture(scope="module")
def model():
    return fx.load_model(2, backend="c")


def config(**values):
    return fx.default_config().with_values(values)


def static_forces(model, theta, p):
    zeros = np.zeros_like(theta)
    return model.forcing(theta, zeros, np.zeros(theta.shape[:-1]), p)


@pytest.mark.parametrize("name", sorted(CASES))
def test_trim_is_an_equilibrium(model, name):
    """f(θ*, 0, 0) = 0: every generalized force balances.

    Scale: the largest single term is the spring torque k |θ_n| (or the inertial load it
    balances). With the default tol (1e-12 rad/s² on M⁻¹ f, i.e. |f| ≲ 1e-12 · 33 kg m²)
    |f| must be below 1e-10 of that scale; with tol = 1e-15 (Newton converges
    quadratically, the round-off floor of M⁻¹ f is ~1e-18) below 1e-13 of it. The
    deflection itself is far from zero, so this is not trivial.
    """
    cfg = fx.default_config().with_values(CASES[name])
    p = model.parameter_array(cfg)
    for tol, relative in ((1e-12, 1e-10), (1e-15, 1e-13)):
        result = trim(cfg, model=model, tol=tol)
        f = static_forces(model, result.theta, p)
        spring_scale = 4.0 * np.abs(result.theta[1:]).max()
        assert spring_scale > 4.0 * 1e-3          # a real deflection (> 1 mrad)
        assert np.abs(f).max() <= relative * spring_scale
        acc = np.linalg.solve(model.mass_matrix(result.theta, p), f)
        assert np.abs(acc).max() <= tol
        assert result.converged and result.residual <= tol and not result.pinned_hub
        assert 1 <= result.iterations <= 6      # Newton from the linear deflection: quadratic


def test_four_booms(model):
    """The four-boom paper configuration trims (different kernels, N = 4)."""
    cfg = fx.load_config("paper_4boom")
    m4 = fx.load_model(4, backend="c")
    result = trim(cfg, model=m4)
    p = m4.parameter_array(cfg)
    assert np.abs(static_forces(m4, result.theta, p)).max() < 1e-13
    # Mirror symmetry of the configuration (booms at ±θ): the hub stays level, pairs mirror.
    assert abs(result.theta[0]) < 1e-14
    np.testing.assert_allclose(result.theta[1::2], -result.theta[2::2], rtol=1e-12)


@pytest.mark.parametrize("name", sorted(CASES))
def test_trim_jacobian_matches_finite_differences(model, name):
    """The analytic ∂f/∂θ at rest (jacobian_q with q̈ = 0) equals central differences of f.

    Step 1e-5 rad: truncation ~h² |f'''| ≈ 1e-10 · |f|, round-off ~eps |f| / h ≈ 1e-11 · |f|;
    compared relative to the largest Jacobian entry at 1e-8.
    """
    cfg = fx.default_config().with_values(CASES[name])
    p = model.parameter_array(cfg)
    theta = trim(cfg, model=model).theta
    n = theta.size
    analytic = model.jacobian_q(theta, np.zeros(n), np.zeros(n), 0.0, p)
    h = 1e-5
    steps = h * np.eye(n)
    numeric = (static_forces(model, theta + steps, p) - static_forces(model, theta - steps, p)).T / (2 * h)
    scale = np.abs(analytic).max()
    np.testing.assert_allclose(analytic, numeric, rtol=0, atol=1e-8 * scale)


@pytest.mark.parametrize("name", ["paper_2boom", "heavy_hub_far_back", "far_forward"])
def test_small_load_trim_equals_linear_static_deflection(model, name):
    """With a thin atmosphere the nonlinear trim is the linear static deflection.

    The linear model's deflection x_ss = −A⁻¹ F0 is one Newton step from θ = 0 on the
    accelerations, so it is exact to first order in the load: the error is
    O(|θ*|²) (geometric nonlinearity, trig functions of the angles with O(1)
    coefficients, plus the curvature of the aerodynamic load, itself proportional to the
    load). So for ρ = 1e-10 (deflections ~1e-3 rad) we require

    * |θ* − θ_lin| ≤ |θ*|² (unit coefficient), i.e. relative error ≤ |θ*| ≈ 1e-3;
    * the difference falls faster than the load: dividing ρ by 10 divides it by more
      than 30 (a first-order discrepancy would give exactly 10; second order gives ~100;
      the aerodynamic-curvature part, third order, makes the ratio larger still).
    """
    differences = []
    for rho in (1e-10, 1e-11):
        cfg = fx.default_config().with_values({**CASES[name], "atmosphere.density": rho})
        result = trim(cfg, model=model, tol=1e-17)
        linear = model.linearize(cfg).static_deflection()
        deflection = np.abs(result.theta).max()
        difference = np.abs(result.theta - linear).max()
        assert difference <= deflection ** 2
        differences.append(difference)
    assert differences[0] / differences[1] > 30.0


def test_free_space_trim_is_unloaded_with_pinned_hub(model):
    """ρ = 0: no loads; the equilibrium is θ_n = 0 for any hub angle, reported with θ_b = 0.

    Also from a non-zero start the Newton iteration (hub row and column removed) lands on
    the unloaded springs: use a boom stiffness that differs per boom to make it non-trivial.
    """
    cfg = config(**{"atmosphere.density": 0.0, "booms[1].stiffness": 7.0})
    result = trim(cfg, model=model)
    np.testing.assert_array_equal(result.theta, 0.0)
    assert result.pinned_hub and result.converged
    # f is independent of θ_b in free space (the reason for pinning): check it.
    p = model.parameter_array(cfg)
    q = np.array([[0.0, 0.1, -0.2], [1.3, 0.1, -0.2]])
    f = static_forces(model, q, p)
    np.testing.assert_allclose(f[0], f[1], rtol=0, atol=1e-14)
    jac = model.jacobian_q(q[1], np.zeros(3), np.zeros(3), 0.0, p)
    np.testing.assert_allclose(jac[:, 0], 0.0, atol=1e-14)
    np.testing.assert_allclose(jac[0, :], 0.0, atol=1e-14)


def test_batched_trim_matches_pointwise(model):
    """A (3, 4) batch over hub area and neutral angle, plus free-space points: each point
    converges independently to the same θ* (and iteration count) as a one-at-a-time solve."""
    area = np.array([1.0, 30.0, 300.0])[:, None]
    angle = np.array([60.0, 120.0, 150.0, 165.0])
    density = np.array([6.7e-9, 6.7e-9, 0.0, 6.7e-9])
    cfg = config(**{"body.area": area, "pair.neutral_angle": angle, "atmosphere.density": density})
    batch = trim(cfg, model=model)
    assert batch.theta.shape == (3, 4, 3)
    assert batch.iterations.shape == batch.residual.shape == batch.converged.shape == (3, 4)
    assert batch.converged.all() and (batch.residual <= 1e-12).all()
    np.testing.assert_array_equal(batch.pinned_hub, np.broadcast_to(density == 0.0, (3, 4)))
    for i in range(3):
        for j in range(4):
            one = trim(model=model, cfg=config(**{"body.area": float(area[i, 0]), "pair.neutral_angle": float(angle[j]),
                                        "atmosphere.density": float(density[j])}))
            np.testing.assert_allclose(batch.theta[i, j], one.theta, rtol=0, atol=1e-13)
            assert batch.iterations[i, j] == one.iterations


def held_hub_by_fsolve(model, p, hub_angle):
    """Torque and boom angles with f(θ_ref, θ_booms, 0, u) = 0, by MINPACK's hybrid method on
    the forcing kernel alone (finite-difference Jacobian, started at zero)."""
    n = model.n_q

    def forces(unknowns):
        q = np.concatenate([[hub_angle], unknowns[:-1]])
        return model.forcing(q, np.zeros(n), np.float64(unknowns[-1]), p)

    solution, info, ok, message = fsolve(forces, np.zeros(n), xtol=1e-14, full_output=True)
    assert ok == 1, message
    return float(solution[-1]), np.concatenate([[hub_angle], solution[:-1]])


HELD = {  # configuration values, hub angle (rad)
    "offset_aero_centre": ({"body.aero_center[0]": 0.3, "body.cl_alpha": 0.5}, 0.05),
    "hub_tilted_back": ({"pair.neutral_angle": 150.0}, -0.2),
    "free_space": ({"atmosphere.density": 0.0, "booms[1].stiffness": 7.0}, 0.1),
}


@pytest.mark.parametrize("name", sorted(HELD))
def test_held_hub_torque_balances_the_forces(model, name):
    values, hub_angle = HELD[name]
    cfg = config(**values)
    p = model.parameter_array(cfg)
    held = solve_equilibrium(model, p, hub_angle=hub_angle)
    assert held.theta[0] == hub_angle and held.converged and not held.pinned_hub
    forces = model.forcing(held.theta, np.zeros(3), np.float64(held.torque), p)
    scale = np.abs(model.jacobian_u(held.theta, p)).max() * max(abs(held.torque), 1e-3)
    assert np.abs(forces).max() <= 1e-10 * scale
    u, q = held_hub_by_fsolve(model, p, hub_angle)
    assert held.torque == pytest.approx(u, rel=1e-9, abs=1e-14)
    np.testing.assert_allclose(held.theta, q, rtol=0, atol=1e-12)
    if name == "free_space":  # nothing loads the booms: the springs are unloaded, the wheel idle
        np.testing.assert_allclose(held.theta[1:], 0.0, atol=1e-15)
        assert abs(held.torque) <= 1e-15
    else:
        assert abs(held.torque) > 1e-3


def test_held_hub_batch_matches_fsolve_pointwise(model):
    area = np.array([1.0, 30.0, 300.0])
    cfg = config(**{"body.area": area, "body.aero_center[0]": 0.2})
    p = model.parameter_array(cfg)
    held = solve_equilibrium(model, p, hub_angle=0.03)
    assert held.theta.shape == (3, 3) and held.torque.shape == (3,)
    for k in range(3):
        u, q = held_hub_by_fsolve(model, p[k], 0.03)
        assert held.torque[k] == pytest.approx(u, rel=1e-9, abs=1e-14)
        np.testing.assert_allclose(held.theta[k], q, rtol=0, atol=1e-12)
    assert np.all(trim(cfg, model=model).torque == 0.0)  # a trim has no wheel torque


def test_held_hub_needs_the_planar_model():
    spatial = fx.model_for(fx.load_config("six_boom_example"))
    with pytest.raises(InvalidInputError, match="hub_angle: .*planar"):
        solve_equilibrium(spatial, spatial.parameter_array(fx.load_config("six_boom_example")), hub_angle=0.1)


def test_linearize_at_trim(model):
    """linearize(point="trim"): operating point θ*, F0 = 0, and its static deflection is θ*.

    Also: the trim linear model's eigenvalues are those of the neutral one up to the
    (second-order) change of operating point: close but not equal.
    """
    cfg = fx.default_config()
    lin = model.linearize(cfg, point="trim")
    theta_star = trim(cfg, model=model).theta
    np.testing.assert_array_equal(lin.x_op[:3], theta_star)
    np.testing.assert_array_equal(lin.x_op[3:], 0.0)
    np.testing.assert_array_equal(lin.F0, 0.0)
    np.testing.assert_allclose(lin.static_deflection(), theta_star, rtol=0, atol=1e-15)
    assert lin.info["point"] == "trim"
    assert lin.info["trim_iterations"] >= 1 and lin.info["trim_residual"] <= 1e-12
    neutral = model.linearize(cfg)
    frequencies = np.sort(np.abs(lin.eigenvalues().imag))
    neutral_frequencies = np.sort(np.abs(neutral.eigenvalues().imag))
    np.testing.assert_allclose(frequencies, neutral_frequencies, rtol=5e-3)
    assert not np.allclose(frequencies, neutral_frequencies, rtol=1e-6)


def test_linearize_at_trim_batched(model):
    """A batched trim linearization holds per-point operating points and Newton counts."""
    cfg = config(**{"body.area": np.array([3.0, 300.0]), "pair.neutral_angle": 165.0})
    lin = model.linearize(cfg, point="trim")
    assert lin.A.shape == (2, 6, 6) and lin.info["trim_iterations"].shape == (2,)
    for k, area in enumerate((3.0, 300.0)):
        one = model.linearize(config(**{"body.area": area, "pair.neutral_angle": 165.0}), point="trim")
        np.testing.assert_allclose(lin.A[k], one.A, rtol=1e-12, atol=1e-15)


def test_non_convergence_raises_trim_error(model):
    """An unreachable tolerance within one step: TrimError with iterations and residual."""
    with pytest.raises(TrimError, match="max_iter=1") as info:
        trim(fx.default_config(), model=model, tol=1e-30, max_iter=1)
    assert info.value.iterations == 1
    assert 0 < info.value.residual < 1e-6
    assert isinstance(info.value, RuntimeError)
    cfg = config(**{"body.area": np.array([3.0, 300.0])})
    with pytest.raises(TrimError, match=r"batch index \(0,\)") as info:
        trim(cfg, model=model, tol=1e-30, max_iter=1)
    assert info.value.index == (0,) and info.value.residual.shape == (2,)


@pytest.mark.parametrize("kwargs", [{"tol": 0.0}, {"tol": float("nan")}, {"max_iter": 0}, {"max_iter": 2.5}])
def test_bad_arguments(model, kwargs):
    with pytest.raises(ValueError):
        trim(fx.default_config(), model=model, **kwargs)


def test_edge_on_trim_is_reported(model):
    """Booms pointing straight back (180°) with no lift (rebound ε = 0): every force is
    along x, so θ = 0 is the trim, with the booms edge-on; the trim exists, but linearizing
    there must raise EdgeOnError (|sin α| has a kink at α = 0)."""
    cfg = config(**{"pair.neutral_angle": 180.0, "boom_defaults.rebound": 0.0})
    result = trim(cfg, model=model)
    np.testing.assert_allclose(result.theta, 0.0, atol=1e-15)
    with pytest.raises(EdgeOnError, match="edge-on"):
        model.linearize(cfg, point="trim")


def test_edge_on_jump_explained(model):
    """With lift (ε = 0.5) the boom lift jumps at α = 0 (C_L ∝ cos α · sgn(sin α)): the
    equilibrium sits on the jump and Newton cannot converge. The TrimError must say so and
    name the boom."""
    cfg = config(**{"pair.neutral_angle": 180.0})
    with pytest.raises(TrimError, match=r"booms\[\d\] \(boom \d\) is edge-on"):
        model.linearize(cfg, point="trim")
