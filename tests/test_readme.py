"""The README's promises: two commands first, and a Python example that runs."""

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
    (example,) = _blocks("python")
    assert len(example.strip().splitlines()) <= 6
    exec(compile(example, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "sigma_load" in out and "F_mob" in out
    value = float(re.search(r"sigma_load = ([0-9.]+)", out).group(1))
    assert 0.07 < value < 0.08  # 0.01 exp(2 mu K 225/37.5) = 0.0764


def test_readme_python_example_honours_direction_and_weight(capsys):
    """The snippet on an upside-down test with weight (Fig 4.14): the weight adds to the load."""
    (example,) = _blocks("python")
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
