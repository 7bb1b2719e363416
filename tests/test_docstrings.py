"""Docstring coverage, as python-control checks it: the API reference renders these.

Every public module has a summary line; every public function and method documents each
parameter of its signature in a numpydoc ``Parameters`` section.
"""

from __future__ import annotations

import inspect
import re

import pytest
from conftest import package_module_names

import flexaero_sym

# The runtime's modules and subpackages by dotted name (``sweeps.sweep``); the mapped generator
# and the emitted models have their own checks.
MODULES = sorted(name.removeprefix("flexaero_sym.")
                 for name in package_module_names(flexaero_sym)
                 if not any(part.startswith("_") for part in name.split("."))
                 and name.split(".")[1] not in ("derive", "generated"))


def _module(name):
    return __import__(f"flexaero_sym.{name}", fromlist=["_"])


def _public_functions():
    """(qualified name, function) of every public function and method defined in the package."""
    found = {}
    for name in MODULES:
        module = _module(name)
        names = getattr(module, "__all__", None)  # an empty __all__: no public names
        if names is None:
            names = [n for n in vars(module) if not n.startswith("_")]
        for attr in names:
            obj = getattr(module, attr)
            if getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj):
                found[f"{module.__name__}.{attr}"] = obj
            elif inspect.isclass(obj):
                for meth_name, meth in vars(obj).items():
                    if inspect.isfunction(meth) and not meth_name.startswith("_"):
                        found[f"{module.__name__}.{attr}.{meth_name}"] = meth
    return sorted(found.items())


def _documented_parameters(doc: str) -> set[str]:
    """Names listed in the numpydoc ``Parameters`` section of ``doc``."""
    lines = inspect.cleandoc(doc).splitlines()
    names, inside = set(), False
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            inside = line.strip() in ("Parameters", "Other Parameters")
            continue
        if inside and line and not line[0].isspace() and not re.fullmatch(r"-{3,}", line.strip()):
            for part in line.split(":")[0].split(","):
                names.add(part.strip().lstrip("*"))
    return names


@pytest.mark.parametrize("name", MODULES)
def test_module_has_summary_line(name):
    doc = inspect.getdoc(_module(name)) or ""
    assert doc.strip() and doc.splitlines()[0].strip(), f"flexaero_sym.{name} has no summary line"


def test_every_parameter_documented():
    missing = []
    for qualname, function in _public_functions():
        params = [p for p in inspect.signature(function).parameters.values()
                  if p.name not in ("self", "cls") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
        if not params:
            continue
        documented = _documented_parameters(function.__doc__ or "")
        absent = [p.name for p in params if p.name not in documented]
        if absent:
            missing.append(f"{qualname}: {', '.join(absent)}")
    assert not missing, "parameters missing from the numpydoc Parameters section:\n" + "\n".join(missing)
