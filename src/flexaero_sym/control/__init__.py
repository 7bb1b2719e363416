"""Wheel-torque control: controller values and files, design laws, the actuator, the closed
loop, stability margins and robustness.  Never imports :mod:`flexaero_sym.sweeps`.
"""
