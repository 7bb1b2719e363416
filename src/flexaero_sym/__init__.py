"""flexaero-sym: stability and controllability of a spacecraft with flexible booms in a
shallow aeroassist (Schultz & Pines, AIAA 2002-4521), from symbolically derived models.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.load_config("paper_2boom")
>>> lin = fx.load_model(cfg.n_booms).linearize(cfg)
>>> lin.A.shape
(6, 6)
"""

from .config import Config, ConfigError, default_config, load_config, shipped_configs
from .linear import EdgeOnError, LinearModel
from .sensitivity import SensitivityResult, eigenvalue_sensitivities
from .models import BackendUnavailableError, Model, ModelNotFoundError, load_model, model_for
from .sweep import load_dataset, save_dataset, sweep
from .simulate import SimulationError, SimulationResult, simulate
from .trim import TrimError, TrimResult, trim

__version__ = "0.1.0"

__all__ = [
    "BackendUnavailableError", "Config", "ConfigError", "EdgeOnError", "LinearModel", "Model",
    "ModelNotFoundError", "default_config", "load_config", "load_model", "model_for", "shipped_configs",
]
__all__ += ["load_dataset", "save_dataset", "sweep"]
__all__ += ["SimulationError", "SimulationResult", "TrimError", "TrimResult", "simulate", "trim"]
__all__ += ["SensitivityResult", "eigenvalue_sensitivities"]
