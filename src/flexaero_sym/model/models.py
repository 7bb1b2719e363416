"""Find a generated model, pick its backend (compiled C or NumPy) and call its kernels.

A generated model is a folder ``booms_N[_<gas-surface model>]`` (the planar model, docs/theory/model.md)
or ``spatial_booms_N[_<gas-surface model>]`` (docs/theory/spatial.md) holding ``manifest.json``,
NumPy modules and C sources. Folders are searched in this order:

1. every folder in the environment variable ``FLEXAERO_MODELS`` (``os.pathsep``-separated);
2. the shipped models, ``flexaero_sym.generated`` (the repository's committed, verified
   ``generated/``, mapped into the distribution);
3. the user cache ``$XDG_CACHE_HOME/flexaero-sym/models`` (default ``~/.cache/...``), where
   ``flexaero generate --booms N`` writes when no ``--out`` is given.

A model found nowhere is generated into the user cache on first use, with a one-line
notice on stderr, unless ``FLEXAERO_NO_GENERATE=1`` is set (then
:class:`ModelNotFoundError` says how to generate it).

The C backend compiles the source on first use with the system compiler (``$CC``, else
``cc``) into ``$XDG_CACHE_HOME/flexaero-sym/c/<hash of source and flags>/`` and loads it
with ctypes; later calls reuse the library. It is the default backend wherever a compiler
is found (:func:`default_backend`).
"""

from __future__ import annotations

import json
import os
from functools import cached_property
from pathlib import Path

import numpy as np

from . import generation
from .equilibrium import solve_equilibrium
from ..config.schema import MODEL_KINDS
from ..errors import InvalidInputError, ModelNotFoundError
from .cache import cache_dir, shipped_models_dir
from .generation import validate_boom_count
from .linear import assemble, assemble_neutral, check_not_edge_on
from .kernels import BACKENDS, CKernels, NumpyKernels, SPATIAL_VECTOR_ARGS, VECTOR_ARGS, batch_shape, resolve_backend

__all__ = [
    "QUATERNION_KERNELS", "Model", "available_boom_counts", "find_model_dir",
    "load_model", "model_for", "search_path", "shipped_models_dir",
]

# The spatial model's quaternion-form kernels take x = [quaternion, θ, ψ, ω_b, θ̇, ψ̇] (2n + 1).
#: The spatial model's quaternion-form kernels (state x = [quaternion, θ, ψ, ω_b, θ̇, ψ̇], 2n + 1).
QUATERNION_KERNELS = ("rhs_quaternion", "energy", "angular_momentum")


def search_path() -> list[Path]:
    """Folders searched for ``booms_N`` models, in order."""
    extra = [Path(p) for p in os.environ.get("FLEXAERO_MODELS", "").split(os.pathsep) if p]
    return extra + [shipped_models_dir(), cache_dir() / "models"]


def available_boom_counts(kind: str = "planar") -> list[int]:
    """Boom counts that have a generated model of ``kind`` somewhere on the search path.

    Parameters
    ----------
    kind : {"planar", "spatial"}
        The model kind (``booms_N`` or ``spatial_booms_N`` folders).
    """
    prefix = "" if kind == "planar" else f"{kind}_"
    found = set()
    for folder in search_path():
        for manifest in folder.glob(f"{prefix}booms_*/manifest.json"):
            try:
                found.add(int(manifest.parent.name[len(prefix):].split("_")[1]))
            except ValueError:
                continue
    return sorted(found)


def folder_name(n_booms: int, gas_surface: str = "paper", kind: str = "planar") -> str:
    """``booms_N`` (the paper's gas-surface model) or ``booms_N_<model>``; ``spatial_`` in front
    for the spatial model.

    Examples
    --------
    >>> folder_name(2), folder_name(6, kind="spatial"), folder_name(1, "sentman", "spatial")
    ('booms_2', 'spatial_booms_6', 'spatial_booms_1_sentman')
    """
    if kind not in MODEL_KINDS:
        raise InvalidInputError(f"kind must be one of {MODEL_KINDS}, got {kind!r}")
    return ("" if kind == "planar" else f"{kind}_") + f"booms_{int(n_booms)}" \
        + ("" if gas_surface == "paper" else f"_{gas_surface}")


