"""
The six-boom spatial example: stability map and mode shapes
============================================================

The shipped ``six_boom_example`` (docs/theory/spatial.md §4: the paper's four booms at ±135° and ±45°
in the x–z plane plus two along ±y) with the spatial model. A sweep over the hub's area and
the density maps the stability (without the neutral roll about the free stream); then the
booms along ±y are tilted out of symmetry (elevation 70°) and the eigenvectors say which
modes couple roll and yaw with the out-of-plane bending of the booms.
"""

import os

import matplotlib.pyplot as plt
import numpy as np

import flexaero_sym as fx
from flexaero_sym.modes import format_mode_table, mode_table
from flexaero_sym.plots import mode_shares, stability_map

# Small grids when the test suite runs the gallery.
n = 5 if os.environ.get("FLEXAERO_EXAMPLE_SMALL") else 40

cfg = fx.load_config("six_boom_example")
ds = fx.sweep(cfg, {"body.area": np.geomspace(0.3, 300, n), "atmosphere.density": np.geomspace(1e-10, 1e-7, n)},
              measures=("stability",), progress=False)

fig, ax = plt.subplots(figsize=(7, 4.5))
growth = ds["max_real_eigenvalue"].transpose("body.area", "atmosphere.density").values
stability_map(ax, ds["atmosphere.density"].values, ds["body.area"].values, growth,
              "density ρ [kg/m³]", "hub area S_b [m²]", "max Re λ, six booms (spatial)", log_y=True)
ax.set_xscale("log")
fig.tight_layout()

tilted = cfg.with_values({"booms[4].elevation": 70.0})
rows = mode_table(fx.model_for(tilted).linearize(tilted))
print(format_mode_table(rows))
mode_shares(rows, title="six_boom_example, +y boom tilted to 70°: mode shapes")
