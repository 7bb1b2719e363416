"""Model evaluations of a configuration moved along a few configuration paths, counted.

One *evaluation* is one linearization and eigen-solve of one point: a stacked batch of k
points counts k, a finite-difference gradient over d paths counts 2d more. The design
routines (onsets, boundaries, optimization) go through an :class:`Evaluator`, so the
counts they report are the model's work, honestly.

The critical eigenvalue is the one that attains the spectral abscissa as
:func:`flexaero_sym.model.linear.max_real_part` defines it: the spatial model's neutral roll (an
eigenvalue 0 wherever roll's column of A vanishes) is left out, any other eigenvalue 0
(a free hub in free space) counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, InvalidInputError
from ..model.linear import NEUTRAL_RTOL, assemble, assemble_fused, edge_on_booms, held_angles
from ..model.models import model_for
from ..analysis.eigen_perturbation import differentiated_rows, eigenvalue_derivatives

#: Relative finite-difference step (of the box width, or of |value|) where no ∂/∂p kernel exists.
FD_RELATIVE_STEP = 1e-6
#: An eigenvalue whose imaginary part is below this fraction of the spectral radius is real.
REAL_RTOL = 1e-10


def counted(eigenvalues: np.ndarray, neutral: int = 0) -> np.ndarray:
    """Mask of the eigenvalues the spectral abscissa counts (as :func:`flexaero_sym.model.linear.max_real_part`).

    Up to ``neutral`` eigenvalues of smallest modulus are left out, each only if it is 0
    to round-off (``|λ| ≤ NEUTRAL_RTOL max |λ|``): the spatial model's neutral roll.

    Parameters
    ----------
    eigenvalues : ndarray, shape (..., n)
        Spectra, one per row.
    neutral : int
        How many zero eigenvalues may be left out (``len(LinearModel.held)``).

    Examples
    --------
    >>> import numpy as np
    >>> counted(np.array([-1.0, 1e-18, -0.1 + 2j]), neutral=1).tolist()
    [True, False, True]
    """
    lam = np.asarray(eigenvalues)
    keep = np.ones(lam.shape, dtype=bool)
    if neutral:
        size = np.abs(lam)
        order = np.argsort(size, axis=-1)[..., :neutral]
        zero = np.take_along_axis(size, order, axis=-1) <= NEUTRAL_RTOL * size.max(axis=-1, keepdims=True)
        np.put_along_axis(keep, order, ~zero, axis=-1)
    return keep


def critical_index(eigenvalues: np.ndarray, neutral: int = 0) -> np.ndarray:
    """Index of the eigenvalue attaining the spectral abscissa (Im ≥ 0 member of a pair).

    The same eigenvalues count as in :func:`flexaero_sym.model.linear.max_real_part` (see :func:`counted`).

    Parameters
    ----------
    eigenvalues : ndarray, shape (..., n)
        Spectra, one per row.
    neutral : int
        How many zero eigenvalues may be left out (``len(LinearModel.held)``).

    Examples
    --------
    >>> import numpy as np
    >>> int(critical_index(np.array([-1.0, 1e-18, -0.1 - 2j, -0.1 + 2j]), neutral=1))
    3
    """
    lam = np.asarray(eigenvalues)
    real = np.where(counted(lam, neutral), np.real(lam), -np.inf)
    top = real.max(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):  # a row of an edge-on point is all −inf
        tie = np.abs(real - top) <= 1e-14 + 1e-12 * np.abs(top)
    # Among the tied (a conjugate pair) take the member with the larger imaginary part.
    score = np.where(tie, np.imag(lam), -np.inf)
    return np.argmax(score, axis=-1)


def is_real(eigenvalue, scale) -> np.ndarray:
    """Whether an eigenvalue is real (a divergence) rather than one of a complex pair (flutter).

    Parameters
    ----------
    eigenvalue : complex or ndarray
        The critical eigenvalue(s).
    scale : float or ndarray
        The spectral radius of each point.
    """
    return np.abs(np.imag(eigenvalue)) <= REAL_RTOL * np.maximum(scale, 1e-300)


@dataclass(frozen=True)
class Critical:
    """The critical eigenvalue of one point, every eigenvalue and their gradients along the paths.

    Attributes
    ----------
    eigenvalue : complex
        The eigenvalue attaining the spectral abscissa (Im ≥ 0 member of a pair).
    gradient : ndarray, shape (d,), complex
        Its ∂λ/∂v_j, configuration units.
    scale : float
        The spectral radius of the point.
    eigenvalues : ndarray, shape (2n,)
    gradients : ndarray, shape (2n, d), complex
    neutral : int
        How many zero eigenvalues are left out (the spatial model's neutral roll).
    perturbed : ndarray, shape (2d, 2n), optional
        Without ∂/∂p kernels (``gradients`` is then None): the spectra at ``v + h e_j``, then
        ``v − h e_j``, from which the crossing functions are differenced.
    steps : ndarray, shape (d,), optional
        The steps ``h`` of ``perturbed``.
    """

    eigenvalue: complex
    gradient: np.ndarray
    scale: float
    eigenvalues: np.ndarray
    gradients: np.ndarray | None
    neutral: int = 0
    perturbed: np.ndarray | None = None
    steps: np.ndarray | None = None

    @property
    def kind(self) -> str:
        """``"divergence"`` (a real eigenvalue) or ``"flutter"`` (a complex pair)."""
        return "divergence" if is_real(self.eigenvalue, self.scale) else "flutter"

    def crossing_function(self, kind: str):
        """A smooth function whose zero is the crossing of that kind, and its gradient.

        ``"flutter"``: Re λ of the critical pair (α itself). ``"divergence"``:
        ``−Re(λ_a λ_b) / |λ_b|`` over the two counted eigenvalues of smallest modulus,
        ``|λ_a| ≤ |λ_b|`` (λ_a the one through zero). It equals α where λ_a is real and
        critical, and stays smooth where λ_a meets its neighbour and the two turn complex
        (α = max Re λ has a square-root branch there: the lightly damped pitch pair
        λ² + cλ + k = 0 near k = 0, on which Newton's method on α fails); its sign is
        α's near the crossing (``−|λ|`` on the stable side where the pair is complex).

        Parameters
        ----------
        kind : {"divergence", "flutter"}
            The crossing sought.
        """
        if kind == "flutter":
            return self.eigenvalue.real, self.gradient.real
        if self.perturbed is not None:
            return self._divergence_by_differences()
        keep = np.flatnonzero(counted(self.eigenvalues, self.neutral))
        a, b = keep[np.argsort(np.abs(self.eigenvalues[keep]))[:2]]
        la, lb = self.eigenvalues[a], self.eigenvalues[b]
        size = max(abs(lb), 1e-300)
        value = -(la * lb).real / size
        gradient = -(lb * self.gradients[a] + la * self.gradients[b]).real / size
        return value, gradient

    def _divergence_by_differences(self):
        """The divergence function from differences, where no eigenvalue gradients exist.

        The product of the counted eigenvalues is a smooth function of A (a coefficient of
        its characteristic polynomial once the structural zeros are left out) and vanishes
        exactly where a real eigenvalue does, however many others sit near zero (the spatial
        model's slow drift modes make pairing eigenvalues unreliable). Its sign is made α's
        by ``−(−1)^r`` (r real eigenvalues at this point, all but the crossing one negative
        near a crossing) and its size α's by dividing by the other moduli; both factors are
        this point's, shared by the differences, so Newton's step is that of the smooth product.
        """
        lam = self.eigenvalues
        keep = counted(lam, self.neutral)
        real = int(np.count_nonzero(is_real(lam[keep], self.scale)))
        smallest = np.min(np.abs(lam[keep]))
        log_norm = np.sum(np.log(np.abs(lam[keep]))) - np.log(max(smallest, 1e-300))
        sign = -(-1.0) ** real

        def scaled_product(spectrum):
            kept = spectrum[counted(spectrum, self.neutral)]
            return sign * np.exp(np.sum(np.log(kept.astype(complex))) - log_norm).real

        d = len(self.steps)
        values = np.array([scaled_product(p) for p in self.perturbed])
        return scaled_product(lam), (values[:d] - values[d:]) / (2 * self.steps)


class Evaluator:
    """A configuration moved along ``paths``: batched spectra and exact (or FD) gradients, counted.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration (no array values, no orbit: take ``cfg.at_time(t, frozen=True)``).
    paths : sequence of str
        Configuration paths (as :meth:`Config.with_values` takes them).
    backend : {"c", "numpy"}, optional
        Kernel backend.
    widths : sequence of float, optional
        Typical range of each path (the finite-difference step is ``FD_RELATIVE_STEP`` of it).

    Attributes
    ----------
    evaluations : int
        Points linearized and eigen-solved so far (a gradient by finite differences adds 2d).
    derivative : str
        ``"exact"`` (the generated ∂/∂p kernels and eigenvector perturbation) or
        ``"finite_difference"`` (central differences of the generated kernels: the spatial
        model has no ∂/∂p kernels; the flight condition is not differentiated).
    """

    def __init__(self, cfg, paths, backend=None, widths=None):
        self.cfg = cfg.require_single("design")
        self.paths = tuple(paths)
        if not self.paths:
            raise InvalidInputError("paths: give at least one configuration path")
        self.model = model_for(cfg, backend)
        self.backend = backend
        self.neutral = len(held_angles(self.model))
        self.nominal = np.array([_numeric(cfg, p) for p in self.paths])
        widths = np.maximum(np.abs(self.nominal), 1.0) if widths is None else np.asarray(widths, dtype=float)
        self.fd_steps = FD_RELATIVE_STEP * widths
        self.evaluations = 0
        self._jacobian = self._packing_jacobian()
        self.derivative = "exact" if self._exact_rows() is not None else "finite_difference"

    # ------------------------------------------------------------------ configurations

    def config(self, values) -> object:
        """The configuration at ``values`` (shape (d,) or (k, d): a batch).

        Parameters
        ----------
        values : array_like
            Values of the paths, in configuration units.
        """
        values = np.asarray(values, dtype=float)
        return self.cfg.with_values({p: (values[..., j] if values.ndim > 1 else float(values[j]))
                                     for j, p in enumerate(self.paths)})

    def _packing_jacobian(self) -> np.ndarray:
        """∂p/∂v (raw model units): the packing is affine in each path (a unit factor and a
        sign, or one value set on several booms), so one difference is exact to rounding."""
        # From the configuration as the paths set it (a pair's second boom may be stored as
        # 225° in the file and set to −135° by "pair.neutral_angle").
        base = self.model.parameter_array(self.config(self.nominal))
        columns = []
        for j in range(len(self.paths)):
            step = np.zeros(len(self.paths))
            step[j] = 1e-3 * max(abs(self.nominal[j]), 1.0)
            try:
                moved = self.model.parameter_array(self.config(self.nominal + step))
            except ConfigError:  # at a bound of the schema: step the other way
                step = -step
                moved = self.model.parameter_array(self.config(self.nominal + step))
            columns.append((moved - base) / step[j])
        return np.stack(columns, axis=-1)  # (n_params, d)

    def _exact_rows(self):
        """Which sensitivity columns carry the paths, or None where a moved parameter has no ∂/∂p kernel."""
        if self.model.kind != "planar" or not self.model.manifest.get("sensitivities"):
            return None
        rows = differentiated_rows(self.model)
        moved = np.flatnonzero(np.any(self._jacobian != 0, axis=1))
        return rows if set(moved.tolist()) <= set(rows) else None

    # ------------------------------------------------------------------ batches

    def linear(self, values):
        """Stacked linear models at a batch of points (k, d), and the mask of points evaluated.

        Edge-on points (the flat plate's kink) are not linearized: their mask entry is False.

        Parameters
        ----------
        values : array_like, shape (k, d)
            Points, in configuration units.
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        p = self.model.parameter_array(self.config(values) if len(values) > 1 else self.config(values[0]))
        p = p.reshape(len(values), -1)
        q = np.zeros((len(values), self.model.n_q))
        ok = ~np.any(edge_on_booms(self.model, q, q, p), axis=-1)
        self.evaluations += int(ok.sum())
        build = assemble_fused if "linearization" in self.model.manifest_functions else assemble
        return build(self.model, q[ok], p[ok]), ok

    def spectra(self, values) -> np.ndarray:
        """Eigenvalues (k, 2n) at a batch of points; NaN rows at edge-on points.

        Parameters
        ----------
        values : array_like, shape (k, d)
            Points, in configuration units.
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        lin, ok = self.linear(values)
        out = np.full((len(values), lin.n_states), np.nan + 0j)
        if ok.any():
            out[ok] = lin.eigenvalues()
        return out

    def scan(self, values):
        """Spectral abscissa α, the critical eigenvalue and the spectral radius at a batch of points.

        NaN at edge-on points (not linearized).

        Parameters
        ----------
        values : array_like, shape (k, d)
            Points, in configuration units.
        """
        lam = self.spectra(values)
        index = critical_index(np.nan_to_num(lam, nan=-np.inf), self.neutral)
        critical = np.take_along_axis(lam, index[:, None], axis=-1)[:, 0]
        bad = np.isnan(lam).any(axis=-1)
        critical = np.where(bad, np.nan, critical)
        return critical.real, critical, np.abs(lam).max(axis=-1)

    def abscissa(self, values) -> np.ndarray:
        """Spectral abscissa α (without the neutral eigenvalues) at a batch of points; NaN when edge-on.

        Parameters
        ----------
        values : array_like, shape (k, d)
            Points, in configuration units.
        """
        return self.scan(values)[0]

    # ------------------------------------------------------------------ one point

    def sensitivities(self, values):
        """Every eigenvalue at one point and its gradient ∂λ/∂v along the paths.

        Exact where the paths move only parameters with ∂/∂p kernels (one evaluation);
        otherwise central differences of the kernels, each eigenvalue followed to the nearest
        one in the moved spectra (1 + 2d evaluations).

        Parameters
        ----------
        values : array_like, shape (d,)
            The point, in configuration units.

        Returns
        -------
        eigenvalues : ndarray, shape (2n,)
            Sorted by real, then imaginary part.
        gradients : ndarray, shape (2n, d), complex
            ``gradients[i, j] = ∂λ_i/∂v_j`` in configuration units.
        """
        values = np.asarray(values, dtype=float)
        rows = self._exact_rows()
        if rows is not None:
            result = eigenvalue_derivatives(self.model, self.model.parameter_array(self.config(values)))
            self.evaluations += 1
            # ∂λ/∂p (raw model units) times the packing Jacobian ∂p/∂v: ∂λ/∂v along the paths.
            return result.eigenvalues, result.derivatives @ self._jacobian[rows]
        lam, perturbed = self.perturbed_spectra(values)
        d = len(self.paths)

        def follow(rows):
            return np.array([row[np.argmin(np.abs(row[None, :] - lam[:, None]), axis=1)] for row in rows])

        gradients = (follow(perturbed[:d]) - follow(perturbed[d:])).T / (2 * self.fd_steps)
        return lam, gradients

    def perturbed_spectra(self, values):
        """The spectrum at one point and at ``v ± h e_j`` (one stacked batch of 1 + 2d points).

        Parameters
        ----------
        values : array_like, shape (d,)
            The point, in configuration units.

        Returns
        -------
        eigenvalues : ndarray, shape (2n,)
        perturbed : ndarray, shape (2d, 2n)
            At ``v + h e_j`` (first d rows), then ``v − h e_j``.
        """
        values = np.asarray(values, dtype=float)
        steps = np.diag(self.fd_steps)
        lam_all = self.spectra(np.vstack([values, values + steps, values - steps]))
        return lam_all[0], lam_all[1:]

    def critical(self, values) -> Critical:
        """The critical eigenvalue at one point and its gradient (see :meth:`sensitivities`).

        Parameters
        ----------
        values : array_like, shape (d,)
            The point, in configuration units.
        """
        if self.derivative == "exact":
            lam, gradients = self.sensitivities(values)
            i = int(critical_index(lam, self.neutral))
            return Critical(complex(lam[i]), gradients[i], float(np.abs(lam).max()), lam, gradients, self.neutral)
        lam, perturbed = self.perturbed_spectra(values)
        i = int(critical_index(lam, self.neutral))
        d = len(self.paths)
        # the critical eigenvalue's own difference: α's gradient where it is smooth
        follow = np.array([row[np.argmin(np.abs(row - lam[i]))] for row in perturbed])
        gradient = (follow[:d] - follow[d:]) / (2 * self.fd_steps)
        return Critical(complex(lam[i]), gradient, float(np.abs(lam).max()), lam, None, self.neutral,
                        perturbed, self.fd_steps)


def _numeric(cfg, path: str) -> float:
    """The configuration's number at a path (a broad path: its first boom's), or an error naming it."""
    value = cfg.value(_resolved_path(cfg, path))
    try:
        return float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{path}: not a single number ({value!r}); give a numeric path "
                                "(a vector entry such as 'body.aero_center[0]')") from None


def _resolved_path(cfg, path: str) -> str:
    """The path of one resolved value that a broad path sets (its first boom)."""
    if path.startswith("boom_defaults."):
        return "booms[0]." + path[len("boom_defaults."):]
    if path.startswith("pair."):
        return "booms[0]." + path[len("pair."):]
    return path
