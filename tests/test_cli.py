import json
import math
import time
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


# ------------------------------------------- values: one number and one unit
def test_percent_is_a_multiplier_for_mu(cli_json):
    data = cli_json("janssen", "--set", "wall.mu=36 %", "--points", "11")
    assert data["mu"] == pytest.approx(0.36)
    # tau_w = mu sigma_r at every depth (eq 2.1): the friction really used is 0.36
    for s_r, t_w in zip(data["sigma_r"], data["tau_w"], strict=True):
        assert t_w == pytest.approx(0.36 * s_r)
    assert cli_json("janssen", "--set", "wall.mu=0.36 ppm")["mu"] == pytest.approx(3.6e-7)


@pytest.mark.parametrize(
    ("value", "field", "words"),
    [("column.length=9**9**9 mm", "column.length", "one number"),
     ("column.length=2**2000 mm", "column.length", "one number"),
     ("column.length=150 mm + 1 m", "column.length", "one number"),
     ("column.length=37,5 mm", "column.length", "decimal comma"),
     ("column.radius=150 %", "column.radius", "expected a length"),
     ("material.cap.W=28 deg", "material.cap.W", "angle"),
     ("material.phi=37 %", "material.phi", "expected an angle")],
)
def test_bad_values_exit_2_at_once_naming_the_key(cli, value, field, words):
    started = time.perf_counter()
    code, out, err = cli("janssen", "--set", value, "--json")
    assert time.perf_counter() - started < 5.0
    assert code == 2 and out == ""
    assert err.startswith(f"error: {field}:") and words in err, err


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(number=st.sampled_from(["150", "1.5e2", ".15e3", "-2"]),
       damage=st.sampled_from([" + 1 m", "**9**9", "**2000", ",5", " * 2", " (mm)", "e99999",
                               " mm mm 3", "/0", " - 1 mm"]),
       key=st.sampled_from(["column.length", "column.radius", "wall.mu", "material.E",
                            "material.phi", "loading.support"]))
def test_fuzz_damaged_values_exit_2(number, damage, key):
    code, out, err = _invoke(["janssen", "--set", f"{key}={number}{damage} mm", "--json"])
    assert code == 2 and out == "" and err.startswith(f"error: {key}:"), err


# ---------------------------------------------------------------- wall regime
@pytest.mark.parametrize("command", [["janssen"], ["mobilize", "--method", "janssen"],
                                     ["design-spring"]], ids=" ".join)
def test_rough_wall_warns_on_stderr_and_says_the_regime(cli, command):
    code, out, err = cli(*command, "--set", "wall.mu=0.9", "--json")
    assert code == 0
    data = json.loads(out)  # stdout stays one JSON object
    assert data["wall_regime"] == "internal-shear"
    assert data["tan_phi"] == pytest.approx(math.tan(math.radians(37.0)))
    assert err.startswith("warning: wall.mu = 0.9 exceeds tan(material.phi)")
    code, out, err = cli(*command, "--json")
    assert code == 0 and json.loads(out)["wall_regime"] == "wall-slip" and err == ""


# ------------------------------------------------------ exit 2, not 1, at once
def test_unwritable_out_exits_2_before_computing(cli, tmp_path, monkeypatch):
    from granucol import janssen

    def never(*args, **kwargs):
        raise AssertionError("computed before checking --out")

    monkeypatch.setattr(janssen, "profile", never)
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    for out in (blocker / "sub", blocker):
        code, stdout, err = cli("janssen", "--out", str(out), "--json")
        assert code == 2 and stdout == "" and err.startswith("error: --out:"), err


def test_unwritable_write_case_exits_2_before_fitting(cli, tmp_path, monkeypatch):
    from granucol.identification import lab

    def never(*args, **kwargs):
        raise AssertionError("fitted before checking --write-case")

    monkeypatch.setattr(lab, "fit_folder", never)
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    code, _, err = cli("fit", "all", str(tmp_path), "--write-case", str(blocker / "c.toml"))
    assert code == 2 and err.startswith("error: --write-case:"), err


