"""Every docstring example of the installed package runs and prints what it says."""

from __future__ import annotations

import doctest
import importlib

import pytest
from conftest import package_module_names

import flexaero_sym

# The emitted models are data (checked byte for byte elsewhere); everything else is code.
MODULES = sorted(name for name in package_module_names(flexaero_sym) if not name.startswith("flexaero_sym.generated"))


def test_every_module_is_found():
    assert {"flexaero_sym.config.configuration", "flexaero_sym.model.models", "flexaero_sym.derive.emit"} <= set(MODULES)


@pytest.mark.parametrize("name", ["flexaero_sym"] + MODULES)
def test_docstring_examples(name, tmp_path, monkeypatch, c_cache):
    monkeypatch.chdir(tmp_path)  # examples that write files write here
    monkeypatch.setenv("XDG_CACHE_HOME", str(c_cache))
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
