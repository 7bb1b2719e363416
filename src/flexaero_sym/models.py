"""Find a generated model, pick its backend (NumPy or compiled C) and call its kernels.

A generated model is a folder ``booms_N`` holding ``manifest.json``, a NumPy module
(``__init__.py``) and a C source. Folders are searched in this order:

1. every folder in the environment variable ``FLEXAERO_MODELS`` (``os.pathsep``-separated);
2. ``generated/`` of this source tree (the committed, verified models);
3. the user cache ``$XDG_CACHE_HOME/flexaero-sym/models`` (default ``~/.cache/...``), where
   ``flexaero generate --booms N`` writes when no ``--out`` is given.

The C backend compiles the source on first use with the system compiler (``$CC``, else
``cc``) into ``$XDG_CACHE_HOME/flexaero-sym/c/<hash of source and flags>/`` and loads it
with ctypes; later calls reuse the library.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import json
import os
import shutil
import subprocess
import tempfile
from functools import cached_property
from pathlib import Path

import numpy as np

from .errors import BackendUnavailableError, ModelNotFoundError

BACKENDS = ("numpy", "c")
C_FLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off")
# Argument kinds of the generated functions and whether each is a vector (last axis).
_VECTOR_ARGS = {"q": True, "qd": True, "qdd": True, "u": False, "p": True}


def cache_dir() -> Path:
    """Root of flexaero-sym's user cache (``$XDG_CACHE_HOME/flexaero-sym``)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "flexaero-sym"


def source_generated_dir() -> Path:
    """``generated/`` of the source tree this package was installed from."""
    return Path(__file__).resolve().parents[2] / "generated"


def search_path() -> list[Path]:
    """Folders searched for ``booms_N`` models, in order."""
    extra = [Path(p) for p in os.environ.get("FLEXAERO_MODELS", "").split(os.pathsep) if p]
    return extra + [source_generated_dir(), cache_dir() / "models"]


def available_boom_counts() -> list[int]:
    """Boom counts that have a generated model somewhere on the search path."""
    found = set()
    for folder in search_path():
        for manifest in folder.glob("booms_*/manifest.json"):
            try:
                found.add(int(manifest.parent.name.split("_")[1]))
            except ValueError:
                continue
    return sorted(found)


def folder_name(n_booms: int, gas_surface: str = "paper") -> str:
    """``booms_N`` (the paper's gas-surface model) or ``booms_N_<model>``."""
    return f"booms_{int(n_booms)}" + ("" if gas_surface == "paper" else f"_{gas_surface}")


def find_model_dir(n_booms: int, gas_surface: str = "paper") -> Path:
    """The folder of the generated model for ``n_booms`` booms and a gas-surface model.

    Raises
    ------
    ModelNotFoundError
        With the folders searched, the boom counts that do exist and how to generate one.
    """
    if isinstance(n_booms, bool) or not isinstance(n_booms, (int, np.integer)) or n_booms < 1:
        raise ValueError(f"n_booms must be an integer >= 1, got {n_booms!r}")
    name = folder_name(n_booms, gas_surface)
    for folder in search_path():
        candidate = folder / name
        if (candidate / "manifest.json").is_file():
            return candidate
    searched = ", ".join(str(p) for p in search_path())
    have = ", ".join(map(str, available_boom_counts())) or "none"
    option = "" if gas_surface == "paper" else f" --gas-surface {gas_surface}"
    what = f"{n_booms} boom(s)" + ("" if gas_surface == "paper" else f" with gas-surface model {gas_surface!r}")
    raise ModelNotFoundError(
        f"no generated model for {what} (searched: {searched}; boom counts available: {have}). "
        f"Generate it with `flexaero generate --booms {n_booms}{option}` (writes to the user cache)"
        + (f" or `make generate BOOMS={n_booms}` (writes generated/)." if not option else ".")
    )


class _NumpyKernels:
    """Calls the generated NumPy module; arrays carry the vector on the last axis."""

    def __init__(self, directory: Path, n_booms: int):
        spec = importlib.util.spec_from_file_location(
            f"flexaero_generated_booms_{n_booms}_{abs(hash(str(directory)))}", directory / "__init__.py")
        self.module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(self.module)

    def __call__(self, function: dict, args: list[np.ndarray]) -> np.ndarray:
        fn = getattr(self.module, function["name"])
        # The NumPy kernels take sequences of entries: move the vector axis to the front.
        return fn(*[np.moveaxis(a, -1, 0) if _VECTOR_ARGS[kind] else a
                    for kind, a in zip(function["args"], args)])