def test_write_failure_during_output_exits_2(tmp_path):
    from granucol.cli.common import Outputs
    from granucol.errors import InputError

    outputs = Outputs(tmp_path / "out")

    def failing(path):
        raise PermissionError(13, "Permission denied")

    with pytest.raises(InputError) as info:
        outputs.write("x.csv", failing)
    assert info.value.field == "--out"


def test_huge_terms_exit_2_at_once(cli):
    started = time.perf_counter()
    code, _, err = cli("fourier-bessel", "--terms", "100000000", "--json")
    assert code == 2 and err.startswith("error: --terms:") and "GiB" in err, err
    code, _, err = cli("fourier-bessel", "--set", "fourier_bessel.terms=100000000", "--json")
    assert code == 2 and err.startswith("error: fourier_bessel.terms:"), err
    assert time.perf_counter() - started < 5.0


def test_tiny_radius_fourier_bessel_no_overflow(cli):
    # a decay length R / (2 mu K) far below any term: b_n, rho^2 must not overflow
    code, out, err = cli("fourier-bessel", "--set", "column.radius=1e-300", "--json")
    assert code == 0 and err == "", err
    assert json.loads(out)["terms"] == 50


# ------------------------------------------------- messages name their cause
@pytest.mark.parametrize(("value", "field"), [("wall.mu=1000", "wall.mu"),
                                              ("column.radius=0.001", "column.radius"),
                                              ("column.length=1e6", "column.length")])
def test_overflow_names_its_cause(cli, value, field):
    code, _, err = cli("mobilize", "--method", "janssen", "--set", value, "--json")
    assert code == 2 and err.startswith(f"error: {field}: the mobilization stress overflows")


@pytest.mark.parametrize("text", ["a", "a,b", "0.3,b"])
def test_range_that_is_not_a_number(cli, text):
    code, _, err = cli("mobilize", "--method", "janssen", "--k-range", text, "--json")
    assert code == 2 and err.startswith("error: --k-range:") and "not a number" in err, err


def test_vary_with_a_wrong_unit_names_the_key(cli, tmp_path):
    code, _, err = cli("mobilize", "study", "--method", "janssen", "--vary",
                       "column.length=3kg", "--out", str(tmp_path / "s"), "--json")
    assert code == 2 and err.startswith("error: column.length:"), err


# ------------------------------------------------------------- case show
@pytest.mark.parametrize("name", ["alumina-pmma", "alumina-pmma-humidity",
                                  "alumina-pmma-scatter"])
def test_case_show_prints_toml_that_loads_back(cli, tmp_path, name):
    import tomllib

    from granucol.cases import load_case

    code, out, err = cli("case", "show", name, "--set", "column.length=22.5 cm")
    assert code == 0, err
    tomllib.loads(out)
    path = tmp_path / "shown.toml"
    path.write_text(out, encoding="utf-8")
    assert load_case(path) == load_case(name, {"column.length": "22.5 cm"})
    code, _, err = cli("janssen", "--case", str(path), "--json")
    assert code == 0, err


# ------------------------------------------------ no Python warnings leak
@pytest.mark.parametrize("argv", [
    ["fit", "all", "src/granucol/identification/data", "--calibrate-cap"],
    ["janssen", "--set", "wall.mu=1e-300", "--set", "column.radius=1e-300"],
    ["janssen", "--set", "loading.surcharge=1e12", "--set", "janssen.K=1e12"],
    ["mobilize", "--method", "janssen", "--mu-range", "0,0.42", "--k-range", "1e-300,0.5"],
    ["design-spring", "--set", "wall.mu=0", "--set", "material.unit_weight=1e-9"],
    ["fourier-bessel", "--set", "column.radius=1e-300"],
], ids=lambda a: " ".join(a[:2]))
def test_successful_runs_print_no_python_warnings(cli, argv, tmp_path):
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")  # what the command line would print on stderr
        code, out, err = cli(*argv, "--json")
    assert code == 0, err
    shown = [f"{w.category.__name__}: {w.message}" for w in caught
             if not issubclass(w.category, DeprecationWarning | PendingDeprecationWarning)]
    assert not shown and "Warning" not in err, shown