def find_model_dir(n_booms: int, gas_surface: str = "paper", generate: bool = True,
                   kind: str = "planar") -> Path:
    """The folder of the generated model for ``n_booms`` booms and a gas-surface model.

    Parameters
    ----------
    n_booms : int
    gas_surface : str
    generate : bool
        Generate a model found nowhere into the user cache (unless the environment
        variable ``FLEXAERO_NO_GENERATE`` is set).
    kind : {"planar", "spatial"}
        docs/theory/model.md's planar model or docs/theory/spatial.md's 3-D one (``[model] kind``).

    Raises
    ------
    ModelNotFoundError
        With the folders searched, the boom counts that do exist and how to generate one.
    GenerationUnavailableError
        When the model must be generated but the ``generate`` extra is not installed.
    """
    n_booms = validate_boom_count(n_booms)
    name = folder_name(n_booms, gas_surface, kind)
    for folder in search_path():
        candidate = folder / name
        if (candidate / "manifest.json").is_file():
            return candidate
    what = ("" if kind == "planar" else f"the {kind} model with ") + f"{n_booms} boom(s)" \
        + ("" if gas_surface == "paper" else f" with gas-surface model {gas_surface!r}")
    if generate:
        made = generation.generate_on_first_use(n_booms, gas_surface, f"no model for {what} is shipped", kind=kind)
        if made is not None:
            return made
    searched = ", ".join(str(p) for p in search_path())
    have = ", ".join(map(str, available_boom_counts(kind))) or "none"
    option = ("" if gas_surface == "paper" else f" --gas-surface {gas_surface}") \
        + ("" if kind == "planar" else f" --{kind}")
    raise ModelNotFoundError(
        f"no generated model for {what} (searched: {searched}; boom counts available: {have}). "
        f"Generate it with `flexaero generate --booms {n_booms}{option}` (writes to the user cache)"
        + (f" or `make generate BOOMS={n_booms}` (writes generated/)." if not option else "."))


