"""generated/ is in sync with derive/ and carries consistent provenance."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from conftest import BOOM_COUNTS, GENERATED, ROOT, subprocess_env

PROVENANCE_KEYS = {"generator_version", "sympy_version", "input_hash", "total_ops"}


def committed_counts():
    return sorted(int(p.name.split("_")[1]) for p in GENERATED.glob("booms_*") if (p / "manifest.json").is_file())


def manifest(n_booms):
    return json.loads((GENERATED / f"booms_{n_booms}" / "manifest.json").read_text())


def generated_files(n_booms):
    folder = GENERATED / f"booms_{n_booms}"
    return {
        "__init__.py": folder / "__init__.py",
        ".c": folder / f"flexaero_b{n_booms}.c",
        ".h": folder / f"flexaero_b{n_booms}.h",
        "equations.tex": folder / "equations.tex",
    }


def header(path, lines=40):
    return path.read_text(encoding="utf-8").splitlines()[:lines]


def test_committed_boom_counts():
    assert set(BOOM_COUNTS) <= set(committed_counts())


def test_generated_in_sync_with_derive():
    result = subprocess.run([sys.executable, "-m", "derive.check"], cwd=ROOT, capture_output=True, text=True,
                            env=subprocess_env(), timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "in sync" in result.stdout and "OUT OF SYNC" not in result.stdout


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_manifest_provenance(n_booms):
    m = manifest(n_booms)
    provenance = m["provenance"]
    assert PROVENANCE_KEYS <= set(provenance)
    assert re.fullmatch(r"[0-9a-f]{64}", provenance["input_hash"])
    assert re.fullmatch(r"\d+\.\d+(\.\d+)?.*", provenance["sympy_version"])
    assert provenance["total_ops"] == sum(f["op_count"] for f in m["functions"])
    assert m["n_booms"] == n_booms and m["n_q"] == n_booms + 1 and m["n_states"] == 2 * n_booms + 2
    assert m["c_source"] == f"flexaero_b{n_booms}.c"
    assert [f["c_symbol"] for f in m["functions"]] == [f"flexaero_b{n_booms}_{f['name']}" for f in m["functions"]]


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_headers_carry_manifest_hash_and_versions(n_booms):
    provenance = manifest(n_booms)["provenance"]
    for kind, path in generated_files(n_booms).items():
        text = "\n".join(header(path))
        hashes = re.findall(r"[Ii]nput hash[^:]*:\s*([0-9a-f]{64})", text)
        assert hashes == [provenance["input_hash"]], (kind, hashes)
        if kind == "equations.tex":
            assert (f"generator {provenance['generator_version']}, SymPy {provenance['sympy_version']}"
                    in text)
        else:
            assert f"Generator version: {provenance['generator_version']}" in text, kind
            assert f"SymPy version: {provenance['sympy_version']}" in text, kind


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_header_op_counts_match_manifest(n_booms):
    m = manifest(n_booms)
    expected = {f["name"]: f["op_count"] for f in m["functions"]}
    expected["total"] = m["provenance"]["total_ops"]
    for kind, path in generated_files(n_booms).items():
        if kind == "equations.tex":
            continue
        counts = {}
        for line in header(path):
            match = re.fullmatch(r"(?:#|//)\s+(\w+)\s+(\d+)", line.strip())
            if match:
                counts[match.group(1)] = int(match.group(2))
        assert counts == expected, kind


@pytest.mark.parametrize("n_booms", BOOM_COUNTS)
def test_c_header_declares_every_manifest_function(n_booms):
    m = manifest(n_booms)
    text = generated_files(n_booms)[".h"].read_text()
    folder = generated_files(n_booms)[".c"].parent
    for function in m["functions"]:
        source = (folder / function["c_source"]).read_text()
        assert re.search(rf"void\s+{function['c_symbol']}\s*\(\s*long P", text), function["c_symbol"]
        assert re.search(rf"void\s+{function['c_symbol']}\s*\(", source), function["c_symbol"]
