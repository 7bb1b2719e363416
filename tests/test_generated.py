"""generated/ is in sync with derive/, carries provenance that does not churn, and ships.

The byte-for-byte check of the model part runs here on the smallest committed model of
every kind and gas-surface model (one boom: every path of the generator, in seconds):
booms_1 and spatial_booms_1, every file, by the generate tests of tests/test_cli.py, the
other N = 1 folders by ``derive.check`` below. Every committed model, sensitivity kernels
included, is checked by ``make check-generated``; ``.ci/run`` runs it after the suite, which
there leaves out the tests marked ``generation`` (their renderings are a subset of it).
"""

from __future__ import annotations

import filecmp
import importlib
import json
import re
import shutil
import sys

import pytest
from conftest import BOOM_COUNTS, GENERATED, REPO_GENERATED, ROOT

PROVENANCE_KEYS = {"generator_version", "sympy_version", "input_hash"}
#: The N = 1 folders whose every file tests/test_cli.py regenerates and compares.
RENDERED_BY_CLI_TESTS = {"booms_1", "spatial_booms_1"}


@pytest.fixture(scope="module")
def repo_derive():
    """The repository's generator package ``derive`` (build-time code is tested from source)."""
    sys.path.insert(0, str(ROOT))
    try:
        yield importlib.import_module("derive.check"), importlib.import_module("derive.emit")
    finally:
        sys.path.remove(str(ROOT))


def model_folders(root=REPO_GENERATED):
    return sorted(p.parent for pattern in ("booms_*/manifest.json", "spatial_booms_*/manifest.json")
                  for p in root.glob(pattern))


def one_boom_folders():
    return [f for f in model_folders() if manifest(f)["n_booms"] == 1]


def manifest(folder):
    return json.loads((folder / "manifest.json").read_text())


def emitted_code(folder):
    """The emitted source files of a model folder: NumPy modules, C sources and headers."""
    return sorted(p for p in folder.iterdir() if p.suffix in {".py", ".c", ".h"})


def header(path, lines=40):
    return path.read_text(encoding="utf-8").splitlines()[:lines]


def test_committed_boom_counts():
    counts = {manifest(f)["n_booms"] for f in model_folders() if manifest(f)["gas_surface"] == "paper"}
    assert set(BOOM_COUNTS) <= counts


def test_every_kind_has_its_one_boom_model(repo_derive):
    """The rendering check below covers every kind and gas-surface model through its N = 1
    folder, and the generator is the SymPy the manifests name."""
    check, _ = repo_derive
    assert check.sympy_mismatch(REPO_GENERATED) is None
    assert {(manifest(f)["kind"], manifest(f)["gas_surface"]) for f in one_boom_folders()} == \
        {(manifest(f)["kind"], manifest(f)["gas_surface"]) for f in model_folders()}, "a kind without its N = 1 model"


@pytest.mark.generation
def test_generated_in_sync_with_derive(repo_derive, tmp_path):
    """The model part of the N = 1 folders the generate tests of tests/test_cli.py do not
    render (those compare every file of booms_1 and spatial_booms_1), through ``derive.check``."""
    check, _ = repo_derive
    for folder in one_boom_folders():
        if folder.name not in RENDERED_BY_CLI_TESTS:
            shutil.copytree(folder, tmp_path / folder.name)
    shutil.copytree(REPO_GENERATED / "eigensolvers", tmp_path / "eigensolvers")
    problems = check.check(parts=("model",), root=tmp_path)
    assert problems == [], "\n".join(problems)


def test_check_names_the_sympy_it_needs(repo_derive, tmp_path):
    check, _ = repo_derive
    folder = tmp_path / "booms_1"
    folder.mkdir()
    data = manifest(REPO_GENERATED / "booms_1")
    data["provenance"]["sympy_version"] = "0.9.9"
    (folder / "manifest.json").write_text(json.dumps(data))
    message = check.sympy_mismatch(tmp_path)
    assert "SymPy 0.9.9" in message and "pip install sympy==0.9.9" in message