class _CKernels:
    """Calls the compiled C kernels over contiguous (P, ...) arrays."""

    def __init__(self, directory: Path, manifest: dict):
        self.directory = directory
        self.default_source = manifest["c_source"]
        self.libraries: dict[str, ctypes.CDLL] = {}
        self.functions = {}
        self._library(self.default_source)  # compile the main unit now: errors surface at load time

    def _library(self, source: str) -> ctypes.CDLL:
        """Compile (once, cached) and load one C translation unit of the model."""
        if source not in self.libraries:
            self.libraries[source] = ctypes.CDLL(str(compile_c(self.directory / source)))
        return self.libraries[source]

    def _function(self, function: dict):
        name = function["name"]
        if name not in self.functions:
            library = self._library(function.get("c_source", self.default_source))
            c_function = getattr(library, function["c_symbol"])
            c_function.restype = None
            c_function.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * (len(function["args"]) + 1)
            self.functions[name] = c_function
        return self.functions[name]

    def __call__(self, function: dict, args: list[np.ndarray]) -> np.ndarray:
        batch = np.broadcast_shapes(*[a.shape[:-1] if _VECTOR_ARGS[k] else a.shape
                                      for k, a in zip(function["args"], args)])
        points = int(np.prod(batch, dtype=np.int64))
        flat = []
        for kind, a in zip(function["args"], args):
            shape = batch + a.shape[-1:] if _VECTOR_ARGS[kind] else batch
            flat.append(np.ascontiguousarray(np.broadcast_to(a, shape), dtype=np.float64))
        out = np.empty(batch + tuple(function["shape"]))
        self._function(function)(points, *[a.ctypes.data for a in flat], out.ctypes.data)
        return out


def compile_c(source: Path) -> Path:
    """Compile ``source`` into a shared library in the cache (once) and return its path.

    Raises
    ------
    BackendUnavailableError
        When no C compiler is found or compilation fails.
    """
    compiler = os.environ.get("CC", "cc")
    if shutil.which(compiler) is None:
        raise BackendUnavailableError(
            f"the C backend needs a C compiler, and {compiler!r} was not found (set CC to one); "
            "the NumPy backend works without it: load_model(n, backend='numpy')")
    key = hashlib.sha256(source.read_bytes() + " ".join((compiler,) + C_FLAGS).encode()).hexdigest()[:20]
    target = cache_dir() / "c" / key / f"lib{source.stem}.so"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        result = subprocess.run([compiler, *C_FLAGS, "-I", str(source.parent), "-o", tmp, str(source), "-lm"],
                                capture_output=True, text=True)
        if result.returncode != 0:
            raise BackendUnavailableError(f"compiling {source} with {compiler} failed:\n{result.stderr}")
        os.replace(tmp, target)  # atomic: a concurrent process sees the old or the new file
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


