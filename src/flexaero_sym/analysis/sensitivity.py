"""Eigenvalue sensitivities ∂λ/∂p for every craft parameter (the paper's future work).

The flight-condition inputs of a pass (``flight.*``) are not differentiated.

From the generated ∂/∂p kernels (symbolic Jacobians of M, f and the linearization pieces)
and first-order eigenvalue perturbation theory, ``dλ = wᴴ dA v / (wᴴ v)`` with right and
left eigenvectors ``v``, ``w`` — no finite differences. At the neutral operating point the
operating acceleration ``θ̈_op = M⁻¹f`` depends on the parameters too, and ``∂E/∂θ`` depends
on ``θ̈_op`` through ``−∂M/∂θ``; both chains are included.

Sensitivities of a repeated (defective or semisimple) eigenvalue are not defined; the
result flags eigenvalues closer than ``1e-9 ‖A‖`` to another.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ..errors import InvalidInputError
from ..model.linear import check_not_edge_on
from ..model.models import model_for

# Typical scale of a parameter whose value is 0 (aero centre, lift coefficients): the
# ranking multiplies ∂λ/∂p by max(|p|, this) so such parameters are not ranked as zero.
ZERO_VALUE_SCALE = {"m": 1.0, "1": 1.0, "1/rad": 1.0, "deg": 1.0}


@dataclass(frozen=True)
class SensitivityResult:
    """∂λ_i/∂p_k of one configuration, in configuration units (angles per degree).

    Attributes
    ----------
    eigenvalues : ndarray, shape (n,)
        Eigenvalues of A (sorted by real part, then imaginary part).
    derivatives : ndarray, shape (n, n_params), complex
        ``derivatives[i, k] = ∂λ_i / ∂p_k``.
    paths, units : tuple of str
        Configuration path and configuration unit of each parameter.
    values : ndarray, shape (n_params,)
        Parameter values in configuration units.
    repeated : ndarray of bool, shape (n,)
        Eigenvalues too close to another for a first-order sensitivity.
    """

    eigenvalues: np.ndarray
    derivatives: np.ndarray
    paths: tuple
    units: tuple
    values: np.ndarray
    repeated: np.ndarray

    @property
    def least_stable(self) -> int:
        """Index of the eigenvalue with the largest real part (Im ≥ 0 member of a pair)."""
        top = self.eigenvalues.real.max()
        candidates = np.flatnonzero(np.isclose(self.eigenvalues.real, top, rtol=0, atol=1e-14 + 1e-12 * abs(top)))
        return int(candidates[np.argmax(self.eigenvalues.imag[candidates])])

    def scaled(self, index: int | None = None) -> np.ndarray:
        """∂Re λ/∂p × ``max(|p|, typical scale)``: the change of Re λ for a 100 % change of p.

        Parameters
        ----------
        index : int or None
            Eigenvalue index (None: the least stable).
        """
        index = self.least_stable if index is None else index
        floor = np.array([ZERO_VALUE_SCALE.get(u, 0.0) for u in self.units])
        return self.derivatives[index].real * np.maximum(np.abs(self.values), floor)

    def ranking(self, index: int | None = None) -> list[dict]:
        """Parameters ranked by their effect on one eigenvalue (default: the least stable).

        Parameters
        ----------
        index : int or None
            Eigenvalue index (None: the least stable).
        """
        index = self.least_stable if index is None else index
        scaled = self.scaled(index)
        order = np.argsort(-np.abs(scaled), kind="stable")
        return [{
            "path": self.paths[k], "value": float(self.values[k]), "unit": self.units[k],
            "d_real": float(self.derivatives[index, k].real), "d_imag": float(self.derivatives[index, k].imag),
            "scaled_real": float(scaled[k]),
        } for k in order]

    def to_json(self, index: int | None = None) -> dict:
        """The eigenvalues and the ranking as plain JSON types.

        Parameters
        ----------
        index : int or None
            Eigenvalue index of the ranking (None: the least stable).
        """
        index = self.least_stable if index is None else index
        return {
            "eigenvalue": [float(self.eigenvalues[index].real), float(self.eigenvalues[index].imag)],
            "eigenvalue_index": index,
            "repeated": bool(self.repeated[index]),
            "parameters": self.ranking(index),
        }


def eigenvalue_sensitivities(cfg, backend: str | None = None) -> SensitivityResult:
    """∂λ/∂p of the neutral-point linear model for every configuration parameter.

    Parameters
    ----------
    cfg : flexaero_sym.config.configuration.Config
        One configuration (no array values).
    backend : {"c", "numpy"}, optional
        Kernel backend (default: C where a compiler exists, else NumPy; see
        :func:`flexaero_sym.model.kernels.default_backend`).

    Returns
    -------
    SensitivityResult

    Raises
    ------
    ValueError
        For a batched configuration, or a model generated without the ∂/∂p kernels.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> result = fx.eigenvalue_sensitivities(fx.default_config())
    >>> result.ranking()[0]["path"]  # doctest: +SKIP
    'booms[0].damping'
    """
    cfg.require_single("eigenvalue_sensitivities")
    model = model_for(cfg, backend)
    if model.kind == "spatial":
        raise InvalidInputError("eigenvalue_sensitivities: the spatial model is generated without the d/dp kernels "
                                "(they would multiply its derive and compile time); use finite differences of "
                                "fx.sweep over the parameter instead")
    if not model.manifest.get("sensitivities"):
        raise InvalidInputError(
            f"{model.directory} was generated without the d/dp kernels; regenerate with "
            f"`flexaero generate --booms {model.n_booms} --sensitivities`")
    p = model.parameter_array(cfg)
    n = model.n_q
    q = np.zeros(n)
    zero = np.zeros(n)
    check_not_edge_on(model, q, zero, p)
    mass = model.mass_matrix(q, p)
    qdd = np.linalg.solve(mass, model.forcing(q, zero, 0.0, p))
    stiffness = model.jacobian_q(q, zero, qdd, 0.0, p)
    damping = model.jacobian_qd(q, zero, p)
    d_mass = model.call("mass_matrix_dp", q, p)  # (k, n, n)
    d_forcing = model.call("forcing_dp", q, zero, 0.0, p)  # (k, n)
    d_stiffness = model.call("jacobian_q_dp", q, zero, qdd, 0.0, p)  # (k, n, n), θ̈ fixed
    d_damping = model.call("jacobian_qd_dp", q, zero, p)
    mass_dq = model.call("mass_matrix_dq", q, p)  # [l, j, k] = ∂M_jk/∂θ_l

    # One batched solve per quantity for all parameters at once (a loop of per-parameter
    # solves costs most of the time for these small matrices).
    X = np.linalg.solve(mass, stiffness)
    Y = np.linalg.solve(mass, damping)
    # θ̈_op moves with p: dθ̈ = M⁻¹(∂f/∂p − ∂M/∂p θ̈); ∂K[j, l]/∂θ̈_k = −∂M_jk/∂θ_l.
    d_qdd = np.linalg.solve(mass, (d_forcing - d_mass @ qdd).T).T  # (k, n)
    d_stiffness_total = d_stiffness - np.einsum("ljk,pk->pjl", mass_dq, d_qdd)
    dX = np.linalg.solve(mass[None], d_stiffness_total - d_mass @ X)
    dY = np.linalg.solve(mass[None], d_damping - d_mass @ Y)

    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = X
    A[n:, n:] = Y
    eigenvalues, left, right = scipy.linalg.eig(A, left=True, right=True)
    order = np.lexsort((eigenvalues.imag, eigenvalues.real))
    eigenvalues, left, right = eigenvalues[order], left[:, order], right[:, order]
    # wᴴ dA v with dA = [[0, 0], [dX, dY]]
    top, bottom = right[:n], right[n:]
    numerator = np.einsum("ai,pab,bi->ip", left[n:].conj(), dX, top) + \
        np.einsum("ai,pab,bi->ip", left[n:].conj(), dY, bottom)
    derivatives = numerator / np.einsum("ai,ai->i", left.conj(), right)[:, None]

    gaps = np.abs(eigenvalues[:, None] - eigenvalues[None, :])
    np.fill_diagonal(gaps, np.inf)
    repeated = gaps.min(axis=1) < 1e-9 * np.linalg.norm(A, 2)
    # The ∂/∂p kernels cover the craft's parameters, not the flight condition of a pass
    # (manifest "sensitivity_parameters"): map them by name.
    differentiated = set(model.manifest["sensitivity_parameters"])
    units, values, paths, per_config_unit = [], [], [], []
    for row, value in zip(model.parameters, p):
        if row["symbol"] not in differentiated:
            continue
        degrees = row["config_unit"] == "deg" and row["unit"] == "rad"
        per_config_unit.append(np.pi / 180 if degrees else 1.0)
        values.append(np.degrees(value) if degrees else value)
        units.append(row["config_unit"])
        paths.append(row["path"])
    derivatives = derivatives * np.array(per_config_unit)[None, :]
    return SensitivityResult(eigenvalues, derivatives, tuple(paths), tuple(units), np.array(values), repeated)
