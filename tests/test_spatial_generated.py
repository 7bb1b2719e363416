"""The committed spatial models (``generated/spatial_booms_N/``) against independent routes.

- the manifest is the contract of docs/CONTRACT.md "Spatial models" (layout, names, paths);
- the emitted NumPy ``mass_matrix`` and ``forcing`` equal the independent
  ``sympy.physics.mechanics`` formulation (``tests/spatial_reference.py``) at random states;
- the fused ``linearization`` and ``rhs`` equal what the separate kernels give after a
  numerical solve with M (``numpy.linalg.solve``);
- the C library gives the NumPy module's values for every function.

Build-time output is tested from the repository (as tests/test_generated.py does).
"""

from __future__ import annotations

import ctypes
import importlib.util
import json
import shutil
import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
for folder in (HERE, HERE.parent):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from test_spatial import random_cases, reference, rel_err, spatial_kernels, vector  # noqa: E402

from flexaero_sym.model.kernels import COLD_C_FLAGS, compile_c

REPO_GENERATED = HERE.parent / "generated"
RTOL = 1e-10
HAVE_CC = shutil.which("cc") is not None
QUATERNION_FORM = ("rhs_quaternion", "energy", "angular_momentum")  # their x is [𝐪, θ, ψ, ω_b, θ̇, ψ̇]


def folder(n_booms):
    return REPO_GENERATED / f"spatial_booms_{n_booms}"


def manifest(n_booms):
    return json.loads((folder(n_booms) / "manifest.json").read_text())


@cache
def numpy_module(n_booms):
    path = folder(n_booms) / "__init__.py"
    spec = importlib.util.spec_from_file_location(f"_spatial_generated_{n_booms}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("n_booms", [1, 2, 4, 6])
def test_manifest_layout(n_booms):
    m = manifest(n_booms)
    n = 3 + 2 * n_booms
    assert (m["kind"], m["n_booms"], m["n_q"], m["n_states"]) == ("spatial", n_booms, n, 2 * n)
    assert m["input_names"] == ["u_roll", "u_pitch", "u_yaw"] and "input_name" not in m
    booms = range(1, n_booms + 1)
    coordinates = (["roll", "pitch", "yaw"] + [f"theta_{k}" for k in booms] + [f"psi_{k}" for k in booms])
    rates = (["roll_dot", "pitch_dot", "yaw_dot"] + [f"theta_dot_{k}" for k in booms]
             + [f"psi_dot_{k}" for k in booms])
    assert m["state_names"] == coordinates + rates
    assert m["c_prefix"] == f"flexaero_s{n_booms}" and m["c_source"] == f"flexaero_s{n_booms}.c"
    assert m["sensitivities"] is False and m["sensitivity_parameters"] == []
    paths = {row["path"]: row for row in m["parameters"]}
    for i in range(n_booms):
        for axis in range(3):
            assert f"booms[{i}].hinge[{axis}]" in paths
        for key in ("elevation", "neutral_angle", "plate_roll"):
            assert (paths[f"booms[{i}].{key}"]["unit"], paths[f"booms[{i}].{key}"]["config_unit"]) == ("rad", "deg")
    assert {f"body.aero_center[{axis}]" for axis in range(3)} <= set(paths)
    functions = {f["name"]: f for f in m["functions"]}
    assert functions["jacobian_u"]["shape"] == [n, 3]
    assert functions["boom_force"]["shape"] == [n_booms, 3]
    assert functions["hub_force"]["shape"] == [3]
    assert functions["body_positions"]["shape"] == [n_booms + 1, 3]
    assert [o["shape"] for o in functions["linearization"]["outputs"]] == [
        [2 * n, 2 * n], [2 * n, 3], [2 * n], [n_booms]]
    assert all(f["c_symbol"] == f"{m['c_prefix']}_{name}" for name, f in functions.items())
    assert functions["rhs_quaternion"]["args"] == ["x", "u", "p"]
    assert functions["rhs_quaternion"]["outputs"] == [{"name": "xdot", "shape": [2 * n + 1]}]
    assert (functions["energy"]["shape"], functions["angular_momentum"]["shape"]) == ([], [3])
    module = numpy_module(n_booms) if n_booms <= 2 else None
    if module is not None:
        assert module.N_Q == n and list(module.STATE_NAMES) == m["state_names"]
        assert list(module.PARAMETERS) == [row["symbol"] for row in m["parameters"]]


@pytest.mark.parametrize("n_booms", [1, 2])
def test_emitted_equations_match_the_mechanics_reference(n_booms):
    """Generated M and f against sympy.physics.mechanics (to 1e-10 relative, as the derivation's test)."""
    module, ref = numpy_module(n_booms), reference(n_booms)
    model = spatial_kernels(n_booms).model
    for angles, rates, wheel, values in random_cases(n_booms, 900 + n_booms, 4):
        p = vector(model, values)
        M_ref, f_ref = ref.reduced(angles, rates, wheel, ref.parameters(values), X=(1.0, 2.0, -1.0),
                                   X_dot=(-3.0, 0.5, 2.0))
        assert rel_err(module.mass_matrix(angles, p), M_ref) < RTOL
        assert rel_err(module.forcing(angles, rates, wheel, p), f_ref) < RTOL


def separate_linearization(module, q, p):
    """A, B, F0 about (q, 0, 0) from the separate kernels and a numerical solve with M."""
    n = len(q)
    M = module.mass_matrix(q, p)
    qdd = np.linalg.solve(M, module.forcing(q, np.zeros(n), np.zeros(3), p))
    K = np.linalg.solve(M, module.jacobian_q(q, np.zeros(n), qdd, np.zeros(3), p))
    D = np.linalg.solve(M, module.jacobian_qd(q, np.zeros(n), p))
    Bu = np.linalg.solve(M, module.jacobian_u(q, p))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [K, D]])
    return A, np.vstack([np.zeros((n, 3)), Bu]), np.r_[np.zeros(n), qdd]


