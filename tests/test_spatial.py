"""The 3-D model of ``derive/spatial.py`` against an independent formulation and its physics.

- ``spatial_reference.build_reference(N)``: Kane's method in ``sympy.physics.mechanics`` on the
  full coordinates (translations eliminated by a Schur complement) must give the same
  ``M`` and ``f`` to 1e-10 relative at random states and parameters (N = 1, 2);
- the symmetric configuration decouples, and its longitudinal A, B, F0 equal the planar
  ``derive.model``'s for the same parameters (docs/theory/spatial.md §4);
- vacuum and undamped: energy and the angular-momentum vector about the system centre
  of mass are conserved along the nonlinear motion; with dampers energy never increases;
- the Jacobian pieces of ``derive.linearize`` equal central differences of f and E.

The model's named-intermediate outputs are evaluated through ``derive.emit.lower`` and the
NumPy printer of the generator, i.e. the route the emitted kernels take.
"""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

import numpy as np
import pytest
import scipy.special
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
# Build-time code is tested from source (as tests/test_generated.py does): the repository's
# derive/ and this folder's reference.
for folder in (HERE, HERE.parent):
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))

from run_cache import source_files, stored
from spatial_reference import build_reference

from derive import emit, linearize, spatial
from derive import model as planar
from derive.backends.python.printer import ModelNumPyPrinter

RTOL = 1e-10
#: What the derived models and their printed kernels are made from (tests/run_cache.py's key).
DERIVE_SOURCES = source_files(HERE.parent / "derive")
JACOBIANS = ("jacobian_q", "jacobian_qd", "jacobian_u")
#: The printed function of all three (a tuple in JACOBIANS' order).
JACOBIAN_PIECES = "jacobian_pieces"
#: Kernels' outputs that are the model's own attributes of the same name.
PLAIN_OUTPUTS = ("mass_matrix", "forcing", "residual", "boom_force", "hub_force", "body_positions",
                 "boom_flow_angle", "hub_angular_velocity", "rotation")
EDGE_ON_MIN_SIN = 1e-2  # draws with a plate (almost) edge-on to its wind are redrawn


# ---------------------------------------------------------------------------------------
# evaluation of the derived model
# ---------------------------------------------------------------------------------------

