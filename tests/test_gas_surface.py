"""Gas–surface models of the booms (docs/theory/model.md §3, §7): ``paper``, ``sentman``, ``schaaf_chambre``.

Every check reaches the generated kernels' coefficients by a route of its own:

1. symmetry: ``C_D`` even and ``C_L`` odd in the flow angle ``α`` (and the fore–aft symmetry
   ``α → 180° − α`` of a plate whose direction is reversed), every model, both backends;
2. the hyperthermal limit ``s → ∞`` against limits derived here from a cold beam (plus
   the beam's own thermal corrections), with the plate geometry done with vectors;
3. fully specular (pure normal force) and fully diffuse Schaaf–Chambre, the linearity of
   Schaaf–Chambre in its accommodation coefficients, and Sentman ``α_E = 1`` ≡
   Schaaf–Chambre ``σ_N = σ_T = 1`` (two independently written formulas, one physics);
4. a direct numerical quadrature of the free-molecular momentum flux of a drifting
   Maxwellian onto each face of the plate (no closed form reused), to 1e-8;
5. the paper model is unchanged with ``[gas_surface]`` absent or ``model = "paper"``, and the
   docs/theory/vectors.md coefficient table and nominal eigenvalues still hold;
6. linearization of the exact models (smooth at edge-on, unlike the paper's ``|sin α|``),
   C vs NumPy, central differences of ``forcing`` against ``jacobian_q`` / ``jacobian_qd``;
7. validation of the ``[gas_surface]`` table by ``load_config``.

Units in the quadrature: number density 1, molecular mass 1, velocities in units of the
most probable thermal speed ``sqrt(2kT_∞/m)``, so the free-stream speed is ``s`` and
``½ρV² = s²/2``.
"""

from __future__ import annotations

import functools
import math
import os
import shutil
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from conftest import random_config_dict
from scipy import integrate

import flexaero_sym as fx
from flexaero_sym.model import models as models_module

EXACT = ("sentman", "schaaf_chambre")
ALL_MODELS = ("paper",) + EXACT
BACKENDS = ("numpy", "c")
GAS_KEYS = {
    "paper": (),
    "sentman": ("energy_accommodation", "wall_temperature_ratio"),
    "schaaf_chambre": ("normal_accommodation", "tangential_accommodation", "wall_temperature_ratio"),
}
GAS_SYMBOLS = {
    "paper": (),
    "sentman": ("alpha_E", "tau_w"),
    "schaaf_chambre": ("sigma_N", "sigma_T", "tau_w"),
}
# Representative inputs (α_E, τ_w) and (σ_N, σ_T, τ_w).
GAS_SETS = {
    "paper": [()],
    "sentman": [(0.9, 0.5), (0.3, 2.0), (0.0, 1.0), (1.0, 3.0)],
    "schaaf_chambre": [(0.8, 0.6, 0.5), (0.0, 0.0, 1.0), (1.0, 1.0, 2.0), (0.3, 0.9, 4.0)],
}
SQRT_PI = math.sqrt(math.pi)


# --------------------------------------------------------------------------- helpers


def gas_values(gas: str, values=()) -> dict:
    """``with_values`` entries selecting a gas-surface model and its inputs."""
    if gas == "paper":
        return {"gas_surface.model": "paper"}
    return {"gas_surface.model": gas, **{f"gas_surface.{k}": float(v) for k, v in zip(GAS_KEYS[gas], values)}}


def nominal_dict(n_booms: int) -> dict:
    """The nominal configuration (docs/theory/model.md §5/§7) with the first ``n_booms`` booms (1 or 2)."""
    data = fx.default_config().to_dict()
    data.pop("gas_surface", None)
    data["booms"] = data["booms"][:n_booms]
    return data


def config(gas: str, values=(), n_booms: int = 1):
    cfg = fx.load_config(nominal_dict(n_booms))
    return cfg if gas == "paper" else cfg.with_values(gas_values(gas, values))


# The C sources are large (seconds to a minute each at -O3): the C backend is checked on the
# 1-boom models here (compiled in parallel); FLEXAERO_SLOW_TESTS=1 adds C vs NumPy for 2 and 4.
SLOW = os.environ.get("FLEXAERO_SLOW_TESTS", "") not in ("", "0")
C_BOOM_COUNTS = (1, 2, 4) if SLOW else (1,)


