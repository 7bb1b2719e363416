"""Figures of the paper's studies (matplotlib, non-interactive Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _stability_norm(values):
    from matplotlib.colors import SymLogNorm

    bound = float(np.nanmax(np.abs(values))) or 1.0
    return SymLogNorm(linthresh=1e-9, vmin=-bound, vmax=bound, base=10)


def stability_map(ax, x, y, growth, xlabel, ylabel, title, log_y=False):
    """Filled map of max Re λ (blue stable, red unstable) with the boundary max Re λ = 0.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes.
    x, y : ndarray
        Grid coordinates.
    growth : ndarray, shape (len(y), len(x))
        max Re λ, 1/s.
    xlabel, ylabel, title : str
        Axis labels and title.
    log_y : bool
        Logarithmic y axis.
    """
    plt = _pyplot()
    mesh = ax.pcolormesh(x, y, growth, cmap="RdBu_r", norm=_stability_norm(growth), shading="nearest")
    ax.contour(x, y, growth, levels=[0.0], colors="k", linewidths=1.5)
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    bar = plt.colorbar(mesh, ax=ax)
    bar.set_label("max Re(λ)  [1/s]   (black line: 0, stability boundary)")
    return mesh


def boundary_overlay(ax, boundary, label: bool = True):
    """Draw the curves of a :class:`flexaero_sym.BoundaryResult` onto axes (any sweep map).

    Divergence points are drawn as a solid black line, flutter as a dashed magenta line,
    switch points (another mode becomes critical) as open circles.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Target axes, in the boundary's x and y units.
    boundary : BoundaryResult
        The traced curves.
    label : bool
        Add legend entries.
    """
    styles = {"divergence": dict(color="k", ls="-"), "flutter": dict(color="m", ls="--")}
    seen = set()
    for curve in boundary.curves:
        x, y, kind = np.asarray(curve["x"]), np.asarray(curve["y"]), list(curve["kind"])
        start = 0
        for i in range(1, len(kind) + 1):  # one line per run of the same kind
            if i == len(kind) or kind[i] != kind[start]:
                name = kind[start]
                ax.plot(x[start:i + 1], y[start:i + 1], lw=2.2, **styles[name],
                        label=f"exact boundary ({name})" if label and name not in seen else None)
                seen.add(name)
                start = i
        switch = np.asarray(curve["switch"], dtype=bool)
        if switch.any():
            ax.plot(x[switch], y[switch], "o", mfc="none", mec="k", ms=7,
                    label="switch point" if label and "switch" not in seen else None)
            seen.add("switch")
    if label and seen:
        ax.legend(loc="best", fontsize=8)


def boundary_figure(boundary, path, title: str = "stability boundary (α = 0) by continuation"):
    """The coarse scan's α map of a :class:`flexaero_sym.BoundaryResult` with its exact curves.

    Parameters
    ----------
    boundary : BoundaryResult
        The traced curves (its ``scan`` is the background).
    path : str or pathlib.Path
        Output file.
    title : str
        Figure title.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    scan = boundary.scan
    stability_map(ax, scan["x"], scan["y"], scan["alpha"], boundary.x_path, boundary.y_path,
                  f"{title}\n{boundary.evaluations} evaluations; background: the {len(scan['x'])} x "
                  f"{len(scan['y'])} starting scan", log_y=boundary.y_scale == "log")
    if boundary.x_scale == "log":
        ax.set_xscale("log")
    boundary_overlay(ax, boundary)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


