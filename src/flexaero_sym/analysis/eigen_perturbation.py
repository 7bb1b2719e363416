"""∂λ/∂p of a planar model's neutral-point A from its generated ∂/∂p kernels, by eigenvalue perturbation.

First-order perturbation theory gives ``∂λ_i/∂p = w_iᴴ (∂A/∂p) v_i / (w_iᴴ v_i)`` with right
and left eigenvectors ``v_i``, ``w_i``: exact derivatives, no finite differences. ``∂A/∂p``
comes from the symbolic Jacobians the generator emits (``mass_matrix_dp``, ``forcing_dp``,
``jacobian_q_dp``, ``jacobian_qd_dp``, ``mass_matrix_dq``; docs/theory/derivation.md). At the
neutral operating point the operating acceleration ``θ̈_op = M⁻¹f`` depends on p too, and
``∂E/∂θ`` depends on ``θ̈_op`` through ``−∂M/∂θ``: both chains are included.

This module works on a model and its raw parameter array only, in the model's units; the
configuration-level ranking (paths, configuration units) is
:func:`flexaero_sym.eigenvalue_sensitivities`, and the design tools use it along their paths.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.default_config()
>>> model = fx.model_for(cfg)
>>> result = eigenvalue_derivatives(model, model.parameter_array(cfg))
>>> result.derivatives.shape == (2 * model.n_q, len(differentiated_rows(model)))
True
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..model.linear import check_not_edge_on

__all__ = ["EigenvalueDerivatives", "differentiated_rows", "eigenvalue_derivatives"]

#: Eigenvalues closer than this share of ‖A‖₂ to another are flagged as repeated.
REPEATED_RTOL = 1e-9


class EigenvalueDerivatives(NamedTuple):
    """The eigenvalues of A and their derivatives along the differentiated parameters.

    Attributes
    ----------
    eigenvalues : ndarray, shape (2n,)
        Sorted by real part, then imaginary part.
    derivatives : ndarray, shape (2n, k), complex
        ``derivatives[i, j] = ∂λ_i/∂p_r`` with ``r = rows[j]``, in the model's units.
    rows : list of int
        Indices into ``model.parameters`` of the k differentiated parameters
        (:func:`differentiated_rows`).
    repeated : ndarray of bool, shape (2n,)
        Eigenvalues too close to another for a first-order derivative (it is not defined there).
    """

    eigenvalues: np.ndarray
    derivatives: np.ndarray
    rows: list
    repeated: np.ndarray


def differentiated_rows(model) -> list[int]:
    """Indices into ``model.parameters`` of the parameters the ∂/∂p kernels differentiate.

    The craft's parameters, in the kernels' order; the flight condition of a pass is not
    differentiated (manifest ``sensitivity_parameters``).

    Parameters
    ----------
    model : flexaero_sym.Model
        A planar model generated with the ∂/∂p kernels.

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> model = fx.model_for(fx.default_config())
    >>> len(differentiated_rows(model)) < len(model.parameters)
    True
    """
    differentiated = set(model.manifest.get("sensitivity_parameters", ()))
    return [i for i, row in enumerate(model.parameters) if row["symbol"] in differentiated]


def eigenvalue_derivatives(model, p: np.ndarray) -> EigenvalueDerivatives:
    """Eigenvalues of the neutral-point A and their exact derivatives ∂λ/∂p.

    Parameters
    ----------
    model : flexaero_sym.Model
        A planar model generated with the ∂/∂p kernels (``manifest["sensitivities"]``).
    p : ndarray, shape (n_params,)
        One raw parameter array (:meth:`flexaero_sym.Model.parameter_array`).

    Returns
    -------
    EigenvalueDerivatives

    Raises
    ------
    flexaero_sym.EdgeOnError
        When a boom is edge-on to the flow at θ = 0 (no linear model there).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.default_config()
    >>> model = fx.model_for(cfg)
    >>> result = eigenvalue_derivatives(model, model.parameter_array(cfg))
    >>> bool(result.repeated.any())
    False
    """
    import scipy.linalg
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
    repeated = gaps.min(axis=1) < REPEATED_RTOL * np.linalg.norm(A, 2)
    return EigenvalueDerivatives(eigenvalues, derivatives, differentiated_rows(model), repeated)
