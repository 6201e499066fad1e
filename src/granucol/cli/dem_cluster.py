"""``granucol dem export`` and ``granucol dem collect``: ``dem mobilize`` as a cluster job."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    Outputs,
    SetOption,
    console,
    emit,
    option_names,
    print_written,
    quantity_option,
    resolve_case,
)
from granucol.cli.dem import RanksOption, dem_app
from granucol.cli.dem_cost import DryRunOption, dry_run
from granucol.errors import InputError


def _load_packing(path: Path):
    """A packing.npz of ``dem fill --out`` (or of a checkpoint)."""
    import json
    import math

    import numpy as np

    from granucol.dem.column import Packing

    try:
        with np.load(path, allow_pickle=False) as data:
            x, d = np.array(data["positions"]), np.array(data["diameters"])
            height, density = float(data["height"]), float(data["solid_density"])
            phi = float(data["packing_fraction"]) if "packing_fraction" in data else math.nan
            info = json.loads(str(data["info"])) if "info" in data else {}
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f"unreadable packing {path} ({exc})", field="--packing") from None
    return Packing(x, d, density, height, phi, 0, info)


@dem_app.command("export")
def export_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: Annotated[Path | None, typer.Option("--out", help="Folder of the job (required).")] = None,
    ranks: RanksOption = None,
    nodes: Annotated[int, typer.Option("--nodes", help="Nodes of the Slurm job.")] = 1,
    packing: Annotated[
        Path | None,
        typer.Option(
            "--packing",
            help="packing.npz of a fill done here (dem fill --out); the job then only pushes.",
        ),
    ] = None,
    speed: Annotated[
        str | None, typer.Option("--speed", help="Push speed (default: --inertial-number).")
    ] = None,
    inertial: Annotated[
        float | None,
        typer.Option("--inertial-number",
                     help="Target inertial number of the push (default: dem.inertial_number)."),
    ] = None,
    hours: Annotated[
        float | None,
        typer.Option("--hours", help="Time limit of the job (default: 2 x the estimate)."),
    ] = None,
    dry_run_: DryRunOption = False,
) -> None:
    """Write dem mobilize as LAMMPS input scripts, data files and a Slurm batch script
    (srun lmp -in ...), to run where granucol is not installed; read back by dem collect."""
    import math

    from granucol import dem
    from granucol.dem.cluster import export_case
    from granucol.dem.ranks import check_ranks

    c = resolve_case(case, set_)
    with option_names({"ranks": "--ranks"}):
        n = check_ranks(c.dem.ranks if ranks is None else ranks)
    if not 1 <= nodes <= n:
        raise InputError(f"must lie in [1, --ranks = {n}], got {nodes}", field="--nodes")
    v = quantity_option(speed, "speed", "--speed")
    if speed is not None and not (v is not None and v > 0):
        raise InputError(f"must be > 0, got {speed!r}", field="--speed")
    if inertial is not None and not 0 < inertial <= 0.1:
        raise InputError(f"must lie in (0, 0.1], got {inertial:g}", field="--inertial-number")
    if hours is not None and not (math.isfinite(hours) and hours > 0):
        raise InputError(f"must be > 0, got {hours:g}", field="--hours")
    run, _ = dem.reduced_case(c)
    if dry_run_:
        dry_run(run, "mobilize", n, as_json)
        return
    if out is None:
        raise InputError("the folder of the job is needed", field="--out")
    outputs = Outputs(out)
    stored = _load_packing(packing) if packing is not None else None
    manifest = export_case(
        run, out, ranks=n, nodes=nodes, packing=stored, speed=v, inertial=inertial, hours=hours
    )
    outputs.written = [out / name for name in manifest["files"]]
    payload = {
        "folder": str(out),
        "files": manifest["files"],
        "ranks": n,
        "nodes": nodes,
        "fill": manifest["fill"],
        "estimate": manifest["estimate"],
    }

    def render() -> None:
        est = manifest["estimate"]
        console().print(
            f"dem export of '{c.name}': {est['grains']:,} grains, at most "
            f"{est['steps']:,} steps, about {est['core_hours']:.3g} core-hours; run "
            f"'sbatch job.slurm' (or ./run-local.sh) in {out}, then 'granucol dem collect "
            f"{out}'"
        )
        print_written(outputs)

    emit(payload, as_json, render)


@dem_app.command("collect")
def collect_command(
    folder: Annotated[Path, typer.Argument(help="The folder of dem export, after the job.")],
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Folder for dem-mobilize.json / .nc (default: FOLDER)."),
    ] = None,
) -> None:
    """Read an exported job's outputs into the JSON and netCDF of dem mobilize."""
    from granucol.cli.dem_results import mobilize_dataset, render_mobilize
    from granucol.dem.collect import result
    from granucol.dem.outputs import write_series, write_snapshot
    from granucol.io import write_json

    if case != DEFAULT_CASE or set_:
        raise InputError(
            "the case is the exported one (FOLDER/manifest.json)",
            field="--set" if set_ else "--case",
        )
    outputs = Outputs(out if out is not None else folder)
    with option_names({"folder": "FOLDER"}):
        test = result(folder)
        exported = resolve_case_of(folder)
    payload = test.to_dict()
    payload["resumed"] = []
    payload["collected_from"] = str(folder)
    packing = test.packing
    outputs.write(
        "packing.vtu", lambda path: write_snapshot(path, packing.positions, packing.diameters)
    )
    ds = mobilize_dataset(test, exported.name)
    outputs.write("dem-mobilize.nc", lambda path: write_series(path, ds))
    outputs.write("dem-mobilize.json", lambda path: write_json(path, payload))
    emit(payload, as_json, lambda: render_mobilize(payload, exported, exported.name, None, outputs))


def resolve_case_of(folder: Path):
    """The case a job was exported from (its manifest)."""
    import json

    from granucol.cases.schema import validate_case

    manifest = json.loads((folder / "manifest.json").read_text())
    return validate_case(manifest["case"])