class Kernels:
    """NumPy functions of a ``SpatialBoomModel`` (or planar ``BoomModel``) output set.

    ``name``: the model's identity in the run's cache (tests/run_cache.py, keyed by derive/'s
    text); each output's printed function is kept there, so that another test file asking for
    the same model and output prints nothing. None: nothing is kept.
    """

    def __init__(self, model, with_jacobians=False, name=None):
        self.model = model
        self.with_jacobians = with_jacobians
        self.name = name
        self._jacobians = None
        self.functions = {}

    def output(self, name):
        """The expressions of output ``name``, derived on first use (a test needs a few of them)."""
        if name in JACOBIANS:
            if self._jacobians is None:
                self._jacobians = linearize.jacobians(self.model)
            return self._jacobians[name]
        model = self.model
        if name == "hub_angular_velocity_rate":  # Ṡ q̇ of the body-rate form: d/dt ω_b at q̈ = 0
            return [sum(model.graph.diff(w, qj) * qdj for qj, qdj in zip(model.q, model.qd))
                    for w in model.hub_angular_velocity]
        if name == "energy":
            return [model.energy]
        if name not in PLAIN_OUTPUTS:
            raise KeyError(name)
        return getattr(model, name)  # hub_angular_velocity and rotation: the spatial model's only

    def _source(self, name):
        """The text of the NumPy function of output ``name``, printed by the generator's printer;
        ``JACOBIAN_PIECES``: the three Jacobians, one tuple, under one CSE (they share most of
        their intermediates: 2.4 s for two spatial booms instead of 3.7 s printed apart)."""
        outputs = JACOBIANS if name == JACOBIAN_PIECES else (name,)
        entries, shapes = [], []
        for output in outputs:
            flat, shape = emit._flatten(self.output(output))
            entries += flat
            shapes.append((len(flat), shape))
        assignments, out = emit.lower(self.model, entries)
        printer = ModelNumPyPrinter()
        u = self.model.u if isinstance(self.model.u, tuple) else (self.model.u,)
        groups = {"q": self.model.q, "qd": self.model.qd, "qdd": self.model.qdd, "u": u,
                  "p": self.model.parameters}
        lines = [f"def {name}(q, qd, qdd, u, p):"]
        for arg, symbols in groups.items():
            lines += [f"    {s.name} = {arg}[{i}]" for i, s in enumerate(symbols)]
        lines += [f"    {s.name} = {printer.doprint(rhs)}" for s, rhs in assignments]
        arrays, start = [], 0
        for size, shape in shapes:
            arrays.append(f"numpy.array([{', '.join(printer.doprint(e) for e in out[start:start + size])}], "
                          f"dtype=float).reshape({shape})")
            start += size
        lines.append(f"    return {arrays[0]}" if len(arrays) == 1 else f"    return ({', '.join(arrays)})")
        return "\n".join(lines)

    def _compile(self, name):
        if name == JACOBIAN_PIECES and not self.with_jacobians:
            raise KeyError(name)  # asked of kernels made without them
        if self.name is None:
            source = self._source(name)
        else:
            source = stored(f"kernel-{self.name}-{name}", DERIVE_SOURCES, lambda: self._source(name))
        namespace = {"numpy": np, "scipy": scipy}  # scipy.special: erf of the Maxwellian models
        exec(source, namespace)  # noqa: S102 - code printed from our own model
        return namespace[name]

    def __call__(self, name, q, qd=None, qdd=None, u=None, p=None):
        n = len(self.model.q)
        n_u = len(self.model.u) if isinstance(self.model.u, tuple) else 1
        zeros = np.zeros(n)
        printed = JACOBIAN_PIECES if name in JACOBIANS else name
        if printed not in self.functions:
            self.functions[printed] = self._compile(printed)
        value = self.functions[printed](q, zeros if qd is None else qd, zeros if qdd is None else qdd,
                                        np.zeros(n_u) if u is None else np.atleast_1d(u), p)
        return value[JACOBIANS.index(name)] if printed == JACOBIAN_PIECES else value


@cache
def spatial_kernels(n_booms, with_jacobians=False, gas_surface="paper"):
    name = f"spatial-{n_booms}-{gas_surface}"
    model = stored(name, DERIVE_SOURCES, lambda: spatial.build(n_booms, gas_surface))
    return Kernels(model, with_jacobians, name)


@cache
def planar_kernels(n_booms, gas_surface="paper"):
    """The planar ``derive.model``'s kernels, Jacobians included."""
    name = f"planar-{n_booms}-{gas_surface}"
    model = stored(name, DERIVE_SOURCES, lambda: planar.build(n_booms, gas_surface))
    return Kernels(model, True, name)


@cache
def reference(n_booms):
    return build_reference(n_booms)


# ---------------------------------------------------------------------------------------
# random draws
# ---------------------------------------------------------------------------------------

