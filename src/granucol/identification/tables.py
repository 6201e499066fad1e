"""Reading the laboratory CSV files: header names carry the units.

Every format is a comma-separated file with one header row. A header name is
``<quantity>_<unit>`` (``axial_stress_MPa``, ``flow_rate_mL_per_min``) or a
bare ``<quantity>`` for dimensionless columns (``axial_strain``). The unit is
part of the format: ``axial_stress_kPa`` is rejected, not converted. More
columns may follow; they are ignored. Lines starting with ``#`` are comments;
a comment of the form ``# key: value`` is metadata (``# specimen_volume:
196.35 cm^3``), read by the fits that need it (values may carry units).

Every problem raises :class:`~granucol.errors.InputError` with the file as
``field`` and a message naming the row or the column, so the command line
prints one line and exits with code 2.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granucol.errors import InputError
from granucol.units import to_internal


@dataclass(frozen=True)
class Column:
    """A column of a format: ``quantity`` plus its fixed ``unit`` suffix ('' = dimensionless)."""

    quantity: str
    unit: str = ""
    required: bool = True

    @property
    def header(self) -> str:
        return f"{self.quantity}_{self.unit}" if self.unit else self.quantity


@dataclass
class Table:
    """Numeric columns of a lab file (keyed by header name), its metadata and row lines."""

    path: Path
    columns: dict[str, np.ndarray]
    metadata: dict[str, str] = field(default_factory=dict)
    lines: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    text: dict[str, tuple[str, ...]] = field(default_factory=dict)  # the text columns present

    def __getitem__(self, header: str) -> np.ndarray:
        return self.columns[header]

    def __contains__(self, header: str) -> bool:
        return header in self.columns

    def __len__(self) -> int:
        return len(self.lines)

    @property
    def name(self) -> str:
        return str(self.path)

    def error(self, message: str) -> InputError:
        return InputError(message, field=self.name)

    def meta_quantity(self, key: str, dimension: str) -> float | None:
        """A metadata value converted to internal units (``None`` when absent)."""
        if key not in self.metadata:
            return None
        try:
            return to_internal(self.metadata[key], dimension)
        except InputError as exc:
            raise self.error(f"metadata '{key}': {exc.message}") from None

    def row_label(self, index: int) -> str:
        return f"row {index + 1} (line {int(self.lines[index])})"


def read_table(path: str | Path, columns: Sequence[Column], min_rows: int = 1,
               text_columns: Sequence[str] = ()) -> Table:
    """Read ``path`` and return the numeric ``columns`` of the format.

    ``text_columns`` names optional text columns (labels such as a series or a date):
    those in the header come back stripped in :attr:`Table.text`, a missing cell as ``""``.

    Raises InputError for a missing file, a missing column, a wrong unit in a
    header, a non-numeric or non-finite cell, a short row or too few rows.
    """
    path = Path(path)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError("file not found", field=name) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", field=name) from None
    metadata, header, header_line, rows = _split(text)
    if header is None:
        raise InputError("no header row (expected " + ",".join(c.header for c in columns) + ")",
                         field=name)
    index = _column_index(columns, header, header_line, name)
    data, lines = _numbers(rows, index, header, header_line, name)
    if len(rows) < min_rows:
        raise InputError(
            f"too few data rows: {len(rows)} (this fit needs at least {min_rows})", field=name
        )
    return Table(path=path, columns=data, metadata=metadata, lines=lines,
                 text=_labels(rows, header, text_columns))


def _labels(rows, header: list[str], names: Sequence[str]) -> dict[str, tuple[str, ...]]:
    """The cells of the text columns ``names`` that the header has, stripped."""
    out = {}
    for name in names:
        if name in header:
            j = header.index(name)
            out[name] = tuple(row[j].strip() if j < len(row) else "" for _, row in rows)
    return out


def _split(text: str):
    """Metadata comments (``# key: value``), the header row, its line and the data rows."""
    metadata: dict[str, str] = {}
    header: list[str] | None = None
    header_line = 0
    rows: list[tuple[int, list[str]]] = []
    for lineno, row in _rows(text):
        if row and row[0].lstrip().startswith("#"):
            comment = ",".join(row).lstrip()[1:].strip()
            key, sep, value = comment.partition(":")
            if sep and key.strip() and " " not in key.strip():
                metadata[key.strip()] = value.strip()
            continue
        if not any(cell.strip() for cell in row):
            continue
        if header is None:
            header = [cell.strip() for cell in row]
            header_line = lineno
        else:
            rows.append((lineno, row))
    return metadata, header, header_line, rows


def _column_index(
    columns: Sequence[Column], header: list[str], header_line: int, name: str
) -> dict[str, int]:
    """Position of each column of the format in ``header``; refuses wrong units."""
    index: dict[str, int] = {}
    for col in columns:
        if col.header in header:
            index[col.header] = header.index(col.header)
            continue
        wrong = _wrong_unit(col, header) if col.required or col.unit else None
        if wrong is not None:
            expected = f"unit {col.unit}" if col.unit else "no unit (dimensionless)"
            raise InputError(
                f"column '{wrong}' has the wrong unit: the format expects '{col.header}' "
                f"({expected}; units are part of the header, values are not converted)",
                field=name,
            )
        if col.required:
            raise InputError(
                f"missing column '{col.header}' (header on line {header_line}: "
                f"{','.join(header)})",
                field=name,
            )
    return index


def _numbers(rows, index: dict[str, int], header: list[str], header_line: int, name: str):
    """The cells of the indexed columns as finite floats, and the line of each row."""
    data = {h: np.empty(len(rows)) for h in index}
    lines = np.empty(len(rows), dtype=int)
    for i, (lineno, row) in enumerate(rows):
        lines[i] = lineno
        if len(row) > len(header) and any(cell.strip() for cell in row[len(header):]):
            # more cells than headers: the row is misaligned, its values would be misread
            raise InputError(
                f"row {i + 1} (line {lineno}): {len(row)} cells, but the header on line "
                f"{header_line} has {len(header)}",
                field=name,
            )
        for h, j in index.items():
            where = f"row {i + 1} (line {lineno}), column '{h}'"
            if j >= len(row) or not row[j].strip():
                raise InputError(f"{where}: empty cell", field=name)
            cell = row[j].strip()
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"{where}: cannot read {cell!r} as a number", field=name) from None
            if not math.isfinite(value):
                raise InputError(f"{where}: value must be finite, got {cell!r}", field=name)
            data[h][i] = value
    return data, lines


def _rows(text: str):
    reader = csv.reader(text.splitlines())
    for row in reader:
        yield reader.line_num, row


def _wrong_unit(col: Column, header: list[str]) -> str | None:
    """A header that names ``col``'s quantity with another unit suffix, if any."""
    for h in header:
        if col.unit:
            if h.startswith(col.quantity + "_") and h != col.header:
                return h
        elif h.startswith(col.quantity + "_"):
            return h
    return None
