"""The grids of the paper's studies (docs/theory/model.md §6), the findings checked on them, the report."""

from __future__ import annotations

from functools import partial

import numpy as np

from ..sweeps.sweep import sweep
from .common import GAS_SURFACE_INPUTS, base_config

STABILITY = ("stability",)

# What the paper states for the summary quantities it quantifies (docs/theory/model.md §6).
PAPER_VALUES = {
    "k2_uncontrollable_S2_0p3": 3.7,
    "k2_uncontrollable_S2_0p2": 4.0,
    "min_hinge_offset_behind_cm_for_xac_0": 1.1,
    "max_aero_center_ahead_with_hinge_at_nominal": 0.35,
}


def grid_study(resolution, backend, gas_surface="paper", *, config, grid, measures=STABILITY, title):
    """One of the paper's grids swept: the body of every study but the gas-surface comparison.

    Parameters
    ----------
    resolution : reproduce.Resolution
        Grid sizes of the studies.
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    config : str
        The shipped configuration swept (``"paper_2boom"``, ``"paper_4boom"``).
    grid : callable
        ``grid(resolution, base)``: the sweep's grid (path → values) for the grid sizes and
        the base configuration.
    measures : tuple of str
        The sweep's measures.
    title : str
        The dataset's ``title`` attribute (the figure's caption in the log).

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> from flexaero_sym.studies.reproduce import Resolution
    >>> ds = grid_study(Resolution(5, 5, 5, 5, 5), None, config="paper_2boom", title="a pair",
    ...                 grid=lambda r, base: {"pair.neutral_angle": np.linspace(100.0, 170.0, r.angles)})
    >>> ds.attrs["title"], ds["max_real_eigenvalue"].shape
    ('a pair', (5,))
    """
    base = base_config(config, gas_surface)
    ds = sweep(base, grid(resolution, base), backend=backend, progress=False, measures=measures)
    ds.attrs["title"] = title
    return ds


def _pair_grid(resolution, base):
    """Figs 6–7: a symmetric pair ±θ_o over hub area S_b (2 booms)."""
    return {"body.area": np.geomspace(0.1, 300.0, resolution.areas),
            "pair.neutral_angle": np.linspace(1.0, 179.0, resolution.angles)}


def gas_surface_comparison(resolution, backend, gas_surface="paper"):
    """Figs 7–8 under the three gas-surface models (the paper's future work).

    Parameters
    ----------
    resolution : reproduce.Resolution
        Grid sizes of the studies.
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    """
    import xarray as xr

    parts = [grid_study(resolution, backend, name, config="paper_2boom", grid=_pair_grid, title="")
             ["max_real_eigenvalue"] for name in GAS_SURFACE_INPUTS]
    ds = xr.concat(parts, dim=xr.DataArray(list(GAS_SURFACE_INPUTS), dims="gas_surface")).to_dataset()
    ds.attrs["title"] = "Figs 7-8 under the paper, Sentman and Schaaf-Chambre gas-surface models"
    ds.attrs["gas_surface_inputs"] = str(GAS_SURFACE_INPUTS)
    return ds


#: The paper's studies by dataset name: each is ``study(resolution, backend, gas_surface)``.
STUDIES = {
    "fig6_7_deflection_stability": partial(
        grid_study, config="paper_2boom", grid=_pair_grid, measures=("stability", "deflection"),
        title="Figs 6-7: static deflection and stability vs neutral angle and hub area"),
    # Fig 8: the stability boundary of far-back booms at large hub area, finer
    "fig8_stability_zoom": partial(
        grid_study, config="paper_2boom", title="Fig 8: stability boundary (zoom)",
        grid=lambda r, base: {"body.area": np.geomspace(10.0, 300.0, r.areas),
                              "pair.neutral_angle": np.linspace(120.0, 179.0, r.angles)}),
    # Fig 9: degree of controllability vs k_2 for several S_2 (booms ±135°), and free space
    "fig9_controllability": partial(
        grid_study, config="paper_2boom", measures=("controllability",),
        title="Fig 9: degree of controllability vs boom-2 spring constant",
        grid=lambda r, base: {"booms[1].area": np.array([0.1, 0.2, 0.3, 0.4]),
                              "atmosphere.density": np.array([0.0, base.value("atmosphere.density")]),
                              "booms[1].stiffness": np.linspace(2.0, 6.0, r.stiffness)}),
    # Fig 10: 4 booms, stability vs hinge x (all booms) and hub aero-centre x
    "fig10_hinge_aero_center": partial(
        grid_study, config="paper_4boom",
        title="Fig 10: stability vs hinge location and hub aero-centre location (4 booms)",
        grid=lambda r, base: {"boom_defaults.hinge[0]": np.linspace(-5.0, 0.0, r.hinge),
                              "body.aero_center[0]": np.linspace(-1.0, 1.0, r.aero_center)}),
    # Fig 11: the neighbourhood of the stability boundary of Fig 10
    "fig11_hinge_aero_center_zoom": partial(
        grid_study, config="paper_4boom", title="Fig 11: stability boundary vs hinge and aero centre (zoom)",
        grid=lambda r, base: {"boom_defaults.hinge[0]": np.linspace(-3.0, -0.5, r.hinge),
                              "body.aero_center[0]": np.linspace(-0.2, 0.8, r.aero_center)}),
    "gas_surface_comparison": gas_surface_comparison,
}


