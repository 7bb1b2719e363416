"""Bulk simulation (ensemble.py): every member agrees with its own single run; shapes; errors."""

from __future__ import annotations

import numpy as np
import pytest

import flexaero_sym as fx
from flexaero_sym.errors import InvalidInputError

T_END = 60.0


def _members(rng, count):
    x0 = np.zeros((count, 6))
    x0[:, 1:3] = rng.uniform(-0.3, 0.3, (count, 2))
    x0[:, 3:] = rng.uniform(-0.05, 0.05, (count, 3))
    return x0


def test_members_agree_with_single_runs():
    rng = np.random.default_rng(800)
    x0 = _members(rng, 4)
    areas = rng.uniform(0.5, 3.0, 4)
    cfg = fx.default_config().with_values({"body.area": areas})
    t_eval = np.linspace(0.0, T_END, 61)
    batch = fx.simulate(cfg, T_END, x0=x0, t_eval=t_eval)
    assert isinstance(batch, fx.BatchSimulationResult)
    assert batch.theta.shape == batch.theta_dot.shape == (4, 61, 3)
    assert batch.n_steps.shape == batch.nfev.shape == (4,)
    for i in (0, 3):
        single = fx.simulate(fx.default_config().with_values({"body.area": float(areas[i])}), T_END,
                             x0=x0[i], t_eval=t_eval, linear_point=None)
        assert np.max(np.abs(single.theta - batch.theta[i])) < 1e-6


def test_shared_configuration_and_constant_torque():
    x0 = np.zeros((2, 6))
    res = fx.simulate(fx.default_config(), 5.0, x0=x0, torque=[0.0, 0.1], t_eval=[0.0, 2.5, 5.0])
    assert res.x.shape == (2, 3, 6)
    np.testing.assert_array_equal(res.theta[:, 0], 0.0)
    assert abs(res.theta[1, -1, 0]) > abs(res.theta[0, -1, 0])  # the torque turns the hub


@pytest.mark.parametrize("kwargs, match", [
    ({"x0": np.zeros((3, 5))}, r"x0 must have shape \(6,\) or \(P, 6\) \(theta_b, "),
    ({"x0": np.zeros((2, 3, 6)), "cfg_members": 2}, r"x0 must have shape \(6,\) or \(P, 6\)"),
    ({"x0": np.zeros((3, 6)), "cfg_members": 2}, "x0 has 3 members"),
    ({"x0": np.zeros((2, 6)), "torque": lambda t, x: 0.0}, "torque"),
    ({"x0": np.zeros((2, 6)), "torque": [1.0, 2.0, 3.0]}, "torque"),
    ({"x0": np.where(np.arange(12).reshape(2, 6) == 8, np.nan, 0.0)}, r"x0\[1, 2\] \(theta_2\) must be finite, got nan"),
    ({"x0": np.zeros((0, 6))}, "x0: a batched simulation needs at least one member"),
])
def test_bad_batches_name_the_argument(kwargs, match):
    cfg = fx.default_config()
    members = kwargs.pop("cfg_members", None)
    if members:
        cfg = cfg.with_values({"body.area": np.linspace(1.0, 2.0, members)})
    with pytest.raises(InvalidInputError, match=match):
        fx.simulate(cfg, 1.0, **kwargs)


def test_two_dimensional_configuration_batch_is_refused():
    cfg = fx.default_config().with_values({"body.area": np.ones((2, 2))})
    with pytest.raises(InvalidInputError, match="cfg"):
        fx.simulate(cfg, 1.0)
