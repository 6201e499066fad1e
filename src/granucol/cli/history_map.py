"""``granucol mobilize history-map``: held / not held and F_mob after a load history, FE and
the slice model side by side (:mod:`granucol.studies.history_map`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    SetOption,
    console,
    emit,
    progress,
    study_progress,
    warn,
)
from granucol.cli.mobilize import mobilize_app
from granucol.errors import InputError

DEFAULT_OUT = Path("granucol-history-map")


def _case(case: str, sets: list[str] | None):
    """``--case`` with the map's settings (free bottom, 8 x 16 mesh) and then every
    ``--set``."""
    from granucol.cases.loader import load_case, parse_set
    from granucol.cli.common import CASE_FLAGS, option_names
    from granucol.studies.history_map import MAP_SETTINGS

    with option_names(CASE_FLAGS):
        return load_case(case, {**MAP_SETTINGS, **dict(parse_set(sets or []))})


def _word(held, slides) -> str:
    if held is None:
        return "failed"
    if slides == 1.0:
        return "slides at 0"
    return "held" if held == 1.0 else "not held"


def _line(row: dict, keys: list[str]) -> str:
    cell = ", ".join(
        f"{k} = {row[k]:g}" if isinstance(row[k], int | float) else f"{k} = {row[k]}" for k in keys
    )
    if not row.get("ok"):
        return f"{cell}: failed ({row.get('error')})"
    fem = _word(row["held_fem"] if row["fem_converged"] == 1.0 else None, row["slides_fem"])
    sl = _word(row["held_slices"], row["slides_slices"])
    ratio = row.get("fem_over_slices")
    text = (
        f"{cell}: FE {fem} {row['sigma_load_fem']:.5g} MPa, slices {sl} "
        f"{row['sigma_load_slices']:.5g} MPa (K_L {row['K_L']:.4g}, K_e {row['K_e']:.4g})"
    )
    return text + (f", FE / slices {ratio:.4f}" if ratio is not None and ratio == ratio else "")


@mobilize_app.command("history-map")
def history_map_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    vary: Annotated[
        list[str] | None,
        typer.Option(
            "--vary",
            help="key=v1,v2,... (repeatable; the grid is the product; "
            "default: material.nu x history.preload x history.release x "
            "column.length of the report's map).",
        ),
    ] = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Dask scheduler address, 'inline', 'processes' "
            "or 'distributed' (see granucol study sweep --help).",
        ),
    ] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="Computing processes.")] = None,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Ignore finished cells stored in --out (no resume).")
    ] = False,
) -> None:
    """Held / not held and F_mob after a load history (free bottom), FE and slice model."""
    from granucol import studies
    from granucol.cli.study import check_folder, executor_line, option_names
    from granucol.io import hold_folder
    from granucol.studies import history_map as hm

    c = _case(case, set_)
    if workers is not None and workers < 1:
        raise InputError(f"must be >= 1, got {workers}", field="--workers")
    with option_names():
        grid = studies.parse_vary(vary) if vary else {k: list(v) for k, v in hm.MAP_GRID.items()}
    for key, values in grid.items():
        for v in values:
            c.with_overrides({key: v})  # a bad value exits 2 before any cell runs
    folder = check_folder(out or DEFAULT_OUT)
    with hold_folder(folder):  # a second run into this folder exits 2 naming this one
        with progress(disable=as_json, forks=True) as bar, option_names():
            task = bar.add_task("history map (FE and slices)", total=None)
            result = hm.run_history_map(
                c,
                grid,
                store=folder / "samples-history-map",
                fresh=fresh,
                scheduler=scheduler,
                workers=workers,
                on_progress=study_progress(bar, task),
                on_warning=warn,
            )
        _finish(c, grid, result, folder, as_json, executor_line(result))


def _finish(c, grid, result, folder: Path, as_json: bool, where: str) -> None:
    import json
    import math

    from granucol import studies
    from granucol.io import atomic_path, write_netcdf
    from granucol.studies import history_map as hm

    rows = hm.map_rows(result)
    clean = [
        {k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in r.items()}
        for r in rows
    ]
    summary = hm.map_summary(clean)
    paths = {
        "dataset": folder / "history_map.nc",
        "csv": folder / "history_map.csv",
        "json": folder / "history_map.json",
    }
    payload = {
        "case": c.name,
        "settings": {k: c.get(k) for k in hm.MAP_SETTINGS},
        "grid": grid,
        "rows": clean,
        "summary": summary,
        "executor": result.executor,
        "executor_reason": getattr(result, "executor_reason", ""),
        **{k: str(p) for k, p in paths.items()},
    }
    write_netcdf(paths["dataset"], result.to_dataset())
    studies.write_csv_table(paths["csv"], result)
    with atomic_path(paths["json"]) as tmp:
        Path(tmp).write_text(json.dumps(payload, indent=1) + "\n")

    def render() -> None:
        con = console()
        con.print(
            f"history map of '{c.name}' (free bottom, mesh {c.mesh.nr} x {c.mesh.nz}): "
            f"{summary['cells']} cells, held FE {summary['held_fem']}, slices "
            f"{summary['held_slices']}, agree {summary['held_agree']}"
        )
        for row in clean:
            con.print("  " + _line(row, list(grid)))
        r = summary["ratio_nu_le"]
        if r is not None:
            con.print(
                f"  FE / slices over the held cells with nu <= "
                f"{summary['nu_held_max']:g}: {r[0]:.4f} .. {r[1]:.4f}"
            )
        con.print(f"  dataset: {paths['dataset']}, table: {paths['csv']}, json: {paths['json']}")
        con.print(f"  {where}")

    emit(payload, as_json, render)
