"""Analysis of a linear model: controllability measures, mode shapes, eigenvalue
sensitivities.
"""
