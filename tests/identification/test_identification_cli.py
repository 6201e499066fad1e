"""``granucol fit ...``: JSON output, the written case file, malformed CSVs exit 2 in one line."""

import shutil
from importlib import resources
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granucol.cases import load_case

DATA = Path(str(resources.files("granucol.identification").joinpath("data")))


def test_poisson(cli_json):
    data = cli_json("fit", "poisson", "--E", "15MPa", "--M", "21.5MPa")
    assert round(data["nu"], 2) == 0.32


def test_poisson_units_and_bad_order(cli):
    code, out, err = cli("fit", "poisson", "--E", "15000 kPa", "--M", "21.5MPa", "--json")
    assert code == 0 and '"nu": 0.3204' in out
    code, out, err = cli("fit", "poisson", "--E", "21.5MPa", "--M", "15MPa", "--json")
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "--M" in err


def test_drucker_prager(cli_json):
    data = cli_json("fit", "drucker-prager", "--phi", "37deg", "--cohesion", "0MPa")
    assert round(data["alpha"], 2) == 0.29 and data["k"] == 0.0
    inner = cli_json("fit", "drucker-prager", "--phi", "37deg", "--matching", "inner")
    assert inner["alpha"] < data["alpha"]


@pytest.mark.parametrize(
    ("command", "fname", "keys"),
    [
        ("friction", "friction.csv", {"mu", "uncertainty"}),
        ("oedometer", "oedometer.csv", {"M", "branches"}),
        ("triaxial", "triaxial.csv", {"E", "branches"}),
        ("failure", "failure.csv", {"phi_deg", "cohesion", "alpha", "k"}),
        ("flowmeter", "flowmeter.csv", {"W", "D"}),
        ("weight-volume", "weight_volume.csv",
         {"void_ratio", "porosity", "density_g_per_cm3", "unit_weight"}),
    ],
)
def test_fit_commands_json(cli_json, command, fname, keys):
    extra = ["--bootstrap", "50"] if command == "flowmeter" else []
    data = cli_json("fit", command, str(DATA / fname), *extra)
    assert keys <= set(data)
    assert data["file"].endswith(fname)


def test_flowmeter_volume_option_overrides_metadata(cli_json):
    base = cli_json("fit", "flowmeter", str(DATA / "flowmeter.csv"), "--bootstrap", "20")
    half = cli_json("fit", "flowmeter", str(DATA / "flowmeter.csv"), "--bootstrap", "20",
                    "--volume", f"{base['specimen_volume_mm3'] * 2 / 1000} cm^3")
    assert half["W"] == pytest.approx(base["W"] / 2, rel=1e-6)  # eps = V_air / V0
    assert half["D"] == pytest.approx(base["D"], rel=1e-6)


def test_fit_all_writes_a_case_every_command_accepts(cli, cli_json, tmp_path):
    target = tmp_path / "lab.toml"
    out = tmp_path / "out"
    data = cli_json("fit", "all", str(DATA), "--write-case", str(target), "--out", str(out),
                    "--bootstrap", "50")
    case = load_case(target)
    assert case.wall.mu == pytest.approx(data["friction"]["mu"], rel=1e-5)
    assert case.material.E == pytest.approx(data["triaxial"]["E"], rel=1e-5)
    assert case.material.nu == pytest.approx(data["poisson"]["nu"], rel=1e-5)
    assert case.material.phi == pytest.approx(data["failure"]["phi_deg"], rel=1e-5)
    assert case.material.cap.W == pytest.approx(data["flowmeter"]["W"], rel=1e-5)
    assert case.material.cap.D == pytest.approx(data["flowmeter"]["D"], rel=1e-5)
    assert case.material.unit_weight == pytest.approx(data["weight_volume"]["unit_weight"],
                                                      rel=1e-5)
    assert case.column.radius == 37.5  # inherited from the base case
    # case_keys + case_key_units read back as the case file's values (the density in g/cm^3
    # becomes the unit weight in N/mm^3 only through its unit)
    from granucol.units import to_internal

    units = data["case_key_units"]
    assert units["material.unit_weight"] == "g/cm^3"
    weight = data["case_keys"]["material.unit_weight"]
    assert to_internal(f"{weight} {units['material.unit_weight']}", "unit_weight") == (
        pytest.approx(case.material.unit_weight, rel=1e-5)
    )
    assert to_internal(f"{data['case_keys']['material.E']} {units['material.E']}", "stress") == (
        pytest.approx(case.material.E, rel=1e-5)
    )
    assert (out / "fig4_12_mohr_circles.png").stat().st_size > 1000
    assert (out / "fit_all.json").exists()
    code, stdout, stderr = cli("case", "show", str(target), "--json")
    assert code == 0, stderr
    code, stdout, stderr = cli("janssen", "--case", str(target), "--points", "3", "--json")
    assert code == 0, stderr


