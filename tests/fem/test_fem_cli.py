"""``granucol fem long-column`` and ``granucol fem uniaxial-strain`` (small meshes)."""

import json

import numpy as np
import pytest

SMALL_LC = ("--set", "mesh.nr=6", "--set", "mesh.nz=40")
SMALL_US = ("--set", "mesh.nr=5", "--set", "mesh.nz=6")


def test_long_column_json(cli_json):
    out = cli_json("fem", "long-column", *SMALL_LC)
    for key in ("loading_end_sigma_z_mean", "wall", "section", "axis", "reaction_top",
                "force_balance_error", "fourier_bessel"):  # fmt: skip
        assert key in out
    assert set(out["wall"]) >= {"z", "sigma_r", "tau", "status"}
    assert set(out["section"]) == {"z", "sigma_z_mean"}
    assert set(out["axis"]) == {"z", "sigma_z", "u_z"}
    assert out["loading_end_sigma_z_mean"] == pytest.approx(0.1, rel=1e-12)
    assert out["force_balance_error"] < 1e-8
    assert min(out["wall"]["sigma_r"]) >= 0 and max(out["wall"]["tau"]) > 0
    assert out["fourier_bessel"]["section_sigma_z_mean_max_rel"] < 0.03
    assert out["fourier_bessel"]["wall_tau_max_rel"] < 0.05


def test_long_column_out_and_resume(cli, tmp_path):
    code, out, err = cli("fem", "long-column", *SMALL_LC, "--json", "--out", str(tmp_path),
                         "--keep-checkpoint")  # fmt: skip
    assert code == 0, err
    first = json.loads(out)
    names = {p.name for p in tmp_path.iterdir()}
    assert {"long-column.nc", "long-column.xdmf", "long-column.h5", "long-column.json",
            "long_column_sigma_z.png", "long_column_profiles.png",
            "checkpoint-long-column", "vtk-long-column"} <= names  # fmt: skip
    code, out, err = cli("fem", "long-column", *SMALL_LC, "--json", "--out", str(tmp_path),
                         "--resume", "--no-vtk")  # fmt: skip
    assert code == 0, err
    again = json.loads(out)
    np.testing.assert_allclose(again["wall"]["tau"], first["wall"]["tau"], rtol=1e-12)
    # a changed problem refuses the old checkpoint
    code, _, err = cli("fem", "long-column", *SMALL_LC, "--set", "wall.mu=0.2", "--out",
                       str(tmp_path), "--resume")  # fmt: skip
    assert code == 2 and "--resume" in err


def test_damaged_checkpoints_exit_2_naming_resume(cli, tmp_path):
    """A checkpoint.json that is a folder, and a step file whose record lacks a field: one
    line naming --resume, no traceback."""
    code, _, err = cli("fem", "long-column", *SMALL_LC, "--out", str(tmp_path),
                       "--keep-checkpoint", "--json")  # fmt: skip
    assert code == 0, err
    ckpt = tmp_path / "checkpoint-long-column"
    steps = sorted(ckpt.glob("step_*.npz"))
    with np.load(steps[-1], allow_pickle=False) as d:
        arrays = {k: d[k] for k in d.files}
    meta = json.loads(str(arrays["meta"]))
    del meta["t"]
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(steps[-1], **arrays)
    code, out, err = cli("fem", "long-column", *SMALL_LC, "--out", str(tmp_path), "--resume")
    assert code == 2 and "--resume" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    info = ckpt / "checkpoint.json"
    info.unlink()
    info.mkdir()
    code, out, err = cli("fem", "long-column", *SMALL_LC, "--out", str(tmp_path), "--resume")
    assert code == 2 and "--resume" in err and len(err.strip().splitlines()) == 1


