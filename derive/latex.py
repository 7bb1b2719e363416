"""Readable LaTeX of the derived equations (the named physical quantities, not the CSE).

The emitted code is left exactly as derived. For reading only, each named quantity is
presented after a light simplification: the boom directions ``t_nx = cos φ_n``,
``t_nz = sin φ_n`` (``φ_n = θ_b + θ_on + θ_n``) and the hub's ``cos θ_b``, ``sin θ_b`` are
written as trigonometric functions, so ``trigsimp`` can apply ``cos² + sin² = 1`` and the
angle-difference identities; terms are then collected by parameter. Every other named
intermediate stays a symbol, defined once in the document, so each expression stays small
and simplifying it stays cheap. ``tests/test_latex.py`` checks the presented forms against
the generated kernels at random points.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.simplify.fu import TR10i

GREEK = {"theta": r"\theta", "epsilon": r"\varepsilon", "xi": r"\xi", "rho": r"\rho", "phi": r"\varphi"}
DERIVATIVE = "__d_"
# Expressions up to this many operations also get the angle-sum identities and factoring.
SMALL = 40


@dataclass(frozen=True)
class Quantity:
    """One presented equation ``lhs = rhs``; ``symbol`` is the named intermediate it defines."""

    symbol: sp.Symbol | None
    lhs: str
    rhs: sp.Expr


def _symbol_latex(symbol: sp.Symbol) -> str:
    """θ_b, θ̇_1, θ_o1, m_2, x_{b1}, C_{Dob} ... from the code names."""
    name = symbol.name
    for stem, accent in (("theta_ddot_", r"\ddot\theta"), ("theta_dot_", r"\dot\theta")):
        if name.startswith(stem):
            return f"{accent}_{{{name[len(stem):]}}}"
    if name.startswith("theta_o"):
        return rf"\theta_{{o{name[7:]}}}"
    head, _, tail = name.partition("_")
    head = GREEK.get(head, head)
    return f"{head}_{{{tail}}}" if tail else head


def phi(i: int) -> sp.Symbol:
    """The absolute angle φ_i of boom i (a presentation-only symbol)."""
    return sp.Symbol(f"phi_{i}", real=True)


def _r(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def presentation_definitions(model) -> dict:
    """``{φ_n: θ_b + θ_on + θ_n}``: the symbols the presented forms add to the model's."""
    P = {s.name: s for s in model.parameters}
    return {phi(i): model.q[0] + P[f"theta_o{i}"] + model.q[i] for i in range(1, model.n_booms + 1)}


def _names(model) -> dict:
    names = {s: _symbol_latex(s) for s in model.q + model.qd + model.qdd + model.parameters}
    names[model.u] = "u"
    names.update({phi(i): rf"\varphi_{{{i}}}" for i in range(1, model.n_booms + 1)})
    for i in range(1, model.n_booms + 1):
        for axis in "xz":
            names[_r(f"aq_{i}_{axis}")] = rf"a_{{{i}{axis}}}"
    names.update(model.graph.latex_names)
    return names


def _derivative_latex(symbol: sp.Symbol, names_by_code: dict) -> str | None:
    """``∂F_{1x}/∂θ̇_1`` for a chain-rule intermediate ``F_1_x__d_theta_dot_1``."""
    base, *variables = symbol.name.split(DERIVATIVE)
    if not variables or base not in names_by_code or any(v not in names_by_code for v in variables):
        return None
    order = f"^{{{len(variables)}}}" if len(variables) > 1 else ""
    below = " ".join(rf"\partial {names_by_code[v]}" for v in variables)
    return rf"\frac{{\partial{order} {names_by_code[base]}}}{{{below}}}"


def _all_names(model, exprs) -> dict:
    """LaTeX names of every symbol in ``exprs``, derivatives of intermediates included."""
    names = _names(model)
    by_code = {s.name: text for s, text in names.items()}
    for expr in exprs:
        for s in expr.free_symbols:
            if s not in names and DERIVATIVE in s.name:
                text = _derivative_latex(s, by_code)
                if text is not None:
                    names[s] = text
    return names


def _trig(model) -> dict:
    """Direction cosines as trigonometric functions of φ_n and θ_b."""
    out = {_r("cos_b"): sp.cos(model.q[0]), _r("sin_b"): sp.sin(model.q[0])}
    for i in range(1, model.n_booms + 1):
        out[_r(f"t_{i}_x")] = sp.cos(phi(i))
        out[_r(f"t_{i}_z")] = sp.sin(phi(i))
    return out


