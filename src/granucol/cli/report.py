"""``granucol report``: the reference analysis as one self-contained HTML page."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from granucol.cli.application import app
from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    counted,
    emit,
    progress,
    resolve_case,
)


@app.command("report")
def report_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    quick: Annotated[
        bool, typer.Option("--quick", help="Coarser meshes and fewer terms (for a first look).")
    ] = False,
    dem: Annotated[
        bool, typer.Option("--dem", help="Run the full discrete element cross-check on the "
                           "case (LAMMPS; minutes to an hour) instead of the stored run.")
    ] = False,
) -> None:
    """Run the reference analyses and write report.html (every reproduced thesis figure)."""
    from granucol import report
    from granucol.io import write_json, write_text

    c = resolve_case(case, set_)
    if dem:
        from granucol.dem import load_lammps

        load_lammps()  # exit 2 with the install line before any section runs
    outputs = Outputs(out or Path("granucol-report"))
    with progress(disable=as_json) as bar:
        task = bar.add_task("report", total=len(report.SECTIONS))

        def advance(title: str) -> None:
            bar.update(task, description=title, advance=0 if bar.tasks[0].completed == 0
                       and title == report.SECTIONS[0][1] else 1)

        sections = report.run_sections(c, quick=quick, on_section=advance, dem=dem)
        bar.update(task, completed=len(report.SECTIONS))
    page = report.render_html(c, sections)
    rows = [vars(r) for s in sections for r in s.rows]
    payload = {"report": str(outputs.path("report.html")),
               "sections": [{"title": s.title, "seconds": s.seconds, "figures": len(s.figures)}
                            for s in sections],
               "reproduction": rows}
    outputs.write("report.html", lambda p: write_text(p, page))
    outputs.write("reproduction.json", lambda p: write_json(p, {"rows": rows}))

    def render() -> None:
        con = console()
        for s in sections:
            con.print(f"  {s.title}: {counted(len(s.figures), 'figure')} ({s.seconds:.1f} s)")
        con.print(f"wrote {payload['report']}")

    emit(payload, as_json, render)
