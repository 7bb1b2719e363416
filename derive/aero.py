"""Free-molecular flat-plate gas–surface models (docs/theory/model.md §3) as symbolic functions.

A model maps the flow seen by one plate to its drag and lift coefficients (along ŵ and
perp(ŵ), per unit plate area and ½ρV²). It receives the signed sine and cosine of the flow
angle, the sign of the sine as a locally constant factor (so that ``|sin α| = sgn · sin α``
differentiates cleanly), the local speed, the boom's and the model's parameters.
Registering a model in ``MODELS`` (its inputs in ``flexaero_sym.gas_surface``) is all the
rest of the derivation needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from flexaero_sym.gas_surface import GAS_SURFACE_MODELS


@dataclass(frozen=True)
class PlateFlow:
    """Flow seen by one plate: signed flow angle pieces and local speed."""

    sin_alpha: sp.Expr
    cos_alpha: sp.Expr
    sign: sp.Expr  # sgn(sin α), locally constant
    speed: sp.Expr  # |v_air|
    thermal_speed: sp.Expr  # mean molecular thermal speed c


def paper_coefficients(flow: PlateFlow, boom: dict, gas: dict):
    """Schultz & Pines eqs 21–24 as decoded in docs/theory/model.md §3 (one face), any sign of α.

    Returns ``(C_D, C_L)``; ``C_D`` is even and ``C_L`` odd in ``α``.
    """
    s, c, sign = flow.sin_alpha, flow.cos_alpha, flow.sign
    eps, xi = boom["rebound"], boom["specular_fraction"]
    abs_sin = sign * s
    flux = abs_sin + flow.thermal_speed / (4 * flow.speed)
    cos_2a = c**2 - s**2
    sin_2a = 2 * s * c
    cd_spec = 2 * flux * (1 - eps * cos_2a)
    cl_spec = 2 * flux * eps * sin_2a
    cd_diff = 2 * flux * (1 + sp.Rational(2, 3) * eps * abs_sin)
    cl_diff = 2 * flux * sp.Rational(2, 3) * eps * c * sign
    drag = xi * cd_spec + (1 - xi) * cd_diff
    lift = xi * cl_spec + (1 - xi) * cl_diff
    return drag, lift


def speed_ratio(flow: PlateFlow):
    """``s = V / sqrt(2kT/m) = 2V / (sqrt(π) c)`` from the mean thermal speed ``c``."""
    return 2 * flow.speed / (sp.sqrt(sp.pi) * flow.thermal_speed)


def _flux_terms(gamma, s):
    """``exp(−γ²s²)`` and ``1 + erf(γs)`` of a face whose inward incidence cosine is ``γ``."""
    return sp.exp(-(gamma * s) ** 2), 1 + sp.erf(gamma * s)


def sentman_face(gamma, s, gas):
    """Sentman's one-face pressure and shear coefficients (per ½ρV² of the plate area).

    Incident momentum of a drifting Maxwellian plus diffuse re-emission at
    ``T_r = T_i + α_E (T_w − T_i)``, ``T_i = (2/3) s² T_∞`` (docs/theory/model.md §3): the re-emitted
    speed ratio is ``r = sqrt(2kT_r/m)/V = sqrt((2/3)(1 − α_E) + α_E (T_w/T_∞) / s²)``.
    The shear is returned divided by ``sin`` of the incidence (``sqrt(1 − γ²)``).
    """
    e, z = _flux_terms(gamma, s)
    root_pi = sp.sqrt(sp.pi)
    alpha_e, tau_w = gas["energy_accommodation"], gas["wall_temperature_ratio"]
    # Written over s² so that SymPy cannot distribute 2/3 into (1 − α_E): the expanded
    # 2/3 − 2α_E/3 cancels catastrophically as α_E → 1.
    reemitted = sp.sqrt(sp.Rational(2, 3) * s**2 * (1 - alpha_e) + alpha_e * tau_w) / s
    incident_pressure = (gamma * s / root_pi * e + (gamma**2 * s**2 + sp.S.Half) * z) / s**2
    reemitted_pressure = reemitted / (2 * s) * (e + root_pi * gamma * s * z)
    shear = (e + root_pi * gamma * s * z) / (s * root_pi)
    return incident_pressure + reemitted_pressure, shear


def schaaf_chambre_face(gamma, s, gas):
    """Schaaf & Chambre's one-face pressure and shear coefficients (per ½ρV²).

    Normal and tangential momentum accommodation ``σ_N``, ``σ_T``; re-emission at the wall
    temperature ratio ``T_w/T_∞``. The shear is returned divided by ``sqrt(1 − γ²)``.
    """
    e, z = _flux_terms(gamma, s)
    root_pi = sp.sqrt(sp.pi)
    sigma_n, sigma_t = gas["normal_accommodation"], gas["tangential_accommodation"]
    wall = sp.sqrt(gas["wall_temperature_ratio"])
    pressure = (((2 - sigma_n) * gamma * s / root_pi + sigma_n / 2 * wall) * e
                + ((2 - sigma_n) * (gamma**2 * s**2 + sp.S.Half)
                   + sigma_n / 2 * root_pi * gamma * s * wall) * z) / s**2
    shear = sigma_t * (e + root_pi * gamma * s * z) / (s * root_pi)
    return pressure, shear


def two_sided_plate(face: Callable):
    """Coefficients of a thin plate from a one-face panel formula applied to both faces.

    With plate direction t̂ and normal n̂ = perp(t̂), ŵ·n̂ = sin α: the face with outward
    normal −n̂ sees ``γ = sin α`` and the one with +n̂ sees ``γ = −sin α`` (its thermal,
    leeward pressure). Pressure pushes each face along minus its outward normal; shear acts
    along the plate's in-plane wind direction, ``cos α t̂`` after the ``sqrt(1 − γ²)``.
    """

    def coefficients(flow: PlateFlow, boom: dict, gas: dict):
        s = speed_ratio(flow)
        sin_a, cos_a = flow.sin_alpha, flow.cos_alpha
        p_plus, shear_plus = face(sin_a, s, gas)
        p_minus, shear_minus = face(-sin_a, s, gas)
        normal = p_plus - p_minus  # along n̂
        along = cos_a * (shear_plus + shear_minus)  # along t̂
        # ŵ·n̂ = sin α, ŵ·t̂ = cos α, perp(ŵ)·n̂ = cos α, perp(ŵ)·t̂ = −sin α
        return normal * sin_a + along * cos_a, normal * cos_a - along * sin_a

    return coefficients


MODELS: dict[str, Callable] = {
    "paper": paper_coefficients,
    "sentman": two_sided_plate(sentman_face),
    "schaaf_chambre": two_sided_plate(schaaf_chambre_face),
}

# The names, inputs and edge-on behaviour of every model come from the runtime's registry
# (one table for config, CLI and manifests); the generator adds the symbolic coefficients.
MODEL_PARAMETERS: dict[str, tuple] = {
    name: tuple((i.key, i.symbol, i.description) for i in model.inputs)
    for name, model in GAS_SURFACE_MODELS.items()
}
KINKED_AT_EDGE_ON = {name: model.kinked_at_edge_on for name, model in GAS_SURFACE_MODELS.items()}
if set(MODELS) != set(GAS_SURFACE_MODELS):
    raise ImportError(f"derive/aero.py MODELS {sorted(MODELS)} and flexaero_sym.gas_surface "
                      f"{sorted(GAS_SURFACE_MODELS)} must name the same gas-surface models")
