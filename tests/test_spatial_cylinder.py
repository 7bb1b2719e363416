"""Cylinder booms of the spatial model (docs/theory/spatial.md §2–3, SPATIAL_DERIVATION.md "Cylinder booms").

Independent routes:

* the closed form of ``derive.spatial_aero.paper_cylinder`` against direct numerical quadrature
  (``scipy.integrate.quad`` over the surface angle) of docs/theory/model.md §3's one-face element law,
  written here in its ``α`` form, over the windward half;
* the generated kernels' ``boom_force`` of a cylinder boom against that quadrature at random
  states, the local wind taken from finite differences of the ``body_positions`` kernel;
* a plate boom next to a cylinder keeps docs/theory/model.md's plate force, and an explicit
  ``shape = "plate"`` (with any diameter) gives bit-for-bit the default's kernels;
* Jacobians against central differences with a cylinder boom; vacuum conservation with
  cylinders; a symmetric cylinder configuration decouples exactly;
* the runtime's axial-flow test, and the configuration's errors.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE.parent):  # build-time code from source, as tests/test_spatial.py
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from derive import spatial_aero

import flexaero_sym as fx
from flexaero_sym.errors import ConfigError, EdgeOnError
from flexaero_sym.model.linear import check_not_edge_on, edge_on_booms

RTOL = 1e-12


# --------------------------------------------------------------------------- the element law


def element_force(s_w, m, eps, xi, kappa):
    """docs/theory/model.md §3 per unit area and ½ρV², one face, at incidence ``sin α = ŵ·m ≥ 0`` (``m``:
    the direction the element is pushed, minus its outward normal): ``C_D ŵ + C_L l̂``."""
    w = s_w
    s = float(w @ m)
    alpha = np.arcsin(s)
    flux = s + kappa
    cd = xi * 2 * flux * (1 - eps * np.cos(2 * alpha)) + (1 - xi) * 2 * flux * (1 + 2 / 3 * eps * s)
    cl = xi * 2 * flux * eps * np.sin(2 * alpha) + (1 - xi) * 2 * flux * 2 / 3 * eps * np.cos(alpha)
    lift = m - s * w
    return cd * w + cl * lift / np.linalg.norm(lift)


def cylinder_by_quadrature(w, t, eps, xi, kappa):
    """``F / (½ρV² d L)`` of a cylinder with axis ``t``: the element law over ``ŵ·m > 0``,
    element area ``(d/2) L dφ``."""
    e1 = w - (w @ t) * t
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(t, e1)

    def component(phi, i):
        return element_force(w, np.cos(phi) * e1 + np.sin(phi) * e2, eps, xi, kappa)[i] / 2

    return np.array([quad(component, -np.pi / 2, np.pi / 2, args=(i,), epsabs=1e-14, epsrel=1e-13, limit=200)[0]
                     for i in range(3)])


def unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def closed_form():
    sigma, V, c, eps, xi = sp.symbols("sigma V c epsilon xi", positive=True)
    a, b = spatial_aero.paper_cylinder(sigma, V, c, {"rebound": eps, "specular_fraction": xi})
    return sp.lambdify((sigma, V, c, eps, xi), (a, b), "numpy")


def test_closed_form_is_the_quadrature_of_the_element_law():
    law = closed_form()
    rng = np.random.default_rng(14)
    for _ in range(20):
        w, t = unit(rng), unit(rng)
        V, c, eps, xi = rng.uniform(300.0, 9000.0), rng.uniform(300.0, 1000.0), rng.uniform(), rng.uniform()
        w_perp = w - (w @ t) * t
        a, b = law(np.linalg.norm(w_perp), V, c, eps, xi)
        reference = cylinder_by_quadrature(w, t, eps, xi, c / (4 * V))
        assert np.max(np.abs(a * w + b * w_perp - reference)) < RTOL * np.linalg.norm(reference)


def test_closed_form_is_the_documented_one():
    """SPATIAL_DERIVATION.md "Cylinder booms" prints a and b; they are SymPy's integrals."""
    sigma, V, c, eps, xi = sp.symbols("sigma V c epsilon xi", positive=True)
    a, b = spatial_aero.paper_cylinder(sigma, V, c, {"rebound": eps, "specular_fraction": xi})
    kappa = c / (4 * V)
    assert sp.simplify(a - (2 * (1 - eps * xi) * sigma + sp.pi * kappa * (1 - eps * xi))) == 0
    documented_b = (sp.Rational(8, 3) * eps * xi * sigma + sp.pi / 3 * eps * (1 - xi) + sp.pi * eps * xi * kappa
                    + sp.Rational(4, 3) * eps * (1 - xi) * kappa / sigma)
    assert sp.simplify(b - documented_b) == 0


