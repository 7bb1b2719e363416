"""Generated models and their backends (docs/CONTRACT.md).

* the compiled C backend agrees with the NumPy backend for every function of the manifest;
* the NumPy module's shape rules (scalar entries -> unbatched, (P,) entries -> (P, ...));
* the parameter layout of the manifest equals the CONTRACT.md table;
* missing models and missing compilers fail with helpful errors;
* the generated NumPy module imports with SymPy and Jinja2 blocked, and documents its
  argument order.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from conftest import BOOM_COUNTS, GENERATED, random_config, subprocess_env

import flexaero_sym as fx
from flexaero_sym.model import kernels as kernels_module
from flexaero_sym.model import models as models_module

P = 7
C_RTOL = 1e-12


def manifest(n_booms):
    return json.loads((GENERATED / f"booms_{n_booms}" / "manifest.json").read_text())


def load_generated_module(n_booms, name="__init__"):
    path = GENERATED / f"booms_{n_booms}" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"_test_models_booms_{n_booms}_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def random_inputs(rng, n_booms, batch=(P,)):
    """Random arguments of every kind, batched along the leading axes (vector last)."""
    n = n_booms + 1
    model = fx.load_model(n_booms)
    p = np.stack([model.parameter_array(random_config(rng, n_booms)) for _ in range(int(np.prod(batch)))])
    return {
        "q": rng.uniform(-np.pi, np.pi, batch + (n,)),
        "qd": rng.uniform(-0.5, 0.5, batch + (n,)),
        "qdd": rng.uniform(-1.0, 1.0, batch + (n,)),
        "u": rng.uniform(-2.0, 2.0, batch),
        "p": p.reshape(batch + p.shape[-1:]),
    }


@pytest.fixture(scope="module")
def c_models(c_cache):
    """Fresh C-backend models compiled into a private cache (not the user's)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("XDG_CACHE_HOME", str(c_cache))
        mp.delenv("CC", raising=False)
        if shutil.which("cc") is None:
            pytest.skip("no C compiler (cc) on this machine")
        return {n: models_module.Model(models_module.find_model_dir(n), "c") for n in BOOM_COUNTS}


# --------------------------------------------------------------------------- C vs NumPy


CONSTANT_FUNCTIONS = {"jacobian_u", "jacobian_u_dp"}


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_c_backend_agrees_with_numpy(n_booms, c_models):
    rng = np.random.default_rng(100 + n_booms)
    numpy_model = fx.load_model(n_booms, backend="numpy")
    c_model = c_models[n_booms]
    assert c_model.backend == "c"
    inputs = random_inputs(rng, n_booms)
    functions = manifest(n_booms)["functions"]
    # The 10 contract kernels, the 2 fused ones (tests/test_fused.py), plus the 6 d/dp
    # kernels where they are emitted (N <= 4).
    assert len(functions) == (18 if manifest(n_booms).get("sensitivities") else 12)
    for function in (f for f in functions if "outputs" not in f):
        args = [inputs[a] for a in function["args"]]
        expected = numpy_model.call(function["name"], *args)
        got = c_model.call(function["name"], *args)
        assert expected.shape == got.shape == (P, *function["shape"]), function["name"]
        assert np.all(np.isfinite(expected)), function["name"]
        # per point, relative to the largest entry of that point's output
        scale = np.max(np.abs(expected.reshape(P, -1)), axis=1)
        if function["name"] in CONSTANT_FUNCTIONS:
            # ∂f/∂u = e_0 whatever the parameters, so its ∂/∂p is exactly zero in both backends
            np.testing.assert_array_equal(got, expected)
            continue
        assert np.all(scale > 0), function["name"]
        err = np.max(np.abs(got - expected).reshape(P, -1), axis=1)
        assert np.all(err <= C_RTOL * scale), (function["name"], err / scale)
        # points differ (the batch is not one point repeated)
        assert not np.allclose(expected[0], expected[1]), function["name"]


def _c_outputs(model, function, inputs, order):
    """Every output array of one C kernel over the points ``order`` of ``inputs``."""
    pick = {kind: value[order] for kind, value in inputs.items()}
    pick["x"] = np.concatenate([pick["q"], pick["qd"]], axis=-1)
    if function["name"] == "linearization":
        return model.linearization(pick["q"], pick["p"])
    if function["name"] == "rhs":
        return (model.rhs(pick["x"], pick["u"], pick["p"]),)
    return (model.call(function["name"], *[pick[a] for a in function["args"]]),)


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_c_kernels_give_each_point_its_own_bits(n_booms, c_models):
    """The C kernels hold two points per vector (derive/backends/c): a point's result does not
    depend on its lane, its partner or the batch's length, to the bit.

    Seven points (odd: the last one fills both lanes) against the same points reversed (each
    in the other lane, beside another partner) and against each point alone.
    """
    rng = np.random.default_rng(160 + n_booms)
    inputs = random_inputs(rng, n_booms)
    model = c_models[n_booms]
    reverse = np.arange(P)[::-1]
    functions = manifest(n_booms)["functions"]
    assert {"linearization", "rhs"} <= {f["name"] for f in functions}
    for function in functions:
        batch = _c_outputs(model, function, inputs, np.arange(P))
        reversed_batch = _c_outputs(model, function, inputs, reverse)
        for i in range(P):
            alone = _c_outputs(model, function, inputs, [i])
            for whole, backwards, single in zip(batch, reversed_batch, alone):
                assert whole[i].tobytes() == backwards[P - 1 - i].tobytes() == single[0].tobytes(), \
                    (function["name"], i)
        if function["name"] not in CONSTANT_FUNCTIONS:
            assert not np.array_equal(batch[0][0], batch[0][1]), function["name"]


def test_c_backend_broadcasts_like_numpy(c_models):
    """The runtime broadcasts C inputs: one q against P parameter vectors."""
    rng = np.random.default_rng(150)
    inputs = random_inputs(rng, 2)
    q = inputs["q"][0]
    expected = fx.load_model(2).mass_matrix(q, inputs["p"])
    got = c_models[2].mass_matrix(q, inputs["p"])
    assert got.shape == (P, 3, 3)
    np.testing.assert_allclose(got, expected, rtol=0, atol=C_RTOL * np.max(np.abs(expected)))


# --------------------------------------------------------------------------- NumPy shapes


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_numpy_module_shapes_and_batching(n_booms):
    rng = np.random.default_rng(200 + n_booms)
    functions = [f for f in manifest(n_booms)["functions"] if "outputs" not in f]  # fused: test_fused.py
    inputs = random_inputs(rng, n_booms)
    for function in functions:
        name, kinds, shape = function["name"], function["args"], tuple(function["shape"])
        fn = getattr(load_generated_module(n_booms, function["python_module"]), name)

        def entries(point):
            """Arguments of one point as sequences of Python floats (u a float)."""
            out = []
            for kind in kinds:
                value = inputs[kind][point]
                out.append(float(value) if kind == "u" else [float(v) for v in value])
            return out

        scalar_results = []
        for point in range(P):
            result = np.asarray(fn(*entries(point)))
            assert result.shape == shape, (name, result.shape)
            scalar_results.append(result)
        scalar_results = np.array(scalar_results)

        # sequences of (P,) entries: the vector axis first (an (n, P) array is valid too)
        batched_args = [inputs[k] if k == "u" else inputs[k].T for k in kinds]
        batched = fn(*batched_args)
        assert batched.shape == (P,) + shape, (name, batched.shape)
        as_lists = fn(*[a if k == "u" else list(a) for k, a in zip(kinds, batched_args)])
        np.testing.assert_array_equal(as_lists, batched)
        scale = np.max(np.abs(scalar_results))
        np.testing.assert_allclose(batched, scalar_results, rtol=0, atol=1e-13 * scale, err_msg=name)

        # only the parameters batched, angles scalar: still (P, ...)
        mixed_args = [entries(0)[i] if k != "p" else inputs["p"].T for i, k in enumerate(kinds)]
        mixed = fn(*mixed_args)
        assert mixed.shape == (P,) + shape, (name, mixed.shape)


def test_model_call_shapes():
    rng = np.random.default_rng(300)
    model = fx.load_model(3)
    inputs = random_inputs(rng, 3)
    assert model.mass_matrix(inputs["q"][0], inputs["p"][0]).shape == (4, 4)
    assert model.mass_matrix(inputs["q"], inputs["p"]).shape == (P, 4, 4)
    assert model.forcing(inputs["q"], inputs["qd"], inputs["u"], inputs["p"]).shape == (P, 4)
    assert model.boom_coefficients(inputs["q"], inputs["qd"], inputs["p"]).shape == (P, 3, 2)
    assert model.body_positions(inputs["q"], inputs["p"]).shape == (P, 4, 2)
    with pytest.raises(TypeError):
        model.call("mass_matrix", inputs["q"])


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_manifest_parameters_follow_contract(n_booms):
    """The parameter layout of docs/CONTRACT.md, written out independently."""
    glob = [("rho", "atmosphere.density"), ("V_o", "atmosphere.speed"), ("c", "atmosphere.thermal_speed"),
            ("m_b", "body.mass"), ("J_b", "body.inertia"), ("S_b", "body.area"), ("C_Dob", "body.cd0"),
            ("C_Lob", "body.cl0"), ("C_Dab", "body.cd_alpha"), ("C_Lab", "body.cl_alpha"),
            ("x_acb", "body.aero_center[0]"), ("z_acb", "body.aero_center[1]"),
            ("I_xxb", "body.inertia_xx"), ("I_zzb", "body.inertia_zz"),
            ("gamma", "flight.flight_path_angle"), ("omega_o", "flight.orbit_rate"),
            ("omega_o_dot", "flight.orbit_acceleration"), ("mu_r3", "flight.gravity_gradient")]
    per_boom = [("m_{k}", "mass"), ("J_{k}", "inertia"), ("L_{k}", "length"), ("S_{k}", "area"),
                ("k_{k}", "stiffness"), ("b_{k}", "damping"), ("x_b{k}", "hinge[0]"), ("z_b{k}", "hinge[1]"),
                ("epsilon_{k}", "rebound"), ("xi_{k}", "specular_fraction"), ("theta_o{k}", "neutral_angle")]
    expected = list(glob)
    for i in range(n_booms):
        expected += [(s.format(k=i + 1), f"booms[{i}].{key}") for s, key in per_boom]
    rows = manifest(n_booms)["parameters"]
    assert [(r["symbol"], r["path"]) for r in rows] == expected
    for r in rows:
        angle = r["path"].endswith("neutral_angle")
        assert (r["unit"], r["config_unit"]) == (("rad", "deg") if angle else (r["unit"], r["unit"]))
    module = load_generated_module(n_booms)
    assert module.PARAMETERS == tuple(s for s, _ in expected)
    assert (module.N_BOOMS, module.N_Q, module.N_PARAMS) == (n_booms, n_booms + 1, 18 + 11 * n_booms)
    assert len(module.STATE_NAMES) == 2 * n_booms + 2
    # packing: config values land where the contract says, angles in radians
    cfg = random_config(np.random.default_rng(400 + n_booms), n_booms)
    p = fx.load_model(n_booms).parameter_array(cfg)
    assert p[0] == cfg.atmosphere["density"] and p[11] == cfg.body["aero_center"][1]
    assert p[12] == p[13] == cfg.body["inertia"] / 2 and np.all(p[14:18] == 0.0)  # no orbit: docs/theory/model.md
    for i, boom in enumerate(cfg.booms):
        base = 18 + 11 * i
        assert p[base + 4] == boom["stiffness"] and p[base + 6] == boom["hinge"][0]
        assert p[base + 10] == pytest.approx(np.radians(boom["neutral_angle"]), rel=1e-15)


# --------------------------------------------------------------------------- errors


def test_missing_boom_count(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("FLEXAERO_MODELS", raising=False)
    with pytest.raises(fx.ModelNotFoundError) as info:
        fx.load_model(97)
    message = str(info.value)
    assert "97" in message and "flexaero generate --booms 97" in message


def test_model_not_shipped_is_generated_on_first_use(monkeypatch, tmp_path, capfd):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("FLEXAERO_MODELS", raising=False)
    monkeypatch.delenv("FLEXAERO_NO_GENERATE")
    model = fx.load_model(5, backend="numpy")
    notice = capfd.readouterr().err.strip().splitlines()
    assert len(notice) == 1 and "5 boom(s)" in notice[0] and "FLEXAERO_NO_GENERATE=1" in notice[0]
    assert re.search(r"done in \d+\.\d s$", notice[0])
    assert model.directory == tmp_path / "flexaero-sym" / "models" / "booms_5"
    # The new model is a real one: its mass matrix is symmetric positive definite at rest.
    cfg = fx.default_config().to_dict()
    cfg["booms"] = [dict(cfg["booms"][0], neutral_angle=a) for a in (135.0, -135.0, 45.0, -45.0, 100.0)]
    mass = model.mass_matrix(np.zeros(6), model.parameter_array(fx.load_config(cfg)))
    np.testing.assert_allclose(mass, mass.T, rtol=1e-14)
    assert np.linalg.eigvalsh(mass).min() > 0
    # second use: found in the cache, no notice
    models_module.LOADED_MODELS.clear()
    assert fx.load_model(5, backend="numpy").directory == model.directory
    assert capfd.readouterr().err == ""


def test_no_c_compiler(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("CC", "/nonexistent/cc")
    monkeypatch.setattr(models_module, "LOADED_MODELS", {})
    with pytest.raises(fx.BackendUnavailableError, match="NumPy backend"):
        fx.load_model(2, backend="c")
    assert not any(tmp_path.rglob("*.so"))
    # the NumPy backend still works
    assert fx.load_model(2, backend="numpy").backend == "numpy"


def test_failing_c_compiler(monkeypatch, tmp_path):
    false = shutil.which("false")
    if false is None:
        pytest.skip("no `false` program")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("CC", false)
    monkeypatch.setattr(models_module, "LOADED_MODELS", {})
    with pytest.raises(fx.BackendUnavailableError, match="failed"):
        fx.load_model(1, backend="c")
    assert not any(tmp_path.rglob("*.so"))


def test_unknown_backend():
    with pytest.raises(fx.InvalidInputError, match="backend"):
        fx.load_model(2, backend="fortran")


def test_default_backend_without_a_compiler(monkeypatch):
    """One default, stated once: NumPy when no compiler is found, with the reason shown."""
    monkeypatch.setenv("CC", "/nonexistent/cc")
    kernels_module.default_backend.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="no C compiler.*NumPy backend"):
            assert kernels_module.default_backend() == "numpy"
        assert fx.simulate(fx.default_config(), 1.0).backend == "numpy"
        assert fx.model_for(fx.default_config()).backend == "numpy"
    finally:
        kernels_module.default_backend.cache_clear()


# --------------------------------------------------------------------------- generated module


def test_generated_module_imports_without_sympy():
    script = f"""
import sys
sys.modules['sympy'] = None
sys.modules['jinja2'] = None
import importlib.util, types
spec = importlib.util.spec_from_file_location('booms_3', {str(GENERATED / 'booms_3' / '__init__.py')!r})
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
imported = sorted(v.__name__ for v in vars(module).values() if isinstance(v, types.ModuleType))
M = module.mass_matrix([0.1, -0.2, 0.3, 0.05], [0.5] * module.N_PARAMS)
print(imported, M.shape)
"""
    env = subprocess_env()  # the generated module needs nothing but NumPy
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "['numpy'] (4, 4)"


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_generated_docstrings_list_argument_order(n_booms):
    module = load_generated_module(n_booms)
    assert ", ".join(module.PARAMETERS) in " ".join(module.__doc__.split())
    for function in manifest(n_booms)["functions"]:
        doc = getattr(load_generated_module(n_booms, function["python_module"]), function["name"]).__doc__
        assert "Arguments (in order):" in doc
        section = doc.split("Arguments (in order):", 1)[1]
        listed = re.findall(r"^\s+(\w+):", section, flags=re.MULTILINE)
        assert listed == function["args"], (function["name"], listed)
    mass_doc = module.mass_matrix.__doc__
    assert mass_doc.index("q:") < mass_doc.index("p:")


def test_compiled_library_is_rebuilt_when_a_header_or_the_compiler_changes(monkeypatch, tmp_path):
    """The compile cache's key covers the included header and the compiler's --version, not
    only the source and the flags: a stale library is never loaded."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler (cc) on this machine")
    unit = tmp_path / "unit"
    unit.mkdir()
    for name in ("flexaero_b1.c", "flexaero_b1.h"):
        shutil.copy(GENERATED / "booms_1" / name, unit / name)
    version = tmp_path / "version.txt"
    version.write_text("cc 1\n")
    wrapper = tmp_path / "cc-wrapper"
    wrapper.write_text(f'#!/bin/sh\nif [ "$1" = --version ]; then cat "{version}"; else exec cc "$@"; fi\n')
    wrapper.chmod(0o755)
    monkeypatch.setenv("CC", str(wrapper))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    source = unit / "flexaero_b1.c"
    # at -O0: the key's logic does not depend on the flags, and -O3 compiles 3 x longer
    flags = kernels_module.COLD_C_FLAGS
    first = kernels_module.compile_c(source, flags)
    assert kernels_module.compile_c(source, flags) == first  # cached
    with open(unit / "flexaero_b1.h", "a") as header:
        header.write("// a changed header\n")
    second = kernels_module.compile_c(source, flags)
    version.write_text("cc 2\n")
    third = kernels_module.compile_c(source, flags)
    assert len({first, second, third}) == 3 and all(path.is_file() for path in (first, second, third))


def test_a_library_asked_for_at_once_compiles_once(tmp_path, monkeypatch):
    """Callers that need one library at the same time (a pool's workers starting together) get
    it compiled once: the compiler, made slow here, runs once; every caller gets the library."""
    if shutil.which("cc") is None:
        pytest.skip("no C compiler (cc) on this machine")
    if kernels_module.fcntl is None:
        pytest.skip("no fcntl (not POSIX): compile_c takes no lock")
    log = tmp_path / "compiles.txt"
    wrapper = tmp_path / "cc-wrapper"
    wrapper.write_text(f'#!/bin/sh\nif [ "$1" = --version ]; then exec cc "$@"; fi\n'
                       f'echo compile >> "{log}"\nsleep 1\nexec cc "$@"\n')
    wrapper.chmod(0o755)
    monkeypatch.setenv("CC", str(wrapper))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    source = GENERATED / "booms_1" / "flexaero_b1.c"
    with ThreadPoolExecutor(3) as pool:  # each thread opens the lock file itself: they exclude each other
        paths = list(pool.map(lambda _: kernels_module.compile_c(source, kernels_module.COLD_C_FLAGS), range(3)))
    assert len(set(paths)) == 1 and paths[0].is_file()
    assert log.read_text().splitlines() == ["compile"]


def test_a_file_system_without_locks_still_compiles(tmp_path, monkeypatch):
    if shutil.which("cc") is None:
        pytest.skip("no C compiler (cc) on this machine")

    class NoLocks:
        LOCK_EX = 2

        @staticmethod
        def flock(fd, operation):
            raise OSError(37, "No locks available")

    monkeypatch.setattr(kernels_module, "fcntl", NoLocks)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    assert kernels_module.compile_c(GENERATED / "booms_1" / "flexaero_b1.c", kernels_module.COLD_C_FLAGS).is_file()


def test_c_backend_rejects_wrong_vector_length(c_cache):
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    script = """
import numpy as np, flexaero_sym as fx
model = fx.load_model(4, backend="c")
p = model.parameter_array(fx.load_config("paper_4boom"))
for q, pp in ((np.zeros(2), p), (np.zeros(5), p[:3])):
    try:
        model.mass_matrix(q, pp)
    except (ValueError, TypeError):
        continue
    raise SystemExit("no error for q of %d entries, p of %d entries" % (q.size, pp.size))
"""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            env=subprocess_env(XDG_CACHE_HOME=str(c_cache)))
    assert result.returncode == 0, result.stdout + result.stderr
