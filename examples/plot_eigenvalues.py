"""
Eigenvalues of the two shipped spacecraft
=========================================

Linearize the paper's two- and four-boom spacecraft about their neutral attitude and plot
the eigenvalues of ``A``: the hub's slow pendulum-like pitch mode and the booms' hinge modes,
all lightly damped by the aerodynamics.
"""

import matplotlib.pyplot as plt

import flexaero_sym as fx

fig, ax = plt.subplots(figsize=(6, 4))
for name, marker in (("paper_2boom", "o"), ("paper_4boom", "x")):
    cfg = fx.load_config(name)
    lin = fx.model_for(cfg).linearize(cfg)
    lam = lin.eigenvalues()
    ax.scatter(lam.real, lam.imag, marker=marker, label=f"{name} (max Re λ = {lam.real.max():.2e} 1/s)")
ax.axvline(0.0, color="k", lw=0.8)
ax.set_xlabel("Re λ  [1/s]")
ax.set_ylabel("Im λ  [rad/s]")
ax.set_title("Eigenvalues at the neutral attitude")
ax.legend(fontsize=8)
fig.tight_layout()