def random_parameters(rng, n_booms, symmetric=False):
    """Parameters by name: aero loads comparable to inertial and spring terms (q̄ 0.5..5 Pa).

    ``symmetric``: every elevation, plate roll, y offset and y product of inertia is zero.
    """
    V_o = float(np.exp(rng.uniform(np.log(300.0), np.log(8300.0))))

    def signed(lo, hi):
        return float(rng.choice([-1.0, 1.0]) * rng.uniform(lo, hi))

    def lateral(lo, hi):
        return 0.0 if symmetric else signed(lo, hi)

    J_b = rng.uniform(50.0, 2000.0)
    values = {
        "rho": 2.0 * rng.uniform(0.5, 5.0) / V_o**2, "V_o": V_o, "c": rng.uniform(300.0, 1000.0),
        "m_b": rng.uniform(20.0, 500.0), "J_b": J_b,
        "I_xxb": J_b * rng.uniform(0.5, 1.5), "I_zzb": J_b * rng.uniform(0.5, 1.5),
        # the flight condition (docs/theory/pass.md): zero, an inertial frame (tests/test_spatial_orbit.py
        # sets it)
        "gamma": 0.0, "omega_o": 0.0, "omega_o_dot": 0.0, "mu_r3": 0.0,
        "I_xy": lateral(1.0, 10.0), "I_xz": signed(1.0, 10.0), "I_yz": lateral(1.0, 10.0),
        "S_b": rng.uniform(0.5, 5.0), "C_Dob": rng.uniform(1.0, 3.0), "C_Lob": signed(0.1, 0.5),
        "C_Dab": signed(0.1, 1.0), "C_Lab": signed(0.5, 3.0), "C_Ybb": signed(0.5, 3.0),
        "x_acb": signed(0.2, 1.0), "y_acb": lateral(0.2, 1.0), "z_acb": signed(0.2, 1.0),
        # inputs of the Maxwellian gas-surface models (unused by "paper")
        "alpha_E": rng.uniform(0.0, 1.0), "tau_w": rng.uniform(0.05, 1.0),
        "sigma_N": rng.uniform(0.0, 1.0), "sigma_T": rng.uniform(0.0, 1.0),
    }
    for k in range(1, n_booms + 1):
        m, L = rng.uniform(0.5, 3.0), rng.uniform(3.0, 15.0)
        J = m * L**2 / 12.0 * rng.uniform(0.5, 1.5)
        values.update({
            f"m_{k}": m, f"J_{k}": J, f"Ja_{k}": J * rng.uniform(0.0, 0.1),
            f"L_{k}": L, f"S_{k}": rng.uniform(0.05, 0.5),
            f"k_{k}": rng.uniform(0.5, 10.0), f"b_{k}": rng.uniform(0.1, 3.0),
            f"kp_{k}": rng.uniform(0.5, 10.0), f"bp_{k}": rng.uniform(0.1, 3.0),
            f"x_b{k}": rng.uniform(-3.0, 3.0), f"y_b{k}": lateral(0.1, 3.0), f"z_b{k}": rng.uniform(-3.0, 3.0),
            f"epsilon_{k}": rng.uniform(0.0, 1.0), f"xi_{k}": rng.uniform(0.0, 1.0),
            f"theta_o{k}": np.deg2rad(signed(10.0, 170.0)),
            f"beta_o{k}": 0.0 if symmetric else np.deg2rad(signed(5.0, 80.0)),
            f"plate_roll_{k}": 0.0 if symmetric else np.deg2rad(signed(5.0, 60.0)),
            # plate booms (the paper model's cylinder: tests/test_spatial_cylinder.py) with a
            # diameter they must ignore; no draw, so the random stream is the plates' own
            f"shape_{k}": 0.0, f"d_{k}": 0.03,
        })
    return values


def vector(model, values):
    return np.array([values[s.name] for s in model.parameters], dtype=float)


def random_state(rng, n_booms, rate_scale=0.5, angle_deg=40.0):
    n = 3 + 2 * n_booms
    return np.deg2rad(rng.uniform(-angle_deg, angle_deg, n)), rng.uniform(-rate_scale, rate_scale, n)


def random_cases(n_booms, seed, count):
    """(angles, rates, wheel torques, parameter dict), no plate within EDGE_ON_MIN_SIN of edge-on."""
    rng = np.random.default_rng(seed)
    kernels = spatial_kernels(n_booms)
    cases = []
    while len(cases) < count:
        values = random_parameters(rng, n_booms)
        angles, rates = random_state(rng, n_booms)
        alpha = kernels("boom_flow_angle", angles, rates, p=vector(kernels.model, values))
        if np.min(np.abs(np.sin(alpha))) < EDGE_ON_MIN_SIN:
            continue
        cases.append((angles, rates, rng.uniform(-5.0, 5.0, 3), values))
    return cases


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