def _pythagoras(expr, angles):
    """``expr`` with ``sin² = 1 − cos²`` (or the reverse) applied where that makes it shorter."""
    for a in angles:
        options = [expr, sp.expand(expr.subs(sp.sin(a) ** 2, 1 - sp.cos(a) ** 2)),
                   sp.expand(expr.subs(sp.cos(a) ** 2, 1 - sp.sin(a) ** 2))]
        expr = min(options, key=sp.count_ops)
    return expr


def _tidy(expr, trig, angles, collect_by):
    """``expr`` after the presentation-only simplification (equal at every point).

    Targeted identities rather than ``trigsimp``, whose search grows quickly with the number of
    terms (it took minutes on the hub's forcing for N = 4).
    """
    written = sp.sympify(expr).xreplace(trig)
    tidy = _rearranged(written, angles, collect_by)
    # Expanding can lengthen a product form (the plate coefficients): keep the shorter.
    return min((tidy, written), key=sp.count_ops)


def _rearranged(expr, angles, collect_by):
    expr = sp.expand(expr)
    expr = _pythagoras(expr, [a for a in angles if a in expr.free_symbols])
    if sp.count_ops(expr) <= SMALL:
        expr = TR10i(expr)  # cos a cos b + sin a sin b = cos(a − b), and the like
    if not expr.is_Add:
        return sp.factor_terms(expr)
    # Single symbols (J_1, u, ...) stand alone; the rest is factored when that is shorter.
    alone = [t for t in expr.args if t.is_Symbol or t.is_Number]
    rest = expr - sp.Add(*alone)
    candidates = [sp.collect(rest, collect_by)]
    if sp.count_ops(rest) <= SMALL // 2:
        candidates.append(sp.factor(rest))
    return sp.Add(*alone) + min(candidates, key=sp.count_ops)


def presented(model) -> list[tuple[str, list[Quantity]]]:
    """The named quantities of ``model``, grouped (kinematics, mass matrix, forcing, aero, Jacobians)."""
    from .linearize import jacobians

    g, N = model.graph, model.n_booms
    n = N + 1
    trig = _trig(model)
    angles = [model.q[0]] + [phi(i) for i in range(1, N + 1)]
    # Collected by the boom masses and lengths only: collecting by every parameter costs more
    # than all the rest of the presentation and reads no better.
    P = {s.name: s for s in model.parameters}
    collect_by = [P[f"{stem}{i}"] for stem in ("m_", "L_") for i in range(1, N + 1)]

    def q(symbol, lhs=None):
        return Quantity(symbol, lhs or _names(model)[symbol], _tidy(g.definitions[symbol], trig, angles, collect_by))

    defs = presentation_definitions(model)
    kinematics = [Quantity(None, rf"\varphi_{{{i}}}", defs[phi(i)]) for i in range(1, N + 1)]
    kinematics.append(q(_r("m_tot")))
    for i in range(1, N + 1):
        kinematics += [q(_r(f"r_{i}_{a}")) for a in "xz"]
    kinematics += [q(_r(f"G_b_{a}")) for a in "xz"]
    for i in range(1, N + 1):
        kinematics += [q(_r(f"aq_{i}_{a}")) for a in "xz"]
    mass = [q(model.mass_matrix[j][k]) for j in range(n) for k in range(j, n)]
    forcing = [q(_r(f"F_tot_{a}")) for a in "xz"] + [q(model.forcing[j]) for j in range(n)]
    aero = [q(_r(s)) for s in ("v_1_x", "v_1_z", "V_1", "w_1_x", "w_1_z", "sin_alpha_1", "cos_alpha_1",
                               "sigma_1", "C_D_1", "C_L_1", "qS_1", "F_1_x", "F_1_z",
                               "qS_b", "F_b_x", "F_b_z")]
    jac = jacobians(model)
    jacobian = []
    for name, wrt, label in (("jacobian_q", model.q, "E"), ("jacobian_qd", model.qd, "f")):
        for j in range(min(n, 2)):  # the hub's row and boom 1's; the others follow by index
            for k in range(n):
                entry = jac[name][j][k]
                if entry == 0:
                    continue
                rhs = g.definitions.get(entry, entry) if entry.is_Symbol else entry
                lhs = rf"\frac{{\partial {label}_{{{j}}}}}{{\partial {_names(model)[wrt[k]]}}}"
                jacobian.append(Quantity(entry if entry.is_Symbol else None, lhs, _tidy(rhs, trig, angles, collect_by)))
    jacobian += [Quantity(None, rf"\frac{{\partial f_{{{j}}}}}{{\partial u}}", sp.sympify(jac["jacobian_u"][j]))
                 for j in range(n)]
    return [("Kinematics", kinematics), ("Mass matrix (symmetric, $j \\le k$)", mass), ("Forcing", forcing),
            ("Aerodynamics of boom 1 and of the hub", aero), ("Jacobians (chain rule, one level)", jacobian)]


