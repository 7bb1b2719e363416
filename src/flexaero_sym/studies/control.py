"""The closed-loop section of ``flexaero reproduce --control``: the paper's maps with a wheel controller.

Three studies, each with its numbers for ``summary.json`` (key ``closed_loop``) and a
paragraph for ``report.md``:

* **Fig 7 closed loop**: one LQR (Bryson weights) designed at the nominal point, held fixed
  over the Fig 7 grid (hub area × neutral angle of the pair), through
  ``fx.sweep(..., controller=)``.
* **Fig 9 uncontrollable mode**: booms at ±135°, S₂ = 0.3 m², k₂ at the summary's
  uncontrollable value; the open-loop eigenvalue with the smallest PBH σ_min is looked for
  among the closed-loop eigenvalues of an LQR designed there.
* **The pass with and without control**: ``paper_2boom_pass`` with a wheel (0.05 N m, 5 N m s)
  and sensors (0.01°, 0.001°/s, seed 0), open loop (:func:`flexaero_sym.simulate`) against an
  LQG scheduled over the inbound half (:func:`flexaero_sym.simulate_pass`).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from ..analysis import controllability
from ..control.closed_loop import linear_closed_loop_eigenvalues
from ..flight.closed_loop import simulate_pass
from ..config.configuration import load_config
from ..control.design import design_controller, design_schedule
from ..model.models import model_for
from ..simulation.planar import simulate
from .common import base_config
from ..sweeps.sweep import sweep

__all__ = ["PASS_HARDWARE", "closed_loop_section"]

#: The wheel and sensors of the pass study (docs/theory/control.md §1 inputs).
PASS_HARDWARE = {"actuator.max_torque": 0.05, "actuator.max_momentum": 5.0, "sensors.attitude_noise": 0.01,
                 "sensors.rate_noise": 0.001, "sensors.seed": 0}


def _fig7(ds_open, backend, gas_surface):
    cfg = base_config("paper_2boom", gas_surface)
    ctrl = design_controller(cfg, "lqr", backend=backend)
    grid = {name: ds_open[name].values for name in ("body.area", "pair.neutral_angle")}
    ds = sweep(cfg, grid, backend=backend, progress=False, measures=("stability",), controller=ctrl)
    evaluated = np.isfinite(ds["max_real_eigenvalue"].values)
    values = {
        "fig7_points": int(evaluated.sum()),
        "fig7_open_loop_stable_fraction": float((ds["max_real_eigenvalue"].values[evaluated] < 0).mean()),
        "fig7_closed_loop_stable_fraction":
            float((ds["closed_loop_max_real_eigenvalue"].values[evaluated] < 0).mean()),
        "fig7_closed_loop_worst_max_real_eigenvalue": float(np.nanmax(ds["closed_loop_max_real_eigenvalue"])),
    }
    return ds, values


def _fig9(k2, backend, gas_surface):
    cfg = base_config("paper_2boom", gas_surface).with_values({"booms[1].area": 0.3, "booms[1].stiffness": k2})
    lin = model_for(cfg, backend).linearize(cfg)
    pbh = controllability.pbh(lin.A, lin.B)
    mode = complex(pbh.least_controllable_eigenvalue)
    closed = linear_closed_loop_eigenvalues(lin, design_controller(cfg, "lqr", backend=backend))
    open_loop = lin.eigenvalues()
    return {
        "fig9_k2": float(k2),
        "fig9_uncontrollable_eigenvalue": [mode.real, abs(mode.imag)],
        "fig9_pbh_sigma_min": float(pbh.least_sigma_min),
        "fig9_distance_to_nearest_closed_loop_eigenvalue": float(np.abs(closed - mode).min()),
        "fig9_open_loop_max_real_eigenvalue": float(open_loop.real.max()),
        "fig9_closed_loop_max_real_eigenvalue": float(closed.real.max()),
    }


def _pass(backend):
    cfg = load_config("paper_2boom_pass").with_values(PASS_HARDWARE)
    sched = design_schedule(cfg, method="lqg", times=np.linspace(-600.0, 0.0, 13), backend=backend)
    run = simulate_pass(cfg, sched, backend=backend)
    free = simulate(cfg, t_eval=run.t, backend=backend)
    zeros = np.zeros(run.t.size)
    open_loop = SimpleNamespace(t=run.t, theta=free.theta, theta_ref=0.0, u=zeros, wheel_momentum=zeros)
    closed = run.summary()
    values = {
        "pass_open_loop_pointing_error_max_deg": float(np.degrees(np.abs(free.theta[:, 0])).max()),
        "pass_closed_loop_pointing_error_max_deg": closed["pointing_error_max_deg"],
        "pass_closed_loop_pointing_error_rms_deg": closed["pointing_error_rms_deg"],
        "pass_open_loop_boom_deflection_max_deg": float(np.degrees(np.abs(free.theta[:, 1:])).max()),
        "pass_closed_loop_boom_deflection_max_deg": float(max(closed["boom_deflection_max_deg"])),
        "pass_max_abs_torque": closed["max_abs_torque"], "pass_max_abs_momentum": closed["max_abs_momentum"],
        "pass_saturated_time_s": closed["saturated_time_s"],
    }
    return [("open loop", open_loop), ("LQG schedule", run)], values


def closed_loop_section(datasets, values, out, backend=None, gas_surface="paper"):
    """The three closed-loop studies: their numbers, the report paragraph and the figures.

    Parameters
    ----------
    datasets : dict of str to xarray.Dataset
        The paper's studies (``fig6_7_deflection_stability`` gives the Fig 7 grid).
    values : dict
        The summary values (``k2_uncontrollable_S2_0p3``).
    out : pathlib.Path
        Folder of the figures.
    backend : {'c', 'numpy'} or None
        Kernel backend (None: the default backend).
    gas_surface : str
        Gas-surface model of the booms (``flexaero_sym.gas_surface.GAS_SURFACE_MODELS``).

    Returns
    -------
    tuple of (dict, str, list of pathlib.Path)
        ``summary.json``'s ``closed_loop`` values, the report section, the figures.

    Examples
    --------
    >>> from flexaero_sym.studies.control import closed_loop_section
    >>> numbers, text, figures = closed_loop_section(datasets, values, out)  # doctest: +SKIP
    """
    from .. import plots

    ds7, fig7 = _fig7(datasets["fig6_7_deflection_stability"], backend, gas_surface)
    fig9 = _fig9(values["k2_uncontrollable_S2_0p3"], backend, gas_surface)
    runs, flown = _pass(backend)
    figures = [plots.closed_loop_fig7(ds7, out / "control_fig7_closed_loop.png"),
               plots.closed_loop_pass_figure(runs, out / "control_pass.png")]
    numbers = {**fig7, **fig9, **flown}
    re, im = fig9["fig9_uncontrollable_eigenvalue"]
    text = "\n".join([
        (f"One LQR (Bryson weights, `lqr`) designed at the nominal point and held fixed over the Fig 7 grid "
        f"({fig7['fig7_points']} points): open loop {100 * fig7['fig7_open_loop_stable_fraction']:.1f} % stable, "
        f"closed loop {100 * fig7['fig7_closed_loop_stable_fraction']:.1f} % (worst closed-loop max Re λ "
        f"{fig7['fig7_closed_loop_worst_max_real_eigenvalue']:.4g} 1/s): the open-loop instabilities move the hub, "
        "which the wheel holds."),
        "",
        (f"Fig 9 configuration (±135°, S₂ = 0.3 m², k₂ = {fig9['fig9_k2']:.6g} N m/rad): the mode the wheel cannot "
        f"move (PBH σ_min {fig9['fig9_pbh_sigma_min']:.2e}) has λ = {re:.6g} ± {im:.6g}j open loop; the nearest "
        f"closed-loop eigenvalue of an LQR designed there is {fig9['fig9_distance_to_nearest_closed_loop_eigenvalue']:.2e} "
        "away — feedback leaves it where it was."),
        "",
        (f"The pass (`paper_2boom_pass`, wheel 0.05 N m / 5 N m s, sensors 0.01° and 0.001°/s, seed 0), "
        f"LQG scheduled in log q̄ over 13 frozen times −600..0 s: hub pointing error max "
        f"{flown['pass_open_loop_pointing_error_max_deg']:.3g}° open loop, "
        f"{flown['pass_closed_loop_pointing_error_max_deg']:.3g}° closed loop (rms "
        f"{flown['pass_closed_loop_pointing_error_rms_deg']:.3g}°); boom deflection max "
        f"{flown['pass_open_loop_boom_deflection_max_deg']:.3g}° open loop, "
        f"{flown['pass_closed_loop_boom_deflection_max_deg']:.3g}° closed loop (the aerodynamic load bends them); "
        f"torque ≤ {flown['pass_max_abs_torque']:.3g} N m, wheel momentum ≤ {flown['pass_max_abs_momentum']:.3g} N m s, "
        f"{flown['pass_saturated_time_s']:g} s in saturation."),
    ])
    return numbers, text, figures