def fig6_deflection(ds, path):
    """Fig 6: static deflection of the +θ_o boom over neutral angle and hub area.

    Parameters
    ----------
    ds : xarray.Dataset
        The study's sweep result.
    path : str or pathlib.Path
        Output file.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    angle, area = ds["pair.neutral_angle"].values, ds["body.area"].values
    deflection = ds["static_deflection_deg"].sel(angle="theta_1").transpose("body.area", "pair.neutral_angle").values
    bound = float(np.nanpercentile(np.abs(deflection), 99)) or 1.0
    mesh = ax.pcolormesh(angle, area, deflection, cmap="PuOr_r", vmin=-bound, vmax=bound, shading="nearest")
    ax.contour(angle, area, deflection, levels=[0.0], colors="k", linewidths=1.5)
    ax.set_yscale("log")
    ax.set_xlabel("neutral boom angle θ_o of the pair ±θ_o  [deg]")
    ax.set_ylabel("hub area S_b  [m²]")
    ax.set_title("Fig 6: static deflection of the +θ_o boom (linear steady state)")
    bar = fig.colorbar(mesh, ax=ax)
    bar.set_label("deflection θ_1  [deg]   (> 0: bends further back; black: 0)")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _pair_map(ds, path, title, boundary=None):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    growth = ds["max_real_eigenvalue"].transpose("body.area", "pair.neutral_angle").values
    stability_map(ax, ds["pair.neutral_angle"].values, ds["body.area"].values, growth,
                  "neutral boom angle θ_o of the pair ±θ_o  [deg]", "hub area S_b  [m²]", title, log_y=True)
    if boundary is not None:
        boundary_overlay(ax, boundary)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def fig9_controllability(ds, path, k2_marks=()):
    """Fig 9: log10 degree of controllability against boom 2's stiffness.

    Parameters
    ----------
    ds : xarray.Dataset
        The study's sweep result.
    path : str or pathlib.Path
        Output file.
    k2_marks : sequence of float
        Stiffnesses to mark (the computed loss of controllability).
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5), constrained_layout=True)
    k2 = ds["booms[1].stiffness"].values
    densities = ds["atmosphere.density"].values
    for area in ds["booms[1].area"].values:
        curve = ds["log10_doc"].sel({"booms[1].area": area, "atmosphere.density": densities.max()})
        ax.plot(k2, curve.values, label=f"aeroassist, S_2 = {area:g} m²")
    free = ds["log10_doc"].sel({"booms[1].area": 0.3, "atmosphere.density": 0.0})
    ax.plot(k2, free.values, "k--", label="free space (ρ = 0), any S_2")
    for k in k2_marks:
        ax.axvline(k, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("spring constant of boom 2, k_2  [N m/rad]")
    ax.set_ylabel("log10 degree of controllability  [–]")
    ax.set_title("Fig 9: degree of controllability, booms at ±135° (|det C| / Π‖A^k B‖)")
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _hinge_map(ds, path, title, values, boundary=None):
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5.5), constrained_layout=True)
    growth = ds["max_real_eigenvalue"].transpose("body.aero_center[0]", "boom_defaults.hinge[0]").values
    stability_map(ax, ds["boom_defaults.hinge[0]"].values, ds["body.aero_center[0]"].values, growth,
                  "hinge location x_b of every boom (body x; < 0: behind the CM)  [m]",
                  "hub aero-centre location x_acb (> 0: ahead of the CM)  [m]", title)
    if boundary is not None:
        boundary_overlay(ax, boundary)
    # The two summary values located by root finding, on the boundary they describe.
    marks = [(-2.5, values["max_aero_center_ahead_with_hinge_at_nominal"], "x_acb max at x_b = −2.5 m"),
             (-values["min_hinge_offset_behind_cm_for_xac_0"], 0.0, "x_b min at x_acb = 0")]
    for x, y, label in marks:
        ax.plot(x, y, "o", mfc="none", mec="k", ms=9)
        ax.annotate(f"{label}: ({x:.3f}, {y:.3f})", (x, y), xytext=(8, 8), textcoords="offset points", fontsize=8)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def gas_surface_comparison(ds, path):
    """Figs 7–8's stability map under each gas-surface model, boundaries overlaid.

    Parameters
    ----------
    ds : xarray.Dataset
        The study's sweep result.
    path : str or pathlib.Path
        Output file.
    """
    plt = _pyplot()
    models = list(ds["gas_surface"].values)
    fig, axes = plt.subplots(1, len(models) + 1, figsize=(5.2 * (len(models) + 1), 4.8), constrained_layout=True)
    angle, area = ds["pair.neutral_angle"].values, ds["body.area"].values
    styles = ["k-", "C1--", "C2:"]
    for ax, name in zip(axes, models):
        growth = ds["max_real_eigenvalue"].sel(gas_surface=name).transpose("body.area", "pair.neutral_angle").values
        stability_map(ax, angle, area, growth, "neutral angle θ_o  [deg]", "hub area S_b  [m²]",
                      f"{name}", log_y=True)
    ax = axes[-1]
    for name, style in zip(models, styles):
        growth = ds["max_real_eigenvalue"].sel(gas_surface=name).transpose("body.area", "pair.neutral_angle").values
        color = style.rstrip("-:")  # "k-" -> "k", "C1--" -> "C1": matplotlib 3.10 rejects "k-" as a colour
        ax.contour(angle, area, growth, levels=[0.0], colors=color, linestyles=style[len(color):] or "-")
        ax.plot([], [], style, label=name)
    ax.set_yscale("log")
    ax.set_xlabel("neutral angle θ_o  [deg]")
    ax.set_ylabel("hub area S_b  [m²]")
    ax.set_title("stability boundaries (max Re λ = 0)")
    ax.legend(loc="lower left")
    fig.suptitle("Figs 7–8 under three gas–surface models (2 booms at ±θ_o)")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def paper_figures(datasets, out_dir, values, boundaries=None) -> list[Path]:
    """Write the PNG figures of Figs 6–11 into ``out_dir``; returns their paths.

    ``values`` are the summary values (marked on Figs 9–11).

    Parameters
    ----------
    datasets : dict of str to xarray.Dataset
        The studies' results by name.
    out_dir : pathlib.Path
        Folder receiving the PNG files.
    values : dict
        The summary values (marked on the figures).
    boundaries : dict of str to BoundaryResult, optional
        Exact boundaries by study name (``studies.paper.exact_boundaries``), drawn on Figs 7, 8, 10, 11.
    """
    out = Path(out_dir)
    pair = datasets["fig6_7_deflection_stability"]
    exact = (boundaries or {}).get
    return [
        fig6_deflection(pair, out / "fig6_static_deflection.png"),
        _pair_map(pair, out / "fig7_stability.png", "Fig 7: largest real part of the eigenvalues (2 booms)",
                  exact("fig6_7_deflection_stability")),
        _pair_map(datasets["fig8_stability_zoom"], out / "fig8_stability_zoom.png",
                  "Fig 8: stability boundary, far-back booms (zoom)", exact("fig8_stability_zoom")),
        fig9_controllability(datasets["fig9_controllability"], out / "fig9_controllability.png",
                             (values["k2_uncontrollable_S2_0p3"], values["k2_uncontrollable_S2_0p2"])),
        _hinge_map(datasets["fig10_hinge_aero_center"], out / "fig10_hinge_aero_center.png",
                   "Fig 10: stability vs hinge and aero-centre location (4 booms)", values,
                   exact("fig10_hinge_aero_center")),
        _hinge_map(datasets["fig11_hinge_aero_center_zoom"], out / "fig11_hinge_aero_center_zoom.png",
                   "Fig 11: stability boundary (zoom)", values, exact("fig11_hinge_aero_center_zoom")),
        gas_surface_comparison(datasets["gas_surface_comparison"], out / "fig7_8_gas_surface_comparison.png"),
    ]


