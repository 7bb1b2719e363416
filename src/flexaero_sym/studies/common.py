"""The inputs every study starts from: a shipped configuration with a gas-surface model's
typical values."""

from __future__ import annotations

from ..config.configuration import load_config
from ..errors import InvalidInputError
from ..gas_surface import GAS_SURFACE_MODELS

__all__ = ["GAS_SURFACE_INPUTS", "base_config"]

# The studies' inputs of each gas-surface model: the registry's typical values.
GAS_SURFACE_INPUTS = {name: model.typical_values() for name, model in GAS_SURFACE_MODELS.items()}


def base_config(name: str, gas_surface: str = "paper"):
    """A shipped configuration with the studies' inputs of a gas-surface model.

    Parameters
    ----------
    name : str
        A shipped configuration.
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    """
    if gas_surface not in GAS_SURFACE_INPUTS:
        raise InvalidInputError(f"gas_surface must be one of {sorted(GAS_SURFACE_INPUTS)}, got {gas_surface!r}")
    return load_config(name).with_values(GAS_SURFACE_INPUTS[gas_surface])


