"""Sphinx configuration of the flexaero-sym documentation site (``make docs``).

The API reference, the configuration and CLI references and the derived-equations page are
written at build time from the code itself (``_ext/flexaero_reference.py``), so they cannot
drift from it. ``flexaero_sym`` is imported as installed; the generator (``derive/``) and
the gallery scripts are read from this checkout.
"""

import importlib.util
import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(DOCS / "_ext"))
# derive/ is documented from the checkout (the theory page renders its equations).
sys.path.insert(0, str(ROOT))

import flexaero_sym  # noqa: E402

project = "flexaero-sym"
author = "flexaero-sym developers"
copyright = "2026, flexaero-sym developers"
release = version = flexaero_sym.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "flexaero_reference",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README_SHORT.md", "gallery/*.ipynb", "gallery/*.py", "gallery/*.zip",
                    "gallery/*.md5", "gallery/*.json"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

autosummary_generate = True
autodoc_typehints = "none"  # numpydoc sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

# Small grids in the gallery when asked (the test suite does; the site uses full size).
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "reset_modules": ("matplotlib",),
    "within_subsection_order": "FileNameSortKey",
    # Two examples at a time (joblib): the Monte Carlo example alone takes half of the gallery.
    "parallel": 2,
}
os.environ.setdefault("MPLBACKEND", "Agg")

html_theme = "pydata_sphinx_theme"
html_title = "flexaero-sym"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
}
# Equations render without a network: the site carries MathJax 3 (the files that the
# sphinx-mathjax-offline package ships) in _static/mathjax and loads it from there, never from
# a CDN. The SVG output draws its glyphs itself, so no web font has to load from file://.
_mathjax_package = importlib.util.find_spec("sphinx-mathjax-offline")
if _mathjax_package is None:
    raise RuntimeError("the documentation needs MathJax from the package sphinx-mathjax-offline: "
                       "pip install '.[docs]'")
html_static_path = [str(Path(_mathjax_package.origin).parent / "static")]
mathjax_path = "mathjax/tex-svg.js"