def sensitivity_bars(report: dict, path, top: int = 15):
    """Horizontal bars of ∂Re λ/∂p × scale for the most influential parameters.

    Parameters
    ----------
    report : dict
        :meth:`SensitivityResult.to_json` of the configuration.
    path : str or pathlib.Path
        Output file.
    top : int
        Number of bars.
    """
    plt = _pyplot()
    rows = report["parameters"][:top][::-1]
    fig, ax = plt.subplots(figsize=(8, 0.35 * len(rows) + 1.5), constrained_layout=True)
    values = [r["scaled_real"] for r in rows]
    ax.barh([f"{r['path']} ({r['unit']})" for r in rows], values,
            color=["tab:red" if v > 0 else "tab:blue" for v in values])
    ax.axvline(0, color="k", lw=0.8)
    re, im = report["eigenvalue"]
    ax.set_xlabel("∂Re(λ)/∂p × max(|p|, 1 unit)  [1/s]   (> 0: destabilizing)")
    ax.set_title(f"Sensitivity of the least-stable eigenvalue λ = {re:.3e} {im:+.3e}j")
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def closed_loop_pass_figure(runs, path):
    """Pointing error, boom deflections, wheel torque and wheel momentum of pass runs vs time.

    Parameters
    ----------
    runs : sequence of (str, ClosedLoopPassResult-like)
        Label and run; a run needs ``t``, ``theta`` (rad), ``theta_ref``, ``u`` and
        ``wheel_momentum`` (an open-loop run may give zeros for the last two).
    path : str or pathlib.Path
        Output file.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(9, 10), sharex=True, constrained_layout=True)
    for i, (label, run) in enumerate(runs):
        color = f"C{i}"
        axes[0].plot(run.t, np.degrees(run.theta[:, 0] - run.theta_ref), color=color, lw=0.8, label=label)
        for n in range(1, run.theta.shape[1]):
            axes[1].plot(run.t, np.degrees(run.theta[:, n]), color=color, lw=0.8,
                         ls=("-", "--", ":", "-.")[(n - 1) % 4], label=f"{label}: boom {n}")
        axes[2].plot(run.t, run.u, color=color, lw=0.8, label=label)
        axes[3].plot(run.t, run.wheel_momentum, color=color, lw=0.8, label=label)
    for ax, name in zip(axes, ("pointing error θ_b − θ_ref (deg)", "boom deflection (deg)", "wheel torque (N m)",
                               "wheel momentum (N m s)")):
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[-1].set_xlabel("time from perigee (s)")
    axes[0].set_title("closed-loop pass")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def closed_loop_fig7(ds, path):
    """Fig 7 side by side: open-loop and closed-loop max Re λ of a fixed design over the same grid.

    Parameters
    ----------
    ds : xarray.Dataset
        A sweep over ``body.area`` × ``pair.neutral_angle`` with ``controller=`` (both
        ``max_real_eigenvalue`` and ``closed_loop_max_real_eigenvalue``).
    path : str or pathlib.Path
        Output file.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5), constrained_layout=True)
    for ax, name, title in zip(axes, ("max_real_eigenvalue", "closed_loop_max_real_eigenvalue"),
                               ("Fig 7 open loop", "Fig 7 closed loop, one LQR designed at the nominal point")):
        growth = ds[name].transpose("body.area", "pair.neutral_angle").values
        stability_map(ax, ds["pair.neutral_angle"].values, ds["body.area"].values, growth,
                      "neutral boom angle θ_o of the pair ±θ_o  [deg]", "hub area S_b  [m²]", title, log_y=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


def mode_shares(rows: list[dict], path=None, title: str = "Mode shapes: share of each angle group"):
    """Map of each mode's angle-group shares, log10 (:func:`flexaero_sym.analysis.modes.mode_table`).

    A boom mode turns the heavy hub by little (shares of 1e-6 to 1e-4) and a decoupled group
    has none (1e-30), so the colour is ``log10(share)`` from -12 to 0; modes where roll or yaw
    take part with the out-of-plane bending ψ are starred.

    Parameters
    ----------
    rows : list of dict
        :func:`flexaero_sym.analysis.modes.mode_table` of one linear model.
    path : str or pathlib.Path, optional
        Output file (the figure is then closed); ``None`` returns the open figure.
    title : str
        Figure title.
    """
    plt = _pyplot()
    groups = list(rows[0]["shares"])
    shares = np.array([[row["shares"][g] for row in rows] for g in groups])
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(rows) + 2.5), 3.6), constrained_layout=True)
    mesh = ax.pcolormesh(np.log10(np.maximum(shares, 1e-12)), cmap="viridis", vmin=-12, vmax=0)
    ax.set_yticks(np.arange(len(groups)) + 0.5, groups)
    labels = [f"{1e3 * row['frequency_hz']:.2f}" + ("*" if row["lateral_bending"] else "") for row in rows]
    ax.set_xticks(np.arange(len(rows)) + 0.5, labels, rotation=60, fontsize="small")
    ax.set_xlabel("mode frequency (mHz; * roll/yaw with out-of-plane bending)")
    ax.set_title(title)
    plt.colorbar(mesh, ax=ax).set_label("log10 share of the mode's squared angles")
    if path is None:
        return fig
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
