"""flexaero-sym: stability and controllability of a spacecraft with flexible booms in a
shallow aeroassist (Schultz & Pines, AIAA 2002-4521), from symbolically derived models.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.load_config("paper_2boom")
>>> lin = fx.model_for(cfg).linearize(cfg)
>>> lin.A.shape
(6, 6)
"""

from . import controllability
from ._version import __version__ as __version__  # the package version, re-exported
from .closed_loop import closed_loop_eigenvalues, closed_loop_matrix
from .closed_loop_pass import ClosedLoopPassResult, simulate_pass
from .config import Config, default_config, load_config, shipped_configs
from .controllers import (
    Controller,
    ControllerError,
    design_controller,
    design_schedule,
    dynamic_pressure,
    load_controller,
    saturate,
)
from .ensemble import BatchSimulationResult
from .errors import (
    BackendUnavailableError,
    ConfigError,
    ConfigFileNotFoundError,
    EdgeOnError,
    ExecutorError,
    FlexaeroError,
    GenerationUnavailableError,
    InvalidInputError,
    ModelNotFoundError,
    OptionalDependencyError,
    SimulationError,
    SweepError,
    SweepStoreError,
    TrimError,
)
from .campaign import campaign
from .flight_pass import flight_pass
from .linear import LinearModel
from .margins import Margins, loop_transfer, margins
from .models import Model, load_model, model_for
from .monte_carlo import MonteCarloResult, monte_carlo
from .robustness import RobustnessResult, robustness
from .sensitivity import SensitivityResult, eigenvalue_sensitivities
from .simulate import SimulationResult, simulate
from .sweep import load_dataset, save_dataset, sweep
from .trim import TrimResult, trim

__all__ = [
    "BackendUnavailableError",
    "BatchSimulationResult",
    "ClosedLoopPassResult",
    "Config",
    "ConfigError",
    "ConfigFileNotFoundError",
    "Controller",
    "ControllerError",
    "EdgeOnError",
    "ExecutorError",
    "FlexaeroError",
    "GenerationUnavailableError",
    "InvalidInputError",
    "LinearModel",
    "Margins",
    "Model",
    "ModelNotFoundError",
    "MonteCarloResult",
    "OptionalDependencyError",
    "RobustnessResult",
    "SensitivityResult",
    "SimulationError",
    "SimulationResult",
    "SweepError",
    "SweepStoreError",
    "TrimError",
    "TrimResult",
    "campaign",
    "closed_loop_eigenvalues",
    "closed_loop_matrix",
    "controllability",
    "default_config",
    "design_controller",
    "design_schedule",
    "dynamic_pressure",
    "eigenvalue_sensitivities",
    "flight_pass",
    "load_config",
    "load_controller",
    "load_dataset",
    "load_model",
    "loop_transfer",
    "margins",
    "model_for",
    "monte_carlo",
    "robustness",
    "saturate",
    "save_dataset",
    "shipped_configs",
    "simulate",
    "simulate_pass",
    "sweep",
    "trim",
]
