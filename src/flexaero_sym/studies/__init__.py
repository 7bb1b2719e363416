"""The studies of ``flexaero reproduce``: the paper's figures, the control studies and the
report.  Imported by :mod:`flexaero_sym.cli` only.
"""
