"""
Degree of controllability against hinge stiffness (the paper's Fig. 9)
======================================================================

With the reaction wheel on the hub as the only input, the two booms become uncontrollable
when they are dynamically identical: here boom 2's stiffness is swept through boom 1's
(4 N m/rad), for two areas of boom 2. The dip marks the loss of controllability.
"""

import os

import matplotlib.pyplot as plt
import numpy as np

import flexaero_sym as fx

n = 41 if os.environ.get("FLEXAERO_EXAMPLE_SMALL") else 401

cfg = fx.load_config("paper_2boom")
k2 = np.linspace(2.0, 6.0, n)
fig, ax = plt.subplots(figsize=(6, 4))
for area in (0.2, 0.3):
    ds = fx.sweep(cfg.with_values({"booms[1].area": area}), {"booms[1].stiffness": k2},
                  measures=("doc",), progress=False)
    ax.plot(k2, ds["log10_doc"].values, label=f"S_2 = {area} m²")
ax.set_xlabel("k_2  [N m/rad]")
ax.set_ylabel("log10 degree of controllability")
ax.set_title("Hadamard-normalized degree of controllability")
ax.legend()
fig.tight_layout()