# ---------------------------------------------------------------------------------------
# layout
# ---------------------------------------------------------------------------------------

def test_layout_extends_the_planar_one():
    """Names and sizes of docs/theory/spatial.md §4; every planar parameter keeps its symbol (the
    symmetric case maps one to one), the new docs/theory/spatial.md keys are there, angles are in deg."""
    model = spatial_kernels(2).model
    assert [s.name for s in model.q] == ["roll", "pitch", "yaw", "theta_1", "theta_2", "psi_1", "psi_2"]
    assert model.state_names[7:] == ("roll_dot", "pitch_dot", "yaw_dot", "theta_dot_1", "theta_dot_2",
                                     "psi_dot_1", "psi_dot_2")
    assert [s.name for s in model.u] == ["u_roll", "u_pitch", "u_yaw"]
    rows = {row["symbol"]: row for row in model.parameter_table}
    assert len(rows) == len(model.parameter_table) == len(model.parameters)
    # every planar parameter, the pass's flight condition included
    assert {row["symbol"] for row in planar.parameter_table(2)} <= set(rows)
    paths = {row["path"] for row in model.parameter_table}
    for key in ("inertia_xx", "inertia_zz", "inertia_xy", "inertia_xz", "inertia_yz", "cy_beta"):
        assert f"body.{key}" in paths
    for key in ("axial_inertia", "out_of_plane_stiffness", "out_of_plane_damping", "elevation",
                "plate_roll", "hinge[2]"):
        assert {f"booms[0].{key}", f"booms[1].{key}"} <= paths
    # boom angles in degrees in the configuration; the flight-path angle in rad, as planar
    assert all(row["config_unit"] == ("rad" if row["symbol"] == "gamma" else "deg")
               for row in rows.values() if row["unit"] == "rad")


# ---------------------------------------------------------------------------------------
# the reference's own conventions (docs/theory/spatial.md §1-2 read literally)
# ---------------------------------------------------------------------------------------

def test_reference_frames_follow_the_spec():
    """Pitch turns the hub nose toward +z; t̂_o = cos β_o (cos θ_o, 0, sin θ_o) + sin β_o ŷ;
    θ_n turns the boom toward p̂ and ψ_n toward −q̂; the plate normal is p̂ turned by plate_roll."""
    ref = reference(1)
    rng = np.random.default_rng(3)
    values = random_parameters(rng, 1)
    p = ref.parameters(values)
    pitch = 0.3
    kin = ref.kinematics(np.r_[0, 0, 0, 0, pitch, 0, 0, 0], np.zeros(8), p)
    assert np.allclose(kin["hub_axes"][0], [np.cos(pitch), 0, np.sin(pitch)], atol=1e-15)
    kin = ref.kinematics(np.zeros(8), np.zeros(8), p)
    th, be, roll = values["theta_o1"], values["beta_o1"], values["plate_roll_1"]
    t_o = np.cos(be) * np.array([np.cos(th), 0, np.sin(th)]) + np.sin(be) * np.array([0, 1, 0])
    p_hat = np.array([-np.sin(th), 0, np.cos(th)])
    q_hat = np.cross(t_o, p_hat)
    assert np.allclose(kin["axis"][0], t_o, atol=1e-15)
    assert np.allclose(kin["normal"][0], np.cos(roll) * p_hat + np.sin(roll) * q_hat, atol=1e-15)
    d = 1e-6
    turned = ref.kinematics(np.r_[np.zeros(6), d, 0], np.zeros(8), p)["axis"][0]
    assert np.allclose((turned - t_o) / d, p_hat, atol=1e-5)
    turned = ref.kinematics(np.r_[np.zeros(6), 0, d], np.zeros(8), p)["axis"][0]
    assert np.allclose((turned - t_o) / d, -q_hat, atol=1e-5)


