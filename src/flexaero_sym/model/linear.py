"""Linear models about an operating point: A, B, F0, eigenvalues, static deflection.

Two routes give the same ``A``, ``B``, ``F0`` to round-off:

* :func:`assemble_fused` (every linearization about θ̇ = 0 with θ̈_op = M⁻¹ f): the fused
  generated kernel ``linearization`` evaluates M, f and the Jacobian pieces in one pass,
  solves with M (Cholesky) inside and writes the arrays directly;
* :func:`assemble` from the separate kernels M, f, ∂(f − M θ̈)/∂θ, ∂f/∂θ̇, ∂f/∂u, solving
  with M here (one batched Cholesky for all right-hand sides) — the reference the fused
  kernel is tested against, and the route for a given θ̈ (trim: θ̈ = 0):

    A = [[0, I], [M⁻¹ ∂E/∂θ, M⁻¹ ∂f/∂θ̇]],  B = [0; M⁻¹ ∂f/∂u],  F0 = [0; θ̈_op].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import EdgeOnError, InvalidInputError, OptionalDependencyError

__all__ = ["EDGE_ON_TOLERANCE", "LinearModel", "assemble", "assemble_fused", "assemble_neutral",
           "assemble_neutral_off_edge", "check_not_edge_on", "edge_on_booms", "held_angles", "max_real_part"]

# A boom closer than this to edge-on (|sin α|) is treated as edge-on: the flat-plate
# coefficients contain |sin α|, whose derivative jumps there.
EDGE_ON_TOLERANCE = 1e-9
# A is called singular (no static deflection) when its reciprocal condition number is below this.
SINGULAR_RCOND = 1e-13
# An eigenvalue this small relative to the largest is the spatial model's neutral roll (exactly 0
# but for round-off, ~1e-16 relative), and a roll column of A this small relative to A is zero.
NEUTRAL_RTOL = 1e-10


@dataclass(frozen=True)
class LinearModel:
    """``ẋ = A (x − x_op) + B u + F0`` stacked over a batch of configurations.

    Attributes
    ----------
    A : ndarray, shape (..., 2n, 2n)
        n = N + 1 angles in the planar model, 3 + 2N in the spatial one.
    B : ndarray, shape (..., 2n, m)
        One column per wheel torque: m = 1 (planar), 3 (spatial: ``input_names``).
    F0 : ndarray, shape (..., 2n)
        Constant term: the accelerations at the operating point (zero at a trim point).
    x_op : ndarray, shape (..., 2n)
        The operating point.
    state_names : tuple of str
    info : dict
    input_names : tuple of str
        The columns of ``B``: ``("u",)`` or ``("u_roll", "u_pitch", "u_yaw")``.
    held : tuple of int
        Angles that may be neutral: ``(0,)`` (roll) in the spatial model, whose loads do not
        change when the craft turns about the free stream (docs/theory/spatial.md: the wind is along the
        reference x axis). At an equilibrium or a symmetric neutral point roll's column of
        ``A`` then vanishes (one eigenvalue 0, ``A`` singular); :meth:`static_deflection`
        holds such an angle at its operating value and :meth:`max_real_eigenvalue` leaves
        that eigenvalue out. Away from equilibrium the chart's kinematics couple roll in
        (docs/theory/spatial.md §1) and nothing is held.
    """

    A: np.ndarray
    B: np.ndarray
    F0: np.ndarray
    x_op: np.ndarray
    state_names: tuple
    info: dict = field(default_factory=dict)
    input_names: tuple = ("u",)
    held: tuple = ()

    @property
    def batch_shape(self) -> tuple:
        return self.A.shape[:-2]

    @property
    def n_states(self) -> int:
        return self.A.shape[-1]

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A sorted by real part, then imaginary part.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> lin = fx.load_model(2).linearize(fx.default_config())
        >>> bool(lin.eigenvalues().real.max() < 0)
        True
        """
        eig = np.linalg.eigvals(self.A)
        eig.sort(axis=-1)  # in place: no second (P, n) complex array on the sweep's hot path
        return eig

    def max_real_eigenvalue(self) -> np.ndarray:
        """Largest real part of the eigenvalues of A (stable when < 0), without the neutral ones.

        The spatial model's roll about the free stream is neutral whatever the configuration
        (``held``): its eigenvalue 0 is left out, see :func:`max_real_part`.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> bool(fx.load_model(2).linearize(fx.default_config()).max_real_eigenvalue() < 0)
        True
        """
        return max_real_part(np.linalg.eigvals(self.A), len(self.held))

    def to_json(self, n_booms: int) -> dict:
        """The ``flexaero linearize --json`` object of one linear model.

        Parameters
        ----------
        n_booms : int
            The configuration's boom count (reported as given, not read off the states).

        Returns
        -------
        dict
            ``n_booms``, ``state_names``, ``A``, ``B``, ``F0``, ``eigenvalues`` (``[re, im]``
            pairs), ``max_real_eigenvalue`` (without the held neutral roll),
            ``static_deflection_deg`` (``None`` where ``A`` is singular) and, with more than the
            planar wheel, ``input_names``.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> cfg = fx.load_config("paper_2boom")
        >>> sorted(fx.model_for(cfg).linearize(cfg).to_json(cfg.n_booms))[:3]
        ['A', 'B', 'F0']
        """
        eig = self.eigenvalues()
        deflection = self.static_deflection(degrees=True)
        report = {
            "n_booms": int(n_booms),
            "state_names": list(self.state_names),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "F0": self.F0.tolist(),
            "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
            "max_real_eigenvalue": float(max_real_part(eig, len(self.held))),
            "static_deflection_deg": None if np.isnan(deflection).any() else deflection.tolist(),
        }
        if self.input_names != ("u",):  # the columns of B, where there is more than the planar wheel
            report["input_names"] = list(self.input_names)
        return report

    def static_deflection(self, degrees: bool = False) -> np.ndarray:
        """Angles of the linear steady state ``x_ss = x_op − A⁻¹ F0`` (θ_b, θ_1..θ_N).

        NaN where A is singular (for example the free hub in free space, ρ = 0).

        Parameters
        ----------
        degrees : bool
            Return degrees instead of radians.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> lin = fx.load_model(2).linearize(fx.default_config())
        >>> lin.static_deflection(degrees=True)[1:].round(4).tolist()
        [4.2352, -4.2352]
        """
        n_q = self.n_states // 2
        if self.held:
            return self._held_deflection(degrees)
        singular = _reciprocal_condition(self.A) < SINGULAR_RCOND
        safe_A = np.where(singular[..., None, None], np.eye(self.n_states), self.A)
        steady = self.x_op - np.linalg.solve(safe_A, self.F0[..., None])[..., 0]
        angles = np.where(singular[..., None], np.nan, steady[..., :n_q])
        return np.degrees(angles) if degrees else angles

    def _held_deflection(self, degrees: bool) -> np.ndarray:
        """Static deflection where the ``held`` angles' columns of A vanish: at rest
        ``K δq = −F0`` (the rate equations give θ̇ = 0), solved for the other angles on their
        own rows, the held ones kept; elsewhere the full ``x_op − A⁻¹ F0``."""
        n_q = self.n_states // 2
        free = [j for j in range(n_q) if j not in self.held]
        K_full = self.A[..., n_q:, :n_q]
        scale = np.max(np.abs(K_full), axis=(-2, -1))
        neutral = np.all(np.abs(K_full[..., :, list(self.held)]) <= NEUTRAL_RTOL * scale[..., None, None],
                         axis=(-2, -1))
        K = K_full[..., free, :][..., :, free]
        singular = _reciprocal_condition(K) < SINGULAR_RCOND
        safe_K = np.where(singular[..., None, None], np.eye(len(free)), K)
        angles = np.array(self.x_op[..., :n_q], dtype=np.float64, copy=True)
        angles[..., free] -= np.linalg.solve(safe_K, self.F0[..., n_q:][..., free, None])[..., 0]
        angles = np.where(singular[..., None], np.nan, angles)
        if not np.all(neutral):
            full = LinearModel(self.A, self.B, self.F0, self.x_op, self.state_names).static_deflection()
            angles = np.where(neutral[..., None], angles, full)
        return np.degrees(angles) if degrees else angles

    def to_control(self):
        """A python-control ``StateSpace`` (outputs: the full state) of one configuration.

        Raises
        ------
        ImportError
            When python-control is not installed (``pip install flexaero-sym[control]``).
        ValueError
            For a batched model: index it first with :meth:`select`.
        """
        try:
            import control
        except ImportError as exc:
            raise OptionalDependencyError("to_control() needs python-control: pip install 'flexaero-sym[control]'") from exc
        if self.batch_shape:
            raise InvalidInputError(f"to_control() needs one configuration; this model is batched {self.batch_shape}: "
                             "use .select(index) first")
        n = self.n_states
        return control.ss(self.A, self.B, np.eye(n), np.zeros((n, self.B.shape[-1])),
                          states=list(self.state_names), inputs=list(self.input_names),
                          outputs=list(self.state_names))

    def select(self, index) -> "LinearModel":
        """The linear model of one point (or a sub-batch) of a batched model.

        Parameters
        ----------
        index : int, slice or tuple
            Index into the batch shape.
        """
        return LinearModel(self.A[index], self.B[index], self.F0[index], self.x_op[index],
                           self.state_names, self.info, self.input_names, self.held)

    def with_inputs(self, inputs) -> "LinearModel":
        """The same system driven by a subset of its wheels (columns of ``B``, in the order given).

        Parameters
        ----------
        inputs : str or sequence of str
            Names from :attr:`input_names`, e.g. ``("u_pitch",)``; ``None`` keeps them all.

        Raises
        ------
        InvalidInputError
            For an unknown or repeated name, or an empty selection.

        Examples
        --------
        >>> import flexaero_sym as fx
        >>> lin = fx.load_model(2).linearize(fx.default_config())
        >>> lin.with_inputs(["u"]).B.shape
        (6, 1)
        """
        if inputs is None:
            return self
        names = (inputs,) if isinstance(inputs, str) else tuple(inputs)
        unknown = [name for name in names if name not in self.input_names]
        if unknown or not names or len(set(names)) != len(names):
            raise InvalidInputError(f"inputs must be distinct names among {', '.join(self.input_names)}, "
                                    f"got {list(names)}")
        columns = [self.input_names.index(name) for name in names]
        return LinearModel(self.A, self.B[..., columns], self.F0, self.x_op, self.state_names, self.info, names,
                           self.held)