@pytest.fixture(scope="session")
def c_model(c_cache):
    """``get(n_booms, gas)``: the compiled C model, built in the session's private cache."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler (cc) on this machine")
    built = {}

    def build(keys):
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("XDG_CACHE_HOME", str(c_cache))
            mp.delenv("CC", raising=False)
            with ThreadPoolExecutor(max_workers=3) as pool:
                models = pool.map(lambda key: models_module.Model(models_module.find_model_dir(*key), "c"), keys)
                built.update(zip(keys, models))

    build([(1, gas) for gas in ALL_MODELS])

    def get(n_booms: int, gas: str):
        if (n_booms, gas) not in built:
            build([(n_booms, gas)])
        return built[n_booms, gas]

    return get


def get_model(backend: str, n_booms: int, gas: str, request):
    if backend == "numpy":
        return fx.load_model(n_booms, "numpy", gas_surface=gas)
    return request.getfixturevalue("c_model")(n_booms, gas)


def plate_inputs(model, cfg, alpha_deg, s):
    """``(q, qd, p)`` for a 1-boom model at rest: flow angle ``α`` and speed ratio ``s``.

    At θ = 0, θ̇ = 0 the boom at neutral angle φ sees ŵ = (−1, 0): ``α = 180° − φ``. The
    speed ratio ``s = 2V/(√π c)`` is set through the thermal speed ``c``.
    """
    alpha_deg, s = np.broadcast_arrays(np.asarray(alpha_deg, float), np.asarray(s, float))
    p = np.array(np.broadcast_to(model.parameter_array(cfg), alpha_deg.shape + (len(model.parameters),)))
    names = model.parameter_names
    speed = p[..., names.index("V_o")]
    p[..., names.index("c")] = 2 * speed / (SQRT_PI * s)
    p[..., names.index("theta_o1")] = np.radians(180.0 - alpha_deg)
    zeros = np.zeros(alpha_deg.shape + (model.n_q,))
    return zeros, zeros, p


def plate_coefficients(model, cfg, alpha_deg, s):
    """[C_D, C_L] of the single boom, shape (..., 2); also checks the flow angle it saw."""
    q, qd, p = plate_inputs(model, cfg, alpha_deg, s)
    alpha = model.boom_flow_angle(q, qd, p)[..., 0]
    expected = np.radians(np.broadcast_to(np.asarray(alpha_deg, float), alpha.shape))
    np.testing.assert_allclose(np.sin(alpha), np.sin(expected), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.cos(alpha), np.cos(expected), rtol=0, atol=1e-12)
    return model.boom_coefficients(q, qd, p)[..., 0, :]


def plate_geometry(alpha_deg):
    """Unit vectors of a plate at flow angle α in the free stream: t̂, n̂ = perp(t̂), ŵ, perp(ŵ)."""
    phi = math.radians(180.0 - alpha_deg)
    t = np.array([math.cos(phi), math.sin(phi)])
    n = np.array([-t[1], t[0]])
    w = np.array([-1.0, 0.0])
    return t, n, w, np.array([-w[1], w[0]])


def coefficients_from_force(force, w, pw, s_dynamic=1.0):
    """[C_D, C_L]: components of a force (per unit area) along ŵ and perp(ŵ) over ½ρV²."""
    return np.array([force @ w, force @ pw]) / s_dynamic


def assert_close(got, expected, rtol, what=""):
    """Componentwise relative tolerance, with an absolute floor relative to |(C_D, C_L)|."""
    got, expected = np.asarray(got), np.asarray(expected)
    floor = max(rtol * 1e-3, 1e-14) * np.linalg.norm(expected, axis=-1, keepdims=True)
    bad = np.abs(got - expected) > rtol * np.abs(expected) + floor
    assert not np.any(bad), f"{what}: got {got[bad]}, expected {expected[bad]}"


# --------------------------------------------------------------------------- 1. symmetry

ANGLES = np.array([3.0, 20.0, 45.0, 70.0, 90.0, 110.0, 135.0, 160.0, 177.0])
RATIOS = np.array([0.3, 1.0, 3.0, 10.0, 100.0])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("gas", ALL_MODELS)
def test_drag_even_lift_odd_in_flow_angle(gas, backend, request):
    model = get_model(backend, 1, gas, request)
    alpha, s = np.meshgrid(ANGLES, RATIOS, indexing="ij")
    for values in GAS_SETS[gas]:
        cfg = config(gas, values)
        plus = plate_coefficients(model, cfg, alpha, s)  # boom at φ = 180° − α
        minus = plate_coefficients(model, cfg, -alpha, s)  # boom at φ = 180° + α ≡ 360° − (180° − α)
        scale = np.max(np.abs(plus))
        assert np.all(np.isfinite(plus)) and scale > 0
        np.testing.assert_allclose(minus[..., 0], plus[..., 0], rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(minus[..., 1], -plus[..., 1], rtol=0, atol=1e-13 * scale)
        # drag is a drag: it opposes the motion (positive along the wind) at every angle
        assert np.all(plus[..., 0] > 0)


@pytest.mark.parametrize("gas", ALL_MODELS)
def test_fore_aft_symmetry_of_the_plate(gas):
    """α → 180° − α reverses t̂: the same plate, so C_D is unchanged and C_L flips sign."""
    model = fx.load_model(1, gas_surface=gas)
    alpha, s = np.meshgrid(ANGLES, RATIOS, indexing="ij")
    for values in GAS_SETS[gas]:
        cfg = config(gas, values)
        one = plate_coefficients(model, cfg, alpha, s)
        other = plate_coefficients(model, cfg, 180.0 - alpha, s)
        scale = np.max(np.abs(one))
        np.testing.assert_allclose(other[..., 0], one[..., 0], rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(other[..., 1], -one[..., 1], rtol=0, atol=1e-13 * scale)
        at_90 = plate_coefficients(model, cfg, 90.0, RATIOS)
        np.testing.assert_allclose(at_90[..., 1], 0.0, atol=1e-14 * scale)


# --------------------------------------------------------------------------- 2. hyperthermal


def beam_face_loads(gas, values, gamma, s):
    """Pressure and shear (over ½ρV²) on the windward face of a plate in a nearly cold beam.

    When the whole Maxwellian moves into the face (``γ s ≫ 1``) every molecule hits it:
    ``Ṅ = nVγ``, ``⟨c_n²⟩ = V²γ² + kT/m``, tangential momentum ``mV√(1 − γ²)`` each, so per
    ½ρV²: incident pressure ``2γ² + 1/s²`` and incident shear ``2γ√(1 − γ²)``. A diffuse
    re-emission at temperature ``T`` adds ``Ṅ m √(πkT/2m)`` → ``√π γ a / s`` with
    ``a = √(T/T_∞)``; the specular part doubles the incident normal momentum.
    Returns ``((p, τ) at this s, (p, τ) at s = ∞)``.
    """
    sine = math.sqrt(1.0 - gamma**2)
    incident_p, incident_tau = 2 * gamma**2 + 1 / s**2, 2 * gamma * sine
    if gas == "sentman":
        alpha_e, tau_w = values
        a_r = math.sqrt(2.0 / 3.0 * s**2 * (1 - alpha_e) + alpha_e * tau_w)  # T_r/T_∞
        exact = (incident_p + SQRT_PI * gamma * a_r / s, incident_tau)
        r_inf = math.sqrt(2.0 / 3.0 * (1 - alpha_e))
        limit = (2 * gamma**2 + SQRT_PI * r_inf * gamma, 2 * gamma * sine)
    else:
        sigma_n, sigma_t, tau_w = values
        exact = ((2 - sigma_n) * incident_p + sigma_n * SQRT_PI * gamma * math.sqrt(tau_w) / s,
                 sigma_t * incident_tau)
        limit = (2 * (2 - sigma_n) * gamma**2, 2 * sigma_t * gamma * sine)
    return exact, limit


def beam_plate_coefficients(gas, values, alpha_deg, s):
    """[C_D, C_L] of the two-sided plate in the beam: only the windward face is hit."""
    t, n, w, pw = plate_geometry(alpha_deg)
    n_out = n if w @ n < 0 else -n  # windward face: outward normal against the wind
    gamma = -(w @ n_out)
    tangential = w - (w @ n) * n
    e_t = tangential / np.linalg.norm(tangential) if np.linalg.norm(tangential) > 1e-15 else np.zeros(2)
    out = []
    for pressure, shear in beam_face_loads(gas, values, gamma, s):
        out.append(coefficients_from_force(pressure * (-n_out) + shear * e_t, w, pw))
    return out


HYPER_ANGLES = (5.0, 30.0, 60.0, 90.0, 150.0, -40.0, -120.0)


@pytest.mark.parametrize("gas", EXACT)
def test_hyperthermal_limit(gas):
    """s → ∞: Schaaf–Chambre pressure 2(2 − σ_N)γ², shear 2σ_Tγ√(1 − γ²); Sentman pressure
    2γ² + √π r_∞ γ with r_∞ = √((2/3)(1 − α_E)), shear 2γ√(1 − γ²).

    (The re-emitted pressure is Ṅ m √(πkT_r/2m) = ρV²γ(√π/2) r, hence the factor √π on
    r_∞γ.) The leeward face's flux is exp(−γ²s²) ≈ 0 here.
    """
    model = fx.load_model(1, gas_surface=gas)
    for values in GAS_SETS[gas]:
        cfg = config(gas, values)
        for s in (1e4, 1e6):
            got = plate_coefficients(model, cfg, np.array(HYPER_ANGLES), s)
            for k, alpha in enumerate(HYPER_ANGLES):
                exact, limit = beam_plate_coefficients(gas, values, alpha, s)
                # the beam with its thermal corrections is exact up to exp(−γ²s²) (relative to
                # |(C_D, C_L)|: C_L is a small difference here, see the rounding test below)
                np.testing.assert_allclose(got[k], exact, rtol=0, atol=1e-10 * np.linalg.norm(exact),
                                           err_msg=f"{gas} {values} α={alpha} s={s}")
                # and the limit is approached like 1/s (thermal re-emission of Schaaf–Chambre)
                np.testing.assert_allclose(got[k], limit, rtol=0, atol=2.0 * (1 + math.sqrt(values[-1])) / s,
                                           err_msg=f"{gas} {values} α={alpha} s={s} (limit)")


def test_sentman_reemission_speed_ratio_rounding_at_full_accommodation():
    """α_E = 1, s = 1e6: C_L = (1/s² + √π γ √τ_w / s) cos α is all re-emission (the cold-beam
    parts cancel exactly), so it exposes the rounding of r = √τ_w / s."""
    model = fx.load_model(1, gas_surface="sentman")
    alpha, s, tau_w = 5.0, 1e6, 3.0
    got = plate_coefficients(model, config("sentman", (1.0, tau_w)), alpha, s)
    gamma = math.sin(math.radians(alpha))
    expected = (1 / s**2 + SQRT_PI * gamma * math.sqrt(tau_w) / s) * math.cos(math.radians(alpha))
    assert got[1] == pytest.approx(expected, rel=1e-9)


def test_hyperthermal_specular_plate_is_newtonian():
    """σ_N = σ_T = 0, s → ∞: C_D = 4 sin³α, C_L = 4 sin²α cos α (Newtonian flat plate)."""
    model = fx.load_model(1, gas_surface="schaaf_chambre")
    cfg = config("schaaf_chambre", (0.0, 0.0, 1.0))
    alpha = np.array([10.0, 30.0, 60.0, 90.0, 120.0])
    got = plate_coefficients(model, cfg, alpha, 1e6)
    a = np.radians(alpha)
    expected = np.stack([4 * np.sin(a) ** 3, 4 * np.sin(a) ** 2 * np.cos(a)], axis=-1)
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-12)


# --------------------------------------------------------------------------- 3. limits


def normal_and_tangential(coefficients, alpha_deg):
    """Force components along n̂ = perp(t̂) and t̂ from [C_D, C_L] (inverse of the rotation)."""
    a = np.radians(alpha_deg)
    cd, cl = coefficients[..., 0], coefficients[..., 1]
    # ŵ·n̂ = sin α, ŵ·t̂ = cos α, perp(ŵ)·n̂ = cos α, perp(ŵ)·t̂ = −sin α
    return cd * np.sin(a) + cl * np.cos(a), cd * np.cos(a) - cl * np.sin(a)


LIMIT_ANGLES = np.array([5.0, 30.0, 60.0, 90.0, 150.0, -30.0, -100.0])
LIMIT_RATIOS = np.array([0.2, 0.5, 2.0, 8.0, 30.0])


def test_specular_schaaf_chambre_is_a_pure_normal_force():
    model = fx.load_model(1, gas_surface="schaaf_chambre")
    alpha, s = np.meshgrid(LIMIT_ANGLES, LIMIT_RATIOS, indexing="ij")
    results = []
    for tau_w in (0.3, 1.0, 5.0):
        got = plate_coefficients(model, config("schaaf_chambre", (0.0, 0.0, tau_w)), alpha, s)
        normal, tangential = normal_and_tangential(got, alpha)
        scale = np.max(np.abs(got))
        np.testing.assert_allclose(tangential, 0.0, atol=1e-13 * scale)  # no shear
        # C_D / C_L = tan α: the force is along n̂
        np.testing.assert_allclose(got[..., 0] * np.cos(np.radians(alpha)),
                                   got[..., 1] * np.sin(np.radians(alpha)), atol=1e-13 * scale)
        # the normal force pushes the plate downwind
        assert np.all(normal * np.sign(np.sin(np.radians(alpha))) > 0)
        results.append(got)
    # a mirror does not care about the wall temperature
    for other in results[1:]:
        np.testing.assert_allclose(other, results[0], rtol=1e-14, atol=1e-15)


def test_schaaf_chambre_is_linear_in_the_accommodation_coefficients():
    """Shear ∝ σ_T, independent of σ_N and τ_w; normal force affine in σ_N, independent of σ_T."""
    model = fx.load_model(1, gas_surface="schaaf_chambre")
    alpha, s = np.meshgrid(LIMIT_ANGLES, LIMIT_RATIOS, indexing="ij")

    def loads(sigma_n, sigma_t, tau_w=0.7):
        got = plate_coefficients(model, config("schaaf_chambre", (sigma_n, sigma_t, tau_w)), alpha, s)
        return normal_and_tangential(got, alpha)

    n00, t00 = loads(0.0, 0.0)
    n11, t11 = loads(1.0, 1.0)
    n_mix, t_mix = loads(0.37, 0.81)
    n_other, t_other = loads(0.37, 0.2, 3.0)
    scale = np.max(np.abs(n11))
    np.testing.assert_allclose(t_mix, 0.81 * t11, atol=1e-13 * scale)
    np.testing.assert_allclose(t_other, 0.2 * t11, atol=1e-13 * scale)
    np.testing.assert_allclose(n_mix, n00 + 0.37 * (n11 - n00), atol=1e-13 * scale)
    # the full-diffuse shear is the whole incident tangential momentum: nonzero off 90°
    off = np.abs(np.cos(np.radians(alpha))) > 1e-3
    assert np.all(np.abs(t11[off]) > 0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_sentman_full_accommodation_equals_diffuse_schaaf_chambre(backend, request):
    """α_E = 1 (r = √τ_w / s) and σ_N = σ_T = 1: both are diffuse re-emission at T_w."""
    sentman = get_model(backend, 1, "sentman", request)
    schaaf = get_model(backend, 1, "schaaf_chambre", request)
    alpha, s = np.meshgrid(np.concatenate([LIMIT_ANGLES, [0.0, 180.0]]), LIMIT_RATIOS, indexing="ij")
    for tau_w in (0.05, 0.5, 1.0, 4.0, 20.0):
        a = plate_coefficients(sentman, config("sentman", (1.0, tau_w)), alpha, s)
        b = plate_coefficients(schaaf, config("schaaf_chambre", (1.0, 1.0, tau_w)), alpha, s)
        assert_close(a, b, 1e-12, f"tau_w={tau_w}")


def test_sentman_shear_is_fully_diffuse():
    """Sentman's tangential force is that of σ_T = 1, whatever α_E and τ_w."""
    sentman = fx.load_model(1, gas_surface="sentman")
    schaaf = fx.load_model(1, gas_surface="schaaf_chambre")
    alpha, s = np.meshgrid(LIMIT_ANGLES, LIMIT_RATIOS, indexing="ij")
    _, reference = normal_and_tangential(
        plate_coefficients(schaaf, config("schaaf_chambre", (0.2, 1.0, 1.0)), alpha, s), alpha)
    for values in GAS_SETS["sentman"]:
        _, tangential = normal_and_tangential(plate_coefficients(sentman, config("sentman", values), alpha, s), alpha)
        np.testing.assert_allclose(tangential, reference, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("gas", EXACT)
def test_edge_on_plate_feels_only_shear(gas):
    """α = 0: each face receives the one-sided flux n/(2β√π) carrying mV along ŵ, so
    C_D = 2σ_T / (s√π) (σ_T = 1 for Sentman) and C_L = 0; the pressures cancel."""
    model = fx.load_model(1, gas_surface=gas)
    for values in GAS_SETS[gas]:
        sigma_t = values[1] if gas == "schaaf_chambre" else 1.0
        got = plate_coefficients(model, config(gas, values), 0.0, LIMIT_RATIOS)
        np.testing.assert_allclose(got[..., 0], 2 * sigma_t / (LIMIT_RATIOS * SQRT_PI), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got[..., 1], 0.0, atol=1e-14)


# --------------------------------------------------------------------------- 4. quadrature

QUAD_ANGLES = (5.0, 30.0, 60.0, 90.0, 150.0, -30.0)
QUAD_RATIOS = (0.5, 2.0, 8.0)
QUAD_TAIL = 12.0  # integrate ±12 thermal widths about the mean: exp(−144) is nothing


def _quad(f, low, high, points=None):
    value, _ = integrate.quad(f, low, high, epsabs=0.0, epsrel=1e-13, limit=400, points=points)
    return value


@functools.lru_cache(maxsize=None)
def incident_fluxes(mu_n: float, mu_t: float):
    """Number, normal-momentum and tangential-momentum flux onto one face, by quadrature.

    ``u`` is the molecular velocity component into the face (mean ``mu_n``) and ``v`` the
    component along t̂ (mean ``mu_t``); the drifting Maxwellian is
    ``f = exp(−(u − μ_n)² − (v − μ_t)² − w²) / π^{3/2}`` (the out-of-plane ``w`` integrates
    to 1: it appears in none of the fluxes). Molecules with ``u > 0`` hit the face:
    ``Ṅ = ∫ u f``, ``P = ∫ u² f`` (into the face), ``T = ∫∫ u v f`` (along t̂, 2-D quadrature).
    """
    high = max(mu_n, 0.0) + QUAD_TAIL
    points = [mu_n] if 0.0 < mu_n < high else None

    def f_n(u):
        return math.exp(-((u - mu_n) ** 2)) / SQRT_PI

    number = _quad(lambda u: u * f_n(u), 0.0, high, points)
    pressure = _quad(lambda u: u * u * f_n(u), 0.0, high, points)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        shear, _ = integrate.dblquad(
            lambda v, u: u * v * f_n(u) * math.exp(-((v - mu_t) ** 2)) / SQRT_PI,
            0.0, high, mu_t - QUAD_TAIL, mu_t + QUAD_TAIL, epsabs=0.0, epsrel=1e-12)
    return number, pressure, shear


@functools.lru_cache(maxsize=None)
def effusion_normal_speed(a: float) -> float:
    """Flux-weighted mean normal speed of a half-range Maxwellian of width ``a = √(2kT/m)``,
    ``∫v² e^{−v²/a²} / ∫v e^{−v²/a²}`` over v > 0, by quadrature (= √(πkT/2m))."""
    weight = lambda v: math.exp(-((v / a) ** 2))
    return _quad(lambda v: v * v * weight(v), 0.0, QUAD_TAIL * a) / _quad(lambda v: v * weight(v), 0.0, QUAD_TAIL * a)


def quadrature_coefficients(gas, values, alpha_deg, s):
    """[C_D, C_L] of the two-sided plate from the momentum fluxes onto its two faces."""
    t, n, w, pw = plate_geometry(alpha_deg)
    force = np.zeros(2)
    for n_out in (n, -n):
        mu_n = -s * float(w @ n_out)  # drift into the face
        mu_t = s * float(w @ t)
        number, p_in, tau_in = incident_fluxes(round(mu_n, 15), round(mu_t, 15))
        if gas == "sentman":
            alpha_e, tau_w = values
            # T_r = T_i + α_E (T_w − T_i), T_i = (2/3) s² T_∞; width a = √(T_r / T_∞)
            t_r = 2.0 / 3.0 * s**2 + alpha_e * (tau_w - 2.0 / 3.0 * s**2)
            pressure = p_in + number * effusion_normal_speed(math.sqrt(t_r))
            shear = tau_in  # full tangential accommodation, diffuse re-emission carries none
        else:
            sigma_n, sigma_t, tau_w = values
            # σ_N = (p_i − p_r)/(p_i − p_w): re-emitted p_r = (1 − σ_N) p_i (mirror) + σ_N p_w
            pressure = p_in + (1 - sigma_n) * p_in + sigma_n * number * effusion_normal_speed(math.sqrt(tau_w))
            shear = sigma_t * tau_in  # σ_T = (τ_i − τ_r)/τ_i
        force += pressure * (-n_out) + shear * t
    return coefficients_from_force(force, w, pw, s_dynamic=s**2 / 2)


def test_effusion_quadrature_matches_textbook():
    for a in (0.3, 1.0, 4.0):
        assert effusion_normal_speed(a) == pytest.approx(SQRT_PI * a / 2, rel=1e-12)


@pytest.mark.parametrize("gas", EXACT)
def test_coefficients_match_direct_quadrature(gas):
    model = fx.load_model(1, gas_surface=gas)
    alpha, s = np.meshgrid(QUAD_ANGLES, QUAD_RATIOS, indexing="ij")
    for values in GAS_SETS[gas]:
        got = plate_coefficients(model, config(gas, values), alpha, s)
        expected = np.array([[quadrature_coefficients(gas, values, a, r) for r in QUAD_RATIOS]
                             for a in QUAD_ANGLES])
        assert_close(got, expected, 1e-8, f"{gas} {values}")


# --------------------------------------------------------------------------- 5. paper model


def test_paper_model_unchanged_without_or_with_explicit_table():
    absent = fx.load_config(nominal_dict(2))
    explicit = fx.load_config({**nominal_dict(2), "gas_surface": {"model": "paper"}})
    assert dict(absent.gas_surface) == dict(explicit.gas_surface) == {"model": "paper"}
    model = fx.model_for(absent)
    assert fx.model_for(explicit) is model and model.directory.name == "booms_2"
    assert len(model.parameters) == 18 + 11 * 2  # 12 + hub second moments + flight condition (docs/theory/pass.md)
    np.testing.assert_array_equal(model.parameter_array(absent), model.parameter_array(explicit))
    a, b = model.linearize(absent), model.linearize(explicit)
    np.testing.assert_array_equal(a.A, b.A)
    np.testing.assert_array_equal(a.B, b.B)
    np.testing.assert_array_equal(a.F0, b.F0)
    # docs/theory/vectors.md, nominal 2 booms
    expected = np.array([-1.5173130618e-02 - 3.7248460650e-01j, -1.5173130618e-02 + 3.7248460650e-01j,
                         -1.5030694540e-02 - 3.7106703712e-01j, -1.5030694540e-02 + 3.7106703712e-01j,
                         -1.7862648405e-06 - 1.1259259545e-02j, -1.7862648405e-06 + 1.1259259545e-02j])
    eig = b.eigenvalues()
    order = np.lexsort((eig.imag, eig.real))
    np.testing.assert_allclose(eig[order], expected, rtol=0, atol=1e-10)


VECTORS_TABLE = {  # docs/theory/vectors.md: paper model, ε = 0.5, ξ = 0.2, c/V = 640/8300
    0.0: (0.034698795181, 0.0),
    10.0: (0.367459744983, 0.114527169469),
    30.0: (1.125100401606, 0.329785256172),
    45.0: (1.726704298758, 0.419213297441),
    60.0: (2.268038990653, 0.389419563048),
    90.0: (2.786024096386, 0.0),
    135.0: (1.726704298758, -0.419213297441),
    -45.0: (1.726704298758, -0.419213297441),
}


@pytest.mark.parametrize("backend", BACKENDS)
def test_paper_coefficient_table(backend, request):
    model = get_model(backend, 1, "paper", request)
    cfg = fx.load_config({**nominal_dict(1), "gas_surface": {"model": "paper"}})
    alphas = np.array(list(VECTORS_TABLE))
    q, qd, p = plate_inputs(model, cfg, alphas, 2 * 8300.0 / (SQRT_PI * 640.0))
    np.testing.assert_allclose(p[:, model.parameter_names.index("c")], 640.0, rtol=1e-15)
    # α = 0: φ = 180° is not exact in floating point (sin α ≈ 1.2e-16 > 0) and the paper's
    # C_L jumps there (sgn(sin α)); use the exactly edge-on φ = 0 (α = 180°, sin α = 0,
    # sgn = 0), which has the same C_D by fore-aft symmetry and C_L = 0.
    p[alphas == 0.0, model.parameter_names.index("theta_o1")] = 0.0
    got = model.boom_coefficients(q, qd, p)[:, 0, :]
    np.testing.assert_allclose(got, np.array(list(VECTORS_TABLE.values())), rtol=0, atol=2e-12)


# --------------------------------------------------------------------------- 6. linearization


# the nominal 2-boom configuration with NumPy; the C backend on the 1-boom one (compile time)
LINEARIZE_CASES = [("numpy", 2), ("c", 1)]


@pytest.mark.parametrize("backend, n_booms", LINEARIZE_CASES)
@pytest.mark.parametrize("gas", EXACT)
def test_linearize_nominal_with_exact_models(gas, backend, n_booms, request):
    model = get_model(backend, n_booms, gas, request)
    values = GAS_SETS[gas][0]
    cfg = config(gas, values, n_booms=n_booms)
    n_paper = 18 + 11 * n_booms
    assert model.manifest["gas_surface"] == gas
    assert model.parameter_names[:n_paper] == fx.load_model(n_booms).parameter_names
    assert model.parameter_names[n_paper:] == GAS_SYMBOLS[gas]
    assert [row["path"] for row in model.parameters[n_paper:]] == [f"gas_surface.{k}" for k in GAS_KEYS[gas]]
    np.testing.assert_array_equal(model.parameter_array(cfg)[n_paper:], values)
    lin = model.linearize(cfg)
    n_x = 2 * n_booms + 2
    assert lin.A.shape == (n_x, n_x) and lin.B.shape == (n_x, 1)
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B)) and np.all(np.isfinite(lin.F0))
    assert np.all(np.isfinite(lin.eigenvalues()))
    # the aerodynamics really differs from the paper's model
    paper_cfg = fx.load_config(nominal_dict(n_booms))
    paper = fx.load_model(n_booms).linearize(paper_cfg)
    assert not np.allclose(lin.A, paper.A, rtol=1e-6, atol=0)
    if backend == "c":
        reference = fx.load_model(n_booms, gas_surface=gas).linearize(cfg)
        np.testing.assert_allclose(lin.A, reference.A, rtol=0, atol=1e-12 * np.max(np.abs(reference.A)))
        np.testing.assert_allclose(lin.B, reference.B, rtol=1e-12)
    if n_booms == 2:
        # symmetric booms ±135°: symmetric static deflection, as for the paper model
        deflection = lin.static_deflection(degrees=True)
        assert deflection[1] == pytest.approx(-deflection[2], rel=1e-9)