# ---------------------------------------------------------------------------------------
# the derived model against the reference
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("n_booms", [1, 2])
def test_mass_matrix_and_forcing_match_reference(n_booms):
    """M and f at 10 random states: 1e-10 relative to the largest entry (round-off of a
    few hundred operations on values up to ~1e4 is ~1e-13; a wrong term is O(1))."""
    kernels, ref = spatial_kernels(n_booms), reference(n_booms)
    worst = 0.0
    for angles, rates, wheel, values in random_cases(n_booms, 100 + n_booms, 10):
        p = vector(kernels.model, values)
        M = kernels("mass_matrix", angles, p=p)
        f = kernels("forcing", angles, rates, u=wheel, p=p)
        M_ref, f_ref = ref.reduced(angles, rates, wheel, ref.parameters(values), X=(3.0, -2.0, 1.0),
                                   X_dot=(5.0, 1.0, -2.0))
        worst = max(worst, rel_err(M, M_ref), rel_err(f, f_ref))
    assert worst < RTOL, worst


@pytest.mark.parametrize("n_booms", [1, 2])
def test_loads_and_positions_match_reference(n_booms):
    """The diagnostics: boom and hub forces and the body positions in reference axes."""
    kernels, ref = spatial_kernels(n_booms), reference(n_booms)
    for angles, rates, _, values in random_cases(n_booms, 200 + n_booms, 5):
        p, p_ref = vector(kernels.model, values), ref.parameters(values)
        q_full, qd_full = np.r_[0, 0, 0, angles], np.r_[0, 0, 0, rates]
        F_hub, F_booms = ref.aero_forces(q_full, qd_full, p_ref)
        assert rel_err(kernels("boom_force", angles, rates, p=p), F_booms) < RTOL
        assert rel_err(kernels("hub_force", angles, rates, p=p), F_hub) < RTOL
        positions = ref.kinematics(q_full, qd_full, p_ref)["position"]
        assert rel_err(kernels("body_positions", angles, p=p)[1:], positions) < RTOL


def test_maxwellian_plate_matches_reference():
    """A Schaaf–Chambre plate in 3-D (elevation, plate roll, out-of-plane wind): the derived
    model's M, f and boom force against the reference with the textbook panel formulas written
    there (spatial_reference.schaaf_chambre_plate_force), accommodation and wall temperature
    drawn, at random states."""
    kernels, ref = spatial_kernels(1, True, "schaaf_chambre"), reference(1)
    worst, compared = 0.0, 0
    for angles, rates, wheel, values in random_cases(1, 260, 6):
        gas = {"model": "schaaf_chambre", **{k: values[k] for k in ("sigma_N", "sigma_T", "tau_w")}}
        p, p_ref = vector(kernels.model, values), ref.parameters(values)
        M_ref, f_ref = ref.reduced(angles, rates, wheel, p_ref, gas=gas)
        worst = max(worst, rel_err(kernels("mass_matrix", angles, p=p), M_ref),
                    rel_err(kernels("forcing", angles, rates, u=wheel, p=p), f_ref))
        _, F_booms = ref.aero_forces(np.r_[0, 0, 0, angles], np.r_[0, 0, 0, rates], p_ref, gas)
        worst = max(worst, rel_err(kernels("boom_force", angles, rates, p=p), F_booms))
        # the out-of-plane wind is there and the Maxwellian force is not the paper model's
        _, F_paper = ref.aero_forces(np.r_[0, 0, 0, angles], np.r_[0, 0, 0, rates], p_ref)
        assert rel_err(F_paper, F_booms) > 1e-2 and abs(F_booms[0, 1]) > 1e-3 * np.abs(F_booms).max()
        compared += 1
    assert worst < RTOL, worst
    assert compared == 6


# ---------------------------------------------------------------------------------------
# the symmetric configuration is the planar model
# ---------------------------------------------------------------------------------------

