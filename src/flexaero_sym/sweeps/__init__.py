"""Parameter sweeps: grids, the plan, chunk evaluation, executors, the resumable store
(the only module that knows the on-disk format) and :func:`~flexaero_sym.sweeps.sweep.sweep`.
"""
