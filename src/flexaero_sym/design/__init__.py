"""Design answers: exact onsets along a path, stability boundaries by continuation, optimal layouts.

Built on the generated kernels and the eigenvalue sensitivities ∂λ/∂p
(:mod:`flexaero_sym.analysis.eigen_perturbation`); every model evaluation is counted
(:class:`flexaero_sym.design.evaluation.Evaluator`).
"""

from .boundary import BoundaryResult, stability_boundary
from .onset import Onset, OnsetResult, onset
from .optimize import DesignResult, design_objective, optimize_design

__all__ = ["BoundaryResult", "DesignResult", "Onset", "OnsetResult", "design_objective", "onset",
           "optimize_design", "stability_boundary"]
