"""The generated kernels at run time: the backend (compiled C through ctypes, or the NumPy
modules), the C compiler and its flags, and the calling conventions of both backends
(arrays carry the vector on the last axis).
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import math
import os
import re
import shutil
import subprocess
import tempfile
import warnings
from contextlib import contextmanager
from functools import cache
from pathlib import Path

import numpy as np

try:
    import fcntl
except ImportError:  # not POSIX: no lock, each process compiles what it needs (see _one_at_a_time)
    fcntl = None

from ..errors import BackendUnavailableError, InvalidInputError
from .cache import cache_dir


__all__ = ["BACKENDS", "COLD_C_FLAGS", "C_FLAGS", "batch_shape", "c_compiler", "compile_c", "default_backend"]

BACKENDS = ("c", "numpy")
# -ffp-contract=off: no fused multiply-adds, so the C kernels round as the NumPy ones do.
# -fno-math-errno: sqrt becomes one instruction instead of a call guarded for errno, which
# nothing here reads (the values are the same, correctly rounded). Measured side by side
# (CPU time, one thread, the same session): the fused linearization of four booms 1.37 ->
# 1.27 µs per point, a four-boom stability sweep 7.0 -> 6.0-6.6 µs per point.
C_FLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-math-errno")
# The other units (the ∂/∂p sensitivity kernels, ~1 MB of straight-line C for N = 4) are
# evaluated at a handful of points per sensitivity, so their compile time is all the user
# sees: cold compile of booms_4's unit 50 s at -O3, 31 s at -O1, 4 s at -O0 (2 busy cores).
COLD_C_FLAGS = ("-O0",) + C_FLAGS[1:]
# Argument kinds of the generated functions and whether each is a vector (last axis): the
# planar model's wheel torque is one number, the spatial model's three (manifest input_names).
VECTOR_ARGS = {"q": True, "qd": True, "qdd": True, "u": False, "p": True, "x": True}
SPATIAL_VECTOR_ARGS = {**VECTOR_ARGS, "u": True, "xq": True}
def c_compiler() -> str:
    return os.environ.get("CC", "cc")


@cache
def default_backend() -> str:
    """The backend used when none is named: ``"c"`` where a C compiler exists, else ``"numpy"``.

    Falling back to NumPy warns once, saying why (the kernels are then ~10-100x slower).

    Examples
    --------
    >>> from flexaero_sym.model.kernels import default_backend
    >>> default_backend() in ("c", "numpy")
    True
    """
    if shutil.which(c_compiler()) is not None:
        return "c"
    warnings.warn(f"flexaero-sym: no C compiler ({c_compiler()!r} not found; set CC to one): "
                  "using the slower NumPy backend", RuntimeWarning, stacklevel=2)
    return "numpy"


def resolve_backend(backend: str | None) -> str:
    if backend is None:
        return default_backend()
    if backend not in BACKENDS:
        raise InvalidInputError(f"backend must be one of {BACKENDS} (or None for the default), got {backend!r}")
    return backend


class NumpyKernels:
    """Calls the generated NumPy modules; arrays carry the vector on the last axis."""

    def __init__(self, directory: Path, vector_args: dict):
        self.directory = directory
        self.vector_args = vector_args
        self.modules = {}

    def _module(self, name: str):
        """Import one generated module of the model (once) from its file."""
        if name not in self.modules:
            path = self.directory / f"{name}.py"
            digest = hashlib.sha256(str(path).encode()).hexdigest()[:16]
            spec = importlib.util.spec_from_file_location(f"flexaero_generated_{digest}", path)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            self.modules[name] = module
        return self.modules[name]

    def __call__(self, function: dict, args: list[np.ndarray]) -> np.ndarray:
        fn = getattr(self._module(function["python_module"]), function["name"])
        # The NumPy kernels take sequences of entries: move the vector axis to the front.
        return fn(*[np.moveaxis(a, -1, 0) if self.vector_args[kind] else a
                    for kind, a in zip(function["args"], args)])

    def fused(self, function: dict, args: list[np.ndarray], outs: list[np.ndarray]) -> None:
        """Evaluate a fused kernel into the arrays ``outs`` (one per manifest output)."""
        results = self(function, args)
        for out, result in zip(outs, results if len(outs) > 1 else (results,)):
            out[...] = result

    def bind_rhs(self, function: dict, u: np.ndarray, p: np.ndarray):
        fn = getattr(self._module(function["python_module"]), function["name"])

        u_arg = u.T if self.vector_args["u"] else u

        def rhs(x, out):
            out[...] = fn(x.T, u_arg, p.T)
        return rhs


def _batches(function: dict, args: list[np.ndarray], vector_args: dict) -> list[tuple]:
    """Each argument's batch shape: its shape less the vector axis where its kind has one."""
    return [a.shape[:-1] if vector_args[kind] else a.shape for kind, a in zip(function["args"], args)]


