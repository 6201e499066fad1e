"""``granucol cases`` and ``granucol case show NAME``."""

from __future__ import annotations

from typing import Annotated

import typer

from granucol.cases import bundled_cases, load_case
from granucol.cli import app
from granucol.cli.common import (
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    resolve_case,
)
from granucol.io import write_json

case_app = typer.Typer(help="Inspect case files.", no_args_is_help=True)
app.add_typer(case_app, name="case")


@app.command("cases")
def cases_command(
    case: CaseOption = "alumina-pmma",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """List the bundled cases."""
    resolve_case(case, set_)  # validates --case/--set like every command
    outputs = Outputs(out)
    rows = []
    for name in bundled_cases():
        c = load_case(name)
        rows.append({"name": name, "description": c.description})
    payload = {"cases": rows}

    def render() -> None:
        con = console()
        for row in rows:
            con.print(f"{row['name']:<20} {row['description']}")

    outputs.write("cases.json", lambda p: write_json(p, payload))
    emit(payload, as_json, render)


@case_app.command("show")
def case_show(
    name: Annotated[str | None, typer.Argument(help="Case name or path (default: --case).")] = None,
    case: CaseOption = "alumina-pmma",
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
) -> None:
    """Print a case with every value in resolved units."""
    resolved = resolve_case(name or case, set_)
    outputs = Outputs(out)
    display = resolved.to_display()
    payload = {"case": display, "internal": resolved.model_dump()}

    def render() -> None:
        con = console()
        con.print(f"# {resolved.name}: {resolved.description}")
        _print_section(con, display, "")

    outputs.write(f"{resolved.name}.json", lambda p: write_json(p, payload))
    emit(payload, as_json, render)


def _print_section(con, data: dict, prefix: str) -> None:
    scalars = {k: v for k, v in data.items() if not isinstance(v, dict)}
    if prefix and scalars:
        con.print(f"\n[{prefix}]", markup=False)
    for key, value in scalars.items():
        if prefix:
            con.print(f"{key} = {value}", markup=False)
    for key, value in data.items():
        if isinstance(value, dict):
            _print_section(con, value, f"{prefix}.{key}" if prefix else key)