def max_real_part(eigenvalues: np.ndarray, neutral: int = 0) -> np.ndarray:
    """Largest real part over the last axis, leaving out up to ``neutral`` eigenvalues that are 0.

    The spatial model has an eigenvalue 0 wherever roll's column of A vanishes (turning the
    craft about the free stream changes no load: the eigenvector is that rotation); whether
    the rest is stable is what a stability map asks, so up to ``neutral`` of the eigenvalues
    of smallest modulus are not counted, each only if it is 0 to round-off
    (``|λ| <= NEUTRAL_RTOL max |λ|``). A further eigenvalue 0 (a free hub in free space)
    still counts.

    Parameters
    ----------
    eigenvalues : ndarray, shape (..., 2n)
    neutral : int
        How many to leave out (``len(LinearModel.held)``).

    Examples
    --------
    >>> import numpy as np
    >>> float(max_real_part(np.array([-1.0, 1e-17, -0.1 + 2j, -0.1 - 2j]), neutral=1))
    -0.1
    """
    real = np.real(eigenvalues)
    if neutral == 0:
        return _last_axis_max(real)
    size = np.abs(eigenvalues)
    order = np.argsort(size, axis=-1)[..., :neutral]
    zero = np.take_along_axis(size, order, axis=-1) <= NEUTRAL_RTOL * size.max(axis=-1, keepdims=True)
    keep = np.ones(real.shape, dtype=bool)
    np.put_along_axis(keep, order, ~zero, axis=-1)
    return _last_axis_max(np.where(keep, real, -np.inf))


