"""What a report section returns: text, figures, tables and rows of the reproduction table."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


@dataclass
class Row:
    """One line of the reproduction table."""

    reference: str
    quantity: str
    thesis: str
    ours: str


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list[tuple[str, Any]] = field(default_factory=list)  # (caption, matplotlib figure)
    tables: list[tuple[str, list[str], list[list[str]]]] = field(default_factory=list)
    rows: list[Row] = field(default_factory=list)
    seconds: float = 0.0


def fmt(value: float | None, digits: int = 5) -> str:
    """A number for a table cell: ``digits`` significant digits, "n/a" when not finite."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"
