"""The plant of a closed-loop analysis taken from a configuration: its linear model, and the
closed-loop eigenvalues of a configuration (or batch) with a fixed design.

The configuration-aware side of :mod:`flexaero_sym.control.closed_loop` (which works on
linear models and arrays only).

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config()
>>> bool(fx.closed_loop_eigenvalues(cfg, fx.design_controller(cfg, "lqr")).real.max() < 0)
True
"""

from __future__ import annotations

import numpy as np

from .closed_loop import linear_closed_loop_eigenvalues
from ..config.configuration import Config, load_config
from .controllers import load_controller
from ..environment.condition import dynamic_pressure
from ..model.models import model_for

__all__ = ["closed_loop_eigenvalues", "linearized_for"]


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
    return linear_closed_loop_eigenvalues(lin, controller, qbar)
