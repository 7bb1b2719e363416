"""Closed loop of a linear plant and a fixed design: the state matrix and its eigenvalues.

The core works on arrays and linear models only (no configuration, no model loading):
:mod:`flexaero_sym.control.plant` builds the linear model of a configuration and calls it.
A design (:class:`flexaero_sym.control.controllers.Controller`) is one linear compensator on the
measurements ``y = C_m x``; with the plant ``ẋ = A x + B u`` the closed loop on ``[x, ξ]``
is ``[[A + B D_c C_m, B C_c], [B_c C_m, A_c]]`` (``A − B K`` for state feedback, plant plus
estimator for LQG).  Batches (sweeps, Monte Carlo draws, frozen pass times) are stacked in
the leading axes; a scheduled design is evaluated at each point's dynamic pressure.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config()
>>> lin = fx.model_for(cfg).linearize(cfg)
>>> bool(linear_closed_loop_eigenvalues(lin, fx.design_controller(cfg, "lqr")).real.max() < 0)
True
"""

from __future__ import annotations

import numpy as np

from .controllers import Controller, load_controller
from ..errors import ControllerError

__all__ = ["closed_loop_matrix", "linear_closed_loop_eigenvalues"]


def closed_loop_matrix(A, B, controller: Controller, qbar=None) -> np.ndarray:
    """Closed-loop state matrix of plant ``(A, B)`` (batched ``(..., n, n)``) and a design.

    ``[[A + B D_c C_m, B C_c], [B_c C_m, A_c]]`` on ``[x, ξ]``: ``A − B K`` for state
    feedback, plant plus estimator for LQG.  A schedule is evaluated at ``qbar`` (shape
    of the batch).

    Parameters
    ----------
    A : array_like, shape (..., n, n)
        Plant state matrix.
    B : array_like, shape (..., n, 1)
        Plant input matrix (the wheel torque).
    controller : Controller
        A design (:func:`flexaero_sym.design_controller`).
    qbar : float or array_like or None
        Dynamic pressure q̄, Pa, at which a schedule is evaluated (None: an unscheduled design).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> lin = fx.model_for(cfg).linearize(cfg)
    >>> ctrl = fx.design_controller(cfg, "lqr")
    >>> bool(np.allclose(fx.closed_loop_matrix(lin.A, lin.B, ctrl), lin.A - lin.B @ ctrl.K))
    True
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    Ac, Bc, Cc, Dc, Cm = controller.matrices(qbar)
    if A.shape[-1] != controller.n_states:
        raise ControllerError(f"controller: designed for {controller.n_states} states, the plant has "
                              f"{A.shape[-1]}", "controller")
    batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], np.shape(Ac)[:-2], np.shape(Dc)[:-2])
    n, nc = A.shape[-1], np.shape(Ac)[-1]
    out = np.zeros(batch + (n + nc, n + nc))
    out[..., :n, :n] = A + B @ (Dc @ Cm)
    if nc:
        out[..., :n, n:] = B @ Cc
        out[..., n:, :n] = Bc @ Cm
        out[..., n:, n:] = Ac
    return out


def linear_closed_loop_eigenvalues(lin, controller, qbar=None) -> np.ndarray:
    """Closed-loop eigenvalues of a linear model (or batch) with a fixed design.

    Sorted by real part, then imaginary part (as ``LinearModel.eigenvalues``), shape
    ``batch_shape + (n + n_c,)``.

    Parameters
    ----------
    lin : LinearModel
        The plant: ``A``, ``B`` (batched) and its ``state_names``, which the design must match.
    controller : Controller or path
        A design (:func:`flexaero_sym.design_controller`) or its file.
    qbar : float or ndarray, optional
        Dynamic pressure(s), Pa, at which a scheduled design is evaluated (default: the
        design's own matrices).

    Returns
    -------
    numpy.ndarray of complex

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> lin = fx.model_for(cfg).linearize(cfg)
    >>> ctrl = fx.design_controller(cfg, "pd")
    >>> linear_closed_loop_eigenvalues(lin, ctrl).shape
    (6,)
    """
    controller = load_controller(controller)
    controller.check_states(lin.state_names)
    return np.sort(np.linalg.eigvals(closed_loop_matrix(lin.A, lin.B, controller, qbar)), axis=-1)
