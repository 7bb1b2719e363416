"""The ``flexaero`` command line: linearize --json, errors, latex, generate."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import FLEXAERO, GENERATED, random_config_dict, subprocess_env, unoptimized_compiler, write_toml

import flexaero_sym as fx
from flexaero_sym import cli
from flexaero_sym.derive import workers
from flexaero_sym.model import models as models_module

REPORT_KEYS = {"n_booms", "state_names", "A", "B", "F0", "eigenvalues", "max_real_eigenvalue",
               "static_deflection_deg"}


def two_workers():
    """The rendering's steps on two processes, whatever the machine: the committed files were
    rendered on one (``make check-generated`` and tests/test_generated.py render each model
    inside a process-pool worker), so the generate tests below also show that the bytes do
    not depend on the number of workers."""
    return 2


def committed_operations(folder):
    """The operation count of a committed model: the totals of its C headers' op-count tables."""
    return sum(int(re.search(r"^//\s+total\s+(\d+)$", h.read_text(), re.MULTILINE).group(1))
               for h in folder.glob("*.h"))


def run_main(capsys, argv):
    status = cli.main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def parse_single_json(text):
    """The whole of ``text`` is exactly one JSON object."""
    decoder = json.JSONDecoder()
    obj, end = decoder.raw_decode(text.strip())
    assert end == len(text.strip()), "more than one JSON value on stdout"
    assert isinstance(obj, dict)
    return obj


def check_report_against_library(report, cfg_name):
    cfg = fx.load_config(cfg_name)
    lin = fx.load_model(cfg.n_booms).linearize(cfg)
    n_x = 2 * cfg.n_booms + 2
    assert set(report) == REPORT_KEYS
    assert report["n_booms"] == cfg.n_booms
    assert report["state_names"] == list(lin.state_names)
    assert len(report["state_names"]) == n_x
    assert report["A"] == lin.A.tolist()
    assert len(report["B"]) == n_x and all(isinstance(row, list) and len(row) == 1 for row in report["B"])
    assert report["B"] == lin.B.tolist()
    assert report["F0"] == lin.F0.tolist()
    eig = report["eigenvalues"]
    assert all(len(pair) == 2 for pair in eig) and len(eig) == n_x
    assert eig == sorted(eig), "eigenvalues not sorted by real, then imaginary part"
    # the same multiset as numpy's eigenvalues of A
    ours = np.array([complex(*pair) for pair in eig])
    theirs = np.linalg.eigvals(np.array(report["A"]))
    for z in theirs:
        assert np.min(np.abs(ours - z)) < 1e-12
    assert report["max_real_eigenvalue"] == max(pair[0] for pair in eig)
    np.testing.assert_array_equal(report["static_deflection_deg"], lin.static_deflection(degrees=True))


def test_linearize_json(capsys):
    status, out, err = run_main(capsys, ["linearize", "paper_2boom", "--json"])
    assert status == 0, err
    report = parse_single_json(out)
    check_report_against_library(report, "paper_2boom")
    # the paper's nominal case: stable, booms bent back symmetrically (docs/theory/vectors.md)
    assert report["max_real_eigenvalue"] < 0
    np.testing.assert_allclose(report["static_deflection_deg"], [0.0, 4.23520930, -4.23520930], atol=2e-8)


def test_linearize_json_4boom(capsys):
    status, out, err = run_main(capsys, ["linearize", "paper_4boom", "--json"])
    assert status == 0, err
    check_report_against_library(parse_single_json(out), "paper_4boom")


def test_linearize_json_subprocess(capsys):
    result = subprocess.run([*FLEXAERO, "linearize", "paper_2boom", "--json"],
                            capture_output=True, text=True, env=subprocess_env())
    assert result.returncode == 0, result.stderr
    report = parse_single_json(result.stdout)
    check_report_against_library(report, "paper_2boom")
    status, out, _ = run_main(capsys, ["linearize", "paper_2boom", "--json"])
    assert status == 0 and report == json.loads(out)


def test_linearize_text_output(capsys):
    status, out, err = run_main(capsys, ["linearize", "paper_2boom"])
    assert status == 0, err
    assert "eigenvalues" in out and "stable" in out and "theta_1=4.235209" in out