def test_closed_form_limits():
    """Cross flow, cold wall: diffuse (ε = 0) C_D = 2, specular (ε = ξ = 1) C_D = 8/3, the
    classical Newtonian cylinder values, and no force along the axis in cross flow."""
    law = closed_form()
    assert law(1.0, 1.0, 0.0, 0.0, 0.0) == pytest.approx((2.0, 0.0), abs=1e-15)
    a, b = law(1.0, 1.0, 0.0, 1.0, 1.0)
    assert a + b == pytest.approx(8 / 3, rel=1e-15)


# --------------------------------------------------------------------------- configurations


def two_booms(shapes=("cylinder", "plate"), **changes):
    """The six-boom example's values on two booms in general directions, hinges at the hub centre
    (so a boom's centre is (L/2) t̂), boom 0 of ``shapes[0]``, boom 1 of ``shapes[1]``."""
    data = fx.load_config("six_boom_example").to_dict()
    nominal = {**data["booms"][0], "hinge": [0.0, 0.0, 0.0]}
    data["booms"] = [
        {**nominal, "neutral_angle": 130.0, "elevation": 25.0, "plate_roll": 20.0, "rebound": 0.7,
         "specular_fraction": 0.3},
        {**nominal, "neutral_angle": -140.0, "elevation": -15.0, "plate_roll": -10.0},
    ]
    for boom, shape in zip(data["booms"], shapes):
        if shape is not None:
            boom["shape"] = shape
        if shape == "cylinder":
            boom["diameter"] = 0.05
    cfg = fx.load_config(data)
    return cfg.with_values(changes) if changes else cfg


def local_winds(model, q, qd, p, speed):
    """ŵ and V at every boom centre, reference axes: the free stream −V_o x̂ minus the centre's
    velocity relative to the hub centre, by central differences of body_positions along q̇."""
    h = 1e-6
    velocity = (model.body_positions(q + h * qd, p) - model.body_positions(q - h * qd, p))[1:] / (2 * h)
    v_air = speed * np.array([-1.0, 0.0, 0.0]) - velocity
    V = np.linalg.norm(v_air, axis=-1)
    return v_air / V[:, None], V


def test_generated_boom_force_is_the_quadrature():
    """Boom 0 (a cylinder, ε = 0.7, ξ = 0.3) at random angles and rates."""
    cfg = two_booms()
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    rho, V_o, c = (cfg.value(f"atmosphere.{k}") for k in ("density", "speed", "thermal_speed"))
    L, d = cfg.value("booms[0].length"), cfg.value("booms[0].diameter")
    rng = np.random.default_rng(3)
    for _ in range(6):
        q = np.radians(rng.uniform(-40.0, 40.0, model.n_q))
        qd = rng.uniform(-0.5, 0.5, model.n_q)
        force = model.boom_force(q, qd, p)[0]
        winds, speeds = local_winds(model, q, qd, p, V_o)
        axis = model.body_positions(q, p)[1] / (L / 2)
        reference = rho * speeds[0] ** 2 / 2 * d * L * cylinder_by_quadrature(winds[0], axis, 0.7, 0.3,
                                                                              c / (4 * speeds[0]))
        assert np.max(np.abs(force - reference)) < RTOL * np.linalg.norm(reference)


def test_a_plate_is_unchanged_by_the_shape_keys():
    """Explicit ``shape = "plate"`` with a diameter packs shape 0 and gives exactly the default's
    kernels; a plate boom's force does not depend on its (unused) diameter."""
    default = two_booms(shapes=(None, None))
    explicit = two_booms(shapes=("plate", "plate"), **{"booms[0].diameter": 0.07})
    model = fx.model_for(default)
    p0, p1 = model.parameter_array(default), model.parameter_array(explicit)
    shape = model.parameter_names.index("shape_1")
    assert p0[shape] == p1[shape] == 0.0 and model.parameter_names[shape + 1] == "d_1"
    rng = np.random.default_rng(5)
    q, qd = np.radians(rng.uniform(-30.0, 30.0, model.n_q)), rng.uniform(-0.3, 0.3, model.n_q)
    assert np.array_equal(model.boom_force(q, qd, p0), model.boom_force(q, qd, p1))
    assert np.array_equal(model.forcing(q, qd, np.zeros(3), p0), model.forcing(q, qd, np.zeros(3), p1))
    a, b = model.linearize(default), model.linearize(explicit)
    assert np.array_equal(a.A, b.A) and np.array_equal(a.F0, b.F0)