def _last_axis_max(a: np.ndarray) -> np.ndarray:
    """``a.max(axis=-1)`` (NaN propagating alike) as one ``np.maximum`` per entry of the short last
    axis: a reduction along it costs ~0.05 µs per row of 6 or 10 entries, this ~0.01."""
    out = np.array(a[..., 0], dtype=a.dtype)
    for j in range(1, a.shape[-1]):
        np.maximum(out, a[..., j], out=out)
    return out[()]


def held_angles(model) -> tuple:
    """The angles a static solution holds fixed: roll in the spatial model (see ``LinearModel.held``).

    Parameters
    ----------
    model : Model
        A loaded model.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> held_angles(fx.load_model(2))
    ()
    """
    return (0,) if model.kind == "spatial" else ()


def _reciprocal_condition(A: np.ndarray) -> np.ndarray:
    s = np.linalg.svd(A, compute_uv=False)
    return s[..., -1] / s[..., 0]


def edge_on_booms(model, q, qd, p, tolerance: float = EDGE_ON_TOLERANCE) -> np.ndarray:
    """Mask (..., N) of the booms edge-on to the flow (``|sin α| < tolerance``) while ρ > 0.

    A spatial cylinder boom's flow angle is the wind's angle to its axis, so for it the test
    is axial flow (``|ŵ_⊥| < tolerance``), and a plate boom's is the plate's edge-on test.

    All false for gas-surface models that are smooth at α = 0 (the exact two-sided plates);
    true only where the paper's ``|sin α|`` kink makes the loads non-differentiable. The one
    edge-on test of the package (linearization, sweeps, trim diagnostics).

    Parameters
    ----------
    model : Model
        A loaded model (:func:`flexaero_sym.load_model`).
    q : array_like, shape (..., n)
        Angles θ_b, θ_1..θ_N, rad.
    qd : array_like, shape (..., n)
        Angular rates, rad/s.
    p : array_like, shape (..., n_params)
        Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
    tolerance : float
        Bound on ``|sin α|`` below which a boom counts as edge-on.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config().with_values({"booms[0].neutral_angle": 180.0}))
    >>> edge_on_booms(model, np.zeros(3), np.zeros(3), p).tolist()
    [True, False]
    """
    return _edge_on(model, np.sin(model.boom_flow_angle(q, qd, p)), p, tolerance)