def test_linearize_c_backend_matches_numpy(capsys, monkeypatch, c_cache):
    if shutil.which("cc") is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("XDG_CACHE_HOME", str(c_cache))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(models_module, "LOADED_MODELS", {})
    reports = {}
    for backend in ("numpy", "c"):
        status, out, err = run_main(capsys, ["linearize", "paper_4boom", "--json", "--backend", backend])
        assert status == 0, err
        reports[backend] = parse_single_json(out)
    a, b = reports["numpy"], reports["c"]
    assert set(a) == set(b) == REPORT_KEYS
    for key in ("A", "B", "F0", "eigenvalues", "static_deflection_deg"):
        x, y = np.array(a[key]), np.array(b[key])
        np.testing.assert_allclose(y, x, rtol=0, atol=1e-12 * np.max(np.abs(x)), err_msg=key)
    assert abs(a["max_real_eigenvalue"] - b["max_real_eigenvalue"]) <= 1e-12 * abs(a["max_real_eigenvalue"])


def test_bad_config_file(capsys, tmp_path):
    data = random_config_dict(np.random.default_rng(10), 2)
    data["booms"][1]["stiffness"] = -1.0
    path = write_toml(tmp_path / "bad.toml", data)
    status, out, err = run_main(capsys, ["linearize", str(path), "--json"])
    assert status == 2
    assert out == ""
    assert "booms[1].stiffness" in err and "Traceback" not in err


def test_bad_config_key(capsys, tmp_path):
    data = random_config_dict(np.random.default_rng(11), 2)
    data["atmosphere"]["density"] = -1e-9
    path = write_toml(tmp_path / "bad_density.toml", data)
    status, out, err = run_main(capsys, ["linearize", str(path), "--json"])
    assert (status, out) == (2, "")
    assert "atmosphere.density" in err


def test_bad_config_file_subprocess(tmp_path):
    data = random_config_dict(np.random.default_rng(12), 3)
    data["booms"][2]["stiffness"] = -2.0
    path = write_toml(tmp_path / "bad.toml", data)
    result = subprocess.run([*FLEXAERO, "linearize", str(path), "--json"],
                            capture_output=True, text=True, env=subprocess_env())
    assert result.returncode == 2
    assert result.stdout == ""
    assert "booms[2].stiffness" in result.stderr


def test_nonexistent_config_file(capsys, tmp_path):
    missing = tmp_path / "does_not_exist.toml"
    status, out, err = run_main(capsys, ["linearize", str(missing), "--json"])
    assert status == 2
    assert out == ""
    assert "does_not_exist.toml" in err


def test_edge_on_config(capsys, tmp_path):
    data = random_config_dict(np.random.default_rng(13), 2)
    data["booms"][0]["neutral_angle"] = 180.0
    path = write_toml(tmp_path / "edge.toml", data)
    status, out, err = run_main(capsys, ["linearize", str(path), "--json"])
    assert (status, out) == (2, "")
    assert "booms[0].neutral_angle" in err


def test_latex_prints_document(capsys):
    status, out, err = run_main(capsys, ["latex", "2"])
    assert status == 0, err
    assert r"\begin{document}" in out and r"\end{document}" in out
    assert out == (GENERATED / "booms_2" / "equations.tex").read_text()


def test_latex_pdf(capsys, tmp_path):
    status, out, err = run_main(capsys, ["latex", "2", "--pdf", "--out", str(tmp_path)])
    assert status == 0, err
    pdf = tmp_path / "booms_2_equations.pdf"
    tex = tmp_path / "booms_2_equations.tex"
    if pdf.exists():
        assert pdf.read_bytes().startswith(b"%PDF")
    else:
        assert tex.read_text() == (GENERATED / "booms_2" / "equations.tex").read_text()
        assert "no TeX engine" in out and str(tex) in out


def test_latex_pdf_without_tex_engine(capsys, tmp_path, monkeypatch):
    empty = tmp_path / "empty_path"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    out_dir = tmp_path / "out"
    status, out, err = run_main(capsys, ["latex", "2", "--pdf", "--out", str(out_dir)])
    assert status == 0, err
    tex = out_dir / "booms_2_equations.tex"
    assert tex.read_text() == (GENERATED / "booms_2" / "equations.tex").read_text()
    assert not (out_dir / "booms_2_equations.pdf").exists()
    assert "no TeX engine" in out and str(tex) in out


