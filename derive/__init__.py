"""Build-time symbolic derivation and code generation for flexaero-sym (needs SymPy, Jinja2)."""

GENERATOR_VERSION = "0.1.0"
