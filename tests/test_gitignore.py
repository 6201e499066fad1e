"""The folders the CLI writes by default are ignored by git."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _default_folders() -> set[str]:
    """Every ``Path("granucol-...")`` default in the command-line modules."""
    found: set[str] = set()
    for path in (ROOT / "src" / "granucol" / "cli").glob("*.py"):
        found.update(re.findall(r'Path\("(granucol-[a-z-]+)"\)', path.read_text()))
    return found


def test_default_output_folders_are_ignored():
    ignored = {line.strip().strip("/") for line in (ROOT / ".gitignore").read_text().splitlines()}
    folders = _default_folders()
    assert {"granucol-study", "granucol-mobilization-study", "granucol-report"} <= folders
    assert folders <= ignored
