"""Free-molecular flat-plate gas–surface models (MODEL.md §3) as symbolic functions.

A model maps the flow geometry of one plate to its drag and lift coefficients. It receives
the signed sine and cosine of the flow angle, the sign of the sine as a locally constant
factor (so that ``|sin α| = sgn · sin α`` differentiates cleanly), the local speed and the
plate's parameters. Registering a new model in ``MODELS`` is all the rest of the
derivation needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp


@dataclass(frozen=True)
class PlateFlow:
    """Flow seen by one plate: signed flow angle pieces and local speed."""

    sin_alpha: sp.Expr
    cos_alpha: sp.Expr
    sign: sp.Expr  # sgn(sin α), locally constant
    speed: sp.Expr  # |v_air|
    thermal_speed: sp.Expr  # mean molecular thermal speed c


def paper_coefficients(flow: PlateFlow, rebound, specular_fraction):
    """Schultz & Pines eqs 21–24 as decoded in MODEL.md §3 (one face), any sign of α.

    Returns ``(C_D, C_L)``; ``C_D`` is even and ``C_L`` odd in ``α``.
    """
    s, c, sign = flow.sin_alpha, flow.cos_alpha, flow.sign
    eps, xi = rebound, specular_fraction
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


MODELS: dict[str, Callable] = {"paper": paper_coefficients}
