"""A pass through the atmosphere: frozen-time analysis over the pass and the closed-loop
nonlinear pass.
"""