def test_a_plate_beside_a_cylinder_keeps_the_plate_force():
    """Boom 1 (a plate) has exactly the same force whether boom 0 is a plate or a cylinder (the
    plate law itself is checked against sympy.physics.mechanics in tests/test_spatial.py)."""
    mixed, plates = two_booms(), two_booms(shapes=("plate", "plate"))
    model = fx.model_for(mixed)
    rng = np.random.default_rng(8)
    q, qd = np.radians(rng.uniform(-30.0, 30.0, model.n_q)), rng.uniform(-0.3, 0.3, model.n_q)
    f_mixed = model.boom_force(q, qd, model.parameter_array(mixed))
    f_plates = model.boom_force(q, qd, model.parameter_array(plates))
    assert np.array_equal(f_mixed[1], f_plates[1])
    assert not np.allclose(f_mixed[0], f_plates[0])


def test_plate_boom_in_axial_flow_stays_finite():
    """A plate boom along the wind (edge-on): its unused cylinder branch must not turn the
    force into NaN (NaN·0 = NaN), and the edge-on test names the plate."""
    cfg = two_booms(shapes=("plate", "plate"), **{"booms[0].neutral_angle": 180.0, "booms[0].elevation": 0.0})
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    zeros = np.zeros(model.n_q)
    assert np.all(np.isfinite(model.boom_force(zeros, zeros, p)))
    assert np.all(np.isfinite(model.forcing(zeros, zeros, np.zeros(3), p)))
    with pytest.raises(EdgeOnError, match=r"booms\[0\] \(boom 1\): the plate is edge-on"):
        model.linearize(cfg)


def test_cylinder_in_axial_flow_is_refused_and_an_edge_on_plate_normal_is_not():
    axial = two_booms(**{"booms[0].neutral_angle": 180.0, "booms[0].elevation": 0.0})
    with pytest.raises(EdgeOnError, match=r"booms\[0\]\.shape \(boom 1\): the cylinder boom is in axial flow"):
        fx.model_for(axial).linearize(axial)
    # in a batch (a sweep over the azimuth through the wind's direction), at q without batch axes
    swept = two_booms(**{"booms[0].elevation": 0.0, "booms[0].neutral_angle": np.array([150.0, 180.0])})
    model = fx.model_for(swept)
    p, zeros = model.parameter_array(swept), np.zeros(model.n_q)
    assert edge_on_booms(model, zeros, zeros, p).tolist() == [[False, False], [True, False]]
    with pytest.raises(EdgeOnError, match=r"booms\[0\]\.shape \(boom 1\): the cylinder boom is in axial flow"):
        check_not_edge_on(model, zeros, zeros, p)
    # a cylinder whose (unused) plate normal is edge-on linearizes: only the axial test applies to it
    rolled = two_booms(**{"booms[0].elevation": 0.0, "booms[0].plate_roll": 90.0})
    model = fx.model_for(rolled)
    zeros = np.zeros(model.n_q)
    p = model.parameter_array(rolled)
    assert abs(np.sin(fx.load_model(2, kind="spatial").boom_flow_angle(zeros, zeros, p)[0])) > 0.5
    assert np.all(np.isfinite(model.linearize(rolled).A))


def test_jacobians_with_a_cylinder_match_central_differences():
    """jacobian_q (at a given q̈) and jacobian_qd against central differences of E = f − M q̈
    and f, step 1e-6, bound 1e-8 as tests/test_spatial.py."""
    cfg = two_booms(**{"atmosphere.density": 4e-8})
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    rng = np.random.default_rng(21)
    n, h = model.n_q, 1e-6
    u = rng.normal(size=3)

    def residual(q, qd, qdd):
        return model.forcing(q, qd, u, p) - model.mass_matrix(q, p) @ qdd

    for _ in range(3):
        q, qd = np.radians(rng.uniform(-40.0, 40.0, n)), rng.uniform(-0.5, 0.5, n)
        qdd = rng.uniform(-1.0, 1.0, n)
        eye = np.eye(n)
        dE = np.column_stack([(residual(q + h * e, qd, qdd) - residual(q - h * e, qd, qdd)) / (2 * h) for e in eye])
        df = np.column_stack([(model.forcing(q, qd + h * e, u, p) - model.forcing(q, qd - h * e, u, p)) / (2 * h)
                              for e in eye])
        for exact, approx in ((model.jacobian_q(q, qd, qdd, u, p), dE), (model.jacobian_qd(q, qd, p), df)):
            assert np.max(np.abs(exact - approx)) < 1e-8 * np.max(np.abs(approx))


