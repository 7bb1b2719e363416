"""The generated model at run time: finding and loading it (shipped, cache or generated
on first use), its kernels (compiled C or NumPy), the linear model about an operating point,
the edge-on test, static equilibrium and trim, and generation on request.
"""
