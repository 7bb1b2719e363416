"""
Which parameters move the least-stable eigenvalue
=================================================

First-order eigenvalue sensitivities ``∂λ/∂p`` from the generated parameter-derivative
kernels, scaled by each parameter's value: the change of Re λ for a 100 % change of that
parameter, for the four-boom spacecraft.
"""

import matplotlib.pyplot as plt
import numpy as np

import flexaero_sym as fx

sens = fx.eigenvalue_sensitivities(fx.load_config("paper_4boom"))
rows = sens.ranking()[:10]

fig, ax = plt.subplots(figsize=(7, 4))
ax.barh([r["path"] for r in rows][::-1], [r["scaled_real"] for r in rows][::-1])
ax.set_xlabel("Δ Re λ for a 100 % change  [1/s]")
ax.set_title(f"least-stable eigenvalue {sens.eigenvalues[sens.least_stable]:.3g}")
ax.axvline(0.0, color="k", lw=0.8)
fig.tight_layout()
print(np.round(sens.eigenvalues, 4))
