"""The package version, in a leaf module so that submodules can read it without
importing the package ``__init__`` (which imports them: an import cycle)."""

__all__ = ["__version__"]

__version__ = "0.2.0"
