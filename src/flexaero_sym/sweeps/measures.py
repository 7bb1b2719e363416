"""The one registry of a sweep's measures: the groups :func:`~flexaero_sym.sweeps.sweep.sweep`
accepts, the parts they expand to, each part's data variables, which of them are complex and
which carry an extra dimension.  Chunk evaluation, the dataset layout and the store all read
these tables; a new measure is added here.
"""

from __future__ import annotations

__all__ = ["COMPLEX_VARIABLES", "DEFAULT_MEASURES", "EXTRA_DIMS", "MEASURES", "MEASURE_PARTS", "PART_VARIABLES",
           "part_variables"]

#: Measure groups accepted by :func:`sweep` (``"controllability"`` = doc + pbh + gramian).
MEASURES = ("stability", "deflection", "controllability")
#: What :func:`sweep` evaluates unless told otherwise.  Controllability (Kalman, PBH and
#: the Gramian) costs up to three times the memory per point and is only needed by the
#: controllability studies, so it is evaluated only when named.
DEFAULT_MEASURES = ("stability", "deflection")
MEASURE_PARTS = {
    "stability": ("stability",),
    "deflection": ("deflection",),
    "controllability": ("doc", "pbh", "gramian"),
    "doc": ("doc",),
    "pbh": ("pbh",),
    "gramian": ("gramian",),
    "closed_loop": ("closed_loop",),  # needs sweep(..., controller=...)
}

#: Data variables of each measure part (``sweep``'s ``measures`` expand to parts), in
#: dataset order.
PART_VARIABLES = {
    "stability": ("max_real_eigenvalue", "eigenvalues"),
    "deflection": ("static_deflection_deg",),
    "doc": ("log10_doc",),
    "pbh": ("pbh_min_sigma", "least_controllable_mode"),
    "gramian": ("gramian_lambda_min", "gramian_n_over_trace_inv", "gramian_det_root"),
    "closed_loop": ("closed_loop_max_real_eigenvalue", "closed_loop_eigenvalues"),  # sweep(controller=)
}


def part_variables(part: str, n_inputs: int = 1) -> tuple[str, ...]:
    """The variables of a measure part for a system of ``n_inputs`` wheels (in dataset order).

    :data:`PART_VARIABLES`, plus ``log10_doc_per_input`` (dimension ``input``: each wheel
    alone) for ``"doc"`` with more than one input (the spatial model's three wheels).

    Parameters
    ----------
    part : str
        A key of :data:`PART_VARIABLES`.
    n_inputs : int
        Columns of ``B`` the controllability measures see.

    Examples
    --------
    >>> part_variables("doc"), part_variables("doc", 3)
    (('log10_doc',), ('log10_doc', 'log10_doc_per_input'))
    """
    return PART_VARIABLES[part] + (("log10_doc_per_input",) if part == "doc" and n_inputs > 1 else ())


#: The complex variables (NetCDF and zarr store them as ``_real`` / ``_imag`` halves).
COMPLEX_VARIABLES = ("eigenvalues", "least_controllable_mode", "closed_loop_eigenvalues")

#: The extra (non-grid) dimension of a variable, by name.
EXTRA_DIMS = {"eigenvalues": "mode", "static_deflection_deg": "angle",
               "closed_loop_eigenvalues": "closed_loop_mode", "log10_doc_per_input": "input"}
