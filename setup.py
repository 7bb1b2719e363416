"""Package layout of the distribution (the metadata is in pyproject.toml).

The repository keeps the design-card layout — runtime in ``src/flexaero_sym``, the
generator in ``derive/`` and the committed models in ``generated/`` at the top — and the
distribution maps the last two into the package as ``flexaero_sym.derive`` and
``flexaero_sym.generated``. Their sub-packages (one per backend, one per generated model)
are found here so that a new ``generated/booms_N`` needs no edit of this file.
"""

from pathlib import Path

from setuptools import setup

HERE = Path(__file__).resolve().parent
MAPPED = {"flexaero_sym.derive": "derive", "flexaero_sym.generated": "generated"}
DATA = ["*.c", "*.h", "*.json", "*.tex", "*.jinja", "*.md"]


def subpackages(package: str, folder: str) -> list[str]:
    root = HERE / folder
    return [".".join([package, *init.parent.relative_to(root).parts])
            for init in sorted(root.rglob("__init__.py")) if "__pycache__" not in init.parts]


mapped = [name for package, folder in MAPPED.items() for name in subpackages(package, folder)]
# The runtime's layers (flexaero_sym.config, .model, .sweeps, ...) and the shipped configurations.
runtime = [*subpackages("flexaero_sym", "src/flexaero_sym"), "flexaero_sym.config.shipped"]
setup(
    packages=[*runtime, *mapped],
    package_dir={"": "src", **MAPPED},
    package_data={"flexaero_sym.config.shipped": ["*.toml"], **{name: DATA for name in mapped}},
)