def _common_batch(batches: list[tuple]) -> tuple:
    # A simulation calls with one point at a time, its arguments already of one batch shape:
    # broadcasting them anyway was most of the 30-50 µs such a call took.
    return batches[0] if batches.count(batches[0]) == len(batches) else np.broadcast_shapes(*batches)


def batch_shape(function: dict, args: list[np.ndarray], vector_args: dict) -> tuple:
    """The batch shape the arguments of a generated function broadcast to.

    Parameters
    ----------
    function : dict
        The function's manifest entry (its ``args`` are the argument kinds).
    args : list of ndarray
        The arguments, in the manifest's order.
    vector_args : dict
        Argument kind -> whether it carries a vector on its last axis (:data:`VECTOR_ARGS`).

    Examples
    --------
    >>> import numpy as np
    >>> batch_shape({"args": ["q", "p"]}, [np.zeros((5, 3)), np.zeros(40)], VECTOR_ARGS)
    (5,)
    """
    return _common_batch(_batches(function, args, vector_args))


def _point_stride(out: np.ndarray, batch: tuple, inner: tuple) -> int:
    """Doubles between consecutive points of ``out``, which a fused C kernel writes in place.

    Each point's block must be C-contiguous; a 1-D batch may have any positive stride (a
    slice of a larger buffer), a multi-dimensional one must be contiguous as a whole.
    """
    block = math.prod(inner)  # np.prod of a short tuple: ~7 µs, a quarter of a one-point Model.rhs call
    if out.strides[len(batch):] != np.empty(inner).strides or (len(batch) > 1 and not out.flags.c_contiguous):
        raise InvalidInputError(f"out: each point's block {inner} must be C-contiguous (strides {out.strides})")
    if len(batch) != 1:
        return block
    if out.strides[0] <= 0 or out.strides[0] % 8:
        raise InvalidInputError(f"out: the point stride must be a positive multiple of 8 bytes, got {out.strides[0]}")
    return out.strides[0] // 8


class CKernels:
    """Calls the compiled C kernels over contiguous (P, ...) arrays."""

    def __init__(self, directory: Path, manifest: dict, vector_args: dict):
        self.directory = directory
        self.vector_args = vector_args
        self.default_source = manifest["c_source"]
        # The spatial units are long straight-line code where -O3 buys 25 % for 25 x the compile
        # time (149 s against 6 s for N = 6, docs/CONTRACT.md): they compile at COLD_C_FLAGS.
        self.main_flags = C_FLAGS if manifest.get("kind", "planar") == "planar" else COLD_C_FLAGS
        self.libraries: dict[str, ctypes.CDLL] = {}
        self.functions = {}
        self._library(self.default_source)  # compile the main unit now: errors surface at load time

    def _library(self, source: str) -> ctypes.CDLL:
        """Compile (once, cached) and load one C translation unit of the model."""
        if source not in self.libraries:
            flags = self.main_flags if source == self.default_source else COLD_C_FLAGS
            self.libraries[source] = ctypes.CDLL(str(compile_c(self.directory / source, flags)))
        return self.libraries[source]

    def _function(self, function: dict):
        name = function["name"]
        if name not in self.functions:
            library = self._library(function.get("c_source", self.default_source))
            c_function = getattr(library, function["c_symbol"])
            c_function.restype = None
            # Fused kernels: a pointer and a point stride per output array.
            outputs = [ctypes.c_void_p, ctypes.c_long] * len(function["outputs"]) if "outputs" in function \
                else [ctypes.c_void_p]
            c_function.argtypes = [ctypes.c_long] + [ctypes.c_void_p] * len(function["args"]) + outputs
            self.functions[name] = c_function
        return self.functions[name]

    def _inputs(self, function: dict, args: list[np.ndarray]):
        vector = [self.vector_args[kind] for kind in function["args"]]
        batches = _batches(function, args, self.vector_args)
        batch = _common_batch(batches)
        flat = []
        for a, is_vector, own in zip(args, vector, batches):
            if own != batch:
                a = np.broadcast_to(a, batch + a.shape[-1:] if is_vector else batch)
            flat.append(np.ascontiguousarray(a, dtype=np.float64))
        return batch, math.prod(batch), flat

    def __call__(self, function: dict, args: list[np.ndarray]) -> np.ndarray:
        batch, points, flat = self._inputs(function, args)
        out = np.empty(batch + tuple(function["shape"]))
        self._function(function)(points, *[a.ctypes.data for a in flat], out.ctypes.data)
        return out

    def fused(self, function: dict, args: list[np.ndarray], outs: list[np.ndarray]) -> None:
        """Evaluate a fused kernel straight into ``outs`` (each at its own point stride)."""
        batch, points, flat = self._inputs(function, args)
        pointers = []
        for out, spec in zip(outs, function["outputs"]):
            pointers += [out.ctypes.data, _point_stride(out, batch, tuple(spec["shape"]))]
        self._function(function)(points, *[a.ctypes.data for a in flat], *pointers)

    def bind_rhs(self, function: dict, u: np.ndarray, p: np.ndarray):
        c_function = self._function(function)
        points, stride = u.shape[0], function["outputs"][0]["shape"][0]
        fixed = (u, p)  # the closure owns the arrays behind the pointers it passes

        def rhs(x, out):
            c_function(points, x.ctypes.data, fixed[0].ctypes.data, fixed[1].ctypes.data, out.ctypes.data, stride)
        return rhs