def test_fit_all_partial_folder(cli_json, tmp_path):
    shutil.copy(DATA / "failure.csv", tmp_path / "failure.csv")
    data = cli_json("fit", "all", str(tmp_path), "--write-case", str(tmp_path / "c.toml"))
    assert set(data["case_keys"]) == {"material.phi", "material.cohesion"}
    case = load_case(tmp_path / "c.toml")
    assert case.material.E == 15.0  # from the base case


GOOD_OEDOMETER = "axial_strain,axial_stress_MPa\n0,0\n0.01,0.05\n0.02,0.1\n0.019,0.08\n0.018,0.06\n"


@pytest.mark.parametrize(
    ("command", "text", "needle"),
    [
        ("oedometer", "axial_strain\n0\n0.1\n0.2\n", "missing column 'axial_stress_MPa'"),
        ("oedometer", "axial_strain,axial_stress_kPa\n0,0\n0.1,1\n0.2,2\n", "axial_stress_kPa"),
        ("oedometer", GOOD_OEDOMETER.replace("0.05", "abc"), "row 2 (line 3), column "
         "'axial_stress_MPa'"),
        ("oedometer", GOOD_OEDOMETER.replace("0.05", ""), "row 2 (line 3)"),
        ("oedometer", GOOD_OEDOMETER.replace("0.05", "nan"), "finite"),
        ("oedometer", "axial_strain,axial_stress_MPa\n0,0\n0.01,0.05\n0.02,0.1\n",
         "no unloading branch"),
        ("oedometer", "axial_strain,axial_stress_MPa\n0,0\n", "too few data rows"),
        ("triaxial", GOOD_OEDOMETER, "missing column 'cell_pressure_MPa'"),
        ("failure", "cell_pressure_MPa,peak_axial_stress_MPa\n0.1,0.4\n0.2,0.8\n", "too few"),
        ("failure", "cell_pressure_MPa,peak_axial_stress_MPa\n0.1,0.4\n0.2,0.1\n0.3,1.2\n",
         "row 2"),
        ("failure", "cell_pressure_psi,peak_axial_stress_MPa\n1,2\n", "cell_pressure_psi"),
        ("flowmeter", "# specimen_volume: 100 cm^3\ntime_s,flow_rate_mL_per_min,cell_pressure_MPa\n"
         "0,1,0\n1,1,0.1\n2,1,0.2\n", "too few"),
        ("flowmeter", "time_s,flow_rate_L_per_min,cell_pressure_MPa\n0,1,0\n",
         "flow_rate_L_per_min"),
        ("flowmeter", "time_s,flow_rate_mL_per_min,cell_pressure_MPa\n" + "".join(
            f"{i},1,{i / 10}\n" for i in range(8)), "--volume"),
        ("flowmeter", "# specimen_volume: 100 cm^3\ntime_s,flow_rate_mL_per_min,cell_pressure_MPa\n"
         + "".join(f"{i % 5},1,{i / 10}\n" for i in range(8)), "times must increase"),
        ("flowmeter", "# specimen_volume: 100 cm^3\ntime_s,flow_rate_mL_per_min,cell_pressure_MPa\n"
         + "".join(f"{10 * i},5,{i / 10}\n" for i in range(8)), "does not level off"),
        ("failure", "cell_pressure_MPa,peak_axial_stress_MPa\n0.1,0.4\n0.2,0.8,7\n0.3,1.2\n",
         "row 2 (line 3): 3 cells"),
        ("weight-volume", "mass_g,fill_depth_mm,tube_diameter_mm\n100,32.8,75\n",
         "particle_density_g_per_cm3"),
        ("weight-volume", "mass_g,fill_depth_mm,tube_diameter_mm,particle_density_g_per_cm3\n"
         "100,32.8,75,-1.8\n", "must be > 0"),
        ("friction", "axial_stress_MPa,sensor_depth_mm,sensor_radial_force_N,"
         "critical_tube_weight_N\n0.1,10,1,5\n0.1,20,1,5\n0.2,10,2,9\n0.2,20,2,9\n", "too few"),
    ],
)
def test_malformed_csv_exits_2_with_one_line(cli, tmp_path, command, text, needle):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    out = tmp_path / "out"
    code, stdout, stderr = cli("fit", command, str(path), "--json", "--out", str(out))
    assert code == 2, stderr
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert needle in lines[0], lines[0]
    if needle != "--volume":
        assert "bad.csv" in lines[0]
    assert not out.exists()


