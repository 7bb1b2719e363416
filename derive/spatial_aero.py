"""Flat-plate gas–surface models in 3-D, written through ``sin α = ŵ·n̂`` only (docs/theory/spatial.md §3).

The force on a plate with unit normal ``n̂`` in a wind of direction ``ŵ`` is

    F = ½ ρ V² S [ C_D ŵ + K (n̂ − sin α ŵ) ],   K = C_L / cos α,

where ``n̂ − sin α ŵ`` is the part of ``n̂`` normal to the wind (its length is ``|cos α|``).
In the plane, ``n̂ − sin α ŵ = cos α perp(ŵ)`` and this is docs/theory/model.md §3 exactly. Every model
of ``derive/aero.py`` has a ``K`` without the ``1 / cos α`` singularity: the paper's lift
carries a factor ``cos α``, and the two-sided Maxwellian plates' shear lies along
``ŵ − sin α n̂``. A model here maps ``(flow, boom, gas)`` to ``(C_D, K)``; ``flow.cos_alpha``
is never used.

A boom may instead be a circular cylinder (``paper_cylinder``): the paper's one-face element
law integrated in closed form over the windward half of its surface (docs/SPATIAL_DERIVATION.md
"Cylinder booms").
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp

from . import aero


def paper_coefficients(flow: aero.PlateFlow, boom: dict, gas: dict):
    """The paper model of docs/theory/model.md §3 (one face): ``C_D`` and ``K = C_L / cos α`` from ``sin α``.

    ``cos 2α = 1 − 2 sin²α``; ``C_L = 2f ε cos α [2ξ sin α + (2/3)(1 − ξ) sgn(sin α)]``.
    """
    s, sign = flow.sin_alpha, flow.sign
    eps, xi = boom["rebound"], boom["specular_fraction"]
    abs_sin = sign * s
    flux = abs_sin + flow.thermal_speed / (4 * flow.speed)
    cos_2a = 1 - 2 * s**2
    drag = 2 * flux * (xi * (1 - eps * cos_2a) + (1 - xi) * (1 + sp.Rational(2, 3) * eps * abs_sin))
    lift_over_cos = 2 * flux * eps * (2 * xi * s + (1 - xi) * sp.Rational(2, 3) * sign)
    return drag, lift_over_cos


def _windward_half_integral(expr, phi):
    """``∫ expr dφ`` over ``|φ| < π/2`` of a polynomial in ``cos φ`` (SymPy's Wallis integrals)."""
    c = sp.Dummy("c")
    poly = sp.Poly(sp.expand(expr).subs(sp.cos(phi), c), c)
    return sum(coefficient * sp.integrate(sp.cos(phi) ** m, (phi, -sp.pi / 2, sp.pi / 2))
               for (m,), coefficient in poly.terms())


def paper_cylinder(cross_flow, speed, thermal_speed, boom: dict):
    """A circular cylinder (STEM tube) in the paper model: ``(a, b)`` of
    ``F = ½ ρ V² d L [a ŵ + b ŵ_⊥]``, ``ŵ_⊥ = ŵ − (ŵ·t̂) t̂``, ``cross_flow = |ŵ_⊥| = σ``.

    The surface element at ``n̂(φ) = cos φ ê₁ + sin φ ê₂`` (``ê₁ = ŵ_⊥/σ``, ``ê₂ = t̂ × ê₁``,
    area ``(d/2) L dφ``; ``n̂`` as the plate's: the direction the element is pushed, minus its
    outward normal, so ``ŵ·n̂ > 0`` on the windward side) takes the one-face plate force of
    docs/theory/model.md §3 with ``sin α_φ = σ cos φ`` on the windward half ``|φ| < π/2``
    only (Newtonian shadowing of the lee side); the ``ê₂`` parts cancel by symmetry. So ``a = ½ ∫ (C_D − sin α_φ K) dφ`` and
    ``b = (1/2σ) ∫ K cos φ dφ``, each a polynomial in σ (``b`` with a ``1/σ`` term: the
    direction of the cross-flow force is undefined in axial flow, σ = 0).
    """
    phi = sp.Dummy("phi", real=True)
    sigma = sp.Dummy("sigma", positive=True)
    s = sigma * sp.cos(phi)
    flow = aero.PlateFlow(s, None, sp.S.One, speed, thermal_speed)
    drag, lift_over_cos = paper_coefficients(flow, boom, {})
    a = _windward_half_integral(drag - s * lift_over_cos, phi) / 2
    b = _windward_half_integral(lift_over_cos * sp.cos(phi), phi) / (2 * sigma)
    return a.subs(sigma, cross_flow), b.subs(sigma, cross_flow)


def two_sided_plate(face: Callable):
    """``(C_D, K)`` of a thin plate from a one-face formula of ``derive/aero.py`` on both faces.

    The coefficient vector is ``P n̂ + T (ŵ − sin α n̂)`` with ``P = p(sin α) − p(−sin α)``
    (pressure on both faces) and ``T`` the two faces' shear divided by ``sqrt(1 − sin²α)``;
    projecting on ``ŵ`` and on ``n̂ − sin α ŵ`` gives ``C_D = P sin α + T (1 − sin²α)`` and
    ``K = P − T sin α``.
    """

    def coefficients(flow: aero.PlateFlow, boom: dict, gas: dict):
        s = aero.speed_ratio(flow)
        sin_a = flow.sin_alpha
        p_plus, shear_plus = face(sin_a, s, gas)
        p_minus, shear_minus = face(-sin_a, s, gas)
        normal = p_plus - p_minus
        shear = shear_plus + shear_minus
        return normal * sin_a + shear * (1 - sin_a**2), normal - shear * sin_a

    return coefficients


MODELS: dict[str, Callable] = {
    "paper": paper_coefficients,
    "sentman": two_sided_plate(aero.sentman_face),
    "schaaf_chambre": two_sided_plate(aero.schaaf_chambre_face),
}
if set(MODELS) != set(aero.MODELS):
    raise ImportError(f"derive/spatial_aero.py MODELS {sorted(MODELS)} and derive/aero.py "
                      f"{sorted(aero.MODELS)} must name the same gas-surface models")