INTRO = (r"Attitude coordinates $\theta = [\theta_b, \theta_1, \dots, \theta_N]$, equations "
         r"$M(\theta)\,\ddot\theta = f(\theta, \dot\theta, u)$ and $E = f - M\ddot\theta$. Positions "
         r"are relative to the hub centre of mass; $m$ is the total mass; "
         r"$G_j = \sum_n m_n\,\partial r_n / \partial\theta_j$; $\varphi_n$ is the absolute angle of "
         r"boom $n$, whose direction is $t_n = (\cos\varphi_n, \sin\varphi_n)$; $a_n$ is the "
         r"velocity-quadratic acceleration of its centre. Quantities are named as in the generated "
         r"code; each is defined once below, after presentation-only simplification "
         r"($\cos^2 + \sin^2 = 1$, angle differences, collected terms). The other booms' "
         r"aerodynamics follow boom 1's with its index. A Jacobian is written in terms of the "
         r"derivatives of the named quantities it uses (the chain rule the generator applies); "
         r"the rows of the hub and of boom 1 are shown, the other booms' rows follow by index, and "
         r"entries not listed are zero.")


def _groups_latex(model):
    groups = presented(model)
    names = _all_names(model, [qt.rhs for _, items in groups for qt in items])
    return [(title, [(qt.lhs, sp.latex(qt.rhs, symbol_names=names)) for qt in items]) for title, items in groups]


def document(model, info: dict) -> str:
    """A standalone LaTeX document for one boom count."""
    parts = [f"% GENERATED by flexaero-sym derive/ (generator {info['generator_version']}); do not edit."]
    parts.append(r"""\documentclass[10pt]{article}
\usepackage[margin=2cm]{geometry}
\usepackage{amsmath,breqn}
\begin{document}
\section*{Hub with %d hinged boom(s): derived equations (gas--surface model: %s)}
%s
""" % (model.n_booms, info["gas_surface"].replace("_", r"\_"), INTRO))
    for title, items in _groups_latex(model):
        parts.append(rf"\subsection*{{{title}}}")
        parts.extend(f"\\begin{{dmath*}}\n{lhs} = {rhs}\n\\end{{dmath*}}\n" for lhs, rhs in items)
    parts.append("\\end{document}\n")
    return "\n".join(parts)


SPATIAL_NAMES = {"roll": r"\phi", "pitch": r"\theta_b", "yaw": r"\psi", "roll_dot": r"\dot\phi",
                 "pitch_dot": r"\dot\theta_b", "yaw_dot": r"\dot\psi", "roll_ddot": r"\ddot\phi",
                 "pitch_ddot": r"\ddot\theta_b", "yaw_ddot": r"\ddot\psi"}
# Greek stems of the spatial model's names beyond GREEK (kept apart so the planar documents do not change).
SPATIAL_GREEK = {"psi": r"\psi", "beta": r"\beta", "omega": r"\omega", "alpha": r"\alpha", "sigma": r"\sigma",
                 "tau": r"\tau"}
SPATIAL_INTRO = (r"Coordinates $q = [\phi, \theta_b, \psi, \theta_1, \dots, \theta_N, \psi_1, \dots, \psi_N]$ "
                 r"(docs/theory/spatial.md), equations $M(q)\,\ddot q = f(q, \dot q, u)$, "
                 r"$u = (u_{roll}, u_{pitch}, u_{yaw})$. "
                 r"Every vector is in hub axes (components $x, y, z$) unless it carries $ref$; $\omega_b$ is "
                 r"the hub's angular velocity, $t_n$, $n_n$ boom $n$'s axis and plate normal, $r_n$ its centre "
                 r"relative to the hub centre, $V_{n,j}$ its partial velocities, $G$ the mass-weighted ones, "
                 r"$a^q_n$, $h^q_n$ the velocity-quadratic acceleration and angular-momentum rate. "
                 r"Quantities are named as in the generated code and shown as derived (no simplification); "
                 r"boom 1 stands for every boom; the Jacobians are the chain-rule derivatives of these "
                 r"quantities and are not listed.")