def test_installed_package_ships_the_committed_models():
    assert "site-packages" in GENERATED.parts, GENERATED  # the installed copy, not the checkout
    for folder in model_folders():
        installed = GENERATED / folder.name
        files = sorted(p.name for p in folder.iterdir() if p.is_file())
        match, mismatch, errors = filecmp.cmpfiles(folder, installed, files, shallow=False)
        assert (mismatch, errors) == ([], []), (folder.name, mismatch, errors)


@pytest.mark.parametrize("folder", model_folders(), ids=lambda f: f.name)
def test_manifest_provenance_is_current(folder, repo_derive):
    _, emit = repo_derive
    m = manifest(folder)
    provenance = m["provenance"]
    assert set(provenance) == PROVENANCE_KEYS
    assert provenance["input_hash"] == emit.input_hash(m["n_booms"], m["gas_surface"], m["kind"])
    assert re.fullmatch(r"\d+\.\d+(\.\d+)?.*", provenance["sympy_version"])
    n = m["n_booms"]
    n_q = 3 + 2 * n if m["kind"] == "spatial" else n + 1
    assert m["n_q"] == n_q and m["n_states"] == 2 * n_q
    assert m["c_prefix"] == m["c_source"][:-2]
    assert [f["c_symbol"] for f in m["functions"]] == [f"{m['c_prefix']}_{f['name']}" for f in m["functions"]]


@pytest.mark.parametrize("folder", model_folders(), ids=lambda f: f.name)
def test_emitted_code_carries_version_and_no_churning_provenance(folder):
    version = manifest(folder)["provenance"]["generator_version"]
    for path in emitted_code(folder) + [folder / "equations.tex"]:
        text = "\n".join(header(path))
        assert "do not edit" in text, path.name
        assert re.search(rf"[Gg]enerator(?: version:)? {re.escape(version)}", text), path.name
        # The inputs' hash and the SymPy version live in the manifest only: an unrelated
        # derive/ edit must not rewrite every file.
        assert not re.search(r"[0-9a-f]{64}", text), path.name
        assert "SymPy version:" not in text and "SymPy 1." not in text, path.name


def _op_counts(path):
    counts = {}
    for line in header(path):
        match = re.fullmatch(r"(?:#|//)\s+(\w+)\s+(\d+)", line.strip())
        if match:
            counts[match.group(1)] = int(match.group(2))
    return counts


@pytest.mark.parametrize("folder", model_folders(), ids=lambda f: f.name)
def test_op_counts_agree_between_backends(folder):
    m = manifest(folder)
    by_unit = {}
    for f in m["functions"]:
        by_unit.setdefault((f["python_module"], f["c_source"]), []).append(f["name"])
    for (python_module, c_source), names in by_unit.items():
        headers = [folder / f"{python_module}.py", folder / c_source, folder / (c_source[:-2] + ".h")]
        counts = [_op_counts(p) for p in headers]
        assert counts[0] == counts[1] == counts[2], c_source
        assert sorted(k for k in counts[0] if k != "total") == sorted(names)
        assert counts[0]["total"] == sum(v for k, v in counts[0].items() if k != "total")


@pytest.mark.parametrize("folder", model_folders(), ids=lambda f: f.name)
def test_c_headers_declare_every_manifest_function(folder):
    for function in manifest(folder)["functions"]:
        source = folder / function["c_source"]
        declared = (folder / (function["c_source"][:-2] + ".h")).read_text()
        assert re.search(rf"void\s+{function['c_symbol']}\s*\(\s*long P", declared), function["c_symbol"]
        assert re.search(rf"void\s+{function['c_symbol']}\s*\(", source.read_text()), function["c_symbol"]
        assert f'#include "{function["c_source"][:-2]}.h"' in source.read_text()