def linear_model(kernels, q_op, p):
    """A, B, F0 about (q_op, 0) from the Jacobian pieces, solving with M numerically."""
    n = len(kernels.model.q)
    M = kernels("mass_matrix", q_op, p=p)
    qdd = np.linalg.solve(M, kernels("forcing", q_op, p=p))
    K = np.linalg.solve(M, kernels("jacobian_q", q_op, qdd=qdd, p=p))
    D = np.linalg.solve(M, kernels("jacobian_qd", q_op, p=p))
    Bu = np.linalg.solve(M, kernels("jacobian_u", q_op, p=p).reshape(n, -1))
    A = np.block([[np.zeros((n, n)), np.eye(n)], [K, D]])
    B = np.vstack([np.zeros_like(Bu), Bu])
    return A, B, np.r_[np.zeros(n), qdd]


@pytest.mark.parametrize("n_booms, gas_surface", [(1, "paper"), (2, "paper"), (1, "sentman"),
                                                  (1, "schaaf_chambre")])
def test_symmetric_case_is_the_planar_model(n_booms, gas_surface):
    """Longitudinal block (pitch, θ_n and rates) of A, B (u_pitch), F0 = the planar model's
    for every gas-surface model (so ``C_L / cos α`` of derive/spatial_aero.py is the planar
    ``C_L``); the longitudinal-lateral blocks of A, the lateral inputs' longitudinal rows,
    the pitch input's lateral rows and the lateral part of F0 vanish (to round-off)."""
    kernels = spatial_kernels(n_booms, True, gas_surface)
    plane = planar_kernels(n_booms, gas_surface)
    N, n = n_booms, 3 + 2 * n_booms
    longitudinal = [1] + list(range(3, 3 + N))
    lateral = [0, 2] + list(range(3 + N, n))
    lon = longitudinal + [n + j for j in longitudinal]
    lat = lateral + [n + j for j in lateral]
    rng = np.random.default_rng(7 + N)
    for _ in range(3):
        values = random_parameters(rng, N, symmetric=True)
        A, B, F0 = linear_model(kernels, np.zeros(n), vector(kernels.model, values))
        A_p, B_p, F0_p = linear_model(plane, np.zeros(N + 1), vector(plane.model, values))
        scale = np.max(np.abs(A))
        assert rel_err(A[np.ix_(lon, lon)], A_p) < RTOL
        assert rel_err(B[lon, 1], B_p[:, 0]) < RTOL
        assert rel_err(F0[lon], F0_p) < RTOL
        assert np.max(np.abs(A[np.ix_(lon, lat)])) < 1e-12 * scale
        assert np.max(np.abs(A[np.ix_(lat, lon)])) < 1e-12 * scale
        assert np.max(np.abs(B[lon][:, [0, 2]])) < 1e-12 * np.max(np.abs(B))
        assert np.max(np.abs(B[lat, 1])) < 1e-12 * np.max(np.abs(B))
        assert np.max(np.abs(F0[lat])) < 1e-12 * np.max(np.abs(F0))


# ---------------------------------------------------------------------------------------
# conservation and dissipation
# ---------------------------------------------------------------------------------------

def free_motion(kernels, p, y0, duration):
    n = len(kernels.model.q)

    def rhs(_t, y):
        q, qd = y[:n], y[n:]
        return np.r_[qd, np.linalg.solve(kernels("mass_matrix", q, p=p), kernels("forcing", q, qd, p=p))]

    sol = solve_ivp(rhs, (0.0, duration), y0, rtol=1e-11, atol=1e-12, dense_output=False)
    assert sol.success
    return sol.y.T


def energy(kernels, values, q, qd):
    """½ q̇ᵀ M q̇ + ½ Σ (k θ² + k' ψ²)."""
    N = kernels.model.n_booms
    M = kernels("mass_matrix", q, p=vector(kernels.model, values))
    springs = sum(values[f"k_{k}"] * q[2 + k] ** 2 + values[f"kp_{k}"] * q[2 + N + k] ** 2 for k in range(1, N + 1))
    return 0.5 * qd @ M @ qd + 0.5 * springs