@pytest.mark.parametrize("backend, n_booms", LINEARIZE_CASES)
@pytest.mark.parametrize("gas", EXACT)
def test_exact_models_linearize_edge_on(gas, backend, n_booms, request):
    """A boom at neutral angle 180° (edge-on) is linearized: the exact models are smooth there."""
    model = get_model(backend, n_booms, gas, request)
    assert model.manifest["edge_on_singular"] is False
    cfg = config(gas, GAS_SETS[gas][0], n_booms=n_booms).with_values({"booms[0].neutral_angle": 180.0})
    lin = model.linearize(cfg)
    assert np.all(np.isfinite(lin.A)) and np.all(np.isfinite(lin.B))


def test_paper_model_still_refuses_edge_on():
    cfg = fx.default_config().with_values({"booms[0].neutral_angle": 180.0})
    with pytest.raises(fx.EdgeOnError, match=r"booms\[0\]"):
        fx.model_for(cfg).linearize(cfg)


@pytest.mark.parametrize("gas", ALL_MODELS)
def test_smooth_through_edge_on_unlike_paper(gas):
    """One-sided slopes of the coefficients at α = 0 agree for the exact models (no kink);
    the paper's C_D has the |sin α| kink."""
    model = fx.load_model(1, gas_surface=gas)
    cfg = config(gas, GAS_SETS[gas][0])
    h = 1e-6
    for s in (0.5, 3.0, 20.0):
        c_minus, c_0, c_plus = plate_coefficients(model, cfg, np.degrees([-h, 0.0, h]), s)
        right, left = (c_plus - c_0) / h, (c_0 - c_minus) / h
        if gas == "paper":
            assert abs(right[0] - left[0]) > 0.5
        else:
            np.testing.assert_allclose(right, left, rtol=0, atol=1e-4 * (1 + np.max(np.abs(right))))


