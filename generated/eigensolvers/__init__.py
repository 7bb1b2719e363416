"""The generated batched eigen-solvers, one C unit per matrix size (never edited by hand: see derive/eigen.py)."""