def test_vacuum_undamped_conserves_energy_and_angular_momentum():
    """ρ = 0, no dampers, no wheel torque: T + V and H_cm (inertial components, computed by
    the reference from positions and velocities) stay constant to the integrator's 1e-11
    (bound 1e-8 relative: ~100 steps of accumulated local error)."""
    N = 2
    kernels, ref = spatial_kernels(N), reference(N)
    rng = np.random.default_rng(17)
    values = random_parameters(rng, N)
    values["rho"] = 0.0
    for k in range(1, N + 1):
        values[f"b_{k}"] = values[f"bp_{k}"] = 0.0
    angles, rates = random_state(rng, N, rate_scale=0.3, angle_deg=20.0)
    rates[0] = 1.0  # spin up in roll: a large, fully three-dimensional motion
    trajectory = free_motion(kernels, vector(kernels.model, values), np.r_[angles, rates], 8.0)
    n = 3 + 2 * N
    # the hub turns by more than a revolution and stays clear of the 3-2-1 chart's
    # singularity at pitch = ±90° (where M is singular)
    assert np.ptp(trajectory[:, 0]) > 2 * np.pi and np.max(np.abs(trajectory[:, 1])) < np.deg2rad(75)
    E = np.array([energy(kernels, values, y[:n], y[n:]) for y in trajectory])
    p_ref = ref.parameters(values)
    H = np.array([np.ravel(ref.angular_momentum(np.r_[0, 0, 0, y[:n]], np.r_[0, 0, 0, y[n:]], p_ref))
                  for y in trajectory])
    T_ref = np.array([ref.relative_kinetic_energy(y[:n], y[n:], p_ref) for y in trajectory])
    assert np.ptp(E) < 1e-8 * np.max(np.abs(E))
    assert np.max(np.ptp(H, axis=0)) < 1e-8 * np.max(np.linalg.norm(H, axis=1))
    assert np.max(np.linalg.norm(H, axis=1)) > 1.0  # a real, non-trivial momentum
    # ½ q̇ᵀ M q̇ is the reference's König kinetic energy relative to the system centre of mass
    p = vector(kernels.model, values)
    T = np.array([0.5 * y[n:] @ kernels("mass_matrix", y[:n], p=p) @ y[n:] for y in trajectory])
    assert rel_err(T, T_ref) < RTOL


def test_damped_energy_never_increases():
    """ρ = 0, dampers on, no wheel: T + V never increases along the motion (beyond the
    integrator's error, 1e-9 of E) and has dropped by the end."""
    N = 2
    kernels = spatial_kernels(N)
    rng = np.random.default_rng(23)
    values = random_parameters(rng, N)
    values["rho"] = 0.0
    p = vector(kernels.model, values)
    angles, rates = random_state(rng, N)
    trajectory = free_motion(kernels, p, np.r_[angles, rates], 5.0)
    n = 3 + 2 * N
    E = np.array([energy(kernels, values, y[:n], y[n:]) for y in trajectory])
    assert np.all(np.diff(E) <= 1e-9 * E[0])
    assert E[-1] < E[0]


# ---------------------------------------------------------------------------------------
# the body-rate (quaternion) form
# ---------------------------------------------------------------------------------------

def body_rate_form(kernels, q, qd, u, p):
    """``M_ν = S⁻ᵀ M S⁻¹``, ``f_ν = S⁻ᵀ f + M_ν Ṡ q̇`` and ``ν = S q̇`` with ``S = diag(W, I)``."""
    n = len(q)
    S = np.eye(n)
    S[:3, :3] = np.column_stack([kernels("hub_angular_velocity", q, e, p=p) for e in np.eye(n)[:3]])
    S_dot_qd = np.r_[kernels("hub_angular_velocity_rate", q, qd, p=p), np.zeros(n - 3)]
    S_inv = np.linalg.inv(S)
    M_nu = S_inv.T @ kernels("mass_matrix", q, p=p) @ S_inv
    f_nu = S_inv.T @ kernels("forcing", q, qd, u=u, p=p) + M_nu @ S_dot_qd
    return M_nu, f_nu, S @ qd