#: The boxes of Figs 7, 8, 10 and 11 (the studies' grids): configuration, x axis, y axis.
BOUNDARY_BOXES = {
    "fig6_7_deflection_stability": ("paper_2boom", ("pair.neutral_angle", 1.0, 179.0), ("body.area", 0.1, 300.0)),
    "fig8_stability_zoom": ("paper_2boom", ("pair.neutral_angle", 120.0, 179.0), ("body.area", 10.0, 300.0)),
    "fig10_hinge_aero_center": ("paper_4boom", ("boom_defaults.hinge[0]", -5.0, 0.0),
                                ("body.aero_center[0]", -1.0, 1.0)),
    "fig11_hinge_aero_center_zoom": ("paper_4boom", ("boom_defaults.hinge[0]", -3.0, -0.5),
                                     ("body.aero_center[0]", -0.2, 0.8)),
}


def exact_boundaries(backend, gas_surface="paper") -> dict:
    """The stability boundaries of Figs 7, 8, 10 and 11 by continuation (:func:`flexaero_sym.stability_boundary`).

    Parameters
    ----------
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    """
    from ..design.boundary import stability_boundary

    return {name: stability_boundary(base_config(config, gas_surface), x, y, backend=backend)
            for name, (config, x, y) in BOUNDARY_BOXES.items()}


def boundary_paragraph(boundaries: dict, datasets: dict) -> str:
    """Each exact boundary's cost beside its figure's grid.

    Parameters
    ----------
    boundaries : dict of str to BoundaryResult
        The traced boundaries by study name.
    datasets : dict of str to xarray.Dataset
        The studies' results by name (their grids).
    """
    lines = ["The black lines on Figs 7, 8, 10 and 11 are traced by pseudo-arclength continuation "
             "(`flexaero boundary`): every point has |α| ≤ 1e-10 of the spectral radius.", "",
             "| figure | curves | points | evaluations | grid points |", "|---|---|---|---|---|"]
    for name, result in boundaries.items():
        ds = datasets[name]
        grid = ds.sizes[BOUNDARY_BOXES[name][1][0]] * ds.sizes[BOUNDARY_BOXES[name][2][0]]
        lines.append(f"| {name} | {len(result.curves)} | {sum(len(c['x']) for c in result.curves)} | "
                     f"{result.evaluations} | {grid} |")
    return "\n".join(lines)


def gas_surface_paragraph(ds, onsets: dict) -> str:
    """What changes in the stability map when the gas-surface model changes (from the data).

    Parameters
    ----------
    ds : xarray.Dataset
        The study's sweep result.
    onsets : dict
        Buckling-onset hub area of each gas-surface model, m².
    """
    growth = ds["max_real_eigenvalue"]
    angle = ds["pair.neutral_angle"].values
    back, far_back = (angle > 95) & (angle < 175), angle >= 170
    lines, same_structure = [], True
    for name in ds["gas_surface"].values:
        g = growth.sel(gas_surface=name)
        small, large = g.isel({"body.area": 0}).values, g.isel({"body.area": -1}).values
        same_structure &= bool(np.all(small[back] < 0) and np.all(large[far_back] > 0))
        inputs = ", ".join(f"{k.split('.')[1]} = {v}" for k, v in GAS_SURFACE_INPUTS[str(name)].items()
                           if k != "gas_surface.model")
        lines.append(f"- `{name}`{f' ({inputs})' if inputs else ''}: {float((g < 0).mean()):.1%} of the "
                     f"Fig 7 grid stable; forward/backward boundary at the smallest S_b at θ_o ≈ "
                     f"{_boundary_angle(angle, small):.0f}°; buckling onset of the ±165° pair at "
                     f"S_b = {onsets[str(name)]:.4g} m².")
    verdict = ("Under all three models backward booms are stable at small S_b and far-back booms buckle at "
               "large S_b: the structure of the map is the paper's, only its boundaries move."
               if same_structure else
               "The structure of the map differs between the models (see the figure).")
    return ("The exact two-sided plates (Sentman, Schaaf–Chambre) add the leeward face's thermal pressure and "
            "replace the paper's rebound/specular model by accommodation coefficients "
            "(`fig7_8_gas_surface_comparison.png`).\n\n" + "\n".join(lines) + "\n\n" + verdict)


