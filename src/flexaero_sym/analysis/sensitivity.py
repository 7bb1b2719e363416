"""Eigenvalue sensitivities ∂λ/∂p for every craft parameter (the paper's future work).

The flight-condition inputs of a pass (``flight.*``) are not differentiated.

The derivatives are exact: the generated ∂/∂p kernels and first-order eigenvalue
perturbation theory, ``dλ = wᴴ dA v / (wᴴ v)``
(:func:`flexaero_sym.analysis.eigen_perturbation.eigenvalue_derivatives`, in model units);
this module maps them to configuration paths and units and ranks them.

Sensitivities of a repeated (defective or semisimple) eigenvalue are not defined; the
result flags eigenvalues closer than ``1e-9 ‖A‖`` to another.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..model.models import model_for
from .eigen_perturbation import eigenvalue_derivatives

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
    result = eigenvalue_derivatives(model, p)
    units, values, paths, per_config_unit = [], [], [], []
    for k in result.rows:
        row, value = model.parameters[k], p[k]
        degrees = row["config_unit"] == "deg" and row["unit"] == "rad"
        per_config_unit.append(np.pi / 180 if degrees else 1.0)
        values.append(np.degrees(value) if degrees else value)
        units.append(row["config_unit"])
        paths.append(row["path"])
    derivatives = result.derivatives * np.array(per_config_unit)[None, :]
    return SensitivityResult(result.eigenvalues, derivatives, tuple(paths), tuple(units), np.array(values),
                             result.repeated)
