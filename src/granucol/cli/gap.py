"""``granucol mobilize gap``: why the experiments are 3-5 times the models, each mechanism
side by side (:mod:`granucol.studies.gap`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    console,
    emit,
    print_written,
    progress,
    resolve_case,
)
from granucol.cli.mobilize import mobilize_app
from granucol.errors import InputError

CSV_COLUMNS = ("mechanism", "model", "inputs", "unmeasured", "sigma_load", "ratio",
               "plausible", "note")


def _mesh_option(text: str | None) -> dict[str, int] | None:
    if text is None:
        return None
    try:
        nr, nz = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(f"expected NRxNZ, e.g. 8x16, got {text!r}", field="--mesh") from None
    if nr < 1 or nz < 1:
        raise InputError(f"needs at least one element each way, got {text!r}", field="--mesh")
    return {"mesh.nr": nr, "mesh.nz": nz}


def _csv(path: Path, rows: list[dict]) -> None:
    import csv
    import io

    from granucol.io import write_text

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([f"{c}_MPa" if c == "sigma_load" else c for c in CSV_COLUMNS])
    for r in rows:
        writer.writerow(["" if r[c] is None else r[c] for c in CSV_COLUMNS])
    write_text(path, buffer.getvalue())


@mobilize_app.command("gap")
def gap_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    mesh: Annotated[
        str | None,
        typer.Option("--mesh", help="NRxNZ of the support and dilating-wall FE rows "
                     "(default: the case's mobilization mesh, 75x25)."),
    ] = None,
    dem: Annotated[
        bool, typer.Option("--dem/--no-dem", help="The DEM rows (from the stored DEM run).")
    ] = True,
) -> None:
    """Why the experiments are 3-5 x the models (thesis 6.3.3): every mechanism side by side."""
    from granucol.io import write_json
    from granucol.studies.gap import MEASURED_BAND, gap_table

    c = resolve_case(case, set_)
    fe_mesh = _mesh_option(mesh)
    outputs = Outputs(out)
    with progress(disable=as_json) as bar:
        task = bar.add_task("mechanisms", total=4 if dem else 3)

        def on_row(name: str) -> None:
            bar.update(task, description=name, advance=0 if name == "support model" else 1)

        table = gap_table(c, dem=dem, fe_mesh=fe_mesh, on_row=on_row)
    payload = table.to_dict()
    outputs.write("gap.json", lambda p: write_json(p, payload))
    outputs.write("gap.csv", lambda p: _csv(p, payload["rows"]))

    def render() -> None:
        con = console()
        con.print(f"'{c.name}': sigma_load over Janssen's support model "
                  f"({table.reference:.5g} MPa); measured {MEASURED_BAND[0]:g}-"
                  f"{MEASURED_BAND[1]:g} x (thesis 6.3.3)")
        for r in table.rows:
            value = "" if r.ratio is None else f"{r.sigma_load:.5g} MPa  {r.ratio:.3g} x"
            note = f"  ({r.note})" if r.note else ""
            con.print(f"  {r.mechanism:14s} {r.model:34s} {r.inputs}: {value}{note}")
        for v in table.verdicts:
            word = "reaches" if v["reaches_band"] else "does not reach"
            line = (f"  {v['mechanism']}: {word} the band, at most {v['largest_ratio']:.3g} x "
                    f"({v['by']}, {v['inputs']}; not measured: {v['unmeasured']})")
            m = v["material_model"]
            if m is not None and m["by"] != v["by"]:
                word = "reaches" if v["material_model_reaches_band"] else "does not reach"
                line += f"; the material's model {word} it: {m['ratio']:.3g} x ({m['by']})"
            con.print(line)
        print_written(outputs)

    emit(payload, as_json, render)
