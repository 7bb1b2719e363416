"""The gas-surface models of the boom plates: one registry for every part of the package.

The configuration schema (``[gas_surface]``), the command line's ``--gas-surface`` choices,
the studies' typical inputs, and the generator (``derive/aero.py``, which pairs each name
with its symbolic coefficients and writes the inputs into every manifest) all read this
table. Adding a model means adding it here and its coefficient function in
``derive/aero.py``.

Examples
--------
>>> from flexaero_sym.gas_surface import GAS_SURFACE_MODELS
>>> list(GAS_SURFACE_MODELS)
['paper', 'sentman', 'schaaf_chambre']
>>> [i.key for i in GAS_SURFACE_MODELS["sentman"].inputs]
['energy_accommodation', 'wall_temperature_ratio']
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["GAS_SURFACE_MODELS", "GasSurfaceInput", "GasSurfaceModel", "gas_surface_names"]


@dataclass(frozen=True)
class GasSurfaceInput:
    """One input of a gas-surface model: a key of ``[gas_surface]``, appended to ``p``.

    Attributes
    ----------
    key : str
        Key in the ``[gas_surface]`` table.
    symbol : str
        Symbol in the generated kernels' parameter vector.
    rule : {"unit", "positive"}
        Validation rule: in [0, 1], or > 0.
    description : str
    typical : float
        A typical value for satellite surfaces at ~130 km (used by the studies).
    """

    key: str
    symbol: str
    rule: str
    description: str
    typical: float


@dataclass(frozen=True)
class GasSurfaceModel:
    """A gas-surface model: its name, inputs and whether its loads have a kink edge-on.

    Attributes
    ----------
    name : str
    inputs : tuple of GasSurfaceInput
    kinked_at_edge_on : bool
        True when the coefficients contain ``|sin α|`` (not differentiable at α = 0): the
        runtime then refuses a boom edge-on to the flow.
    description : str
    """

    name: str
    inputs: tuple[GasSurfaceInput, ...]
    kinked_at_edge_on: bool
    description: str

    def typical_values(self) -> dict[str, object]:
        """``{"gas_surface.model": name, "gas_surface.<key>": typical, ...}`` for ``with_values``."""
        return {"gas_surface.model": self.name, **{f"gas_surface.{i.key}": i.typical for i in self.inputs}}


# Typical values at ~130 km: T_inf ~ 540 K (c = 640 m/s for N2), a wall near 300 K, and the
# high accommodation of adsorbed oxygen.
_WALL_RATIO = GasSurfaceInput("wall_temperature_ratio", "tau_w", "positive",
                              "wall to free-stream temperature ratio T_w/T_inf", 0.55)

GAS_SURFACE_MODELS: dict[str, GasSurfaceModel] = {
    model.name: model for model in (
        GasSurfaceModel("paper", (), True,
                        "the paper's decoded one-face flat plate (rebound and specular fraction per boom)"),
        GasSurfaceModel("sentman", (
            GasSurfaceInput("energy_accommodation", "alpha_E", "unit", "energy accommodation coefficient", 0.93),
            _WALL_RATIO,
        ), False, "Sentman's two-sided flat plate (drifting Maxwellian, diffuse re-emission)"),
        GasSurfaceModel("schaaf_chambre", (
            GasSurfaceInput("normal_accommodation", "sigma_N", "unit",
                            "normal momentum accommodation coefficient", 0.93),
            GasSurfaceInput("tangential_accommodation", "sigma_T", "unit",
                            "tangential momentum accommodation coefficient", 0.93),
            _WALL_RATIO,
        ), False, "Schaaf & Chambre's two-sided flat plate (normal/tangential accommodation)"),
    )
}


def gas_surface_names() -> tuple[str, ...]:
    """The registered model names, ``"paper"`` first (the default).

    Examples
    --------
    >>> gas_surface_names()
    ('paper', 'sentman', 'schaaf_chambre')
    """
    return tuple(GAS_SURFACE_MODELS)
