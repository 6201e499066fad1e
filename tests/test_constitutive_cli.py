"""``granucol point ...``: JSON payload, exit codes, output files."""

from __future__ import annotations

import json

import pytest

from granucol.cli import run

KEYS = ("I1", "sqrtJ2", "eps_v", "eps_v_plastic", "stress", "strain", "regime")


def _json(capsys, argv):
    code = run(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_point_hydrostatic_json(capsys):
    data = _json(capsys, ["point", "hydrostatic", "--json", "--increments", "10"])
    for key in KEYS:
        assert len(data[key]) == 31  # initial state + 3 legs of 10 increments
    assert data["model"] == "cap"
    assert data["sign_convention"] == "tension-positive"
    assert len(data["stress"][0]) == 4
    assert data["stress"][10][1] == pytest.approx(-0.1)
    assert 0.13 <= -data["eps_v"][10] <= 0.155  # Fig 5.8
    assert set(data["regime"][11:]) == {"elastic"}


@pytest.mark.parametrize("model", ["elastic", "drucker-prager", "cap", "cap-thesis"])
def test_point_triaxial_models(capsys, model):
    data = _json(capsys, ["point", "triaxial", "--json", "--model", model, "--increments", "8"])
    assert data["model"] == model
    assert len(data["I1"]) == 17
    assert data["stress"][-1][0] == pytest.approx(-0.05, rel=0.05)


def test_model_option_equals_set(capsys):
    a = _json(
        capsys, ["point", "oedometer", "--json", "--model", "drucker-prager", "--increments", "4"]
    )
    b = _json(
        capsys,
        [
            "point",
            "oedometer",
            "--json",
            "--set",
            "material.model=drucker-prager",
            "--increments",
            "4",
        ],
    )
    assert a["stress"] == b["stress"]


def test_pressure_with_units(capsys):
    data = _json(
        capsys, ["point", "hydrostatic", "--json", "--pressure", "50 kPa", "--increments", "2"]
    )
    assert data["stress"][2][0] == pytest.approx(-0.05)


def test_path_command_and_outputs(capsys, tmp_path):
    csv = tmp_path / "p.csv"
    csv.write_text(
        "rr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz\n"
        "-0.02,-0.02,-0.02,0,s,s,s,e\n"
        "-0.02,-0.03,-0.02,0,s,e,s,e\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    data = _json(
        capsys, ["point", "path", str(csv), "--json", "--increments", "5", "--out", str(out)]
    )
    assert len(data["strain"]) == 11
    names = {p.name for p in out.iterdir()}
    assert {
        "point_path.csv",
        "point_path.json",
        "point_path_meridional.png",
        "point_path_volumetric.png",
    } <= names


@pytest.mark.parametrize(
    "argv, field",
    [
        (["point", "hydrostatic", "--model", "nope"], "--model"),
        (["point", "hydrostatic", "--increments", "0"], "--increments"),
        (["point", "triaxial", "--pressure", "-3 kPa"], "--pressure"),
        (["point", "triaxial", "--pressure", "3 mm"], "--pressure"),
        (["point", "hydrostatic", "--set", "material.cap.W=-1"], "material.cap.W"),
        (["point", "path", "/nonexistent/file.csv"], "FILE"),
        (["point", "hydrostatic", "--model", "cap", "--set", "material.phi=0deg"],
         "material.phi"),
        (["point", "hydrostatic", "--model", "cap-thesis", "--set", "material.phi=0deg"],
         "material.phi"),
        (["point", "triaxial", "--model", "drucker-prager", "--set", "material.phi=0deg"],
         "material.phi"),
    ],
)
def test_bad_input_exits_2(capsys, tmp_path, argv, field):
    out = tmp_path / "o"
    code = run([*argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert field in err and len(err.strip().splitlines()) == 1
    assert not out.exists()  # no partial output


HEADER = "rr,zz,tt,rz,ctrl_rr,ctrl_zz,ctrl_tt,ctrl_rz,increments\n"


@pytest.mark.parametrize(("rows", "words"), [
    ("-0.01,-0.01,-0.01,0,s,s,s,e,inf\n", "not a finite integer"),
    ("-0.01,-0.01,-0.01,0,s,s,s,e,10000000\n", "segment 1 (data row 1): increments must be <= "
     "100000, got 10000000"),
    ("-0.01,-0.01,-0.01,0,s,s,s,e,2\n# a comment\n-0.02,-0.01,-0.01,0,s,s,s,e,100001\n",
     "segment 2 (data row 2)"),
])
def test_path_file_with_an_unbounded_segment_exits_2(capsys, tmp_path, rows, words):
    csv = tmp_path / "p.csv"
    csv.write_text(HEADER + rows, encoding="utf-8")
    out = tmp_path / "o"
    code = run(["point", "path", str(csv), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and not out.exists()
    [line] = err.strip().splitlines()
    assert line.startswith("error: FILE:") and words in line


@pytest.mark.parametrize("endless", [True, False])
def test_huge_path_file_exits_2_after_a_bounded_read(capsys, tmp_path, monkeypatch, endless):
    import tracemalloc

    from granucol.cli import constitutive

    if endless:
        path = "/dev/zero"  # no end: only a bounded read returns
    else:
        path = tmp_path / "big.csv"
        path.write_text(HEADER + "-0.01,-0.01,-0.01,0,s,s,s,e,1\n" * 200, encoding="utf-8")
        monkeypatch.setattr(constitutive, "MAX_PATH_FILE_BYTES", 1000)
    tracemalloc.start()
    code = run(["point", "path", str(path)])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    err = capsys.readouterr().err
    assert code == 2
    [line] = err.strip().splitlines()
    assert line.startswith("error: FILE:") and "larger than" in line
    assert peak < 3 * constitutive.MAX_PATH_FILE_BYTES + (64 << 20)
