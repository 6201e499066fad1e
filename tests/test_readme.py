"""The README's promises: two commands first, and Python examples that run."""

import inspect
import math
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks(lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", README.read_text(encoding="utf-8"), re.S)


def test_readme_starts_with_two_commands():
    first = README.read_text(encoding="utf-8").split("```bash\n", 1)[1].split("```", 1)[0]
    lines = [line for line in first.splitlines() if line.strip()]
    assert len(lines) == 2
    assert "granucol" in lines[0] and "pip install ." in lines[0]
    assert "pytest" in lines[1] and '".[test]"' in lines[1]


def test_readme_python_example_runs(capsys):
    example = _blocks("python")[0]
    assert len(example.strip().splitlines()) <= 6
    exec(compile(example, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "sigma_load" in out and "F_mob" in out
    value = float(re.search(r"sigma_load = ([0-9.]+)", out).group(1))
    assert 0.07 < value < 0.08  # 0.01 exp(2 mu K 225/37.5) = 0.0764


def test_readme_python_example_honours_direction_and_weight(capsys):
    """The snippet on an upside-down test with weight (Fig 4.14): the weight adds to the load."""
    example = _blocks("python")[0]
    source = 'load_case("alumina-pmma")'
    assert source in example
    upside_down = example.replace(
        source, 'load_case("alumina-pmma", {"loading.direction": "up", '
                '"material.unit_weight": "0.69 g/cm^3"})')
    exec(compile(upside_down, "README.md", "exec"), {})
    value = float(re.search(r"sigma_load = ([0-9.]+)", capsys.readouterr().out).group(1))
    # slice equilibrium pushed up (friction and weight against the push), sigma_z(0) = support:
    # sigma_load = s e^{aL} + gamma (e^{aL} - 1) / a, a = 2 mu K / R, K = nu / (1 - nu)
    mu, nu, radius, length, support = 0.36, 0.32, 37.5, 225.0, 0.01
    gamma = 0.69e-3 * 9.80665e3 * 1e-9 * 1e3  # g/cm^3 -> N/mm^3 (0.69 g/cm^3 = 690 kg/m^3)
    a = 2 * mu * nu / (1 - nu) / radius
    expected = support * math.exp(a * length) + gamma * math.expm1(a * length) / a
    down = support * math.exp(a * length)  # what a direction-blind weightless call gives
    assert value == pytest.approx(expected, abs=1e-5)
    assert abs(value - down) > 1e-3


def _area(case) -> float:
    return math.pi * case.column.radius**2


def test_readme_results_are_swappable(capsys):
    """The first snippet with the FE test in place of Janssen's: both results read by key."""
    from granucol import load_case, mobilization

    example = _blocks("python")[0]
    assert "mobilization.janssen_mobilization(case)" in example
    coarse = example.replace('load_case("alumina-pmma")',
                             'load_case("alumina-pmma", {"mesh.nr": 10, "mesh.nz": 20})')
    exec(compile(coarse.replace("janssen_mobilization", "fem_mobilization"), "README.md",
                 "exec"), {})
    fem_value = float(re.search(r"sigma_load = ([0-9.]+)", capsys.readouterr().out).group(1))
    case = load_case("alumina-pmma", {"mesh.nr": 10, "mesh.nz": 20, "column.length": "22.5 cm"})
    fem = mobilization.fem_mobilization(case)
    janssen = mobilization.janssen_mobilization(case)
    for result in (fem, janssen):
        d = result.to_dict()
        assert result["sigma_load"] == d["sigma_load"] == result.sigma_load
        assert result["force"] == pytest.approx(result["sigma_load"] * _area(case), rel=1e-12)
        assert "sigma_load" in result and set(result.keys()) == set(d)
    assert fem_value == pytest.approx(fem["sigma_load"], abs=1e-5)
    # pushed down against the support: friction opposes the push, so both exceed the support
    assert fem["sigma_load"] > case.loading.support and janssen["sigma_load"] > case.loading.support
    assert fem["force_balance_error"] < 1e-8
    # Janssen's closed form, eq 6.7 weightless: s exp(2 mu K L / R), K = nu / (1 - nu)
    a = 2 * 0.36 * 0.32 / (1 - 0.32) / 37.5
    assert janssen["sigma_load"] == pytest.approx(0.01 * math.exp(a * 225.0), rel=1e-12)


def test_readme_history_example_runs(capsys):
    """The load-history snippet: each stage in equilibrium, Coulomb's law at the wall, and the
    push at the onset of sliding (friction fully mobilized, the support unchanged)."""
    from granucol import load_case
    from granucol.mobilization import fem_mobilization

    example = _blocks("python")[1]
    exec(compile(example, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert out.startswith("held True")
    case = load_case("alumina-pmma", {"history.preload": "0.05 MPa", "history.release": 0.5})
    fem = fem_mobilization(case)
    value = float(re.search(r"sigma_load = ([0-9.]+)", out).group(1))
    assert value == pytest.approx(fem.sigma_load, abs=1e-5)
    locked = float(re.search(r"normal force ([0-9.]+) N", out).group(1))
    assert locked == pytest.approx(fem.locked_in_wall_normal_force, abs=0.5)
    rows = {row["stage"]: row for row in fem["history"]}
    area, mu = _area(case), case.wall.mu
    for row in rows.values():  # top load + weight = bottom reaction + wall friction
        assert row["top_stress"] * area + row["weight"] == pytest.approx(
            row["bottom_reaction"] + row["wall_friction_force"], rel=1e-6)
        assert abs(row["wall_friction_force"]) <= mu * row["wall_normal_force"] * (1 + 1e-6)
    assert rows["preload"]["top_stress"] == pytest.approx(0.05)
    assert rows["release"]["top_stress"] == pytest.approx(0.025)
    assert rows["release"]["wall_normal_force"] == pytest.approx(
        fem.locked_in_wall_normal_force)
    assert rows["release"]["wall_normal_force"] < rows["preload"]["wall_normal_force"]
    push = rows["push"]
    assert push["wall_friction_force"] == pytest.approx(mu * push["wall_normal_force"],
                                                        rel=1e-3)
    assert push["bottom_reaction"] == pytest.approx(case.loading.support * area, rel=1e-6)
    # the onset lies within the bracket of the last push increment (tolerance 1e-4)
    assert fem["sigma_load"] == pytest.approx(push["top_stress"], rel=1e-4)


def test_readme_dem_example():
    """The DEM snippet's names import with the signatures it uses; with LAMMPS it runs (a
    hundred grains, seconds), each stage in static balance, the wall carrying weight."""
    from granucol import dem
    from granucol.results import Result

    assert {"case", "stages"} <= set(inspect.signature(dem.janssen_case).parameters)
    assert "case" in inspect.signature(dem.mobilize_case).parameters
    assert issubclass(dem.JanssenTest, Result) and issubclass(dem.MobilizeTest, Result)
    example = _blocks("python")[2]
    if not dem.available():
        pytest.skip("LAMMPS is not installed (granucol[dem])")
    scope: dict = {}
    exec(compile(example, "README.md", "exec"), scope)
    test = scope["test"]
    d = test.to_dict()
    assert test["mu_K"] == d["mu_K"] == test.mu_K > 0
    lo, hi = test.mu_K_ci
    assert lo <= test.mu_K <= hi
    for stage in test.stages:  # weight = bottom force + wall friction, the wall holds some
        assert stage.bottom_force + stage.wall_force == pytest.approx(stage.weight, rel=0.02)
        assert 0 < stage.bottom_force < stage.weight
