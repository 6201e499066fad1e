"""Options every command shares and the plumbing that keeps the CLI thin.

Every command takes ``--case NAME|PATH``, ``--set key=value`` (repeatable),
``--json`` (one JSON object on stdout, nothing else) and ``--out DIR``.
Commands compute first and write files last, through :class:`Outputs`, so
bad input never leaves a partial output file.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

# granucol.cases.loader reads names and files only; pydantic loads with the first case
from granucol.cases.loader import DEFAULT_CASE, load_case, parse_set
from granucol.errors import InputError

if TYPE_CHECKING:
    from granucol.cases import Case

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


def command_group(name: str, help: str) -> typer.Typer:
    """The group ``granucol NAME ...`` (its help without a subcommand), on the application."""
    from granucol.cli.application import app

    group = typer.Typer(help=help, no_args_is_help=True)
    app.add_typer(group, name=name)
    return group


@contextmanager
def option_names(flags: Mapping[str, str]) -> Iterator[None]:
    """Show library errors that name a Python parameter with the option that set it.

    The library names its own parameters (``field="min_stress"``); a command maps
    them to its flags (``{"min_stress": "--min-stress"}``). Other fields pass as they are.
    """
    try:
        yield
    except InputError as exc:
        if exc.field in flags:
            raise InputError(exc.message, field=flags[exc.field]) from None
        raise


#: the fields :mod:`granucol.cases` uses for the case reference and the ``key=value`` pairs
CASE_FLAGS = {"case": "--case", "overrides": "--set"}


def resolve_case(case: str, sets: list[str] | None) -> Case:
    """Load ``--case`` and apply every ``--set`` in order."""
    with option_names(CASE_FLAGS):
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


def counted(n: int, word: str, plural: str | None = None) -> str:
    """``n`` and the noun in the number it takes: "1 figure", "0 figures", "2 samples"."""
    return f"{n} {word if n == 1 else plural or word + 's'}"


def warn(message: str) -> None:
    """One warning line on stderr (never on stdout, so --json output stays one object)."""
    sys.stderr.write("warning: " + " ".join(message.split()) + "\n")


def wall_regime(case: Case, warnings: list[str] | None = None) -> dict[str, Any]:
    """The wall regime of ``case`` for the JSON, warning on stderr for a rough wall (and
    appending the warning to ``warnings``, for a command whose JSON lists them)."""
    from granucol.janssen import wall_regime_of_case

    regime = wall_regime_of_case(case)
    if regime.rough_wall:
        warn(regime.warning())
        if warnings is not None:
            warnings.append(" ".join(regime.warning().split()))
    return regime.to_dict()


def emit(payload: Mapping[str, Any], as_json: bool, render: Callable[[], None]) -> None:
    """Print ``payload`` as one JSON object, or call ``render`` for people."""
    if as_json:
        from granucol.io import dumps_json

        sys.stdout.write(dumps_json(payload) + "\n")
    else:
        render()


def check_writable_folder(folder: Path, option: str = "--out") -> Path:
    """Refuse, before any computation, a folder that cannot be created or written in.

    Nothing is created: the nearest existing ancestor must be a folder that
    accepts a (temporary, removed at once) file, which also holds for root and
    read-only file systems, where permission bits say nothing.
    """
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder} exists and is not a folder", field=option)
    ancestor = folder.absolute()
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise InputError(f"cannot create {folder}: {ancestor} is not a folder", field=option)
    try:
        with tempfile.NamedTemporaryFile(dir=ancestor, prefix=".granucol-write-test-"):
            pass
    except OSError as exc:
        raise InputError(f"cannot write in {ancestor}: {exc.strerror or exc}",
                         field=option) from None
    return folder


def check_writable_file(path: Path, option: str) -> Path:
    """Refuse, before any computation, a file path that cannot be written."""
    if path.is_dir():
        raise InputError(f"{path} is a folder", field=option)
    check_writable_folder(path.parent, option)
    return path


@contextmanager
def writing(path: Path, option: str) -> Iterator[None]:
    """Turn a failed write of ``path`` (disk full, folder gone) into exit 2 naming ``option``."""
    try:
        yield
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}", field=option) from None


class Outputs:
    """Collects writers for ``--out DIR`` and runs them only at the end."""

    def __init__(self, folder: Path | None):
        self.folder = folder
        self.written: list[Path] = []
        if folder is not None:
            check_writable_folder(folder, "--out")

    @property
    def enabled(self) -> bool:
        return self.folder is not None

    def path(self, name: str) -> Path:
        assert self.folder is not None
        return self.folder / name

    def write(self, name: str, writer: Callable[[Path], Any]) -> None:
        if self.folder is None:
            return
        path = self.folder / name
        with writing(path, "--out"):  # checked at the start; the disk may still fill up
            self.folder.mkdir(parents=True, exist_ok=True)
            writer(path)
        self.written.append(path)

    def held(self):
        """Hold the folder for the run (a second run into it exits 2 naming this one);
        nothing without --out."""
        import contextlib

        from granucol.io import hold_folder

        return hold_folder(self.folder) if self.folder is not None else contextlib.nullcontext()


def print_written(outputs: Outputs) -> None:
    """Tell people which files ``--out`` received."""
    if outputs.written:
        console().print("wrote: " + ", ".join(str(p) for p in outputs.written))


def print_each_written(con: Any, outputs: Outputs) -> None:
    """One indented ``wrote PATH`` line per file ``--out`` received (after a summary)."""
    for path in outputs.written:
        con.print(f"  wrote {path}")


def console():
    from rich.console import Console

    return Console(stderr=False, highlight=False, soft_wrap=True, markup=False)


def progress(disable: bool, load: bool = False, forks: bool = False):
    """A rich progress bar on stderr (disabled for --json).

    ``load``: the task counts percent of the load (an FEM run, total 100), shown
    as "load 17 %" rather than a count that reads like steps. ``forks``: this process
    forks workers while the bar is shown (a study), so the bar has no refresh thread, which
    could hold rich's or stderr's lock at a fork and leave it held in the child for good;
    it is redrawn by :func:`study_progress` instead.
    """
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
        # "n/?" while the total is unknown (an FEM run's steps)
        TextColumn("load {task.percentage:.0f} %") if load else MofNCompleteColumn(),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        disable=disable,
        transient=True,
        auto_refresh=not forks,
    )


#: a study's bar is redrawn at most this often (seconds): a redraw takes 0.45-0.52 ms in
#: the thread that records the samples, which thousands of cheap samples would feel
REDRAW_S = 0.1


def study_progress(bar: Any, task: Any) -> Callable[[int, int], None]:
    """The ``on_progress`` of a study shown on ``progress(..., forks=True)``: the count at
    every sample, a redraw when :data:`REDRAW_S` has passed since the last and at the end."""
    last = -REDRAW_S

    def on_progress(done: int, total: int) -> None:
        nonlocal last
        now = time.monotonic()
        due = done >= total or now - last >= REDRAW_S
        if due:
            last = now
        bar.update(task, completed=done, refresh=due)

    return on_progress
