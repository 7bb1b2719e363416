"""``p(t)`` along a pass: a model's parameter array with the flight condition at time t, for
the right-hand sides of the simulations (open and closed loop).

The condition itself comes from :func:`flexaero_sym.environment.condition.flight_condition`
(the one pass-condition function); this module only places it in the model's parameter
columns (the manifest's order).
"""

from __future__ import annotations

import numpy as np

from ..environment.condition import flight_condition

__all__ = ["PassParameters"]


class PassParameters:
    """``p(t)`` along a pass: the craft's parameters with the flight condition at time t.

    Parameters
    ----------
    model : flexaero_sym.model.models.Model
        The configuration's model (its ``parameter_names`` say where each value goes).
    cfg : flexaero_sym.config.configuration.Config
        One configuration with an ``[orbit]`` section.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom_pass")
    >>> model = fx.model_for(cfg)
    >>> p = PassParameters(model, cfg)
    >>> bool(np.allclose(p(150.0), model.parameter_array(cfg.at_time(150.0)), rtol=1e-12))
    True
    """

    #: The parameters the flight condition sets, in :class:`FlightCondition` order.
    COLUMNS = ("rho", "V_o", "c", "gamma", "omega_o", "omega_o_dot", "mu_r3")

    def __init__(self, model, cfg):
        self.base = model.parameter_array(cfg.at_time(cfg.orbit["window"][0]))
        self.columns = [model.parameter_names.index(name) for name in self.COLUMNS]
        self.orbit = cfg.orbit
        self.atmosphere = cfg.atmosphere
        self.perturbation = cfg.perturbation

    def __call__(self, t):
        c = flight_condition(self.orbit, self.atmosphere, t, self.perturbation)
        values = (c.density, c.speed, c.thermal_speed, c.flight_path_angle, c.orbit_rate,
                  c.orbit_acceleration, c.gravity_gradient)
        if np.ndim(t) == 0:  # one right-hand side: plain floats, no stacking
            p = self.base.copy()
            p[self.columns] = values
            return p
        p = np.array(np.broadcast_to(self.base, np.shape(t) + self.base.shape))
        p[..., self.columns] = np.stack(values, axis=-1)
        return p
