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

from .analysis import controllability
from ._version import __version__ as __version__  # the package version, re-exported
from .control.closed_loop import closed_loop_matrix, linear_closed_loop_eigenvalues
from .control.plant import closed_loop_eigenvalues
from .flight.closed_loop import ClosedLoopPassResult, simulate_pass
from .config.configuration import Config, default_config, load_config, shipped_configs
from .control.controllers import Controller, load_controller
from .errors import ControllerError
from .control.design import design_controller, design_schedule
from .environment.condition import dynamic_pressure
from .control.actuator import saturate
from .design import (
    BoundaryResult,
    DesignResult,
    OnsetResult,
    onset,
    optimize_design,
    stability_boundary,
)
from .simulation.batch import BatchSimulationResult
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
from .explore.animation import animate
from .explore.explorer import explore
from .flight.campaign import campaign
from .flight.frozen import flight_pass
from .model.linear import LinearModel
from .control.margins import Margins, loop_transfer, margins
from .model.models import Model, load_model, model_for
from .control.robustness import RobustnessResult, robustness
from .analysis.sensitivity import SensitivityResult, eigenvalue_sensitivities
from .simulation.planar import SimulationResult, simulate
from .sweeps.store import load_dataset, save_dataset
from .sweeps.sweep import sweep
from .flight.monte_carlo import MonteCarloResult, monte_carlo
from .model.trim import TrimResult, trim

__all__ = [
    "BackendUnavailableError",
    "BatchSimulationResult",
    "BoundaryResult",
    "ClosedLoopPassResult",
    "Config",
    "ConfigError",
    "ConfigFileNotFoundError",
    "Controller",
    "ControllerError",
    "DesignResult",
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
    "OnsetResult",
    "OptionalDependencyError",
    "RobustnessResult",
    "SensitivityResult",
    "SimulationError",
    "SimulationResult",
    "SweepError",
    "SweepStoreError",
    "TrimError",
    "TrimResult",
    "animate",
    "campaign",
    "closed_loop_eigenvalues",
    "closed_loop_matrix",
    "controllability",
    "default_config",
    "design_controller",
    "design_schedule",
    "dynamic_pressure",
    "eigenvalue_sensitivities",
    "explore",
    "flight_pass",
    "linear_closed_loop_eigenvalues",
    "load_config",
    "load_controller",
    "load_dataset",
    "load_model",
    "loop_transfer",
    "margins",
    "model_for",
    "monte_carlo",
    "onset",
    "optimize_design",
    "robustness",
    "saturate",
    "save_dataset",
    "shipped_configs",
    "simulate",
    "simulate_pass",
    "stability_boundary",
    "sweep",
    "trim",
]
