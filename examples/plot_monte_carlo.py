"""
Failure odds of a dispersed pass, open loop and with the LQG schedule
=====================================================================

``paper_2boom_mission`` flies the nominal two-boom craft through its 130 × 2000 km pass with a
mean-reverting density perturbation (σ = 0.3 in log ρ, τ = 60 s), dispersed drag, aero centre,
boom stiffness and damping, accommodation and initial attitude, sensor noise and a wheel of
0.05 N m and 1.5 N m s. A pass fails when the pointing error passes 1°, a boom 8° or the
hottest surface 6e5 J/m². The Monte Carlo flies the same draws open loop and with an LQG
schedule designed on the nominal pass; then a campaign of passes walks the apogee down.
"""

import os

import matplotlib.pyplot as plt
import numpy as np

import flexaero_sym as fx
from flexaero_sym.flight.dispersions import nominal_config

small = bool(os.environ.get("FLEXAERO_EXAMPLE_SMALL"))
cfg = fx.load_config("paper_2boom_mission")
if small:
    cfg = cfg.with_values({"orbit.window": [-100.0, 100.0]})
draws = 10 if small else 100
start = cfg.orbit["window"][0]

# The flight computer knows the nominal pass only: the schedule is designed there.
schedule = fx.design_schedule(nominal_config(cfg), method="lqg", times=np.linspace(start, 0.0, 7))
runs = {"open loop": fx.monte_carlo(cfg, draws=draws, seed=0),
        "LQG schedule": fx.monte_carlo(cfg, schedule, draws=draws, seed=0)}

fig, axes = plt.subplots(1, 3, figsize=(12, 4))
for k, (name, run) in enumerate(runs.items()):
    ds = run.dataset
    p = ds["failure_probability"].sel(requirement="any").item()
    low, high = (ds[f"failure_ci_{s}"].sel(requirement="any").item() for s in ("low", "high"))
    print(f"{name}: P(fail) = {p:.2f} [{low:.2f}, {high:.2f}] (95 %), Δv p50 "
          f"{run.to_json()['delta_v']['p50']:.3f} m/s")
    band = ds["pointing_error_band"]
    axes[0].fill_between(ds["t"], band[0], band[2], alpha=0.3, color=f"C{k}")
    axes[0].plot(ds["t"], band[1], color=f"C{k}", label=f"{name}: P(fail) {p:.2f} [{low:.2f}, {high:.2f}]")
    axes[1].hist(ds["peak_pointing_error_deg"], bins=20, alpha=0.6, color=f"C{k}", label=name)
axes[0].set_xlabel("time from perigee (s)")
axes[0].set_ylabel("pointing error (deg), p5-p50-p95")
axes[0].legend(fontsize=7)
axes[1].axvline(cfg.requirements["max_pointing_error_deg"], color="k", lw=1, label="limit")
axes[1].set_xlabel("peak pointing error (deg)")
axes[1].set_ylabel("draws")
axes[1].legend(fontsize=7)

campaign = fx.campaign(cfg, passes=2 if small else 6, points=41 if small else 241)
axes[2].plot(campaign["pass_number"], campaign["apogee_after"], "o-")
axes[2].set_xlabel("pass")
axes[2].set_ylabel("apogee after the pass (km)")
axes[2].set_title(f"Δv {campaign['delta_v'].values.mean():.2f} m/s per pass", fontsize=9)
fig.tight_layout()
