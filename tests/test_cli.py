import json
import math
from contextlib import redirect_stderr, redirect_stdout
from io import StringIO

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granucol.cli import run

COMMANDS = [["janssen"], ["mobilize", "--method", "janssen"], ["design-spring"], ["case", "show"],
            ["cases"]]

BAD_INPUTS = [
    (["--case", "/no/such/file.toml"], "--case"),
    (["--case", "no-such-case"], "--case"),
    (["--set", "column.length=3 MPa"], "column.length"),
    (["--set", "column.radius=-37.5mm"], "column.radius"),
    (["--set", "material.nu=0.5"], "material.nu"),
    (["--set", "column.bogus=1"], "column.bogus"),
    (["--set", "noequals"], "--set"),
]


@pytest.mark.parametrize("command", COMMANDS, ids=" ".join)
@pytest.mark.parametrize(("args", "field"), BAD_INPUTS, ids=lambda x: str(x))
def test_bad_input_exits_2_with_one_line(cli, tmp_path, command, args, field):
    out = tmp_path / "out"
    code, stdout, stderr = cli(*command, *args, "--json", "--out", str(out))
    assert code == 2
    assert stdout == ""
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and field in lines[0], stderr
    assert "Traceback" not in stderr
    assert not out.exists()  # no partial output


def test_janssen_json(cli_json):
    data = cli_json("janssen", "--points", "11")
    assert set(data) >= {"z", "sigma_z", "sigma_r", "tau_w", "K", "mu"}
    assert len(data["z"]) == 11 and data["z"][-1] == 150.0
    assert data["sigma_z"][0] == pytest.approx(0.1)
    assert data["sigma_r"][5] == pytest.approx(data["K"] * data["sigma_z"][5])
    data = cli_json("janssen", "--depth", "35 cm", "--points", "3")
    assert data["z"] == [0.0, 175.0, 350.0]


def test_mobilize_json_reference_case(cli_json):
    data = cli_json("mobilize", "--method", "janssen")
    assert data["method"] == "janssen"
    assert data["sigma_load"] == pytest.approx(0.01 * math.exp(2 * 0.36 * 0.32 / 0.68 * 4))
    assert data["force"] == pytest.approx(data["sigma_load"] * math.pi * 37.5**2)
    assert data["support"] == 0.01 and data["length"] == 150.0


def test_mobilize_set_length_and_bounds(cli_json):
    data = cli_json("mobilize", "--method", "janssen", "--set", "column.length=225mm",
                    "--mu-range", "0.3,0.42")
    assert data["length"] == 225.0
    assert data["bounds"]["sigma_load_min"] < data["sigma_load"] < data["bounds"]["sigma_load_max"]


def test_design_spring_json(cli_json):
    data = cli_json("design-spring", "--min-stress", "10 kPa", "--safety-factor", "1.5",
                    "--spring-force", "200 N")
    assert data["top_stress_required"] == pytest.approx(0.01 * math.exp(2 * 0.36 * 0.32 / 0.68 * 4))
    assert data["force"] == pytest.approx(1.5 * data["force_required"])
    assert 0 < data["compressed_length"] < 150.0


@pytest.mark.parametrize(
    ("args", "field"),
    [(["janssen", "--points", "1"], "--points"), (["janssen", "--depth", "3 MPa"], "--depth"),
     (["design-spring", "--min-stress", "1 mm"], "--min-stress"),
     (["design-spring", "--safety-factor", "0.5"], "--safety-factor"),
     (["mobilize", "--method", "magic"], "--method"),
     (["mobilize", "--method", "janssen", "--mu-range", "0.3"], "--mu-range"),
     (["mobilize", "--method", "janssen", "--mu-range", "0.5,0.2"], "--mu-range"),
     (["mobilize", "--method", "janssen", "--phi-range", "30,95"], "--phi-range"),
     (["mobilize", "--method", "fem", "--mu-range", "0.2,0.4"], "--mu-range"),
     (["janssen", "--no-such-option"], "--no-such-option")],
)
def test_bad_options_exit_2(cli, args, field):
    code, stdout, stderr = cli(*args, "--json")
    assert code == 2 and stdout == ""
    assert len(stderr.strip().splitlines()) == 1 and field in stderr


