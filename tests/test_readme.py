"""The README's promises: two commands first, and a Python example that runs."""

import re
from pathlib import Path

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