def _edge_on(model, sin_alpha: np.ndarray, p, tolerance: float) -> np.ndarray:
    """The edge-on test of :func:`edge_on_booms` on each boom's ``sin α``."""
    if not model.manifest.get("edge_on_singular", True):
        return np.zeros(sin_alpha.shape, dtype=bool)
    density = np.asarray(p)[..., model.parameter_names.index("rho")]
    return (np.abs(sin_alpha) < tolerance) & (density[..., None] > 0)


def _is_cylinder(model, p, edge_on: np.ndarray, index: tuple) -> bool:
    """Whether the boom at ``index`` (batch indices..., boom) of the mask ``edge_on`` is a cylinder."""
    name = f"shape_{index[-1] + 1}"
    if name not in model.parameter_names:  # planar models, spatial models without cylinders
        return False
    shape = np.broadcast_to(np.asarray(p)[..., model.parameter_names.index(name)], edge_on.shape[:-1])
    return bool(shape[index[:-1]] == 1)


def check_not_edge_on(model, q, qd, p) -> None:
    """Raise :class:`EdgeOnError` naming the boom if one is edge-on while ρ > 0 (see :func:`edge_on_booms`).

    Parameters
    ----------
    model : Model
        A loaded model (:func:`flexaero_sym.load_model`).
    q : array_like, shape (..., n)
        Angles θ_b, θ_1..θ_N, rad.
    qd : array_like, shape (..., n)
        Angular rates, rad/s.
    p : array_like, shape (..., n_params)
        Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
    """
    edge_on = edge_on_booms(model, q, qd, p)
    if np.any(edge_on):
        index = tuple(np.argwhere(edge_on)[0])
        boom = int(index[-1])
        alpha = model.boom_flow_angle(q, qd, p)[index]
        if _is_cylinder(model, p, edge_on, index):
            # A cylinder boom's flow angle is the wind's angle to its axis: sin = |w_perp|.
            raise EdgeOnError(
                f"booms[{boom}].shape (boom {boom + 1}): the cylinder boom is in axial flow (the wind "
                f"along its axis, angle {np.degrees(alpha):.6g} deg); the direction of its cross-flow "
                "force is undefined there (w_perp / |w_perp|) and it cannot be linearized. Turn the "
                "boom off the wind (its neutral_angle or elevation), or set atmosphere.density = 0 "
                "for free space.")
        if model.kind == "spatial":
            # In 3-D the plate's normal n depends on the azimuth, the elevation and the plate roll.
            raise EdgeOnError(
                f"booms[{boom}] (boom {boom + 1}): the plate is edge-on to the flow (sin alpha = w.n = 0, "
                f"flow angle {np.degrees(alpha):.6g} deg); the flat-plate aerodynamics has a kink there "
                "(|sin alpha|) and cannot be linearized. Turn the plate off edge-on (its neutral_angle, "
                "elevation or plate_roll), or set atmosphere.density = 0 for free space.")
        raise EdgeOnError(
            f"booms[{boom}].neutral_angle (boom {boom + 1}): the boom is edge-on to the flow "
            f"(flow angle {np.degrees(alpha):.6g} deg); the flat-plate aerodynamics "
            "has a kink there (|sin alpha|) and cannot be linearized. Move the boom off 0/180 deg, "
            "or set atmosphere.density = 0 for free space.")