@pytest.mark.parametrize("n_booms", [1, 2])
def test_fused_kernels_match_separate_ones(n_booms):
    module = numpy_module(n_booms)
    model = spatial_kernels(n_booms).model
    for angles, rates, wheel, values in random_cases(n_booms, 950 + n_booms, 3):
        p = vector(model, values)
        fused = module.linearization(angles, p)
        for got, want in zip(fused, separate_linearization(module, angles, p)):
            assert got.shape == want.shape
            assert rel_err(got, want) < 1e-12
        # the fourth output, sin α of each boom, against sin of the flow-angle kernel's atan2
        flow_angle = module.boom_flow_angle(angles, np.zeros_like(angles), p)
        np.testing.assert_allclose(fused[3], np.sin(flow_angle), rtol=0, atol=4e-16)
        M = module.mass_matrix(angles, p)
        want = np.r_[rates, np.linalg.solve(M, module.forcing(angles, rates, wheel, p))]
        assert rel_err(module.rhs(np.r_[angles, rates], wheel, p), want) < 1e-12


def call_c(library, function, arguments):
    """Call one manifest function of the C library at a single point; its output arrays."""
    c_function = getattr(library, function["c_symbol"])
    c_function.restype = None
    inputs = [np.ascontiguousarray(a, dtype=np.float64) for a in arguments]
    shapes = [o["shape"] for o in function["outputs"]] if "outputs" in function else [function["shape"]]
    outputs = [np.zeros(shape) for shape in shapes]
    pointers = []
    for out in outputs:
        pointers.append(ctypes.c_void_p(out.ctypes.data))
        if "outputs" in function:
            pointers.append(ctypes.c_long(out.size))
    c_function(ctypes.c_long(1), *[ctypes.c_void_p(a.ctypes.data) for a in inputs], *pointers)
    return outputs


@pytest.mark.skipif(not HAVE_CC, reason="no C compiler")
def test_c_library_matches_numpy_module():
    """Every function of spatial_booms_1's C library (compiled at -O0: the values, not the
    speed, are under test) equals the NumPy module's to round-off."""
    m = manifest(1)
    module = numpy_module(1)
    library = ctypes.CDLL(str(compile_c(folder(1) / m["c_source"], COLD_C_FLAGS)))
    model = spatial_kernels(1).model
    rng = np.random.default_rng(5)
    for angles, rates, wheel, values in random_cases(1, 990, 2):
        p = vector(model, values)
        qdd = rng.uniform(-1.0, 1.0, len(angles))
        quaternion = rng.normal(size=4)
        values_of = {"q": angles, "qd": rates, "qdd": qdd, "u": wheel, "p": p, "x": np.r_[angles, rates]}
        # the quaternion form's state: [quaternion, boom angles, body rates and boom rates]
        body_x = np.r_[quaternion / np.linalg.norm(quaternion), angles[3:], rates]
        for function in m["functions"]:
            arguments = [body_x if a == "x" and function["name"] in QUATERNION_FORM else values_of[a]
                         for a in function["args"]]
            want = getattr(module, function["name"])(*arguments)
            want = want if isinstance(want, tuple) else (want,)
            for got, expected in zip(call_c(library, function, arguments), want):
                assert got.shape == expected.shape, function["name"]
                np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected)),
                                           err_msg=function["name"])