class Model:
    """A generated N-boom model with one backend.

    Obtain one with :func:`load_model` or :func:`model_for`. The kernel methods
    (``mass_matrix`` ... ``body_positions``, docs/CONTRACT.md) take arrays whose last axis
    is the vector — ``q``, ``qd``, ``qdd``: (..., N + 1) in rad, rad/s, rad/s²; ``u``: (...)
    in N m; ``p``: (..., n_params) from :meth:`parameter_array` — and return the broadcast
    batch shape followed by the function's output shape.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config())
    >>> model.mass_matrix(np.zeros(3), p).shape
    (3, 3)
    """

    def __init__(self, directory: Path, backend: str):
        self.directory = Path(directory)
        self.manifest = json.loads((self.directory / "manifest.json").read_text())
        self.backend = backend
        self.n_booms = int(self.manifest["n_booms"])
        self.n_q = int(self.manifest["n_q"])
        self.kind = self.manifest.get("kind", "planar")
        # The wheel torques: one ("u") in the planar model, (u_roll, u_pitch, u_yaw) in the spatial one.
        self.input_names = tuple(self.manifest.get("input_names", ["u"]))
        self.parameters = self.manifest["parameters"]
        self.state_names = tuple(self.manifest["state_names"])
        self._functions = {f["name"]: f for f in self.manifest["functions"]}
        self._vector_args = VECTOR_ARGS if self.kind == "planar" else SPATIAL_VECTOR_ARGS
        self._vector_length = {"q": self.n_q, "qd": self.n_q, "qdd": self.n_q, "p": len(self.parameters),
                               "x": 2 * self.n_q, **({} if self.kind == "planar" else {"u": len(self.input_names)})}
        if backend == "numpy":
            self._kernels = NumpyKernels(self.directory, self._vector_args)
        elif backend == "c":
            self._kernels = CKernels(self.directory, self.manifest, self._vector_args)
        else:
            raise InvalidInputError(f"backend must be one of {BACKENDS}, got {backend!r}")

    def __repr__(self):
        kind = "" if self.kind == "planar" else f", kind={self.kind!r}"
        return f"Model(n_booms={self.n_booms}{kind}, backend={self.backend!r}, directory='{self.directory}')"

    @property
    def manifest_functions(self) -> tuple[str, ...]:
        """Names of the generated functions this model has (manifest ``functions``)."""
        return tuple(self._functions)

    @cached_property
    def parameter_names(self) -> tuple[str, ...]:
        """Symbols of the parameter vector, in order (manifest ``parameters``)."""
        return tuple(row["symbol"] for row in self.parameters)

    def call(self, name: str, *args) -> np.ndarray:
        """Evaluate the generated function ``name`` (see docs/CONTRACT.md) on batched arrays.

        Parameters
        ----------
        name : str
            Name of a generated function in the manifest.
        *args : array_like
            Its arguments, in the manifest's order, broadcast together.
        """
        function = self._functions[name]
        return self._kernels(function, self._checked(function, args))

    def _checked(self, function: dict, args) -> list[np.ndarray]:
        """``args`` as float64 arrays, their vector lengths checked against the manifest."""
        name = function["name"]
        if len(args) != len(function["args"]):
            raise TypeError(f"{name} takes {function['args']}, got {len(args)} arguments")
        arrays = [np.asarray(a, dtype=np.float64) for a in args]
        for kind, a in zip(function["args"], arrays):
            # The C kernels trust these lengths: check them before any pointer is passed.
            expected = self._vector_length.get(kind)
            if kind in ("x", "xq") and name in QUATERNION_KERNELS:
                expected = 2 * self.n_q + 1
            if expected is not None and (a.ndim == 0 or a.shape[-1] != expected):
                raise InvalidInputError(f"{name}: argument {kind!r} needs {expected} entries on its last axis, "
                                 f"got shape {a.shape}")
        return arrays

    def mass_matrix(self, q, p):
        """Mass matrix ``M(θ)`` of ``M θ̈ = f``, (..., n, n), symmetric positive definite.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("mass_matrix", q, p)

    def forcing(self, q, qd, u, p):
        """Forcing ``f(θ, θ̇, u)`` (aero, springs, dampers, wheel, velocity-quadratic terms), (..., n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        u : array_like
            Wheel torque on the hub, N m.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("forcing", q, qd, u, p)

    def jacobian_q(self, q, qd, qdd, u, p):
        """``∂(f − M θ̈)/∂θ`` with ``θ̈ = qdd`` held fixed, (..., n, n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        qdd : array_like, shape (..., n)
            Angular accelerations, rad/s² (the operating point's θ̈ in ``E = f − M θ̈``).
        u : array_like
            Wheel torque on the hub, N m.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("jacobian_q", q, qd, qdd, u, p)

    def jacobian_qd(self, q, qd, p):
        """``∂f/∂θ̇``, (..., n, n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("jacobian_qd", q, qd, p)

    def jacobian_u(self, q, p):
        """``∂f/∂u`` (the wheel torque acts on the hub), (..., n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("jacobian_u", q, p)

    def boom_flow_angle(self, q, qd, p):
        """Signed flow angle ``α_n`` of each boom, rad, (..., N).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("boom_flow_angle", q, qd, p)

    def boom_coefficients(self, q, qd, p):
        """``[C_D, C_L]`` of each boom, (..., N, 2).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("boom_coefficients", q, qd, p)

    def boom_force(self, q, qd, p):
        """Aerodynamic force on each boom, inertial ``(x, z)``, N, (..., N, 2).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("boom_force", q, qd, p)

    def hub_force(self, q, p):
        """Aerodynamic force on the hub, inertial ``(x, z)``, N, (..., 2).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("hub_force", q, p)

    def body_positions(self, q, p):
        """Hub (row 0, zeros) and boom centres of mass relative to the hub's, m, (..., N + 1, 2).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        return self.call("body_positions", q, p)

    def parameter_array(self, cfg) -> np.ndarray:
        """Pack a configuration into this model's parameter vector(s), (..., n_params).

        Parameters
        ----------
        cfg : Config, str, pathlib.Path or Mapping
            The configuration (anything :func:`flexaero_sym.load_config` accepts).
        """
        if cfg.n_booms != self.n_booms:
            raise InvalidInputError(f"configuration has {cfg.n_booms} booms but this model has {self.n_booms}")
        if cfg.kind != self.kind:
            raise InvalidInputError(f"model.kind: the configuration is {cfg.kind!r}, but {self.directory} "
                                    f"is the {self.kind!r} model")
        wanted = cfg.gas_surface["model"]
        if wanted != self.manifest.get("gas_surface", "paper"):
            raise InvalidInputError(
                f"gas_surface.model: the configuration asks for {wanted!r}, but {self.directory} "
                f"was generated for {self.manifest.get('gas_surface')!r}")
        flown = [f"flight.{k}" for k, v in cfg.flight.items() if np.any(np.asarray(v) != 0.0)] \
            if cfg.orbit is None else []
        missing = [path for path in flown if path not in {row["path"] for row in self.parameters}]
        if missing:
            # Packing only reads the manifest's paths: the flight condition would be dropped silently.
            raise InvalidInputError(f"{missing[0]}: {self.directory} has no orbital terms (docs/theory/pass.md §3), so it "
                                    "cannot fly this condition; set the flight.* values to 0")
        return cfg.parameter_array(self.parameters)

    def _fused(self, name: str, args: list, out):
        """Run the fused kernel ``name`` into ``out``; the arrays.

        ``out``: one array, or a sequence with an entry (an array, or ``None``) for each of
        the kernel's leading outputs; what it leaves out is allocated.
        """
        function = self._functions[name]
        arrays = self._checked(function, args)
        batch = batch_shape(function, arrays, self._vector_args)
        shapes = [batch + tuple(spec["shape"]) for spec in function["outputs"]]
        given = [] if out is None else list(out) if isinstance(out, (list, tuple)) else [out]
        given += [None] * (len(shapes) - len(given))
        out = []
        for array, shape, spec in zip(given, shapes, function["outputs"]):
            if array is None:
                array = np.empty(shape)
            elif not isinstance(array, np.ndarray) or array.shape != shape or array.dtype != np.float64:
                raise InvalidInputError(f"out: {name} writes {spec['name']} as float64 of shape {shape}, "
                                        f"got {getattr(array, 'shape', type(array).__name__)}")
            out.append(array)
        self._kernels.fused(function, arrays, out)
        return out

    def fused_outputs(self, name: str) -> tuple[str, ...]:
        """The names of the arrays the fused kernel ``name`` writes, in order (the manifest's).

        Parameters
        ----------
        name : str
            A fused kernel of the manifest: ``"linearization"``, ``"rhs"`` (spatial models
            also ``"rhs_quaternion"``).

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> fx.load_model(2).fused_outputs("linearization")
        ('A', 'B', 'F0', 'sin_alpha')
        """
        return tuple(spec["name"] for spec in self._functions[name]["outputs"])

    def linearization(self, q, p, out=None, sin_alpha=None):
        """Fused ``A, B, F0`` about ``(θ = q, θ̇ = 0, u = 0)`` in one kernel pass.

        One pass over the shared intermediates computes M, f and the Jacobian pieces, solves
        with M (Cholesky, inside the kernel; θ̈_op = M⁻¹ f feeds ∂E/∂θ) and writes the
        arrays; the same values as :func:`flexaero_sym.model.linear.assemble` from the separate
        kernels, to round-off.

        Parameters
        ----------
        q : array_like, shape (..., N+1)
        p : array_like, shape (..., n_params)
        out : (A, B, F0), optional
            float64 arrays of shapes (..., 2n, 2n), (..., 2n, 1), (..., 2n) to write into;
            the C kernel writes them in place at any point stride (e.g. slices of larger
            buffers) as long as each point's block is contiguous.
        sin_alpha : ndarray, shape (..., N), optional
            float64 array the kernel also writes each boom's ``sin α`` into (``sin`` of
            :meth:`boom_flow_angle` at θ̇ = 0, to round-off), where the model's kernel has
            that output (``fused_outputs``; models generated before it do not).

        Returns
        -------
        A, B, F0 : ndarray

        Examples
        --------
        >>> import numpy as np
        >>> import flexaero_sym as fx
        >>> model = fx.load_model(2)
        >>> A, B, F0 = model.linearization(np.zeros(3), model.parameter_array(fx.default_config()))
        >>> A.shape, B.shape, F0.shape
        ((6, 6), (6, 1), (6,))
        """
        arrays = [None] * 3 if out is None else list(out)
        if sin_alpha is not None:
            if "sin_alpha" not in self.fused_outputs("linearization"):
                raise InvalidInputError(f"sin_alpha: the linearization kernel of {self.directory} does not write "
                                        "sin alpha (generated before it had that output); regenerate the model")
            arrays.append(sin_alpha)
        return tuple(self._fused("linearization", [q, p], arrays)[:3])

    def rhs(self, x, u, p, out=None):
        """Fused state derivative ``ẋ = [θ̇, M⁻¹ f(θ, θ̇, u)]`` (Cholesky inside), (..., 2n).

        Parameters
        ----------
        x : array_like, shape (..., 2n)
            State ``[θ, θ̇]``, rad and rad/s.
        u : array_like, shape (...)
            Wheel torque on the hub, N m.
        p : array_like, shape (..., n_params)
            Parameter vector(s).
        out : ndarray, optional
            float64 array of the broadcast shape + (2n,) to write into.

        Examples
        --------
        >>> import numpy as np
        >>> import flexaero_sym as fx
        >>> model = fx.load_model(2)
        >>> p = model.parameter_array(fx.default_config())
        >>> x = np.array([0.0, 0.1, -0.1, 0.0, 0.0, 0.0])
        >>> bool(np.allclose(model.rhs(x, 0.0, p)[3:], model.accelerations(x[:3], x[3:], 0.0, p)))
        True
        """
        return self._fused("rhs", [x, u, p], out)[0]

    def bind_rhs(self, u, p):
        """The fused right-hand side for fixed torques and parameters, as a fast ``rhs(x, out)``.

        For integrators that call it many times on the same P members: the arguments are
        checked once here, and each call then only passes pointers. ``x`` and ``out`` must
        be C-contiguous float64 arrays of shape (P, 2n); ``u`` (P,) and ``p`` (P, n_params)
        are kept alive by the returned function.

        Parameters
        ----------
        u : array_like, shape (P,)
            Wheel torque of each member, N m.
        p : array_like, shape (P, n_params)
            Parameter vector of each member.

        Examples
        --------
        >>> import numpy as np
        >>> import flexaero_sym as fx
        >>> model = fx.load_model(2)
        >>> p = model.parameter_array(fx.default_config())[None, :]
        >>> rhs, out = model.bind_rhs(np.zeros(1), p), np.empty((1, 6))
        >>> rhs(np.zeros((1, 6)), out); bool(np.allclose(out, model.rhs(np.zeros(6), 0.0, p)))
        True
        """
        u = np.ascontiguousarray(u, dtype=np.float64)
        p = np.ascontiguousarray(p, dtype=np.float64)
        u_shape = "(P,)" if self.kind == "planar" else f"(P, {len(self.input_names)})"
        if u.ndim != (1 if self.kind == "planar" else 2) or p.shape != (u.shape[0], len(self.parameters)) \
                or (self.kind != "planar" and u.shape[1] != len(self.input_names)):
            raise InvalidInputError(f"bind_rhs: u must have shape {u_shape} and p (P, {len(self.parameters)}), "
                                    f"got {u.shape} and {p.shape}")
        return self._kernels.bind_rhs(self._functions["rhs"], u, p)

    def _kernel(self, name: str, args: list):
        """A fused kernel (manifest ``outputs``) or a plain one, by what the manifest says."""
        if name not in self._functions:
            raise InvalidInputError(f"{self.directory} has no {name!r} kernel (the spatial model's quaternion "
                                    "form); regenerate the model")
        if "outputs" in self._functions[name]:
            return self._fused(name, args, None)[0]
        return self.call(name, *args)

    def rhs_quaternion(self, x, u, p):
        """Spatial model: ``ẋ`` of the quaternion form ``x = [𝐪, θ, ψ, ω_b, θ̇, ψ̇]``, (..., 2n + 1).

        Parameters
        ----------
        x : array_like, shape (..., 2n + 1)
            Quaternion (w, x, y, z; hub → reference), hinge angles, hub body rates (hub axes),
            hinge rates.
        u : array_like, shape (..., 3)
            ``(u_roll, u_pitch, u_yaw)``, N m.
        p : array_like, shape (..., n_params)
        """
        return self._kernel("rhs_quaternion", [x, u, p])

    def energy(self, x, p):
        """Spatial model: kinetic (relative to the system centre of mass) plus spring energy, J, (...).

        Parameters
        ----------
        x : array_like, shape (..., 2n + 1)
            The quaternion-form state (:meth:`rhs_quaternion`).
        p : array_like, shape (..., n_params)
        """
        return self._kernel("energy", [x, p])

    def angular_momentum(self, x, p):
        """Spatial model: angular momentum of hub and booms about the system centre of mass, reference axes, (..., 3).

        Parameters
        ----------
        x : array_like, shape (..., 2n + 1)
            The quaternion-form state (:meth:`rhs_quaternion`).
        p : array_like, shape (..., n_params)
        """
        return self._kernel("angular_momentum", [x, p])

    def accelerations(self, q, qd, u, p):
        """``θ̈ = M⁻¹ f`` of the nonlinear model (solved numerically, batched), (..., n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Angles θ_b, θ_1..θ_N, rad.
        qd : array_like, shape (..., n)
            Angular rates, rad/s.
        u : array_like
            Wheel torque on the hub, N m.
        p : array_like, shape (..., n_params)
            Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
        """
        mass = self.mass_matrix(q, p)
        rhs = self.forcing(q, qd, u, p)
        return np.linalg.solve(mass, rhs[..., None])[..., 0]

    def linearize(self, cfg, point: str = "neutral"):
        """Linear model ``ẋ = A (x − x_op) + B u + F0`` of ``cfg`` about an operating point.

        Parameters
        ----------
        cfg : flexaero_sym.Config
            One configuration or a batch (array values give stacked results).
        point : {"neutral", "trim"}
            ``"neutral"``: θ = 0, θ̇ = 0 as in the paper (F0 holds the constant
            accelerations there). ``"trim"``: the static equilibrium θ* of the nonlinear
            model (:func:`flexaero_sym.trim`; F0 = 0; ``info`` holds ``trim_iterations``,
            ``trim_residual`` (rad/s²) and ``trim_pinned_hub``).

        Returns
        -------
        flexaero_sym.LinearModel

        Raises
        ------
        EdgeOnError
            If a boom is edge-on to the flow in an atmosphere (ρ > 0) at the operating point.
        TrimError
            For ``point="trim"`` when the Newton iteration does not converge.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.default_config()
        >>> lin = fx.model_for(cfg).linearize(cfg)
        >>> lin.A.shape, lin.B.shape
        ((6, 6), (6, 1))
        """
        if point not in ("neutral", "trim"):
            raise InvalidInputError(f"point must be 'neutral' or 'trim', got {point!r}")
        p = self.parameter_array(cfg)
        if point == "neutral":
            q = np.zeros(p.shape[:-1] + (self.n_q,))
            check_not_edge_on(self, q, np.zeros_like(q), p)
            return assemble_neutral(self, p)
        result = solve_equilibrium(self, p)
        check_not_edge_on(self, result.theta, np.zeros_like(result.theta), p)
        lin = assemble(self, result.theta, p, qdd=np.zeros_like(result.theta))
        lin.info.update(point="trim", trim_iterations=result.iterations,
                        trim_residual=result.residual, trim_pinned_hub=result.pinned_hub)
        return lin


LOADED_MODELS: dict[tuple[str, str], Model] = {}


def load_model(n_booms: int, backend: str | None = None, gas_surface: str = "paper", kind: str = "planar") -> Model:
    """Load the generated model for ``n_booms`` booms.

    Parameters
    ----------
    n_booms : int
        Number of booms (structural: one generated model per count).
    backend : {"c", "numpy"}, optional
        ``"c"`` compiles the generated C on first use (cached) and calls it through
        ctypes; ``"numpy"`` imports the generated NumPy modules. Default:
        :func:`default_backend` (C where a compiler exists, else NumPy).
    gas_surface : {"paper", "sentman", "schaaf_chambre"}
        The gas-surface model the kernels were generated with (structural, like N).
    kind : {"planar", "spatial"}
        docs/theory/model.md's planar model (``generated/booms_N``) or docs/theory/spatial.md's
        (``generated/spatial_booms_N``: n = 3 + 2N angles, three wheel torques).

    Returns
    -------
    Model

    Raises
    ------
    ModelNotFoundError
        If no model exists for ``n_booms`` and generating it on first use is turned off.
    GenerationUnavailableError
        If the model must be generated and the ``generate`` extra is missing.
    BackendUnavailableError
        For an unknown backend, or ``backend="c"`` with no working C compiler.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> model.n_booms, model.state_names[:3]
    (2, ('theta_b', 'theta_1', 'theta_2'))
    """
    backend = resolve_backend(backend)
    directory = find_model_dir(n_booms, gas_surface, kind=kind)
    key = (str(directory), backend)
    if key not in LOADED_MODELS:
        LOADED_MODELS[key] = Model(directory, backend)
    return LOADED_MODELS[key]


def model_for(cfg, backend: str | None = None) -> Model:
    """The generated model matching a configuration (its kind, boom count and gas-surface model).

    Parameters
    ----------
    cfg : flexaero_sym.Config
    backend : {"c", "numpy"}, optional
        Default: :func:`default_backend`.

    Returns
    -------
    Model

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> fx.model_for(fx.default_config(), backend="numpy").backend
    'numpy'
    """
    return load_model(cfg.n_booms, backend, gas_surface=cfg.gas_surface["model"], kind=cfg.kind)
