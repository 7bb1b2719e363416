"""Closed loop of a plant and a fixed design: the state matrix and its eigenvalues.

A design (:class:`flexaero_sym.control.controllers.Controller`) is one linear compensator on the
measurements ``y = C_m x``; with the plant ``ẋ = A x + B u`` the closed loop on ``[x, ξ]``
is ``[[A + B D_c C_m, B C_c], [B_c C_m, A_c]]`` (``A − B K`` for state feedback, plant plus
estimator for LQG).  Batches (sweeps, Monte Carlo draws, frozen pass times) are stacked in
the leading axes; a scheduled design is evaluated at each point's dynamic pressure.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config()
>>> bool(fx.closed_loop_eigenvalues(cfg, fx.design_controller(cfg, "lqr")).real.max() < 0)
True
"""

from __future__ import annotations

import numpy as np

from ..config.configuration import Config, load_config
from .controllers import Controller, load_controller
from ..errors import ControllerError
from ..environment.condition import dynamic_pressure
from ..model.models import model_for

__all__ = ["closed_loop_eigenvalues", "closed_loop_matrix", "linearized_for"]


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


def linearized_for(cfg, backend=None, point="neutral"):
    """The configuration and its linear model, as the closed-loop analyses take them.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path or Mapping
        Configuration(s) (anything :func:`flexaero_sym.load_config` accepts).
    backend : {"c", "numpy"} or None, optional
        Kernel backend (None: the default backend).
    point : {"neutral", "trim"}, optional
        Operating point of the linear model.

    Returns
    -------
    tuple of (Config, LinearModel)

    Examples
    --------
    >>> cfg, lin = linearized_for("paper_2boom")
    >>> lin.A.shape
    (6, 6)
    """
    cfg = cfg if isinstance(cfg, Config) else load_config(cfg)
    model = model_for(cfg, backend)
    return cfg, model.linearize(cfg, point=point)


def closed_loop_eigenvalues(cfg, controller, *, backend=None, point="neutral", qbar=None) -> np.ndarray:
    """Closed-loop eigenvalues of a configuration (or batch) with a fixed design.

    Sorted by real part, then imaginary part (as ``LinearModel.eigenvalues``), shape
    ``batch_shape + (n + n_c,)``.  A scheduled design uses the gains at each point's
    ``q̄``.

    Parameters
    ----------
    cfg : Config, str, pathlib.Path, Mapping or LinearModel
        Configuration(s), or an already linearized model.
    controller : Controller or path
    backend : {"c", "numpy"} or None, optional
    point : {"neutral", "trim"}, optional
    qbar : float or ndarray, optional
        Dynamic pressure(s) of a scheduled design when `cfg` is a ``LinearModel``
        (default: the design's own matrices).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> ctrl = fx.design_controller(cfg, "pd")
    >>> batch = cfg.with_values({"atmosphere.density": np.array([0.0, 6.7e-9, 2e-8])})
    >>> fx.closed_loop_eigenvalues(batch, ctrl).shape
    (3, 6)
    """
    controller = load_controller(controller)
    if hasattr(cfg, "A") and hasattr(cfg, "B"):
        lin = cfg
    else:
        cfg, lin = linearized_for(cfg, backend, point)
        qbar = dynamic_pressure(cfg) if controller.scheduled else None
    controller.check_states(lin.state_names)
    return np.sort(np.linalg.eigvals(closed_loop_matrix(lin.A, lin.B, controller, qbar)), axis=-1)