def _spd_inverse(mass: np.ndarray) -> np.ndarray:
    """Inverse of a stack (..., n, n) of symmetric positive definite matrices.

    Cholesky ``M = L Lᵀ``, ``X = L⁻¹`` and ``M⁻¹ = Xᵀ X`` written entry by entry, each
    entry one NumPy operation over the whole stack (batch axis contiguous). For the tiny
    mass matrices here (n = N + 1) LAPACK through ``np.linalg.solve``/``inv`` is dominated
    by its per-matrix and per-right-hand-side overhead: for 20 000 matrices, 1.0 ms here
    against 7.0 ms for ``np.linalg.inv`` (n = 3), 5.2 against 14-18 ms (n = 5), 55 against
    80 ms (n = 13), measured with one BLAS thread. Raises ``LinAlgError`` for a
    non-positive pivot (NaN propagates, as with LAPACK).
    """
    n = mass.shape[-1]
    a = np.array(np.moveaxis(mass, (-2, -1), (0, 1)), dtype=np.float64, order="C")
    L = [[None] * n for _ in range(n)]
    rdiag = [None] * n
    for j in range(n):
        s = a[j, j]
        for k in range(j):
            s = s - L[j][k] * L[j][k]
        if np.any(s <= 0):
            raise np.linalg.LinAlgError("mass matrix is not positive definite")
        rdiag[j] = 1.0 / np.sqrt(s)
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k]
            L[i][j] = s * rdiag[j]
    X = [[None] * n for _ in range(n)]  # L⁻¹, lower triangular
    for j in range(n):
        X[j][j] = rdiag[j]
        for i in range(j + 1, n):
            s = L[i][j] * X[j][j]
            for k in range(j + 1, i):
                s = s + L[i][k] * X[k][j]
            X[i][j] = -s * rdiag[i]
    out = np.empty(mass.shape)
    for i in range(n):
        for j in range(i + 1):
            s = X[i][i] * X[i][j]
            for k in range(i + 1, n):
                s = s + X[k][i] * X[k][j]
            out[..., i, j] = s
            out[..., j, i] = s
    return out