def test_missing_file_and_bad_file_in_fit_all(cli, tmp_path):
    code, _, err = cli("fit", "oedometer", str(tmp_path / "none.csv"))
    assert code == 2 and "file not found" in err and "none.csv" in err
    (tmp_path / "oedometer.csv").write_text("axial_strain,axial_stress_MPa\n0,0\n0.1,x\n0.2,1\n")
    target = tmp_path / "new.toml"
    code, _, err = cli("fit", "all", str(tmp_path), "--write-case", str(target), "--json")
    assert code == 2 and "oedometer.csv" in err and len(err.strip().splitlines()) == 1
    assert not target.exists()  # no partial case file
    code, _, err = cli("fit", "all", str(tmp_path / "empty"))
    assert code == 2 and "not a folder" in err


def test_fit_oedometer_calibrate_cap(cli_json, tmp_path):
    data = cli_json("fit", "oedometer", str(DATA / "oedometer.csv"), "--calibrate-cap",
                    "--out", str(tmp_path))
    assert (tmp_path / "fig4_9_cap_calibration.png").stat().st_size > 1000
    assert data["cap_comparison"]["reference"].startswith("case")
    assert 4 < data["cap_comparison"]["strain_ratio_flowmeter_over_measured"] < 7
    assert {"W", "D", "R"} <= set(data["cap_calibration"])


def test_fit_R_needs_calibrate_cap(cli):
    code, out, err = cli("fit", "oedometer", str(DATA / "oedometer.csv"), "--fit-R", "--json")
    assert code == 2 and out == "" and "--calibrate-cap" in err


FIT_COMMANDS = [
    ["fit", "poisson", "--E", "15MPa", "--M", "21.5MPa"],
    ["fit", "drucker-prager", "--phi", "37deg"],
    ["fit", "failure", str(DATA / "failure.csv")],
    ["fit", "weight-volume", str(DATA / "weight_volume.csv")],
    ["fit", "all", str(DATA)],
]


@pytest.mark.parametrize("command", FIT_COMMANDS, ids=lambda c: c[1])
@pytest.mark.parametrize(("args", "field"), [
    (["--set", "material.nu=0.5"], "material.nu"),
    (["--case", "/no/such/file.toml"], "--case"),
])
def test_fit_commands_validate_case_and_set(cli, tmp_path, command, args, field):
    out = tmp_path / "out"
    code, stdout, stderr = cli(*command, *args, "--json", "--out", str(out))
    assert code == 2 and stdout == ""
    assert len(stderr.strip().splitlines()) == 1 and field in stderr
    assert not out.exists()


def test_fit_all_with_a_case_path_as_base(cli_json, tmp_path):
    base = tmp_path / "mybase.toml"
    base.write_text('base = "alumina-pmma"\n[column]\nradius = "50 mm"\n')
    shutil.copy(DATA / "failure.csv", tmp_path / "failure.csv")
    target = tmp_path / "sub" / "fitted.toml"
    cli_json("fit", "all", str(tmp_path), "--case", str(base), "--write-case", str(target))
    case = load_case(target)
    assert case.column.radius == 50.0  # inherited through the path base


def test_fit_all_explicit_matching_goes_into_the_case(cli, tmp_path):
    shutil.copy(DATA / "failure.csv", tmp_path / "failure.csv")
    target = tmp_path / "c.toml"
    code, out, err = cli("fit", "all", str(tmp_path), "--matching", "inner",
                         "--write-case", str(target))
    assert code == 0, err
    assert "material.dp_matching = inner" in out
    assert load_case(target).material.dp_matching == "inner"


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cell=st.text(max_size=8), row=st.integers(0, 4), col=st.integers(0, 1))
def test_any_cell_either_fits_or_exits_2(cli, tmp_path, cell, row, col):
    rows = [r.split(",") for r in GOOD_OEDOMETER.strip().splitlines()]
    rows[1 + row][col] = cell.replace("\n", " ").replace("\r", " ").replace(",", ";")
    path = tmp_path / "fuzz.csv"
    path.write_text("\n".join(",".join(r) for r in rows) + "\n", encoding="utf-8")
    code, stdout, stderr = cli("fit", "oedometer", str(path), "--json")
    assert code in (0, 2), stderr
    if code == 2:
        assert stdout == "" and len(stderr.strip().splitlines()) == 1
