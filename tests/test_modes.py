"""Tests for flexaero_sym.analysis.modes: mode shares against analytic systems and the spatial model's decoupling."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import flexaero_sym as fx
from flexaero_sym.errors import InvalidInputError
from flexaero_sym.model.linear import LinearModel
from flexaero_sym.analysis.modes import format_mode_table, mode_table


def oscillators(k, d, coupling=0.0):
    """Angles (theta_b, theta_1) of two unit-inertia oscillators, optionally spring-coupled."""
    K = np.array([[-k[0] - coupling, coupling], [coupling, -k[1] - coupling]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [K, -np.diag(d)]])
    names = ("theta_b", "theta_1", "theta_dot_b", "theta_dot_1")
    return LinearModel(A, np.zeros((4, 1)), np.zeros(4), np.zeros(4), names)


def test_decoupled_oscillators_analytic():
    rows = mode_table(oscillators([4.0, 9.0], [0.4, 0.3]))
    assert [row["dominant"] for row in rows] == ["pitch", "theta"]
    for row, k, d in zip(rows, [4.0, 9.0], [0.4, 0.3]):
        # λ = −d/2 ± i sqrt(k − d²/4): f = Im λ / 2π, ζ = d / (2 sqrt k)
        assert row["frequency_hz"] == pytest.approx(np.sqrt(k - d * d / 4) / (2 * np.pi), rel=1e-12)
        assert row["damping_ratio"] == pytest.approx(d / (2 * np.sqrt(k)), rel=1e-12)
        assert max(row["shares"].values()) == pytest.approx(1.0, abs=1e-15)
        assert not row["lateral_bending"]


def test_coupled_shares_match_the_eigenvector_of_k():
    k, c = [4.0, 9.0], 0.7
    rows = mode_table(oscillators(k, [0.0, 0.0], coupling=c))
    # undamped: the angle shape is an eigenvector of the stiffness matrix
    _, vectors = scipy.linalg.eigh(np.array([[k[0] + c, -c], [-c, k[1] + c]]))
    for row, v in zip(rows, vectors.T):
        assert row["shares"]["pitch"] == pytest.approx(v[0] ** 2, rel=1e-10)
        assert row["shares"]["theta"] == pytest.approx(v[1] ** 2, rel=1e-10)


def spatial_paper_2boom():
    data = fx.load_config("paper_2boom").to_dict()
    data["model"] = {"kind": "spatial"}
    data["body"]["aero_center"] = [0.0, 0.0, 0.0]
    for boom in data["booms"]:
        boom["hinge"] = [boom["hinge"][0], 0.0, boom["hinge"][1]]
    return fx.load_config(data)


def test_symmetric_spatial_modes_are_longitudinal_or_lateral():
    cfg = spatial_paper_2boom()
    lin = fx.model_for(cfg).linearize(cfg)
    names = list(lin.state_names)
    longitudinal = [i for i, s in enumerate(names) if s.startswith(("pitch", "theta"))]
    lateral_states = [i for i in range(len(names)) if i not in longitudinal]
    # the decoupling itself is exact: A's cross blocks are 0
    assert not lin.A[np.ix_(longitudinal, lateral_states)].any()
    assert not lin.A[np.ix_(lateral_states, longitudinal)].any()
    rows = mode_table(lin)
    # LAPACK's eigenvectors of the badly scaled, non-normal A mix the two blocks' nearly
    # repeated near-zero eigenvalues (-3e-8 and ~1e-17 1/s) by round-off: up to ~1e-5 in
    # amplitude, 1e-10 in share, still far below COUPLING_THRESHOLD (1e-6)
    for row in rows:
        s = row["shares"]
        assert min(s["pitch"] + s["theta"], s["roll"] + s["yaw"] + s["psi"]) < 1e-9
    lateral = [row for row in rows if row["lateral_bending"]]
    assert lateral and all(row["shares"]["pitch"] < 1e-9 for row in lateral)
    # the longitudinal modes are the planar model's
    planar = fx.load_config("paper_2boom")
    frequencies = sorted(row["frequency_hz"] for row in mode_table(fx.model_for(planar).linearize(planar)))
    longitudinal = sorted(row["frequency_hz"] for row in rows if row["shares"]["pitch"] + row["shares"]["theta"] > 0.5)
    np.testing.assert_allclose(longitudinal, frequencies, rtol=1e-10)


def test_tilted_boom_couples_pitch_into_the_lateral_modes():
    cfg = spatial_paper_2boom().with_values({"booms[0].elevation": 30.0, "booms[1].elevation": 30.0})
    rows = mode_table(fx.model_for(cfg).linearize(cfg))
    assert any(row["shares"]["pitch"] > 1e-6 and row["shares"]["psi"] > 1e-6 for row in rows)


def test_mode_table_checks_and_formats():
    lin = fx.model_for(fx.default_config()).linearize(fx.default_config().with_values({"body.area": np.ones(2)}))
    with pytest.raises(InvalidInputError, match="batched"):
        mode_table(lin)
    with pytest.raises(InvalidInputError, match="threshold"):
        mode_table(lin.select(0), threshold=1.5)
    text = format_mode_table(mode_table(lin.select(0)))
    assert text.count("\n") == 2 + 3 - 1