def assemble_fused(model, q, p, out=None, sin_alpha=None) -> LinearModel:
    """Linear model about angles ``q`` (rates zero, θ̈_op = M⁻¹ f) from the fused kernel.

    Parameters
    ----------
    model : Model
        A loaded model whose manifest lists the fused ``linearization`` kernel.
    q : array_like, shape (..., n)
        Operating-point angles θ_b, θ_1..θ_N, rad.
    p : array_like, shape (..., n_params)
        Parameter vector(s) (:meth:`Model.parameter_array`).
    out : (A, B, F0), optional
        Arrays the kernel writes into (as :meth:`Model.linearization`); the linear model
        holds them.
    sin_alpha : ndarray, shape (..., N), optional
        Array the kernel also writes each boom's ``sin α`` into (:meth:`Model.linearization`).

    Returns
    -------
    LinearModel

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> p = model.parameter_array(fx.default_config())
    >>> fused, separate = assemble_fused(model, np.zeros(3), p), assemble(model, np.zeros(3), p)
    >>> bool(np.allclose(fused.A, separate.A, rtol=1e-12, atol=0.0))
    True
    """
    q, p = np.asarray(q, dtype=np.float64), np.asarray(p, dtype=np.float64)
    batch = np.broadcast_shapes(q.shape[:-1], p.shape[:-1])
    q = np.broadcast_to(q, batch + q.shape[-1:])
    A, B, F0 = model.linearization(q, p, out, sin_alpha=sin_alpha)
    x_op = np.concatenate([q, np.zeros_like(q)], axis=-1)
    return LinearModel(A, B, F0, x_op, model.state_names, input_names=model.input_names, held=held_angles(model))


def assemble_neutral_off_edge(model, p, out=None) -> tuple[np.ndarray, LinearModel | None]:
    """The points of ``p`` that are not edge-on at the neutral point, and their linear models.

    Where the fused kernel writes ``sin α`` (:meth:`Model.fused_outputs`), one pass: every
    point is linearized and the edge-on ones (the test of :func:`edge_on_booms` on that
    ``sin α``) are dropped after, which saves a sweep the separate pass over the geometry
    (``boom_flow_angle``) and its ``atan2``. Otherwise the edge-on test comes first and the
    other points are linearized (:func:`assemble_neutral`). The two ``sin α`` agree to
    round-off, so the routes differ only for a boom within round-off of the tolerance.

    Parameters
    ----------
    model : Model
        A loaded model (:func:`flexaero_sym.load_model`).
    p : array_like, shape (P, n_params)
        Parameter vectors (:meth:`Model.parameter_array`).
    out : (A, B, F0, sin_alpha), optional
        Arrays for all P points (shapes as :meth:`Model.linearization`) that the kernel
        writes into; the linear model holds their leading rows where no point is edge-on.

    Returns
    -------
    ok : ndarray of bool, shape (P,)
        The points not edge-on.
    lin : LinearModel or None
        The linear models of ``p[ok]`` (``None`` when every point is edge-on).

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> model = fx.load_model(2)
    >>> cfg = fx.default_config()
    >>> p = np.stack([model.parameter_array(cfg.with_values({"booms[0].neutral_angle": angle}))
    ...               for angle in (30.0, 180.0)])
    >>> ok, lin = assemble_neutral_off_edge(model, p)
    >>> ok.tolist(), lin.A.shape
    ([True, False], (1, 6, 6))
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.zeros(p.shape[:-1] + (model.n_q,))
    fused = "linearization" in model.manifest_functions and "sin_alpha" in model.fused_outputs("linearization")
    if not fused:
        ok = ~edge_on_booms(model, q, q, p).any(axis=-1)
        count = int(ok.sum())
        arrays = None if out is None else tuple(array[:count] for array in out[:3])
        return ok, assemble_neutral(model, p if count == len(ok) else p[ok], arrays) if count else None
    sin_alpha = np.empty(p.shape[:-1] + (model.n_booms,)) if out is None else out[3]
    lin = assemble_fused(model, q, p, None if out is None else out[:3], sin_alpha=sin_alpha)
    ok = ~_edge_on(model, sin_alpha, p, EDGE_ON_TOLERANCE).any(axis=-1)
    if ok.all():
        return ok, lin
    return ok, lin.select(ok) if ok.any() else None


def assemble_neutral(model, p, out=None) -> LinearModel:
    """Linear model about the neutral point (θ = 0, θ̇ = 0) of packed parameter vectors ``p``.

    The fused kernel where the model has it (:func:`assemble_fused`), else the separate
    kernels (:func:`assemble`; models generated before the fused kernels). No edge-on test:
    :meth:`Model.linearize` makes it first, a sweep masks the edge-on points
    (:func:`edge_on_booms`) and passes the others.

    Parameters
    ----------
    model : Model
        A loaded model (:func:`flexaero_sym.load_model`).
    p : array_like, shape (..., n_params)
        Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
    out : (A, B, F0), optional
        Arrays the fused kernel writes into (a sweep reuses them between chunks); the
        separate kernels allocate their own.

    Returns
    -------
    LinearModel

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> model = fx.load_model(2)
    >>> bool((assemble_neutral(model, model.parameter_array(cfg)).A == model.linearize(cfg).A).all())
    True
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.zeros(p.shape[:-1] + (model.n_q,))
    return assemble_fused(model, q, p, out) if "linearization" in model.manifest_functions else assemble(model, q, p)