def _boundary_angle(angle, growth):
    """The smallest neutral angle above which the pair is stable (forward/backward boundary)."""
    unstable = angle[(growth > 0) & (angle < 120)]
    return float(unstable.max()) if unstable.size else float("nan")


def _finding(paper, ours, agrees):
    return {"paper": paper, "ours": ours, "agrees": bool(agrees)}


def findings(datasets, values) -> list[dict]:
    """The paper's statements (docs/theory/model.md §6) beside what our data show.

    Parameters
    ----------
    datasets : dict of str to xarray.Dataset
        The studies' results by name.
    values : dict
        The summary values.
    """
    ds = datasets["fig6_7_deflection_stability"]
    angle = ds["pair.neutral_angle"].values
    stab = ds["max_real_eigenvalue"]
    small, large = stab.isel({"body.area": 0}).values, stab.isel({"body.area": -1}).values
    s_small, s_large = ds["body.area"].values[0], ds["body.area"].values[-1]
    back, fwd = (angle > 95) & (angle < 175), (angle > 5) & (angle < 85)
    far_back, far_fwd = angle >= 170, angle <= 20
    deflect = ds["static_deflection_deg"].sel(angle="theta_1").isel({"body.area": -1}).values
    out = [
        _finding("At small hub area, backward booms (θ_o > 90°) are stable.",
                 f"S_b = {s_small:.3g} m²: {np.mean(small[back] < 0):.0%} of θ_o in (95°, 175°) stable.",
                 np.all(small[back] < 0)),
        _finding("At small hub area, forward booms are unstable.",
                 f"S_b = {s_small:.3g} m²: {np.mean(small[fwd] > 0):.0%} of θ_o in (5°, 85°) unstable; the "
                 f"boundary sits at θ_o ≈ {_boundary_angle(angle, small):.0f}° (the paper's text says 90°), so "
                 "booms slightly forward of vertical are still stable.",
                 np.all(small[angle <= 75] > 0)),
        _finding("As S_b grows, far-back booms go unstable (buckling-like mode).",
                 f"S_b = {s_large:.3g} m²: {np.mean(large[far_back] > 0):.0%} of θ_o ≥ 170° unstable; onset at "
                 f"±165° for S_b = {values['buckling_onset_hub_area_at_165deg']:.4g} m².",
                 np.all(large[far_back] > 0)),
        _finding("As S_b grows, far-forward booms become stable.",
                 f"S_b = {s_large:.3g} m²: {np.mean(large[far_fwd] < 0):.0%} of θ_o ≤ 20° stable.",
                 np.any(large[far_fwd] < 0)),
        _finding("Booms bend forward when the hub decelerates more than the booms (Fig 6).",
                 f"S_b = {s_large:.3g} m²: the +θ_o boom deflects {np.nanmin(deflect[back]):.3g}° to "
                 f"{np.nanmax(deflect[back]):.3g}° for θ_o in (95°, 175°) (negative = forward); sign change at "
                 f"±135° for S_b = {values['deflection_sign_change_hub_area_at_135deg']:.4g} m².",
                 np.all(deflect[back] < 0)),
        _finding("With S_2 = 0.2 the degree of controllability drops to zero at k_2 = 4.",
                 f"minimum at k_2 = {values['k2_uncontrollable_S2_0p2']:.6f} N m/rad.",
                 abs(values["k2_uncontrollable_S2_0p2"] - 4.0) < 1e-6),
        _finding("With S_2 = 0.3 it drops to zero near k_2 ≈ 3.7 N m/rad.",
                 f"minimum at k_2 = {values['k2_uncontrollable_S2_0p3']:.6f} N m/rad.",
                 abs(values["k2_uncontrollable_S2_0p3"] - 3.7) < 0.05),
        _finding("The same craft is controllable in free space at that k_2 (uncontrollable only in the aeroassist).",
                 _free_space_text(datasets["fig9_controllability"], values["k2_uncontrollable_S2_0p3"]),
                 _free_space_controllable(datasets["fig9_controllability"], values["k2_uncontrollable_S2_0p3"])),
        _finding("With aero centre and centre of mass coincident, the booms must be at least ~1.1 m behind.",
                 f"{values['min_hinge_offset_behind_cm_for_xac_0']:.4f} m.",
                 abs(values["min_hinge_offset_behind_cm_for_xac_0"] - 1.1) < 0.1),
        _finding("With the booms at the tail (x_b = −2.5 m) the aero centre may sit ~0.35 m ahead of the CM.",
                 f"{values['max_aero_center_ahead_with_hinge_at_nominal']:.4f} m.",
                 abs(values["max_aero_center_ahead_with_hinge_at_nominal"] - 0.35) < 0.05),
    ]
    return out


