"""Free-molecular heating of the hub and the booms along a pass (Schaaf & Chambre).

The heat flux into a face at incidence ``θ`` (the angle between the free stream and the face)
of a Maxwellian free stream of density ``ρ``, speed ``V`` and mean thermal speed ``c``
(``docs/theory/model.md §3``), with the most probable molecular speed ``c_mp = √π c / 2``,
the speed ratio ``s = V / c_mp`` and ``σ = s sin θ``::

    q = α ρ c_mp³ / (4√π) · { [s² + γ/(γ−1) − (γ+1)/(2(γ−1)) · T_w/T∞] · [e^{−σ²} + √π σ (1 + erf σ)]
                              − ½ e^{−σ²} }

``α`` is the thermal accommodation, ``γ`` the ratio of specific heats, ``T_w/T∞`` the wall to
free-stream temperature ratio (``[thermal]``). For ``s → ∞`` it tends to ``½ α ρ V³ sin θ``:
the accommodated share of the directed kinetic energy flux through the face.

The hub is a face normal to the stream (``θ = 90°``); each boom's windward face sees the
stream at its flow angle: ``sin θ = |sin α_n|`` (:meth:`flexaero_sym.model.models.Model.boom_flow_angle`,
the rotation-induced wind included). Fluxes are per unit area of each surface (W/m²), in the
order hub, boom 1..N; the heat load is their integral over the window (J/m²).

Examples
--------
>>> import numpy as np
>>> q = heat_flux(6.7e-9, 7.9e3, 640.0, np.pi / 2)
>>> bool(0.9 < q / (0.5 * 6.7e-9 * 7.9e3**3) < 1.1)     # hypersonic: ½ ρ V³
True
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["heat_flux", "heat_load", "pass_heat_flux", "surface_incidence", "surface_names"]


def heat_flux(density, speed, thermal_speed, incidence, *, accommodation=1.0, wall_temperature_ratio=0.6,
              heat_capacity_ratio=1.4):
    """Schaaf–Chambre free-molecular heat flux into one face, W/m² (elementwise, broadcast).

    Parameters
    ----------
    density : float or array_like
        ``ρ``, kg/m³.
    speed : float or array_like
        Free-stream speed ``V``, m/s.
    thermal_speed : float or array_like
        Mean molecular thermal speed ``c``, m/s (> 0 where ``density`` > 0).
    incidence : float or array_like
        ``θ``, rad: the angle between the free stream and the face (``π/2``: facing the stream).
    accommodation : float, optional
        Thermal accommodation ``α`` in [0, 1] (default 1).
    wall_temperature_ratio : float, optional
        ``T_w/T∞`` (default 0.6).
    heat_capacity_ratio : float, optional
        ``γ`` > 1 (default 1.4).

    Returns
    -------
    ndarray or float
        W/m² (0 where ``ρ = 0``).

    Examples
    --------
    >>> round(float(heat_flux(1e-9, 7800.0, 700.0, np.radians(30.0))), 2)
    119.91
    """
    import scipy.special
    rho = np.asarray(density, dtype=float)
    c_mp = 0.5 * math.sqrt(math.pi) * np.asarray(thermal_speed, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.asarray(speed, dtype=float) / c_mp
    sigma = s * np.sin(incidence)
    g = heat_capacity_ratio
    energy = s**2 + g / (g - 1) - (g + 1) / (2 * (g - 1)) * wall_temperature_ratio
    gauss = np.exp(-sigma**2)
    flux = accommodation * rho * c_mp**3 / (4 * math.sqrt(math.pi)) * (
        energy * (gauss + math.sqrt(math.pi) * sigma * (1 + scipy.special.erf(sigma))) - 0.5 * gauss)
    flux = np.where(rho > 0, flux, 0.0)
    return float(flux) if flux.ndim == 0 else flux


def surface_names(n_booms: int) -> list[str]:
    """``["hub", "boom_1", ..]``: the surfaces of :func:`surface_incidence`, in order.

    Parameters
    ----------
    n_booms : int
        N.

    Examples
    --------
    >>> surface_names(2)
    ['hub', 'boom_1', 'boom_2']
    """
    return ["hub"] + [f"boom_{i + 1}" for i in range(n_booms)]


def surface_incidence(model, q, qd, p) -> np.ndarray:
    """Incidence ``θ`` of the hub (``π/2``) and of each boom's windward face (``asin |sin α_n|``), rad.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    q, qd : array_like, shape (..., N+1)
        Angles (rad) and rates (rad/s).
    p : array_like, shape (..., n_params)
        Parameter vector(s).

    Returns
    -------
    ndarray, shape (..., N+1)

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config())
    >>> np.degrees(surface_incidence(model, np.zeros(3), np.zeros(3), p)).round(6).tolist()
    [90.0, 45.0, 45.0]
    """
    alpha = np.asarray(model.boom_flow_angle(q, qd, p))
    booms = np.arcsin(np.minimum(np.abs(np.sin(alpha)), 1.0))
    return np.concatenate([np.full(booms.shape[:-1] + (1,), 0.5 * math.pi), booms], axis=-1)


def pass_heat_flux(model, thermal, q, qd, p) -> np.ndarray:
    """Heat flux (..., N+1) of hub and booms at states ``(q, qd)`` and conditions ``p``, W/m².

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
    thermal : Mapping
        ``Config.thermal``.
    q, qd : array_like, shape (..., N+1)
        Angles (rad) and rates (rad/s).
    p : array_like, shape (..., n_params)
        Parameter vector(s) with the flight condition (``rho``, ``V_o``, ``c``).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass")
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(cfg.at_time(0.0))
    >>> pass_heat_flux(model, cfg.thermal, np.zeros(3), np.zeros(3), p).shape
    (3,)
    """
    p = np.asarray(p, dtype=float)
    names = model.parameter_names
    rho, speed, c = (p[..., names.index(k)][..., None] for k in ("rho", "V_o", "c"))
    return heat_flux(rho, speed, c, surface_incidence(model, q, qd, p), accommodation=thermal["accommodation"],
                     wall_temperature_ratio=thermal["wall_temperature_ratio"],
                     heat_capacity_ratio=thermal["heat_capacity_ratio"])


def heat_load(t, flux) -> np.ndarray:
    """``∫ q dt`` over the times ``t`` (trapezoids), J/m² per surface.

    Parameters
    ----------
    t : array_like, shape (T,)
        s.
    flux : array_like, shape (..., T, S)
        W/m².

    Examples
    --------
    >>> heat_load([0.0, 1.0, 2.0], [[1.0], [1.0], [1.0]]).tolist()
    [2.0]
    """
    import scipy.integrate
    return scipy.integrate.trapezoid(np.asarray(flux, dtype=float), np.asarray(t, dtype=float), axis=-2)