def test_vacuum_conservation_with_cylinders():
    cfg = two_booms(shapes=("cylinder", "cylinder"), **{"atmosphere.density": 0.0, "boom_defaults.damping": 0.0,
                                                       "boom_defaults.out_of_plane_damping": 0.0})
    x0 = np.zeros(14)
    x0[:7] = [0.3, -0.2, 0.5, 0.1, -0.2, 0.15, 0.05]
    x0[7:] = [0.4, 0.3, -0.3, 0.1, -0.1, 0.05, 0.2]
    res = fx.simulate(cfg, 20.0, x0=x0, t_eval=np.linspace(0.0, 20.0, 101), rtol=1e-12, atol=1e-13,
                      linear_point=None)
    assert np.max(np.abs(res.energy - res.energy[0])) < 1e-9 * abs(res.energy[0])
    H0 = res.angular_momentum[0]
    assert np.max(np.linalg.norm(res.angular_momentum - H0, axis=-1)) < 1e-9 * np.linalg.norm(H0)


def test_symmetric_cylinders_decouple_the_lateral_block():
    """Cylinders in the x–z plane (hinges, aero centre with y = 0): the cross terms of A, B, F0
    between (pitch, θ_n) and (roll, yaw, ψ_n) are exactly 0, and the cylinders load both blocks."""
    data = fx.load_config("paper_2boom").to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [data["body"]["aero_center"][0], 0.0, data["body"]["aero_center"][1]]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
        boom["shape"], boom["diameter"] = "cylinder", 0.04
    cfg = fx.load_config(data)
    lin = fx.model_for(cfg).linearize(cfg)
    plates = fx.model_for(cfg).linearize(cfg.with_values({"booms[0].shape": "plate", "booms[1].shape": "plate"}))
    n = 7
    lon = [1, 3, 4]
    lat = [0, 2, 5, 6]
    lon, lat = lon + [n + j for j in lon], lat + [n + j for j in lat]
    assert np.all(lin.A[np.ix_(lon, lat)] == 0.0) and np.all(lin.A[np.ix_(lat, lon)] == 0.0)
    assert np.all(lin.B[lon][:, [0, 2]] == 0.0) and np.all(lin.B[lat, 1] == 0.0)
    assert np.all(lin.F0[lat] == 0.0)
    assert not np.allclose(lin.A[np.ix_(lon, lon)], plates.A[np.ix_(lon, lon)], rtol=1e-6, atol=0)
    assert not np.allclose(lin.A[np.ix_(lat, lat)], plates.A[np.ix_(lat, lat)], rtol=1e-6, atol=0)


# --------------------------------------------------------------------------- configuration


def test_shape_is_packed_as_zero_or_one():
    cfg = two_booms()
    model = fx.model_for(cfg)
    p = model.parameter_array(cfg)
    names = model.parameter_names
    assert [p[names.index(f"shape_{k}")] for k in (1, 2)] == [1.0, 0.0]
    assert [p[names.index(f"d_{k}")] for k in (1, 2)] == [0.05, 0.0]
    assert cfg.value("booms[1].shape") == "plate" and cfg.value("booms[1].diameter") == 0.0


@pytest.mark.parametrize("changes, field, words", [
    ({"booms[0].shape": "tube"}, r"booms\[0\]\.shape", "must be one of 'plate', 'cylinder'"),
    ({"booms[1].shape": "cylinder"}, r"booms\[1\]\.diameter", "must be > 0 for a cylinder boom"),
    ({"booms[0].diameter": -0.1}, r"booms\[0\]\.diameter", "must be >= 0"),
    ({"booms[0].diameter": np.array([0.05, 0.0])}, r"booms\[0\]\.diameter", "must be > 0 for a cylinder boom"),
])
def test_shape_errors_name_the_field(changes, field, words):
    with pytest.raises(ConfigError, match=rf"{field}.*{words}"):
        two_booms().with_values(changes)


def test_cylinder_needs_the_paper_model():
    data = two_booms().to_dict()
    data["gas_surface"] = {"model": "sentman", "energy_accommodation": 0.9, "wall_temperature_ratio": 0.3}
    with pytest.raises(ConfigError, match=r"booms\[0\]\.shape.*paper gas-surface model only.*'sentman'.*Bessel"):
        fx.load_config(data)
    data["booms"][0]["shape"] = "plate"
    assert fx.load_config(data).value("booms[0].shape") == "plate"


def test_shape_is_a_spatial_key():
    data = fx.load_config("paper_2boom").to_dict()
    data["booms"][0]["shape"] = "cylinder"
    with pytest.raises(ConfigError, match=r"booms\[0\]\.shape.*belongs to the spatial model"):
        fx.load_config(data)