def test_mobilize_fit_at_one_length_prints_no_rank_warning(cli, tmp_path):
    import warnings

    path = tmp_path / "one-length.csv"
    path.write_text("length_mm,top_weight_N,mobilization_stress_MPa\n"
                    "75,8.836,0.008986\n75,8.836,0.006521\n75,8.836,0.0071\n")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        code, out, err = cli("mobilize", "fit", str(path), "--json")
    assert code == 0, err
    assert not [w for w in caught if "Polyfit" in str(w.message)]
    # one length, known support: mu K from sigma = s exp(2 mu K L / R) at the mean log ratio
    data = json.loads(out)
    support = 8.836 / (math.pi * 37.5**2)
    log_ratio = sum(math.log(v / support) for v in (0.008986, 0.006521, 0.0071)) / 3
    assert data["mu_K"] == pytest.approx(log_ratio * 37.5 / (2 * 75), rel=1e-6)


# ------------------------------------------------------------- design-spring: a short spring
R_REF, L_REF, MU_REF, K_REF = 37.5, 150.0, 0.36, 0.32 / 0.68  # the reference case (weightless)
AREA_REF = math.pi * R_REF**2
#: the top stress that keeps sigma_z >= 10 kPa at z = L: Janssen's sigma_z(L) = s0 exp(-a L)
A_REF = 2 * MU_REF * K_REF / R_REF
REQUIRED_REF = 0.01 * math.exp(A_REF * L_REF)


