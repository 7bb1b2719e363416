"""Nonlinear simulation: the planar model, the spatial model on its quaternion form, bulk
integration of batches, and the checks of their inputs.
"""
