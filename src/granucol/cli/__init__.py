"""Command line: thin wrappers that parse, call the analyses, print and write.

Bad input exits with code 2 and one line on stderr naming the field and the
problem; no traceback, no partial output file. Set ``GRANUCOL_DEBUG=1`` to
see tracebacks of internal errors.
"""

from __future__ import annotations

import os
import sys

import typer

# command modules register themselves on ``app`` (defined in .application, so that they
# import it from there and not from this package, which imports them)
from granucol.cli import cases as _cases  # noqa: F401
from granucol.cli import constitutive as _constitutive  # noqa: F401
from granucol.cli import dem as _dem  # noqa: F401
from granucol.cli import dem_cluster as _dem_cluster  # noqa: F401
from granucol.cli import export as _export  # noqa: F401
from granucol.cli import fem as _fem  # noqa: F401
from granucol.cli import fit as _fit  # noqa: F401
from granucol.cli import fit_all as _fit_all  # noqa: F401
from granucol.cli import fourier_bessel as _fourier_bessel  # noqa: F401
from granucol.cli import gap as _gap  # noqa: F401
from granucol.cli import history_map as _history_map  # noqa: F401
from granucol.cli import janssen as _janssen  # noqa: F401
from granucol.cli import mobilize as _mobilize  # noqa: F401
from granucol.cli import report as _report  # noqa: F401
from granucol.cli import study as _study  # noqa: F401
from granucol.cli import verify as _verify  # noqa: F401
from granucol.cli.application import app
from granucol.errors import ConvergenceError, InputError

__all__ = ["app", "main", "run"]


def _fail(message: str, code: int) -> int:
    sys.stderr.write("error: " + " ".join(message.split()) + "\n")
    return code


def _named(exc: BaseException, *names: str) -> bool:
    """Match click's exceptions by name: typer >= 0.2x vendors its own copy of click."""
    return any(cls.__name__ in names for cls in type(exc).__mro__)


def run(argv: list[str] | None = None) -> int:
    """Run the CLI on ``argv`` and return the exit code (never raises for bad input)."""
    command = typer.main.get_command(app)
    try:
        result = command.main(args=argv, prog_name="granucol", standalone_mode=False)
    except InputError as exc:
        return _fail(str(exc), 2)
    except ConvergenceError as exc:
        return _fail(str(exc), 3)
    except BrokenPipeError:
        return 0
    except Exception as exc:
        if _named(exc, "NoArgsIsHelpError"):
            sys.stdout.write(exc.ctx.get_help() + "\n")  # type: ignore[attr-defined]
            return 0
        if _named(exc, "ClickException"):
            return _fail(exc.format_message(), 2)  # type: ignore[attr-defined]
        if _named(exc, "Exit"):
            return int(getattr(exc, "exit_code", 0) or 0)
        if _named(exc, "Abort"):
            return _fail("aborted", 130)
        if os.environ.get("GRANUCOL_DEBUG"):
            raise
        return _fail(f"internal error ({type(exc).__name__}): {exc}", 1)
    return result if isinstance(result, int) else 0


def main() -> None:
    # one BLAS thread unless the environment says otherwise (numpy is not imported yet): the
    # products granucol hands to BLAS are small (4 x 4 tangents over the points), where a
    # second thread costs more than it gives (docs/performance.md)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    sys.exit(run(sys.argv[1:]))