def test_generate_reproduces_committed_files(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(workers, "default_workers", two_workers)
    status, out, err = run_main(capsys, ["generate", "--booms", "1", "--out", str(tmp_path)])
    assert status == 0, err
    assert "booms_1" in out
    fresh, committed = tmp_path / "booms_1", GENERATED / "booms_1"
    assert f" {committed_operations(committed)} operations " in out
    names = sorted(p.name for p in committed.iterdir() if p.is_file())
    assert sorted(p.name for p in fresh.iterdir()) == names
    for name in names:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), name


def test_generate_spatial_reproduces_committed_files(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(workers, "default_workers", two_workers)
    status, out, err = run_main(capsys, ["generate", "--spatial", "--booms", "1", "--out", str(tmp_path)])
    assert status == 0, err
    assert "spatial_booms_1" in out
    fresh, committed = tmp_path / "spatial_booms_1", GENERATED / "spatial_booms_1"
    assert f" {committed_operations(committed)} operations " in out
    names = sorted(p.name for p in committed.iterdir() if p.is_file())
    assert sorted(p.name for p in fresh.iterdir()) == names
    for name in names:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), name


def test_generate_rejects_bad_count(capsys, tmp_path):
    status, out, err = run_main(capsys, ["generate", "--booms", "0", "--out", str(tmp_path)])
    assert (status, out) == (2, "")
    assert "--booms" in err


# --------------------------------------------------------------------------- as installed


def _run_installed(args, cwd, **env):
    """The installed ``flexaero`` command, run from a folder outside the repository."""
    return subprocess.run([*FLEXAERO, *args], cwd=cwd, capture_output=True, text=True,
                          env=subprocess_env(**env))


def test_installed_command_works_outside_the_repository(tmp_path):
    cache = tmp_path / "cache"
    result = _run_installed(["latex", "2"], tmp_path, XDG_CACHE_HOME=str(cache))
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("% GENERATED") and r"\begin{document}" in result.stdout
    result = _run_installed(["generate", "--booms", "5"], tmp_path, XDG_CACHE_HOME=str(cache))
    assert result.returncode == 0, result.stderr
    assert (cache / "flexaero-sym" / "models" / "booms_5" / "manifest.json").is_file()
    # the new model is found and used (a 5-boom configuration written here), its C compiled at
    # -O0: the run needs the library, not fast code (-O3 took 8 s of the test's 12)
    data = random_config_dict(np.random.default_rng(5), 5)
    path = write_toml(tmp_path / "five.toml", data)
    result = _run_installed(["linearize", str(path), "--json"], tmp_path, XDG_CACHE_HOME=str(cache),
                            CC=str(unoptimized_compiler(tmp_path)))
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["n_booms"] == 5
    assert len(list((cache / "flexaero-sym" / "c").glob("*/libflexaero_b5.so"))) == 1


def test_generation_without_its_extra_names_the_extra(tmp_path):
    """Without SymPy/Jinja2 the runtime works and generating says which extra to install."""
    script = (
        "import sys; sys.modules['sympy'] = None; sys.modules['jinja2'] = None\n"
        "import flexaero_sym as fx\n"
        "cfg = fx.default_config(); fx.model_for(cfg).linearize(cfg)\n"
        "from flexaero_sym.cli import main\n"
        "sys.exit(main(['generate', '--booms', '5', '--out', sys.argv[1]]))\n")
    result = subprocess.run([sys.executable, "-c", script, str(tmp_path / "out")], cwd=tmp_path,
                            capture_output=True, text=True, env=subprocess_env())
    assert result.returncode == 2, result.stderr
    assert "pip install 'flexaero-sym[generate]'" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out" / "booms_5").exists()


def test_a_bug_keeps_its_traceback(monkeypatch, capsys):
    """Only FlexaeroError and file errors become one-line messages."""
    def broken(args):
        raise KeyError("a bug")

    monkeypatch.setattr(cli, "cmd_latex", broken)
    with pytest.raises(KeyError):
        cli.main(["latex", "2"])

    def missing_file(args):
        raise FileNotFoundError(2, "No such file or directory", "nowhere.toml")

    monkeypatch.setattr(cli, "cmd_latex", missing_file)
    assert cli.main(["latex", "2"]) == 2
    assert "nowhere.toml" in capsys.readouterr().err