def test_uniaxial_resume_starts_the_comparison_model_fresh(cli, cli_json, tmp_path):
    """Killed during the first model, the elastic comparison has stored nothing: --resume
    continues the first and runs the second from its start, with the fresh run's result."""
    args = ("fem", "uniaxial-strain", *SMALL_US, "--steps", "4", "--no-vtk")
    fresh = cli_json(*args, "--out", str(tmp_path / "fresh"))
    folder = tmp_path / "resumed"
    cli_json(*args, "--out", str(folder), "--keep-checkpoint")
    import shutil

    shutil.rmtree(folder / "checkpoint-uniaxial-strain-elastic")  # as if killed before it
    again = cli_json(*args, "--out", str(folder), "--resume")
    for key in ("loading_end_sigma_z_mean", "force_balance_error"):
        assert again[key] == pytest.approx(fresh[key], rel=1e-12, abs=1e-15)
    assert again["elastic"]["loading_end_sigma_z_mean"] == pytest.approx(
        fresh["elastic"]["loading_end_sigma_z_mean"], rel=1e-12)
    # the elastic column carries more than the cap one (a physical check of both runs)
    assert again["elastic"]["loading_end_sigma_z_mean"] > again["loading_end_sigma_z_mean"]


def test_uniaxial_strain_elastic_json(cli_json):
    out = cli_json("fem", "uniaxial-strain", *SMALL_US, "--model", "elastic")
    assert out["model"] == "elastic"
    assert out["measured_loading_end_sigma_z"] == 0.071
    # elastic: more than M * 1 % strain (the friction carries part of the push: the
    # platen must also drive the wall shear), far below the printed "40 x measured"
    assert 21.5 * 0.01 < out["loading_end_sigma_z_mean"] < 2 * 21.5 * 0.01
    assert out["force_balance_error"] < 1e-8
    assert out["ratio_to_measured"] == pytest.approx(out["loading_end_sigma_z_mean"] / 0.071)


def test_uniaxial_strain_cap_with_elastic_comparison(cli_json, tmp_path):
    out = cli_json("fem", "uniaxial-strain", *SMALL_US, "--steps", "4", "--out", str(tmp_path),
                   "--no-vtk")  # fmt: skip
    names = {p.name for p in tmp_path.iterdir()}
    assert {"uniaxial_strain.png", "uniaxial-strain.json", "uniaxial-strain-cap.nc",
            "uniaxial-strain-elastic.nc"} <= names  # fmt: skip
    assert out["model"] == "cap"
    assert out["elastic"]["loading_end_sigma_z_mean"] > out["loading_end_sigma_z_mean"]
    assert len(out["newton"]) == 4


@pytest.mark.parametrize(
    "args, field",
    [
        (("fem", "long-column", "--contact", "magic"), "--contact"),
        (("fem", "long-column", "--top", "wobbly"), "--top"),
        (("fem", "long-column", "--set", "mesh.nr=0"), "mesh.nr"),
        (("fem", "long-column", "--set", "mesh.element=q5"), "mesh.element"),
        (("fem", "long-column", "--length", "100 mm"), "column.length"),
        (("fem", "long-column", "--length", "-3 mm", "--no-compare"), "--length"),
        (("fem", "uniaxial-strain", "--model", "plastic-ish"), "--model"),
        (("fem", "uniaxial-strain", "--displacement", "0 mm"), "--displacement"),
        (("fem", "uniaxial-strain", "--steps", "0"), "--steps"),
        (("fem", "uniaxial-strain", "--length", "0 mm"), "--length"),
        (("fem", "uniaxial-strain", "--resume"), "--resume"),
        (("fem", "uniaxial-strain", "--tangent", "secant"), "--tangent"),
    ],
)
def test_bad_input_exit_2(cli, args, field):
    code, out, err = cli(*args)
    assert code == 2
    assert out == ""
    assert field in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(("build", "kwargs", "field"), [
    ("long_column", {"contact": "glue"}, "contact"),
    ("long_column", {"length": -3.0}, "length"),
    ("uniaxial_strain", {"displacement": 0.0}, "displacement"),
    ("uniaxial_strain", {"steps": 0}, "steps"),
])
def test_the_problems_name_their_parameters(build, kwargs, field):
    """The commands above show these as --contact, --length, ...; the library its names."""
    from granucol import load_case
    from granucol.cases import DEFAULT_CASE
    from granucol.errors import InputError
    from granucol.fem import problems

    with pytest.raises(InputError) as err:
        getattr(problems, build)(load_case(DEFAULT_CASE), **kwargs)
    assert err.value.field == field
