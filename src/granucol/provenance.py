"""Where a data file comes from: measured, or SYNTHETIC example data.

The example files shipped with granucol (``data/mobilization-synthetic.csv``,
``identification/data/*.csv``) are generated, not measured (the thesis prints
no raw data); their header comments say ``SYNTHETIC``. Every plot of such a
file labels its points "synthetic", never "measured".
"""

from __future__ import annotations

from pathlib import Path

MARK = "synthetic"


def is_synthetic(path: str | Path | None) -> bool:
    """True when a comment line before the header of ``path`` calls the data synthetic."""
    if path is None:
        return False
    try:
        with open(path, encoding="utf-8-sig") as handle:
            for line in handle:
                stripped = line.strip()
                if not stripped:
                    continue
                if not stripped.startswith("#"):
                    return False  # the header row: the provenance comments come before it
                if MARK in stripped.lower():
                    return True
    except (OSError, UnicodeDecodeError):
        return False
    return False


def data_label(path: str | Path | None, measured: str = "measured") -> str:
    """``"synthetic"`` for a synthetic file, else ``measured`` (the caller's word for real data)."""
    return "synthetic" if is_synthetic(path) else measured