@pytest.mark.parametrize("n_booms", C_BOOM_COUNTS)
@pytest.mark.parametrize("gas", EXACT)
def test_c_agrees_with_numpy(gas, n_booms, c_model):
    rng = np.random.default_rng(7 + n_booms + 10 * EXACT.index(gas))
    numpy_model = fx.load_model(n_booms, gas_surface=gas)
    cmodel = c_model(n_booms, gas)
    points = 8
    ps = []
    for k in range(points):
        data = random_config_dict(rng, n_booms)
        data["atmosphere"]["thermal_speed"] = float(rng.uniform(300.0, 20000.0))  # s ≈ 0.4..30
        values = [rng.uniform(0.0, 1.0) for _ in GAS_KEYS[gas][:-1]] + [rng.uniform(0.1, 5.0)]
        data["gas_surface"] = {"model": gas, **dict(zip(GAS_KEYS[gas], map(float, values)))}
        ps.append(numpy_model.parameter_array(fx.load_config(data)))
    n = n_booms + 1
    args = {
        "q": rng.uniform(-0.4, 0.4, (points, n)),
        "qd": rng.uniform(-0.05, 0.05, (points, n)),
        "qdd": rng.uniform(-1.0, 1.0, (points, n)),
        "u": rng.uniform(-2.0, 2.0, points),
        "p": np.stack(ps),
    }
    for name in ("boom_coefficients", "jacobian_q", "forcing", "jacobian_qd", "boom_force"):
        function = numpy_model._functions[name]
        call = [args[a] for a in function["args"]]
        expected, got = numpy_model.call(name, *call), cmodel.call(name, *call)
        assert np.all(np.isfinite(expected)), name
        scale = np.max(np.abs(expected.reshape(points, -1)), axis=1)
        err = np.max(np.abs(got - expected).reshape(points, -1), axis=1)
        assert np.all(err <= 1e-12 * scale), (name, err / scale)