def euler_321(R):
    """(roll, pitch, yaw) of ``R = Rz(yaw) Ry(−pitch) Rx(roll)``."""
    return np.array([np.arctan2(R[2, 1], R[2, 2]), np.arcsin(R[2, 0]), np.arctan2(R[1, 0], R[0, 0])])


@pytest.mark.parametrize("n_booms", [1, 2])
def test_body_rate_form_is_independent_of_the_chart(n_booms):
    """Turning the craft about the free-stream axis changes all three 3-2-1 angles but not the
    free stream in hub axes: at the same boom angles and body rates ν, ``M_ν`` and ``f_ν``
    (the quaternion form of the module docstring) must not change, to round-off (observed
    ~1e-15; bound 1e-11 allows for S⁻¹ at pitch up to 80°)."""
    kernels = spatial_kernels(n_booms)
    rng = np.random.default_rng(41 + n_booms)
    for angles, rates, wheel, values in random_cases(n_booms, 400 + n_booms, 3):
        p = vector(kernels.model, values)
        angles[1] = np.clip(angles[1], -0.5, 0.5)
        M1, f1, nu = body_rate_form(kernels, angles, rates, wheel, p)
        R = kernels("rotation", angles, p=p)
        chi = rng.uniform(-1.0, 1.0)
        turn = np.array([[1, 0, 0], [0, np.cos(chi), -np.sin(chi)], [0, np.sin(chi), np.cos(chi)]])
        turned = np.r_[euler_321(turn @ R), angles[3:]]
        assert abs(turned[1]) < np.deg2rad(80)
        assert not np.allclose(turned[:3], angles[:3])
        W2 = np.column_stack([kernels("hub_angular_velocity", turned, e, p=p) for e in np.eye(len(angles))[:3]])
        rates2 = np.r_[np.linalg.solve(W2, nu[:3]), rates[3:]]
        M2, f2, nu2 = body_rate_form(kernels, turned, rates2, wheel, p)
        assert rel_err(nu2, nu) < 1e-12
        assert rel_err(M2, M1) < 1e-11
        assert rel_err(f2, f1) < 1e-11


# ---------------------------------------------------------------------------------------
# Jacobians
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("n_booms", [1, 2])
def test_jacobians_match_central_differences(n_booms):
    """jacobian_q (at a given q̈), jacobian_qd and jacobian_u against central differences of
    E and f; step 1e-6 gives truncation ~1e-12 and round-off ~1e-10 relative (observed
    2e-10..4e-10): bound 1e-8."""
    kernels = spatial_kernels(n_booms, with_jacobians=True)
    rng = np.random.default_rng(31 + n_booms)
    h = 1e-6
    for angles, rates, wheel, values in random_cases(n_booms, 300 + n_booms, 3):
        p = vector(kernels.model, values)
        qdd = rng.uniform(-1.0, 1.0, len(angles))
        n = len(angles)
        eye = np.eye(n)
        dE = np.column_stack([(kernels("residual", angles + h * e, rates, qdd, wheel, p)
                               - kernels("residual", angles - h * e, rates, qdd, wheel, p)) / (2 * h) for e in eye])
        df = np.column_stack([(kernels("forcing", angles, rates + h * e, u=wheel, p=p)
                               - kernels("forcing", angles, rates - h * e, u=wheel, p=p)) / (2 * h) for e in eye])
        du = np.column_stack([(kernels("forcing", angles, rates, u=wheel + h * e, p=p)
                               - kernels("forcing", angles, rates, u=wheel - h * e, p=p)) / (2 * h) for e in np.eye(3)])
        assert rel_err(kernels("jacobian_q", angles, rates, qdd, wheel, p), dE) < 1e-8
        assert rel_err(kernels("jacobian_qd", angles, rates, u=wheel, p=p), df) < 1e-8
        assert rel_err(kernels("jacobian_u", angles, p=p), du) < 1e-8