def assemble(model, q, p, qdd=None) -> LinearModel:
    """Linear model about angles ``q`` (rates zero) for parameter array ``p``.

    Parameters
    ----------
    model : Model
        A loaded model (:func:`flexaero_sym.load_model`).
    q : array_like, shape (..., n)
        Angles θ_b, θ_1..θ_N, rad.
    p : array_like, shape (..., n_params)
        Parameter vector(s) in the manifest's order (:meth:`Model.parameter_array`).
    qdd : array_like or None
        θ̈ at the operating point (None: ``M⁻¹ f`` at ``q``).
    """
    batch = np.broadcast_shapes(q.shape[:-1], p.shape[:-1])
    q = np.broadcast_to(q, batch + q.shape[-1:])
    qd = np.zeros_like(q)
    inputs = model.input_names
    u = np.zeros(batch) if model.kind == "planar" else np.zeros(batch + (len(inputs),))
    mass = model.mass_matrix(q, p)
    # One Cholesky factorization for every right-hand side (see _spd_inverse).
    inv_mass = _spd_inverse(mass)
    f = model.forcing(q, qd, u, p)
    if qdd is None:
        qdd = np.matmul(inv_mass, f[..., None])[..., 0]
    stiffness = model.jacobian_q(q, qd, qdd, u, p)
    damping = model.jacobian_qd(q, qd, p)
    control = model.jacobian_u(q, p)
    if control.ndim == len(batch) + 1:  # one input: the planar kernel returns a column (..., n)
        control = control[..., None]
    n = q.shape[-1]
    A = np.zeros(batch + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    np.matmul(inv_mass, stiffness, out=A[..., n:, :n])
    np.matmul(inv_mass, damping, out=A[..., n:, n:])
    B = np.zeros(batch + (2 * n, control.shape[-1]))
    np.matmul(inv_mass, control, out=B[..., n:, :])
    F0 = np.zeros(batch + (2 * n,))
    F0[..., n:] = qdd
    x_op = np.concatenate([q, qd], axis=-1)
    return LinearModel(A, B, F0, x_op, model.state_names, input_names=inputs, held=held_angles(model))