def test_out_writes_figures_and_data(cli, tmp_path):
    code, _, err = cli("mobilize", "--method", "janssen", "--out", str(tmp_path / "o"))
    assert code == 0, err
    names = {p.name for p in (tmp_path / "o").iterdir()}
    assert {"fig2_9_janssen_stresses.png", "fig6_20_mobilization_vs_support.png",
            "fig6_21_mobilization_vs_length.png", "mobilization_vs_support.csv",
            "mobilization.json"} <= names
    assert not [n for n in names if n.endswith(".tmp")]
    code, _, err = cli("janssen", "--out", str(tmp_path / "j"))
    assert code == 0, err
    written = {p.name for p in (tmp_path / "j").iterdir()}
    assert {"janssen_profile.csv", "janssen_profile.nc"} <= written


def test_case_show_and_cases(cli_json):
    shown = cli_json("case", "show", "alumina-pmma")
    assert shown["case"]["column"]["radius"] == "37.5 mm"
    assert shown["internal"]["material"]["E"] == 15.0
    listed = cli_json("cases")
    assert "alumina-pmma" in [c["name"] for c in listed["cases"]]


# ------------------------------------------------------------------ fuzzing
VALUE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6), st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["3.75 cm", "0.1 MPa", "37 deg", "-1 mm", "1e999", "nan", "0.69 g/cm^3",
                     "elastic", "as3774", "up", "down", "cap", "", "1/0", "mm", "[1]"]),
)
KEYS = st.sampled_from([
    "column.radius", "column.length", "material.E", "material.nu", "material.phi",
    "material.unit_weight", "material.model", "material.cap.W", "material.cap.D", "wall.mu",
    "loading.surcharge", "loading.support", "loading.direction", "janssen.K",
    "fourier_bessel.terms", "column", "bogus.key", "material.cap", "",
])


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else
                                                 ("inf" if v > 0 else "-inf"))
    if isinstance(v, int):
        return str(v)
    return json.dumps(v)


def _invoke(argv):
    out, err = StringIO(), StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = run(argv)
    return code, out.getvalue(), err.getvalue()


def _assert_clean(code, out, err):
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err
    if code == 2:
        assert len(err.strip().splitlines()) == 1, err
        assert out == ""
    else:
        json.loads(out)  # --json: exactly one JSON object


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(command=st.sampled_from(COMMANDS),
       sets=st.lists(st.tuples(KEYS, VALUE), max_size=3))
def test_fuzz_set_values(command, sets):
    argv = [*command, "--json"]
    for key, value in sets:
        argv += ["--set", f"{key}={value if not isinstance(value, float) else repr(value)}"]
    _assert_clean(*_invoke(argv))


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(
    entries=st.lists(st.tuples(KEYS, VALUE), max_size=6),
    use_base=st.booleans(),
    garbage=st.one_of(st.none(), st.text(max_size=30)),
    command=st.sampled_from(COMMANDS),
)
def test_fuzz_case_files(tmp_path_factory, entries, use_base, garbage, command):
    sections: dict[str, dict[str, str]] = {}
    for key, value in entries:
        section, _, name = key.rpartition(".")
        if not name:
            continue
        sections.setdefault(section, {})[name] = _toml_value(value)
    lines = ['base = "alumina-pmma"'] if use_base else []
    for name, value in sections.pop("", {}).items():
        lines.append(f"{name} = {value}")
    for section, values in sections.items():
        lines.append(f"[{section}]")
        lines += [f"{k} = {v}" for k, v in values.items()]
    if garbage is not None:
        lines.append(garbage)
    path = tmp_path_factory.mktemp("fuzz") / "case.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    _assert_clean(*_invoke([*command, "--case", str(path), "--json"]))
