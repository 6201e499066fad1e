"""Options every command shares and the plumbing that keeps the CLI thin.

Every command takes ``--case NAME|PATH``, ``--set key=value`` (repeatable),
``--json`` (one JSON object on stdout, nothing else) and ``--out DIR``.
Commands compute first and write files last, through :class:`Outputs`, so
bad input never leaves a partial output file.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Annotated, Any

import typer

from granucol.cases import DEFAULT_CASE, Case, load_case, parse_set
from granucol.errors import InputError
from granucol.io import dumps_json

CaseOption = Annotated[
    str,
    typer.Option("--case", help="Bundled case name or path of a TOML case file."),
]
SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override a case key, e.g. --set column.length=225mm (repeatable, units allowed).",
    ),
]
JsonOption = Annotated[
    bool, typer.Option("--json", help="Print one JSON object on stdout and nothing else.")
]
OutOption = Annotated[
    Path | None, typer.Option("--out", help="Folder for figures and data files.")
]

DEFAULT = DEFAULT_CASE


def resolve_case(case: str, sets: list[str] | None) -> Case:
    """Load ``--case`` and apply every ``--set`` in order."""
    return load_case(case, dict(parse_set(sets or [])) or None)


def quantity_option(value: str | None, dimension: str, name: str) -> float | None:
    """Parse a CLI option that may carry a unit; errors name the option."""
    if value is None:
        return None
    from granucol.units import to_internal

    try:
        return to_internal(value, dimension)
    except InputError as exc:
        raise InputError(exc.message, field=name) from None


def emit(payload: Mapping[str, Any], as_json: bool, render: Callable[[], None]) -> None:
    """Print ``payload`` as one JSON object, or call ``render`` for people."""
    if as_json:
        sys.stdout.write(dumps_json(payload) + "\n")
    else:
        render()


class Outputs:
    """Collects writers for ``--out DIR`` and runs them only at the end."""

    def __init__(self, folder: Path | None):
        self.folder = folder
        self.written: list[Path] = []
        if folder is not None and folder.exists() and not folder.is_dir():
            raise InputError(f"{folder} exists and is not a folder", field="--out")

    @property
    def enabled(self) -> bool:
        return self.folder is not None

    def path(self, name: str) -> Path:
        assert self.folder is not None
        return self.folder / name

    def write(self, name: str, writer: Callable[[Path], Any]) -> None:
        if self.folder is None:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / name
        writer(path)
        self.written.append(path)


def print_written(outputs: Outputs) -> None:
    """Tell people which files ``--out`` received."""
    if outputs.written:
        console().print("wrote: " + ", ".join(str(p) for p in outputs.written))


def console():
    from rich.console import Console

    return Console(stderr=False, highlight=False, soft_wrap=True, markup=False)


def progress(disable: bool):
    """A rich progress bar on stderr (disabled for --json)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    # no bar where nobody watches (pipes, CI): rich would still print a newline at the end
    disable = disable or not sys.stderr.isatty()
    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),  # "n/?" while the total is unknown (an FEM run's steps)
        TimeRemainingColumn(),
        console=Console(stderr=True),
        disable=disable,
        transient=True,
    )