class Model:
    """A generated N-boom model with one backend.

    Obtain one with :func:`load_model`. Kernel methods take arrays whose last axis is the
    vector (``q``: (..., N + 1), ``p``: (..., n_params)) and return the broadcast batch shape
    followed by the function's output shape.
    """

    def __init__(self, directory: Path, backend: str):
        self.directory = Path(directory)
        self.manifest = json.loads((self.directory / "manifest.json").read_text())
        self.backend = backend
        self.n_booms = int(self.manifest["n_booms"])
        self.n_q = int(self.manifest["n_q"])
        self.parameters = self.manifest["parameters"]
        self.state_names = tuple(self.manifest["state_names"])
        self._functions = {f["name"]: f for f in self.manifest["functions"]}
        self._vector_length = {"q": self.n_q, "qd": self.n_q, "qdd": self.n_q, "p": len(self.parameters)}
        if backend == "numpy":
            self._kernels = _NumpyKernels(self.directory, self.n_booms)
        elif backend == "c":
            self._kernels = _CKernels(self.directory, self.manifest)
        else:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")

    def __repr__(self):
        return f"Model(n_booms={self.n_booms}, backend={self.backend!r}, directory='{self.directory}')"

    @cached_property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(row["symbol"] for row in self.parameters)

    def call(self, name: str, *args) -> np.ndarray:
        """Evaluate the generated function ``name`` (see docs/CONTRACT.md) on batched arrays."""
        function = self._functions[name]
        if len(args) != len(function["args"]):
            raise TypeError(f"{name} takes {function['args']}, got {len(args)} arguments")
        arrays = [np.asarray(a, dtype=np.float64) for a in args]
        for kind, a in zip(function["args"], arrays):
            # The C kernels trust these lengths: check them before any pointer is passed.
            expected = self._vector_length.get(kind)
            if expected is not None and (a.ndim == 0 or a.shape[-1] != expected):
                raise ValueError(f"{name}: argument {kind!r} needs {expected} entries on its last axis, "
                                 f"got shape {a.shape}")
        return self._kernels(function, arrays)

    def mass_matrix(self, q, p):
        return self.call("mass_matrix", q, p)

    def forcing(self, q, qd, u, p):
        return self.call("forcing", q, qd, u, p)

    def jacobian_q(self, q, qd, qdd, u, p):
        return self.call("jacobian_q", q, qd, qdd, u, p)

    def jacobian_qd(self, q, qd, p):
        return self.call("jacobian_qd", q, qd, p)

    def jacobian_u(self, q, p):
        return self.call("jacobian_u", q, p)

    def boom_flow_angle(self, q, qd, p):
        return self.call("boom_flow_angle", q, qd, p)

    def boom_coefficients(self, q, qd, p):
        return self.call("boom_coefficients", q, qd, p)

    def boom_force(self, q, qd, p):
        return self.call("boom_force", q, qd, p)

    def hub_force(self, q, p):
        return self.call("hub_force", q, p)

    def body_positions(self, q, p):
        return self.call("body_positions", q, p)

    def parameter_array(self, cfg) -> np.ndarray:
        """Pack a configuration into this model's parameter vector(s)."""
        if cfg.n_booms != self.n_booms:
            raise ValueError(f"configuration has {cfg.n_booms} booms but this model has {self.n_booms}")
        wanted = cfg.gas_surface["model"]
        if wanted != self.manifest.get("gas_surface", "paper"):
            raise ValueError(
                f"gas_surface.model: the configuration asks for {wanted!r}, but {self.directory} "
                f"was generated for {self.manifest.get('gas_surface')!r}")
        return cfg.parameter_array(self.parameters)

    def accelerations(self, q, qd, u, p):
        """θ̈ = M⁻¹ f of the nonlinear model (solved numerically, batched)."""
        mass = self.mass_matrix(q, p)
        rhs = self.forcing(q, qd, u, p)
        return np.linalg.solve(mass, rhs[..., None])[..., 0]

    def linearize(self, cfg, point: str = "neutral"):
        """Linear model ``ẋ = A x + B u + F0`` of ``cfg`` about an operating point.

        See :func:`flexaero_sym.linear.linearize`.
        """
        from .linear import linearize

        return linearize(self, cfg, point=point)


_LOADED: dict[tuple[str, str], Model] = {}


def load_model(n_booms: int, backend: str = "numpy", gas_surface: str = "paper") -> Model:
    """Load the generated model for ``n_booms`` booms.

    Parameters
    ----------
    n_booms : int
        Number of booms (structural: one generated model per count).
    backend : {"numpy", "c"}
        ``"numpy"`` imports the generated NumPy module; ``"c"`` compiles the generated C on
        first use (cached) and calls it through ctypes.
    gas_surface : {"paper", "sentman", "schaaf_chambre"}
        The gas-surface model the kernels were generated with (structural, like N).

    Returns
    -------
    Model

    Raises
    ------
    ModelNotFoundError
        If no model was generated for ``n_booms``.
    BackendUnavailableError
        If ``backend="c"`` and no working C compiler exists.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> model.n_booms, model.state_names[:3]
    (2, ('theta_b', 'theta_1', 'theta_2'))
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    directory = find_model_dir(n_booms, gas_surface)
    key = (str(directory), backend)
    if key not in _LOADED:
        _LOADED[key] = Model(directory, backend)
    return _LOADED[key]


def model_for(cfg, backend: str = "numpy") -> Model:
    """The generated model matching a configuration (its boom count and gas-surface model).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> fx.model_for(fx.default_config()).n_booms
    2
    """
    return load_model(cfg.n_booms, backend, gas_surface=cfg.gas_surface["model"])
