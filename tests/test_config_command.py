"""``flexaero config NAME``: a shipped configuration as commented TOML to start from;
``flexaero --version`` and ``python -m flexaero_sym``."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib

import pytest

import flexaero_sym as fx
from flexaero_sym import cli


@pytest.mark.parametrize("name", sorted(fx.shipped_configs()))
def test_written_configuration_loads_back_equal(name, tmp_path, capsys):
    out = tmp_path / f"{name}.toml"
    assert cli.main(["config", name, "--out", str(out)]) == 0
    assert fx.load_config(out) == fx.load_config(name)
    # printed without --out: the same text
    assert cli.main(["config", name]) == 0
    assert capsys.readouterr().out.endswith(out.read_text())


@pytest.mark.parametrize("name", sorted(fx.shipped_configs()))
def test_every_key_carries_its_unit_and_meaning(name, tmp_path):
    out = tmp_path / "c.toml"
    cli.main(["config", name, "--out", str(out)])
    text = out.read_text()
    data = tomllib.loads(text)
    key_lines = [line for line in text.splitlines() if re.match(r"^[A-Za-z_][A-Za-z0-9_]* = ", line)]

    def count_keys(table):  # the values of a table and of the tables nested in it
        n = 0
        for value in table.values():
            if isinstance(value, dict):
                n += count_keys(value)
            elif isinstance(value, list) and value and isinstance(value[0], dict):
                n += sum(count_keys(entry) for entry in value)
            else:
                n += 1
        return n

    n_keys = count_keys(data)
    assert len(key_lines) == n_keys > 10
    for line in key_lines:
        comment = line.partition("  # ")[2]
        assert len(comment) > 3, line
    # units where the quantity has one (spot checks against docs/theory/model.md §5)
    assert re.search(r"^mass = 500\.0  # kg, hub mass", text, re.M)
    assert re.search(r"^stiffness = 4\.0  # N m/rad, ", text, re.M)


def test_unknown_configuration_is_refused(capsys):
    with pytest.raises(SystemExit):
        cli.main(["config", "no_such_config"])
    assert "invalid choice" in capsys.readouterr().err


def test_version_and_module_entry_point():
    result = subprocess.run([sys.executable, "-m", "flexaero_sym", "--version"], capture_output=True, text=True)
    assert result.returncode == 0
    assert result.stdout.strip() == f"flexaero {fx.__version__}"
