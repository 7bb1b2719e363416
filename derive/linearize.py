"""Jacobian pieces of the equations of motion, with no inversion of the mass matrix.

With ``E(θ, θ̇, θ̈, u) = f(θ, θ̇, u) − M(θ) θ̈``, the linearization about ``(θ_op, θ̇ = 0)``
with ``θ̈_op = M⁻¹ f(θ_op, 0, 0)`` is

    M δθ̈ = (∂E/∂θ) δθ + (∂f/∂θ̇) δθ̇ + (∂f/∂u) δu.

``∂E/∂θ`` holds ``∂f/∂θ − (∂M/∂θ) θ̈_op``: the products of the constant loads with the
derivatives of the mass matrix that the paper's eqs 40–44 keep. The runtime solves with M
numerically; nothing here inverts it.
"""

from __future__ import annotations

from .model import FLIGHT_CONDITION, BoomModel


def jacobians(model: BoomModel) -> dict[str, list]:
    """``jacobian_q`` (n x n), ``jacobian_qd`` (n x n) and ``jacobian_u`` of ``model``.

    ``jacobian_u`` is ``(n,)`` for one input symbol ``model.u`` (the planar wheel) and
    ``(n, m)`` for a tuple of m inputs (the spatial model's three wheels).
    """
    g = model.graph
    if isinstance(model.u, tuple):
        control = [[g.diff(f, v) for v in model.u] for f in model.forcing]
    else:
        control = [g.diff(f, model.u) for f in model.forcing]
    return {
        "jacobian_q": [[g.diff(e, v) for v in model.q] for e in model.residual],
        "jacobian_qd": [[g.diff(f, v) for v in model.qd] for f in model.forcing],
        "jacobian_u": control,
    }


def sensitivity_parameters(model: BoomModel) -> tuple:
    """The parameters the ∂/∂p kernels differentiate: all but the flight condition.

    The flight-condition inputs (γ, ω_o, ω̇_o, μ/r³) describe where the craft is on its
    pass, not the craft; leaving them out keeps the ∂/∂p kernels (N² × n_params entries,
    already the slowest to compile) from growing with them.
    """
    return tuple(s for s in model.parameters if s.name not in FLIGHT_CONDITION)


def parameter_jacobians(model: BoomModel, pieces: dict) -> dict[str, list]:
    """Derivatives of the linearization pieces with respect to the craft's parameters.

    Leading index = parameter, in manifest order over :func:`sensitivity_parameters`
    (the manifest lists them as ``"sensitivity_parameters"``). ``mass_matrix_dq[i][j][k] = ∂M_jk/∂θ_i``
    carries the dependence of ``jacobian_q`` on the operating point's ``θ̈``
    (``∂ jacobian_q[j][i] / ∂θ̈_k = −∂M_jk/∂θ_i``), which itself depends on the parameters.
    """
    g = model.graph
    M = model.mass_matrix

    def by_parameter(nested):
        def d(entry, v):
            return [d(e, v) for e in entry] if isinstance(entry, list) else g.diff(entry, v)
        return [d(nested, v) for v in sensitivity_parameters(model)]

    return {
        "mass_matrix_dq": [[[g.diff(M[j][k], v) for k in range(len(M))] for j in range(len(M))] for v in model.q],
        "mass_matrix_dp": by_parameter(M),
        "forcing_dp": by_parameter(model.forcing),
        "jacobian_q_dp": by_parameter(pieces["jacobian_q"]),
        "jacobian_qd_dp": by_parameter(pieces["jacobian_qd"]),
        "jacobian_u_dp": by_parameter(pieces["jacobian_u"]),
    }
