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
    #: the FE meshes this section ran: (what ran, e.g. "uniaxial strain, cap", "20 x 25 Q4")
    meshes: list[tuple[str, str]] = field(default_factory=list)


def fmt(value: float | None, digits: int = 5) -> str:
    """A number for a table cell: ``digits`` significant digits, "n/a" when not finite."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def mesh_text(nr: int, nz: int, element: str = "q4", integration: str = "full") -> str:
    """An FE mesh for the Inputs table: "50 x 350 Q4" (nr x nz), "reduced" when it is."""
    text = f"{nr} x {nz} {element.upper()}"
    return text + " reduced" if integration == "reduced" else text


def counted(n: int, word: str, plural: str | None = None) -> str:
    """``n`` and the noun in the number it takes: "1 iteration", "2 iterations"."""
    return f"{n} {word if n == 1 else plural or word + 's'}"
