"""The keyword language of ABAQUS and CalculiX input decks (``.inp``), as plain text.

A deck is a list of lines: keyword lines (``*NAME, PARAM=VALUE``), data lines
(comma-separated numbers or labels, at most 16 entries a line for sets) and
comments (``**``). :class:`Deck` writes them; :func:`parse` reads a deck back
into keyword blocks (for the tests and for reading ``.dat`` companions).
Numbers are written with 12 significant digits, labels in upper case.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

#: entries per data line of set definitions (ABAQUS reads at most 16)
SET_ENTRIES_PER_LINE = 16


def number(x: float | int) -> str:
    """A number for a data line: integers as such, floats with 12 significant digits."""
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    value = float(x)
    if value == 0.0:
        return "0."
    text = f"{value:.12g}"
    if "e" not in text and "." not in text:
        text += "."
    return text


def _entry(x: object) -> str:
    return x if isinstance(x, str) else number(x)  # type: ignore[arg-type]


@dataclass
class Deck:
    """Lines of an input deck under construction."""

    lines: list[str] = field(default_factory=list)

    def comment(self, text: str = "") -> None:
        for line in text.splitlines() or [""]:
            self.lines.append(f"** {line}".rstrip())

    def keyword(self, keyword: str, /, **params: object) -> None:
        """``*NAME, KEY=VALUE, FLAG``: ``True`` values give bare flags, ``None`` is left out.

        Python names map to keyword parameters with ``_`` read as a blank
        (``type="C"`` -> ``TYPE=C``, ``pressure_overclosure=...`` ->
        ``PRESSURE-OVERCLOSURE=...`` where ``__`` stands for a hyphen).
        """
        parts = [f"*{keyword.upper()}"]
        for key, value in params.items():
            if value is None or value is False:
                continue
            label = key.upper().replace("__", "-").replace("_", " ")
            parts.append(label if value is True else f"{label}={_entry(value)}")
        self.lines.append(", ".join(parts))

    def data(self, *entries: object) -> None:
        self.lines.append(", ".join(_entry(e) for e in entries))

    def rows(self, rows: Iterable[Sequence[object]]) -> None:
        for row in rows:
            self.data(*row)

    def labels(self, values: Iterable[object]) -> None:
        """Set members (node or element numbers, or set names), 16 a line."""
        items = [_entry(v) for v in values]
        for i in range(0, len(items), SET_ENTRIES_PER_LINE):
            self.lines.append(", ".join(items[i : i + SET_ENTRIES_PER_LINE]))

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


@dataclass
class Block:
    """One keyword with its parameters and the data lines that follow it."""

    keyword: str
    params: dict[str, str]
    data: list[list[str]]
    line: int  # 1-based line number of the keyword line


def parse(text: str) -> list[Block]:
    """Keyword blocks of a deck (keywords and parameter names upper case, values as written).

    Raises ``ValueError`` on a data line before the first keyword.
    """
    blocks: list[Block] = []
    for number_, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            head, *rest = [p.strip() for p in line[1:].split(",")]
            params: dict[str, str] = {}
            for p in rest:
                if not p:
                    continue
                key, _, value = p.partition("=")
                params[key.strip().upper()] = value.strip()
            blocks.append(Block(head.upper(), params, [], number_))
        else:
            if not blocks:
                raise ValueError(f"line {number_}: data line before any keyword")
            blocks[-1].data.append([e.strip() for e in line.split(",") if e.strip() != ""])
    return blocks
