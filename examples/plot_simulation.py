"""
Nonlinear response beside the linear model
==========================================

Start the two-boom spacecraft with the booms deflected by ±5° and integrate the nonlinear
equations; the linear model about the neutral attitude follows the same motion closely at
this amplitude.
"""

import os

import matplotlib.pyplot as plt
import numpy as np

import flexaero_sym as fx

t_end = 60.0 if os.environ.get("FLEXAERO_EXAMPLE_SMALL") else 600.0

cfg = fx.load_config("paper_2boom")
run = fx.simulate(cfg, t_end=t_end, x0=np.radians([0, 5, -5, 0, 0, 0]),
                  t_eval=np.linspace(0.0, t_end, 601))

fig, ax = plt.subplots(figsize=(7, 4))
for i, name in enumerate(run.state_names[: run.theta.shape[1]]):
    line, = ax.plot(run.t, np.degrees(run.theta[:, i]), label=f"{name} (nonlinear)")
    ax.plot(run.t, np.degrees(run.linear.theta[:, i]), "--", color=line.get_color())
ax.set_xlabel("t  [s]")
ax.set_ylabel("angle  [deg]   (dashed: linear)")
ax.set_title("Free response from ±5° boom deflection")
ax.legend(fontsize=8)
fig.tight_layout()
