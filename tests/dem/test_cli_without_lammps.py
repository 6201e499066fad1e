"""Without LAMMPS every dem command exits 2 with the one line that installs it."""

import sys

import pytest

from granucol.cli import run
from granucol.dem import engine


@pytest.mark.parametrize("command", [["dem", "fill"], ["dem", "janssen"],
                                     ["dem", "mobilize", "--set", "loading.direction=up"],
                                     ["dem", "mobilize"]])
def test_missing_lammps_exits_2_with_install_line(monkeypatch, capsys, command, tmp_path):
    monkeypatch.setattr(engine, "_lammps_module", None)
    monkeypatch.setitem(sys.modules, "lammps", None)  # import lammps -> ImportError
    code = run([*command, "--json", "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "pip install 'granucol[dem]'" in lines[0]
    assert not (tmp_path / "out").exists()


def test_bad_dem_key_exits_2(capsys):
    assert run(["dem", "fill", "--set", "dem.spread=0.7"]) == 2
    assert "dem.spread" in capsys.readouterr().err