def strong_aero_parameters(model, gas, values, neutral_angles):
    """Dense, slow, hot gas (s ≈ 1.5) so that the erf/exp aerodynamics dominates the springs."""
    data = nominal_dict(2)
    data["atmosphere"] = {"density": 3e-6, "speed": 2000.0, "thermal_speed": 1500.0}
    for boom, angle in zip(data["booms"], neutral_angles):
        boom.update(neutral_angle=float(angle), damping=0.0)
    data["gas_surface"] = {"model": gas, **dict(zip(GAS_KEYS[gas], map(float, values)))}
    cfg = fx.load_config(data)
    p = model.parameter_array(cfg)
    vacuum = p.copy()
    vacuum[model.parameter_names.index("rho")] = 0.0
    return p, vacuum


@pytest.mark.parametrize("angles", [(135.0, -135.0), (179.99, 60.0)], ids=["nominal", "near-edge-on"])
@pytest.mark.parametrize("gas", EXACT)
def test_jacobians_match_central_differences(gas, angles):
    model = fx.load_model(2, gas_surface=gas)
    rng = np.random.default_rng(31 + EXACT.index(gas))
    h = 1e-6
    for values in GAS_SETS[gas][:2]:
        p, vacuum = strong_aero_parameters(model, gas, values, angles)
        q = rng.uniform(-0.2, 0.2, 3)
        qd = rng.uniform(-0.05, 0.05, 3)
        qdd = rng.uniform(-0.5, 0.5, 3)
        u = 0.3

        def residual(qq):
            return model.forcing(qq, qd, u, p) - model.mass_matrix(qq, p) @ qdd

        jq = model.jacobian_q(q, qd, qdd, u, p)
        jqd = model.jacobian_qd(q, qd, p)
        fd_q = np.stack([(residual(q + h * e) - residual(q - h * e)) / (2 * h) for e in np.eye(3)], axis=-1)
        fd_qd = np.stack([(model.forcing(q, qd + h * e, u, p) - model.forcing(q, qd - h * e, u, p)) / (2 * h)
                          for e in np.eye(3)], axis=-1)
        # the aerodynamic part is what is being checked: measure errors against it
        aero_q = np.max(np.abs(jq - model.jacobian_q(q, qd, qdd, u, vacuum)))
        aero_qd = np.max(np.abs(jqd - model.jacobian_qd(q, qd, vacuum)))
        assert aero_q > 0.1 * np.max(np.abs(jq)) and aero_qd > 1e-3
        np.testing.assert_allclose(fd_q, jq, rtol=0, atol=1e-7 * aero_q)
        np.testing.assert_allclose(fd_qd, jqd, rtol=0, atol=1e-7 * aero_qd)


