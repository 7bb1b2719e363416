"""Mode shapes of a linear model: which angles each oscillation (or decay) moves.

For every eigenvalue of ``A`` (one of each complex-conjugate pair) the angle part ``v_q`` of
its eigenvector gives the mode's shape; since the rate part is ``λ v_q`` the angles say it
all. Each angle's share is ``|v_q,j|² / Σ |v_q|²`` (all angles are radians, so the shares
compare like with like), summed into groups: the hub's pitch (θ_b), roll and yaw, the booms'
in-plane angles θ_n and, in the spatial model, their out-of-plane angles ψ_n. A group takes
part in a mode when it carries at least ``threshold`` of it (default 1e-6 of the squared
angles, i.e. about 1e-3 of the mode's amplitude: the hub is some 300 times heavier than a
boom, so a bending mode turns it by little, and a symmetric layout's decoupled blocks
give shares of 1e-30). In the spatial model the modes where roll or yaw take part together
with ψ_n are flagged ``lateral_bending``: in a configuration symmetric about the x–z plane
they are the lateral block's, and pitch does not take part in them.

Examples
--------
>>> import flexaero_sym as fx
>>> cfg = fx.load_config("paper_2boom")
>>> table = mode_table(fx.model_for(cfg).linearize(cfg))
>>> [row["dominant"] for row in table][:2]
['pitch', 'theta']
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError

__all__ = ["COUPLING_THRESHOLD", "GROUPS", "format_mode_table", "mode_table"]

#: A group carrying at least this share of a mode's squared angles takes part in it.
COUPLING_THRESHOLD = 1e-6
#: The angle groups, by the state names' stems.
GROUPS = ("pitch", "roll", "yaw", "theta", "psi")


def _group(name: str) -> str:
    if name in ("theta_b", "pitch"):
        return "pitch"
    if name in ("roll", "yaw"):
        return name
    return name.split("_")[0]  # theta_n, psi_n


def mode_table(lin, threshold: float = COUPLING_THRESHOLD) -> list[dict]:
    """One row per mode (complex pairs once, positive imaginary part) of one linear model.

    Parameters
    ----------
    lin : flexaero_sym.model.linear.LinearModel
        One configuration (not a batch).
    threshold : float
        Share of the mode a group needs to count as taking part (default 1e-6).

    Returns
    -------
    list of dict
        Sorted by frequency: ``eigenvalue`` (complex, 1/s), ``frequency_hz`` (``|Im λ| / 2π``),
        ``damping_ratio`` (``−Re λ / |λ|``, NaN for λ = 0), ``shares`` (group -> share of the
        mode, summing to 1), ``dominant`` (the largest group), ``groups`` (those above
        ``threshold``) and ``lateral_bending`` (roll or yaw together with ψ above ``threshold``).

    Raises
    ------
    InvalidInputError
        For a batched model or a threshold outside (0, 1).

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom")
    >>> rows = mode_table(fx.model_for(cfg).linearize(cfg))
    >>> len(rows), round(sum(rows[0]["shares"].values()), 12)
    (3, 1.0)
    """
    if lin.batch_shape:
        raise InvalidInputError(f"mode_table takes one linear model; this one is batched {lin.batch_shape}")
    if not 0.0 < threshold < 1.0:
        raise InvalidInputError(f"threshold must be in (0, 1), got {threshold!r}")
    n_q = lin.n_states // 2
    names = lin.state_names[:n_q]
    eigenvalues, vectors = np.linalg.eig(lin.A)
    rows = []
    for k in np.flatnonzero(eigenvalues.imag >= 0):
        angles = np.abs(vectors[:n_q, k]) ** 2
        if angles.sum() == 0.0:  # a pure-rate vector cannot occur (rates = λ angles); guard anyway
            continue
        angles = angles / angles.sum()
        shares = {g: 0.0 for g in GROUPS if any(_group(name) == g for name in names)}
        for name, share in zip(names, angles):
            shares[_group(name)] += float(share)
        lam = complex(eigenvalues[k])
        groups = [g for g, share in shares.items() if share >= threshold]
        rows.append({
            "eigenvalue": lam,
            "frequency_hz": abs(lam.imag) / (2 * np.pi),
            "damping_ratio": -lam.real / abs(lam) if lam != 0 else float("nan"),
            "shares": shares,
            "dominant": max(shares, key=shares.get),
            "groups": groups,
            "lateral_bending": "psi" in groups and ("roll" in groups or "yaw" in groups),
        })
    rows.sort(key=lambda row: (row["frequency_hz"], row["eigenvalue"].real))
    return rows


def format_mode_table(rows: list[dict]) -> str:
    """The rows of :func:`mode_table` as a Markdown table (shares of the squared angles).

    Parameters
    ----------
    rows : list of dict

    Examples
    --------
    >>> import flexaero_sym as fx
    >>> cfg = fx.load_config("paper_2boom")
    >>> print(format_mode_table(mode_table(fx.model_for(cfg).linearize(cfg))).splitlines()[0])
    | mode | eigenvalue (1/s) | f (mHz) | zeta | pitch | theta | takes part |
    """
    groups = list(rows[0]["shares"]) if rows else []
    lines = ["| mode | eigenvalue (1/s) | f (mHz) | zeta | " + " | ".join(groups) + " | takes part |",
             "|---" * (len(groups) + 5) + "|"]
    for i, row in enumerate(rows, 1):
        lam = row["eigenvalue"]
        shares = " | ".join(f"{row['shares'][g]:.2g}" for g in groups)
        couples = ", ".join(row["groups"]) + (" **(roll/yaw + out-of-plane)**" if row["lateral_bending"] else "")
        lines.append(f"| {i} | {lam.real:.3e} {lam.imag:+.3e}j | {1e3 * row['frequency_hz']:.3f} | "
                     f"{row['damping_ratio']:.3g} | {shares} | {couples} |")
    return "\n".join(lines)
