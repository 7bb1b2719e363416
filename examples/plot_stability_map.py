"""
Stability over boom angle and hub area (the paper's Fig. 7)
===========================================================

Sweep the neutral angle of the boom pair and the hub's reference area and map the largest
real part of the eigenvalues: booms swept far back are stable, booms ahead of the hub are
not, with the boundary moving as the hub's drag grows.
"""

import os

import matplotlib.pyplot as plt
import numpy as np

import flexaero_sym as fx
from flexaero_sym.plots import stability_map

# Small grids when the test suite runs the gallery.
n = 12 if os.environ.get("FLEXAERO_EXAMPLE_SMALL") else 90

cfg = fx.load_config("paper_2boom")
ds = fx.sweep(cfg, {"body.area": np.geomspace(0.1, 300, n), "pair.neutral_angle": np.linspace(91, 179, n)},
              measures=("stability",), progress=False)

fig, ax = plt.subplots(figsize=(7, 4.5))
growth = ds["max_real_eigenvalue"].transpose("body.area", "pair.neutral_angle").values
stability_map(ax, ds["pair.neutral_angle"].values, ds["body.area"].values, growth,
              "neutral angle θ_o [deg]", "hub area S_b [m²]", "max Re λ, two booms", log_y=True)
fig.tight_layout()