def _free_space_curve(ds, k2):
    curve = ds["log10_doc"].sel({"booms[1].area": 0.3, "atmosphere.density": 0.0})
    return curve.interp({"booms[1].stiffness": k2}).item(), curve.min().item()


def _free_space_text(ds, k2):
    at, lowest = _free_space_curve(ds, k2)
    return (f"free space (ρ = 0), S_2 = 0.3, k_2 = {k2:.3f}: log10 DoC = {at:.2f} "
            f"(lowest on the curve, at k_2 = 4 where the booms are identical in vacuum: {lowest:.2f}).")


def _free_space_controllable(ds, k2):
    at, lowest = _free_space_curve(ds, k2)
    return at > lowest + 2


def report(datasets, values, findings_, resolution, timings, figures, sections=(), gas_surface="paper") -> str:
    """``report.md``: findings beside the paper's, summary values, resolution and timing.

    Parameters
    ----------
    datasets : dict of str to xarray.Dataset
        The studies' results by name.
    values : dict
        The summary values.
    findings_ : list
        The checked findings (:func:`findings`).
    resolution : reproduce.Resolution
        Grid sizes of the studies.
    timings : dict
        Seconds per study.
    figures : list of pathlib.Path
        The written figures.
    sections : sequence of str
        Extra report sections.
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).
    """
    lines = ["# Schultz & Pines (AIAA 2002-4521) reproduced with flexaero-sym", "",
             "Each finding the paper states, beside what our model gives (docs/theory/model.md §6), with the "
             f"`{gas_surface}` gas-surface model.", "",
             "| # | the paper | ours | agrees |", "|---|---|---|---|"]
    for i, f in enumerate(findings_, 1):
        lines.append(f"| {i} | {f['paper']} | {f['ours']} | {'yes' if f['agrees'] else '**no**'} |")
    lines += ["", "## Summary values (`summary.json`, each found by root finding or 1-D minimization)", "",
              "| key | ours | paper |", "|---|---|---|"]
    for key, value in values.items():
        paper = PAPER_VALUES.get(key)
        lines.append(f"| `{key}` | {value:.6g} | {'' if paper is None else f'≈ {paper:g}'} |")
    for title, text in sections:
        lines += ["", f"## {title}", "", text]
    lines += ["", "## Figures", ""]
    lines += [f"- ![{p.stem}]({p.name})" for p in figures]
    lines += ["", "## Resolution and time", "",
              f"Grids: {resolution}.", "",
              "| study | points | seconds |", "|---|---|---|"]
    for name, ds in datasets.items():
        points = int(np.prod([ds.sizes[d] for d in ds.dims if d not in ("mode", "angle")]))
        lines.append(f"| {name} | {points} | {timings[name]:.2f} |")
    lines.append(f"| summary (root finding) | | {timings['summary']:.2f} |")
    lines += ["", "Controllability measure: the paper's |det [B, AB, …, A^{n−1}B]|, computed in the log "
              "domain from an orthonormal Krylov basis and normalized by Hadamard's bound "
              "Π‖A^k B‖ (so 1 means orthogonal Krylov vectors); `log10_doc` is its base-10 logarithm.", ""]
    return "\n".join(lines)
