"""The "Control" and "3-D model" test vectors of docs/theory/vectors.md.

The numbers below are copied from docs/theory/vectors.md: they come from an independent
implementation of the model (numeric differentiation, its own LQR), not from this code. They
agree with it to about 1e-8 relative; eigenvalue real parts near zero get absolute tolerances
as the page says.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import linear_sum_assignment

import flexaero_sym as fx

# docs/theory/vectors.md, "Control": nominal 2-boom craft, k_2 = 4.5 N m/rad,
# Q = diag(10, 1, 1, 1, 1, 1), R = 0.1.
CONTROL_K = [8.694540e+00, 1.452127e-02, 1.611449e-02, 4.409401e+02, 1.325770e+00, 1.355446e+00]
CONTROL_CLOSED_LOOP = [-1.971901e-02 + 2.272753e-02j, -1.511453e-02 + 3.915766e-01j,
                       -1.510322e-02 + 3.717488e-01j]

# docs/theory/vectors.md, "The 3-D model".
SPATIAL_EIGENVALUES = [-1.517743e-02 + 3.565686e-01j, -1.512484e-02 + 3.718902e-01j,
                       -1.511006e-02 + 3.549724e-01j, -1.509020e-02 + 3.685384e-01j,
                       -1.638931e-06 + 1.094301e-02j, -3.109750e-07 + 9.576729e-03j,
                       -7.042966e-09 + 1.193946e-03j]
SPATIAL_F0 = [-2.05e-17, 1.213138e-06, -4.701643e-06, 1.019486e-02, -1.019839e-02, -3.054553e-03,
              -9.037060e-06]
SPATIAL_STATES = ["roll", "pitch", "yaw", "theta_1", "theta_2", "psi_1", "psi_2"]
# rate rows in SPATIAL_STATES order, columns u_roll, u_pitch, u_yaw; the page's "~0" are 0 here
SPATIAL_B = [
    [1.666667e-04, 0.0, 0.0],
    [0.0, 9.019403e-05, -1.841714e-08],
    [0.0, -1.841714e-08, 1.427697e-04],
    [5.892557e-05, -1.019605e-04, -5.045587e-05],
    [0.0, -1.140596e-04, 5.794335e-08],
    [1.178511e-04, -1.196520e-05, 1.472753e-04],
    [-1.178511e-04, -3.539971e-08, 1.544185e-04],
]
# The page prints 7 significant digits: 5e-7 relative, and entries it calls ~0 (|x| < ~1e-20)
VECTOR_RTOL = 1e-6


def _matched(found, expected):
    """``found`` reordered to pair with ``expected`` (least total distance)."""
    found, expected = np.asarray(found), np.asarray(expected)
    rows, cols = linear_sum_assignment(np.abs(found[:, None] - expected[None, :]))
    return found[rows][np.argsort(cols)]


def _with_conjugates(values):
    values = np.asarray(values)
    return np.concatenate([values, values.conj()])


def test_control_vector_lqr_gain_and_closed_loop():
    cfg = fx.default_config().with_values({"booms[1].stiffness": 4.5})
    ctrl = fx.design_controller(cfg, "lqr", q_diag=[10.0, 1, 1, 1, 1, 1], r=0.1)
    np.testing.assert_allclose(np.ravel(ctrl.K), CONTROL_K, rtol=VECTOR_RTOL)
    closed = fx.closed_loop_eigenvalues(cfg, ctrl)
    expected = _with_conjugates(CONTROL_CLOSED_LOOP)
    got = _matched(np.ravel(closed), expected)
    np.testing.assert_allclose(got.imag, expected.imag, rtol=VECTOR_RTOL)
    np.testing.assert_allclose(got.real, expected.real, rtol=VECTOR_RTOL)


def test_control_vector_closed_loop_by_hand():
    """The same closed loop from the page's K and this code's A, B: eig(A − B K)."""
    cfg = fx.default_config().with_values({"booms[1].stiffness": 4.5})
    lin = fx.model_for(cfg).linearize(cfg)
    closed = scipy.linalg.eigvals(lin.A - lin.B @ np.atleast_2d(CONTROL_K))
    expected = _with_conjugates(CONTROL_CLOSED_LOOP)
    np.testing.assert_allclose(_matched(closed, expected), expected, rtol=2e-6)


@pytest.fixture(scope="module")
def spatial_vector_config():
    data = fx.load_config("paper_2boom").to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"].update(aero_center=[0.0, 0.0, 0.0], inertia_xx=6000.0, inertia_zz=7000.0, cl0=0.0,
                        cl_alpha=0.0, cd_alpha=0.0, cy_beta=0.0)
    for boom, elevation in zip(data["booms"], (30.0, 0.0)):
        boom["hinge"] = [-2.5, 0.0, 0.0]
        boom["elevation"] = elevation
    cfg = fx.load_config(data)
    assert [cfg.value(f"booms[{i}].neutral_angle") for i in range(2)] == [135.0, -135.0]
    return cfg


def test_spatial_vector_eigenvalues_f0_and_b(spatial_vector_config):
    cfg = spatial_vector_config
    model = fx.model_for(cfg)
    lin = model.linearize(cfg)
    assert list(model.state_names[:7]) == SPATIAL_STATES
    n_q = 7
    expected = _with_conjugates(SPATIAL_EIGENVALUES)
    got = _matched(lin.eigenvalues(), expected)
    np.testing.assert_allclose(got.imag, expected.imag, rtol=VECTOR_RTOL)
    # real parts: relative where they are the boom modes' (1e-2), absolute for the slow ones
    np.testing.assert_allclose(got.real, expected.real, rtol=VECTOR_RTOL, atol=1e-12)
    F0 = np.ravel(lin.F0)[n_q:]
    np.testing.assert_allclose(F0[1:], SPATIAL_F0[1:], rtol=VECTOR_RTOL)
    assert abs(F0[0]) < 1e-15
    B = np.asarray(lin.B)[n_q:, :]
    expected_B = np.array(SPATIAL_B)
    zero = expected_B == 0.0
    np.testing.assert_allclose(B[~zero], expected_B[~zero], rtol=VECTOR_RTOL)
    assert np.abs(B[zero]).max() < 1e-15 * np.abs(expected_B).max()