# --------------------------------------------------------------------------- 7. configuration


@pytest.mark.parametrize("gas, table, key", [
    ("sentman", {"energy_accommodation": 0.5, "wall_temperature_ratio": 1.0, "normal_accommodation": 0.5},
     "gas_surface.normal_accommodation"),
    ("schaaf_chambre", {"normal_accommodation": 0.5, "tangential_accommodation": 0.5,
                        "wall_temperature_ratio": 1.0, "energy_accommodation": 0.5}, "gas_surface.energy_accommodation"),
    ("paper", {"wall_temperature_ratio": 1.0}, "gas_surface.wall_temperature_ratio"),
    ("sentman", {"energy_accommodation": 1.5, "wall_temperature_ratio": 1.0}, "gas_surface.energy_accommodation"),
    ("sentman", {"energy_accommodation": 0.5, "wall_temperature_ratio": 0.0}, "gas_surface.wall_temperature_ratio"),
    ("schaaf_chambre", {"normal_accommodation": -0.1, "tangential_accommodation": 0.5,
                        "wall_temperature_ratio": 1.0}, "gas_surface.normal_accommodation"),
    ("schaaf_chambre", {"normal_accommodation": 0.5, "tangential_accommodation": 1.01,
                        "wall_temperature_ratio": 1.0}, "gas_surface.tangential_accommodation"),
    ("schaaf_chambre", {"normal_accommodation": 0.5, "tangential_accommodation": 0.5},
     "gas_surface.wall_temperature_ratio"),
    ("sentman", {"energy_accommodation": float("nan"), "wall_temperature_ratio": 1.0},
     "gas_surface.energy_accommodation"),
    ("unknown_model", {}, "gas_surface.model"),
])
def test_gas_surface_table_validation(gas, table, key):
    with pytest.raises(fx.ConfigError) as info:
        fx.load_config({**nominal_dict(2), "gas_surface": {"model": gas, **table}})
    assert info.value.key == key
    assert key in str(info.value)


def test_gas_surface_accepts_bounds_and_model_must_match():
    for values in ((0.0, 1e-3), (1.0, 100.0)):
        cfg = config("sentman", values, n_booms=2)
        assert cfg.gas_surface["energy_accommodation"] == values[0]
    cfg = config("schaaf_chambre", (0.0, 1.0, 2.0), n_booms=2)
    assert fx.model_for(cfg).manifest["gas_surface"] == "schaaf_chambre"
    with pytest.raises(ValueError, match="gas_surface.model"):
        fx.load_model(2).parameter_array(cfg)  # a paper model cannot pack a Schaaf-Chambre config


def test_with_values_switches_gas_surface_model():
    cfg = config("sentman", (0.9, 0.5), n_booms=2)
    assert dict(cfg.with_values({"gas_surface.model": "paper"}).gas_surface) == {"model": "paper"}
    other = cfg.with_values(gas_values("schaaf_chambre", (1.0, 1.0, 0.5)))
    assert other.gas_surface["model"] == "schaaf_chambre"
