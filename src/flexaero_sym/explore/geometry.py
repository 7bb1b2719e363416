"""The craft to scale: where hub, hinges, booms and aero centre are for given angles.

Everything is in the reference frame of the model (inertial, or the orbital frame of a pass),
metres, with the hub's centre of mass at the origin (docs/theory/model.md §1,
docs/theory/spatial.md §1-2):

- planar: a point in hub body axes ``a`` is at ``rot(θ_b) a`` (x forward, z up); boom n's
  hinge at ``rot(θ_b) x_bn`` and its tip ``L_n`` further along ``φ_n = θ_b + θ_on + θ_n``;
  the free stream moves along ``−(cos γ, sin γ)`` (γ the flight-path angle, 0 without a pass).
  The picture is the x–z plane; ``y`` is 0 throughout.
- spatial: the hub-to-reference rotation ``R = Rz(yaw) Ry(−pitch) Rx(roll)``; boom n's axis in
  hub axes is ``Rot(q̂, θ_n) Rot(p̂, ψ_n) t̂_o`` with ``t̂_o = cos β_o (cos θ_o, 0, sin θ_o) +
  sin β_o ŷ``, ``p̂ = (−sin θ_o, 0, cos θ_o)`` and ``q̂ = t̂_o × p̂``; the free stream moves
  along ``−x``.

The hub itself has no shape in the model, only a reference area ``S_b``: it is drawn as a
square (a cube in 3-D) of side ``√S_b`` about its centre of mass, so that its size is to
scale with the booms.

Examples
--------
>>> import numpy as np
>>> import flexaero_sym as fx
>>> geo = craft_geometry(fx.load_config("paper_2boom"), np.zeros(3))
>>> geo.hinges[0].tolist(), np.round(geo.tips[0], 6).tolist()
([-2.5, 0.0, 0.0], [-9.571068, 0.0, 7.071068])
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError

__all__ = ["CraftGeometry", "craft_geometry", "exaggerate", "segments"]


@dataclass(frozen=True)
class CraftGeometry:
    """Points of the craft in the reference frame, metres (hub centre of mass at the origin).

    Attributes
    ----------
    kind : str
        ``"planar"`` (the picture is the x–z plane, ``y = 0``) or ``"spatial"``.
    hub : ndarray, shape (K, 3)
        Corners of the hub's outline: a square of side ``√S_b`` (planar, closed polygon of 5
        points) or the 8 corners of a cube (spatial).
    hinges : ndarray, shape (N, 3)
    tips : ndarray, shape (N, 3)
        The free end of each boom.
    aero_center : ndarray, shape (3,)
        Where the hub's aerodynamic force acts.
    flow : ndarray, shape (3,)
        Unit vector along which the free stream moves relative to the craft.
    """

    kind: str
    hub: np.ndarray
    hinges: np.ndarray
    tips: np.ndarray
    aero_center: np.ndarray
    flow: np.ndarray

    @property
    def hub_outline(self) -> np.ndarray:
        """The hub as one polyline (the square closed; every edge of the cube), shape (K, 3)."""
        return self.hub if self.kind == "planar" else self.hub[list(_CUBE_PATH)]

    @property
    def extent(self) -> float:
        """Largest distance of any drawn point from the hub's centre of mass, m."""
        points = np.concatenate([self.hub, self.hinges, self.tips, self.aero_center[None]])
        return float(np.linalg.norm(points, axis=1).max())


# Corners of _hub_corners' cube (index bits: x, y, z) in an order that draws all 12 edges.
_CUBE_PATH = (0, 1, 3, 2, 0, 4, 5, 7, 6, 4, 5, 1, 3, 7, 6, 2)


