"""``granucol fem export``: files, JSON and bad input."""

import json

import pytest

from granucol.export.inp import parse

SMALL = ["--set", "mesh.nr=4", "--set", "mesh.nz=6"]


@pytest.mark.parametrize("dialect", ["abaqus", "calculix"])
@pytest.mark.parametrize("problem", ["long-column", "uniaxial-strain", "mobilization"])
def test_export_writes_one_deck(cli, tmp_path, problem, dialect):
    # the reference case's cap: CalculiX writes its elastic part only when asked
    extra = ["--substitute-elastic"] if dialect == "calculix" else []
    code, stdout, stderr = cli("fem", "export", problem, "--dialect", dialect, *SMALL, *extra,
                               "--json", "--out", str(tmp_path))
    assert code == 0, stderr
    data = json.loads(stdout)
    path = tmp_path / f"{problem}.inp"
    assert data["written"] == [str(path)] and data["nodes"] == 35
    blocks = parse(path.read_text())
    assert blocks[0].keyword == "HEADING"


@pytest.mark.parametrize(("args", "field"), [
    (["bogus"], "PROBLEM"),
    (["long-column", "--dialect", "ansys"], "--dialect"),
    (["long-column", "--format", "bdf"], "--format"),
    (["mobilization", "--path", "sideways"], "--path"),
    (["mobilization", "--displacement", "-1 mm"], "--displacement"),
    (["uniaxial-strain", "--model", "plastic-ish"], "--model"),
    (["uniaxial-strain", "--length", "-2 mm"], "--length"),
    (["long-column", "--set", "mesh.element=q8"], "mesh.element"),
])
def test_bad_input_exits_2(cli, tmp_path, args, field):
    out = tmp_path / "out"
    code, stdout, stderr = cli("fem", "export", *args, "--json", "--out", str(out))
    assert code == 2 and stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], stderr
    assert not out.exists()


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"problem": "mobilization", "path": "sideways"}, "path"),
    ({"problem": "mobilization", "displacement": -1.0}, "displacement"),
    ({"problem": "uniaxial-strain", "model": "plastic-ish"}, "model"),
    ({"problem": "uniaxial-strain", "length": -2.0}, "length"),
    ({"problem": "long-column", "dialect": "ansys"}, "dialect"),
])
def test_the_library_names_its_parameters(kwargs, field):
    """The CLI shows these as its options (above); the library names its own parameters."""
    from granucol import load_case
    from granucol.cases import DEFAULT_CASE
    from granucol.errors import InputError
    from granucol.export import export_problem

    with pytest.raises(InputError) as err:
        export_problem(load_case(DEFAULT_CASE), **kwargs)
    assert err.value.field == field


def test_penalty_stiffnesses_must_be_positive():
    from granucol.errors import InputError
    from granucol.export import ContactSettings

    assert ContactSettings().resolve(15.0, 2.0) == (7.5e4, 7.5e2)  # 1e4 E / h, 1e-2 of it
    with pytest.raises(InputError) as err:
        ContactSettings(normal_stiffness=-1.0).resolve(15.0, 2.0)
    assert err.value.field == "contact"