def _spatial_symbol_latex(symbol: sp.Symbol) -> str:
    """``\\dot\\psi_{1}``, ``\\phi``, ... for the spatial coordinates; :func:`_symbol_latex` otherwise."""
    name = symbol.name
    if name in SPATIAL_NAMES:
        return SPATIAL_NAMES[name]
    for stem, accent in (("psi_ddot_", r"\ddot\psi"), ("psi_dot_", r"\dot\psi")):
        if name.startswith(stem):
            return f"{accent}_{{{name[len(stem):]}}}"
    head, _, tail = name.partition("_")
    if head in SPATIAL_GREEK:
        return f"{SPATIAL_GREEK[head]}_{{{tail}}}" if tail else SPATIAL_GREEK[head]
    return _symbol_latex(symbol)


def spatial_presented(model) -> list[tuple[str, list[Quantity]]]:
    """The named quantities of a spatial model (``derive.spatial``), grouped, as derived."""
    g = model.graph
    n = len(model.q)

    def q(*names):
        """The named quantities among ``names`` (trivial ones, such as a zero, are not named)."""
        symbols = [_r(name) for name in names]
        return [Quantity(s, _spatial_symbol_latex(s), g.definitions[s]) for s in symbols if s in g.definitions]

    def vector(name):
        return q(*(f"{name}_{axis}" for axis in "xyz"))

    kinematics = vector("omega_b") + vector("d") + q(*(f"R_{i}{j}" for i in range(3) for j in range(3)))
    kinematics += vector("t_o1") + vector("t_1") + vector("n_1") + vector("r_1")
    kinematics += [e for coordinate in model.q for e in vector(f"V_1_{coordinate.name}")]
    kinematics += q("m_tot") + vector("v_1") + vector("aq_1") + vector("h_1") + vector("hq_1")
    mass = q(*(f"M_{j}_{k}" for j in range(n) for k in range(j, n)))
    forcing = vector("F_tot") + vector("tau_b") + q(*(f"f_{j}" for j in range(n)))
    aero = vector("v_air_1") + q("V_1") + vector("w_1") + q("sin_alpha_1", "cos_alpha_1", "sigma_1", "C_D_1",
                                                          "K_1", "qS_1")
    aero += vector("F_1") + q("cos_beta_b", "alpha_b", "beta_b", "qS_b") + vector("F_b")
    return [("Kinematics", kinematics), ("Mass matrix (symmetric, $j \\le k$)", mass), ("Forcing", forcing),
            ("Aerodynamics of boom 1 and of the hub", aero)]


def spatial_document(model, info: dict) -> str:
    """A standalone LaTeX document of a spatial model (``derive.spatial``)."""
    names = {}
    groups = spatial_presented(model)
    for _, items in groups:
        for quantity in items:
            names.update({s: _spatial_symbol_latex(s) for s in quantity.rhs.free_symbols})
    parts = [f"% GENERATED by flexaero-sym derive/ (generator {info['generator_version']}); do not edit."]
    parts.append(r"""\documentclass[10pt]{article}
\usepackage[margin=2cm]{geometry}
\usepackage{amsmath,breqn}
\begin{document}
\section*{3-D hub with %d boom(s) on two-axis hinges: derived equations (gas--surface model: %s)}
%s
""" % (model.n_booms, info["gas_surface"].replace("_", r"\_"), SPATIAL_INTRO))
    for title, items in groups:
        parts.append(rf"\subsection*{{{title}}}")
        parts.extend(f"\\begin{{dmath*}}\n{qt.lhs} = {sp.latex(qt.rhs, symbol_names=names)}\n\\end{{dmath*}}\n"
                     for qt in items)
    parts.append("\\end{document}\n")
    return "\n".join(parts)


def markdown(n_booms: int, gas_surface: str = "paper") -> str:
    """The presented equations of one boom count as a MyST page with MathJax blocks."""
    from .model import build

    model = build(n_booms, gas_surface)
    parts = [f"# Derived equations, N = {n_booms}", "",
             f"Generated at build time by `derive.latex.markdown({n_booms})` from the same derivation "
             f"that emits the kernels (`flexaero latex {n_booms}` prints the LaTeX document).", "", INTRO, ""]
    for title, items in _groups_latex(model):
        parts += [f"## {title}", ""]
        parts += [f"$$\n{lhs} = {rhs}\n$$\n" for lhs, rhs in items]
    return "\n".join(parts)
