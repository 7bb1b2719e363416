"""Static equilibrium (trim) of a configuration: ``f(θ*, θ̇ = 0, u = 0) = 0``.

Newton's method with the generated model's analytic Jacobian (see
:mod:`flexaero_sym.model.equilibrium` for the method, its start and the free hub in free space).

Examples
--------
>>> import numpy as np
>>> import flexaero_sym as fx
>>> result = fx.trim(fx.default_config())
>>> bool(result.converged), np.degrees(result.theta[1:]).round(3).tolist()
(True, [4.235, -4.235])
"""

from __future__ import annotations

from ..config.configuration import load_config
from .equilibrium import TrimResult, solve_equilibrium
from .models import model_for

__all__ = ["TrimResult", "trim"]


def trim(cfg, *, backend: str | None = None, model=None, tol: float = 1e-12, max_iter: int = 50) -> TrimResult:
    """Static equilibrium ``θ*`` of the nonlinear model (rates and wheel torque zero).

    Parameters
    ----------
    cfg : flexaero_sym.Config, str, path or mapping
        One configuration or a batch (array values); anything :func:`flexaero_sym.load_config`
        takes.
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists, else NumPy).
    model : flexaero_sym.Model, optional
        An already loaded model for ``cfg`` (overrides ``backend``).
    tol : float, optional
        Convergence threshold on ``‖M⁻¹ f‖∞`` (the accelerations at rest), rad/s².
    max_iter : int, optional
        Largest number of Newton steps per point.

    Returns
    -------
    TrimResult

    Raises
    ------
    TrimError
        If a point does not reach ``tol`` within ``max_iter`` steps, the line search
        stalls, or the Jacobian is singular (other than the free hub in free space,
        which is pinned at ``θ_b = 0``). The message names the batch index, the
        iterations and the residual.
    ValueError
        For ``tol <= 0`` or ``max_iter < 1``.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config().with_values({"body.area": np.array([1.0, 3.0])})
    >>> result = fx.trim(cfg, backend="numpy")
    >>> result.theta.shape, bool(result.converged.all()), bool(result.residual.max() < 1e-12)
    ((2, 3), True, True)
    """
    cfg = load_config(cfg)
    model = model if model is not None else model_for(cfg, backend)
    return solve_equilibrium(model, model.parameter_array(cfg), tol=tol, max_iter=max_iter)