def _build_key(source: Path, compiler: str, flags: tuple[str, ...]) -> str:
    """What a compiled library depends on: the source, the headers it includes from its own
    folder, the compiler (its ``--version``, so that an upgraded compiler builds anew) and
    the flags."""
    text = source.read_bytes()
    digest = hashlib.sha256(text)
    for name in sorted(set(re.findall(rb'#include "([^"]+)"', text))):
        header = source.parent / name.decode()
        digest.update(name + b"\0" + (header.read_bytes() if header.is_file() else b""))
    version = subprocess.run([compiler, "--version"], capture_output=True, text=True)
    digest.update("\0".join((compiler, version.stdout, *flags)).encode())
    return digest.hexdigest()[:20]


def compile_c(source: Path, flags: tuple[str, ...] = C_FLAGS) -> Path:
    """Compile ``source`` with ``flags`` into a shared library in the cache (once); its path.

    The cache folder is named after what the library depends on: the source, the headers it
    includes from its own folder, the compiler's ``--version`` and the flags. Processes that
    ask for the same library at the same time compile it once (a lock file in that folder).

    Parameters
    ----------
    source : pathlib.Path
        The emitted C source.
    flags : tuple of str
        Compiler flags: :data:`C_FLAGS` (default, -O3) or :data:`COLD_C_FLAGS` (-O0, for
        units whose compile time matters more than their run time).

    Raises
    ------
    BackendUnavailableError
        When no C compiler is found or compilation fails.
    """
    compiler = c_compiler()
    if shutil.which(compiler) is None:
        raise BackendUnavailableError(
            f"the C backend needs a C compiler, and {compiler!r} was not found (set CC to one); "
            "the NumPy backend works without it: load_model(n, backend='numpy')")
    target = cache_dir() / "c" / _build_key(source, compiler, flags) / f"lib{source.stem}.so"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with _one_at_a_time(target.parent / ".lock"):
        if target.is_file():  # compiled by another process while this one waited
            return target
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
        os.close(fd)
        try:
            result = subprocess.run([compiler, *flags, "-I", str(source.parent), "-o", tmp, str(source), "-lm"],
                                    capture_output=True, text=True)
            if result.returncode != 0:
                raise BackendUnavailableError(f"compiling {source} with {compiler} failed:\n{result.stderr}")
            os.replace(tmp, target)  # atomic: a process that does not lock sees the old or the new file
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
    return target


@contextmanager
def _one_at_a_time(lock: Path):
    """Hold an exclusive lock on the file ``lock`` (created if missing) for the block.

    Processes (or threads) that need the same library at the same time, e.g. the workers of a
    process pool or of a test run starting together, then compile it once: the others wait,
    and find it. Without ``fcntl`` (not POSIX) each compiles it, as before there was a lock.
    """
    if fcntl is None:
        yield
        return
    with open(lock, "a") as handle:  # each open() is its own lock holder, even in one process
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        except OSError:  # a file system without locks (some network mounts): as without fcntl
            pass
        yield  # closing the file releases the lock