def segments(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Segments ``starts[i]``–``ends[i]`` as one polyline broken by NaN rows, shape (3 S, 3).

    Parameters
    ----------
    starts, ends : ndarray, shape (S, 3)

    Examples
    --------
    >>> segments(np.zeros((1, 3)), np.ones((1, 3))).tolist()
    [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [nan, nan, nan]]
    """
    gap = np.full((len(starts), 1, 3), np.nan)
    return np.concatenate([np.asarray(starts, float)[:, None], np.asarray(ends, float)[:, None], gap],
                          axis=1).reshape(-1, 3)


def _planar_rotation(angle: float) -> np.ndarray:
    """``rot(θ)`` of model.md §1 acting on (x, y, z) with y untouched."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _as_3d(vector, kind: str) -> np.ndarray:
    """A configuration vector ([x, z] planar, [x, y, z] spatial) as (x, y, z)."""
    v = np.asarray(vector, dtype=float)
    return np.array([v[0], 0.0, v[1]]) if kind == "planar" else v


def _hub_corners(side: float, kind: str) -> np.ndarray:
    h = side / 2
    if kind == "planar":
        return np.array([[h, 0, h], [-h, 0, h], [-h, 0, -h], [h, 0, -h], [h, 0, h]])
    return np.array([[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)])


def _boom_axis(neutral_deg: float, elevation_deg: float, theta: float, psi: float) -> np.ndarray:
    """Boom axis in hub axes after the two-axis hinge turns θ then ψ (spatial.md §2)."""
    from scipy.spatial.transform import Rotation
    azimuth, elevation = np.radians(neutral_deg), np.radians(elevation_deg)
    t_o = np.cos(elevation) * np.array([np.cos(azimuth), 0.0, np.sin(azimuth)]) \
        + np.sin(elevation) * np.array([0.0, 1.0, 0.0])
    p = np.array([-np.sin(azimuth), 0.0, np.cos(azimuth)])
    q = np.cross(t_o, p)
    turn = Rotation.from_rotvec(theta * q) * Rotation.from_rotvec(psi * p)
    return turn.apply(t_o)


def craft_geometry(cfg, angles, *, flight_path_angle: float = 0.0) -> CraftGeometry:
    """The craft's points for one configuration at the given angles.

    Parameters
    ----------
    cfg : flexaero_sym.Config
        One configuration (no array values).
    angles : array_like
        The model's angles in state order, rad: ``[θ_b, θ_1..θ_N]`` (planar) or
        ``[roll, pitch, yaw, θ_1..θ_N, ψ_1..ψ_N]`` (spatial).
    flight_path_angle : float, optional
        γ, rad (planar pass: the free stream moves along ``−(cos γ, sin γ)``).

    Returns
    -------
    CraftGeometry

    Raises
    ------
    InvalidInputError
        If ``angles`` does not have one entry per angle of the model.

    Examples
    --------
    >>> import numpy as np
    >>> import flexaero_sym as fx
    >>> geo = craft_geometry(fx.load_config("paper_2boom"), [np.pi / 2, 0.0, 0.0])
    >>> np.round(geo.hinges[0], 12) + 0.0  # (+ 0.0: no negative zero)
    array([ 0. ,  0. , -2.5])
    """
    from scipy.spatial.transform import Rotation
    cfg = cfg.require_single("a drawing of the craft")
    n = cfg.n_booms
    spatial = cfg.kind == "spatial"
    angles = np.asarray(angles, dtype=float).reshape(-1)
    expected = 3 + 2 * n if spatial else 1 + n
    if angles.size != expected:
        raise InvalidInputError(f"angles: expected {expected} angles (the model's, in state order), "
                                f"got {angles.size}")
    hub_side = float(np.sqrt(cfg.value("body.area")))
    if spatial:
        roll, pitch, yaw = angles[:3]
        hub_to_ref = (Rotation.from_euler("z", yaw) * Rotation.from_euler("y", -pitch)
                      * Rotation.from_euler("x", roll)).as_matrix()
        theta, psi = angles[3:3 + n], angles[3 + n:]
        axes = [_boom_axis(cfg.value(f"booms[{i}].neutral_angle"), cfg.value(f"booms[{i}].elevation"),
                           theta[i], psi[i]) for i in range(n)]
        flow = np.array([-1.0, 0.0, 0.0])
    else:
        hub_to_ref = _planar_rotation(angles[0])
        axes = [_as_3d([np.cos(a), np.sin(a)], "planar")
                for a in np.radians([cfg.value(f"booms[{i}].neutral_angle") for i in range(n)]) + angles[1:]]
        flow = -_as_3d([np.cos(flight_path_angle), np.sin(flight_path_angle)], "planar")
    hinges_body = np.array([_as_3d(cfg.value(f"booms[{i}].hinge"), cfg.kind) for i in range(n)])
    lengths = np.array([cfg.value(f"booms[{i}].length") for i in range(n)])
    hinges = hinges_body @ hub_to_ref.T
    tips = hinges + lengths[:, None] * (np.array(axes) @ hub_to_ref.T)
    return CraftGeometry(kind=cfg.kind, hub=_hub_corners(hub_side, cfg.kind) @ hub_to_ref.T,
                         hinges=hinges, tips=tips,
                         aero_center=hub_to_ref @ _as_3d(cfg.value("body.aero_center"), cfg.kind),
                         flow=flow)


def exaggerate(angles, n_booms: int, kind: str, factor: float) -> np.ndarray:
    """The angles with every boom deflection (θ_n, and ψ_n in 3-D) multiplied by ``factor``.

    The hub's attitude stays as it is: only the bending is made visible.

    Parameters
    ----------
    angles : array_like
        The model's angles in state order, rad.
    n_booms : int
    kind : {"planar", "spatial"}
    factor : float
        1 = to scale.

    Examples
    --------
    >>> exaggerate([0.1, 0.01, -0.02], 2, "planar", 10.0).tolist()
    [0.1, 0.1, -0.2]
    """
    out = np.array(angles, dtype=float)
    hub = 3 if kind == "spatial" else 1
    out[hub:hub + (2 * n_booms if kind == "spatial" else n_booms)] *= factor
    return out