@pytest.mark.parametrize(("factor", "fraction", "words"), [
    (1.0, 0.5, "below the required"),
    (2.0, 0.9, "below the required"),
    (2.0, 1.5, "of safety factor 2"),  # enough for the column, short of the factor
])
def test_design_spring_warns_when_the_spring_force_is_short(cli, factor, fraction, words):
    force = fraction * REQUIRED_REF * AREA_REF
    code, out, err = cli("design-spring", "--spring-force", f"{force!r} N",
                         "--safety-factor", str(factor), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["force_required"] == pytest.approx(REQUIRED_REF * AREA_REF, rel=1e-12)
    [warning] = data["warnings"]
    assert "--spring-force" in warning and words in warning
    assert err.strip().splitlines() == ["warning: " + warning]
    # physics: the length kept at 10 kPa is where Janssen's profile under the spring's top
    # stress (divided by the factor) falls to 10 kPa, short of L
    top = force / factor / AREA_REF
    kept = math.log(top / 0.01) / A_REF
    assert data["compressed_length"] == pytest.approx(kept, rel=1e-9)
    assert 0 < data["compressed_length"] < L_REF
    assert f"{data['compressed_length']:.6g} mm of L = 150 mm" in warning


@pytest.mark.parametrize("factor", [1.0, 1.5])
def test_design_spring_is_silent_for_a_spring_that_holds(cli, factor):
    force = 1.001 * factor * REQUIRED_REF * AREA_REF
    code, out, err = cli("design-spring", "--spring-force", f"{force!r} N",
                         "--safety-factor", str(factor), "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["warnings"] == []
    # sigma_z(L) under the spring (with the factor taken off) is at or above 10 kPa
    assert force / factor / AREA_REF * math.exp(-A_REF * L_REF) >= 0.01
    assert data["compressed_length"] >= L_REF


def test_design_spring_lists_the_rough_wall_warning_too(cli):
    code, out, err = cli("design-spring", "--set", "wall.mu=0.9", "--spring-force", "1 N",
                         "--json")
    assert code == 0
    data = json.loads(out)
    assert data["wall_regime"] == "internal-shear" and len(data["warnings"]) == 2
    assert err.strip().splitlines() == ["warning: " + w for w in data["warnings"]]


def test_design_spring_human_output_says_short_of_l(cli):
    code, out, err = cli("design-spring", "--spring-force", "100 N")
    assert code == 0 and "(short of L)" in out
    assert err.startswith("warning: --spring-force 100 N is below the required")


@pytest.mark.parametrize(("args", "field", "words"), [
    (["--spring-force", "-5 N"], "--spring-force", ">= 0"),
    (["--spring-force", "5 mm"], "--spring-force", "expected a force"),
    (["--min-stress", "-1 kPa"], "--min-stress", "-0.001 MPa"),
    (["--min-stress", "1e307 MPa"], "--min-stress", "overflows"),
    (["--safety-factor", "1e308"], "--safety-factor", "overflows"),
    (["--safety-factor", "inf"], "--safety-factor", "finite"),
])
def test_design_spring_bad_numbers_exit_2(cli, args, field, words):
    code, out, err = cli("design-spring", *args, "--json")
    assert code == 2 and out == ""
    [line] = err.strip().splitlines()
    assert line.startswith(f"error: {field}:") and words in line


# ------------------------------------------------------------------ counts: 1 sample, 2 samples
def test_a_study_of_one_sample_says_one_sample(cli, tmp_path):
    code, out, err = cli("study", "sweep", "--vary", "column.length=150mm", "--out",
                         str(tmp_path))
    assert code == 0, err
    assert out.splitlines()[0] == "sweep with janssen: 1 sample"


@pytest.mark.parametrize(("failed", "last"), [(21, "... and 1 more failed sample (see the CSV)"),
                                              (23, "... and 3 more failed samples (see the CSV)")])
def test_failure_lines_count_in_the_number_they_take(failed, last):
    from granucol.cli.study import failure_lines
    from granucol.studies import Sample

    class Result:
        def failures(self):
            return [(Sample(i, {}, 0), "diverged") for i in range(failed)]

    lines = failure_lines(Result())
    assert len(lines) == 21 and lines[0] == "sample 0 failed: diverged" and lines[-1] == last


def test_counted():
    from granucol.cli.common import counted

    assert [counted(n, "figure") for n in (0, 1, 2)] == ["0 figures", "1 figure", "2 figures"]
    assert counted(1, "analysis", "analyses") == "1 analysis"
    assert counted(3, "analysis", "analyses") == "3 analyses"


# ------------------------------------------------------------------ --resume usage errors
SMALL_FEM = {"long-column": ["--set", "mesh.nr=2", "--set", "mesh.nz=8", "--no-compare"],
             "uniaxial-strain": ["--set", "mesh.nr=2", "--set", "mesh.nz=2", "--steps", "2",
                                 "--no-compare-elastic"]}


def _misuse(problem, folder):
    """Each way of misusing --resume: (extra arguments, what prepares folder, words)."""
    ckpt = folder / f"checkpoint-{problem}-cap" if problem == "uniaxial-strain" \
        else folder / f"checkpoint-{problem}"

    def damaged(text):
        def write():
            ckpt.mkdir(parents=True)
            (ckpt / "checkpoint.json").write_text(text)
        return write

    return [
        ([], None, "needs --out"),
        (["--resume=yes"], None, "does not take a value"),
        (["--out", str(folder)], None, "no checkpoint in"),
        (["--out", str(folder)], damaged("{"), "unreadable checkpoint"),
        (["--out", str(folder)], damaged('{"last_step": 1}'), "older granucol"),
    ]


@pytest.mark.parametrize("problem", ["long-column", "uniaxial-strain"])
@pytest.mark.parametrize("case", range(5))
def test_resume_usage_errors_name_resume_in_one_line(cli, tmp_path, problem, case):
    extra, prepare, words = _misuse(problem, tmp_path / "out")[case]
    if prepare:
        prepare()
    args = ["fem", problem, *SMALL_FEM[problem], *extra]
    code, out, err = cli(*args, *([] if "--resume=yes" in extra else ["--resume"]), "--json")
    assert code == 2 and out == ""
    [line] = err.strip().splitlines()
    assert "--resume" in line and words in line, line
