"""``granucol dem fill|janssen|mobilize``: the discrete element cross-check on LAMMPS."""

from __future__ import annotations

from typing import Annotated

import typer

from granucol.cli.common import (
    DEFAULT_CASE,
    CaseOption,
    JsonOption,
    OutOption,
    Outputs,
    SetOption,
    command_group,
    console,
    emit,
    option_names,
    print_written,
    progress,
    quantity_option,
    resolve_case,
)
from granucol.cli.dem_coarse import register as register_coarse
from granucol.cli.dem_cost import DryRunOption, dry_run
from granucol.cli.dem_results import (
    Bar,
    janssen_dataset,
    mobilize_dataset,
    render_janssen,
    render_mobilize,
    resumed_note,
)
from granucol.cli.dem_triaxial import register as register_triaxial
from granucol.errors import InputError

dem_app = command_group("dem", "Discrete element cross-check on LAMMPS: the column as grains.")

ThreadsOption = Annotated[int, typer.Option("--threads", help="OpenMP threads (package omp).")]
RanksOption = Annotated[
    int | None,
    typer.Option(
        "--ranks",
        help="MPI ranks (mpiexec of the mpich wheel; the column cut into slabs along its "
        "axis); default: the case's dem.ranks.",
    ),
]
ResumeOption = Annotated[
    bool,
    typer.Option(
        "--resume",
        help="Continue from the stages stored in OUT/checkpoint-dem-<command> by a run that "
        "stopped (the packing after the fill, a finished push); refused when an input changed.",
    ),
]
SeedsOption = Annotated[
    int | None,
    typer.Option(
        "--seeds",
        help="Packings to run (seeds dem.seed, dem.seed + 1, ...): mean and spread of the "
        "results in seed_scatter; default: the case's dem.seeds.",
    ),
]
KeepCheckpointOption = Annotated[
    bool,
    typer.Option(
        "--keep-checkpoint",
        help="Keep OUT/checkpoint-dem-<command> after a finished run (default: removed).",
    ),
]


def _threads(threads: int) -> int:
    if not 1 <= threads <= 64:
        raise InputError(f"must lie in [1, 64], got {threads}", field="--threads")
    return threads


def _prepare(case: str, set_: list[str] | None, out, threads: int, resume: bool = False):
    c = resolve_case(case, set_)
    outputs = Outputs(out)
    _threads(threads)
    if resume and out is None:
        raise InputError("needs --out (the stored stages live in OUT)", field="--resume")
    return c, outputs


def _engine(case, ranks: int | None):
    """granucol.dem on one rank, or the same functions on --ranks (else dem.ranks) ranks."""
    from granucol.dem.ranks import engine

    with option_names({"ranks": "--ranks"}):
        return engine(case.dem.ranks if ranks is None else ranks)


def _seeds(case, seeds: int | None) -> int:
    from granucol.studies.coarse_graining import check_seeds

    with option_names({"seeds": "--seeds"}):
        return check_seeds(case.dem.seeds if seeds is None else seeds)


def _scatter(case, n: int, first: dict, run_one, summary, keys, store) -> dict:
    """The seed scatter over ``n`` packings (``first`` the case's own seed's JSON)."""
    from granucol.dem.seeds import over_seeds

    return over_seeds(case, n, summary(first), lambda other: summary(run_one(other)), keys,
                      store)


def _checked(case, mode: str, command: str) -> None:
    """Grains that fit the tube, and a column within dem.grain_limit and the memory
    available: refused (exit 2) before the lock, the checkpoint or any work; then LAMMPS
    (exit 2 with the install line)."""
    from granucol import dem
    from granucol.dem.limits import check_run

    check_run(case, mode, command)
    dem.load_lammps()


def _holding(outputs: Outputs):
    """Hold ``--out`` for the run (a second run into it exits 2), nothing without it; the
    stored stages' errors name ``--resume``."""
    import contextlib

    stack = contextlib.ExitStack()
    stack.enter_context(option_names({"resume": "--resume", "ranks": "--ranks"}))
    stack.enter_context(outputs.held())
    return stack


def _stages(outputs: Outputs, command: str, inputs: dict):
    from granucol.dem.checkpoint import Stages

    return Stages(outputs.folder, command, inputs)


def _grains(case) -> int:
    from granucol.dem.limits import estimate

    return estimate(case)["grains"]


def _write_packing(outputs: Outputs, packing, name: str = "packing.vtu") -> None:
    from granucol.dem.outputs import write_snapshot

    outputs.write(name, lambda path: write_snapshot(path, packing.positions, packing.diameters))


@dem_app.command("fill")
def fill_command(case: CaseOption = DEFAULT_CASE, set_: SetOption = None,
                 as_json: JsonOption = False, out: OutOption = None,
                 threads: ThreadsOption = 1, resume: ResumeOption = False,
                 keep_checkpoint: KeepCheckpointOption = False,
                 ranks: RanksOption = None) -> None:
    """Pour grains into the tube and let them settle under gravity; write the packing."""
    from granucol import dem
    from granucol.io import write_json

    c, outputs = _prepare(case, set_, out, threads, resume)
    runner = _engine(c, ranks)
    _checked(c, "janssen", "dem fill")
    stages = _stages(outputs, "fill", {"case": c.model_dump()})
    with _holding(outputs):
        stages.open(resume)
        packing = stages.packing() if resume else None
        if packing is None:
            with progress(disable=as_json) as bar:
                p, packing = runner.fill_case(c, threads=threads,
                                              on_block=Bar(bar, "DEM fill", _grains(c)))
            stages.save_packing(packing)
        else:
            p = dem.parameters(c, "janssen")
        payload = dem.fill_payload(p, packing)
        payload["resumed"] = list(stages.resumed)
        if outputs.enabled:
            _write_packing(outputs, packing)
            outputs.write("packing.npz", lambda path: _save_npz(path, packing))
            outputs.write("dem-fill.json", lambda path: write_json(path, payload))
        stages.finish(keep_checkpoint)

    def render() -> None:
        con = console()
        con.print(f"DEM fill of '{c.name}': {payload['particles']} grains, height "
                  f"{payload['height']:.1f} mm, phi = {payload['packing_fraction']:.3f}, "
                  f"{payload['mass']:.2f} g; unit weight {payload['unit_weight_source']}; "
                  f"max overlap {100 * payload['max_overlap']:.2f} % of d; "
                  f"{payload['seconds']:.1f} s" + resumed_note(payload))
        print_written(outputs)

    emit(payload, as_json, render)


def _save_npz(path, packing) -> None:
    import numpy as np

    from granucol.io import atomic_path

    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        np.savez(handle, positions=packing.positions, diameters=packing.diameters,
                 solid_density=packing.solid_density, height=packing.height)


@dem_app.command("janssen")
def janssen_command(case: CaseOption = DEFAULT_CASE, set_: SetOption = None,
                    as_json: JsonOption = False, out: OutOption = None,
                    threads: ThreadsOption = 1,
                    stages: Annotated[int, typer.Option("--stages",
                                                        help="Fill heights measured.")] = 8,
                    resume: ResumeOption = False,
                    keep_checkpoint: KeepCheckpointOption = False,
                    ranks: RanksOption = None, seeds: SeedsOption = None,
                    dry_run_: DryRunOption = False) -> None:
    """The Janssen test: apparent mass against fill height, fitted Janssen length and mu K;
    the wall's K = sigma_r / sigma_z and its friction, the stress profiles."""
    from granucol.dem.outputs import write_series, write_snapshot
    from granucol.dem.seeds import JANSSEN_KEYS, janssen_summary
    from granucol.io import write_json

    if not 3 <= stages <= 100:
        raise InputError(f"must lie in [3, 100], got {stages}", field="--stages")
    c, outputs = _prepare(case, set_, out, threads, resume)
    n_seeds = _seeds(c, seeds)
    runner = _engine(c, ranks)
    if dry_run_:
        return dry_run(c, "janssen", c.dem.ranks if ranks is None else ranks, as_json, stages)
    _checked(c, "janssen", "dem janssen")
    store = _stages(outputs, "janssen", {"case": c.model_dump(), "stages": stages})
    snapshots: list = []
    with _holding(outputs):
        store.open(resume)
        packing = store.packing() if resume else None
        with progress(disable=as_json) as bar:
            progress_bar = Bar(bar, "DEM Janssen", _grains(c))
            result = runner.janssen_case(c, stages=stages, threads=threads,
                                         on_block=progress_bar,
                                         snapshot=lambda i, x, d: snapshots.append((i, x, d)),
                                         packing=packing, on_packing=store.save_packing)
            payload = result.to_dict()
            if n_seeds > 1:
                payload["seed_scatter"] = _scatter(
                    c, n_seeds, payload, lambda other: runner.janssen_case(
                        other, stages=stages, threads=threads, on_block=progress_bar
                    ).to_dict(), janssen_summary, JANSSEN_KEYS, store)
        payload["resumed"] = list(store.resumed)
        if outputs.enabled:
            _write_packing(outputs, result.packing)
            for i, x, d in snapshots:
                outputs.write(f"janssen-stage-{i:02d}.vtu",
                              lambda path, x=x, d=d: write_snapshot(path, x, d))
            ds = janssen_dataset(result, c.name)
            outputs.write("dem-janssen.nc", lambda path: write_series(path, ds))
            outputs.write("dem-janssen.json", lambda path: write_json(path, payload))
        store.finish(keep_checkpoint)

    emit(payload, as_json, lambda: render_janssen(payload, c, outputs))


ReduceOption = Annotated[
    bool,
    typer.Option(
        "--reduce",
        help="Run a geometrically reduced column (R and L scaled alike, to dem.max_particles "
        "grains, or 800 when that is 0) instead of the case's; its force is then reported "
        "as reduced_column_force, not as force.",
    ),
]


@dem_app.command("mobilize")
def mobilize_command(case: CaseOption = DEFAULT_CASE, set_: SetOption = None,
                     as_json: JsonOption = False, out: OutOption = None,
                     threads: ThreadsOption = 1,
                     speed: Annotated[str | None, typer.Option(
                         "--speed", help="Push speed, e.g. '4 mm/s' (a plain number: mm/s; "
                         "default: from --inertial-number)")] = None,
                     inertial: Annotated[float | None, typer.Option(
                         "--inertial-number", help="Target inertial number of the push "
                         "(default: the case's dem.inertial_number).")] = None,
                     check_speed: Annotated[bool, typer.Option(
                         "--check-speed", help="Push the same packing again at half the speed "
                         "(quasi-static check).")] = False,
                     resume: ResumeOption = False,
                     keep_checkpoint: KeepCheckpointOption = False,
                     ranks: RanksOption = None, reduce: ReduceOption = False,
                     seeds: SeedsOption = None, dry_run_: DryRunOption = False) -> None:
    """Push the case's column (loading.direction: up, Fig 4.14, or down); F_mob where the
    force has stopped rising, the wall's radial stress before the push and at sliding."""
    from granucol import dem
    from granucol.dem.outputs import write_series
    from granucol.io import write_json

    v = quantity_option(speed, "speed", "--speed")  # mm/s ("4 mm/s", "0.4 cm/s", "4")
    if speed is not None and not (v is not None and v > 0):
        raise InputError(f"must be > 0, got {speed!r}", field="--speed")
    if inertial is not None and not 0 < inertial <= 0.1:
        raise InputError(f"must lie in (0, 0.1], got {inertial:g}", field="--inertial-number")
    c, outputs = _prepare(case, set_, out, threads, resume)
    inertial = c.dem.inertial_number if inertial is None else inertial
    n_seeds = _seeds(c, seeds)
    runner = _engine(c, ranks)
    run, reduction = dem.reduced_case(c, reduce=reduce)
    if dry_run_:
        return dry_run(run, "mobilize", c.dem.ranks if ranks is None else ranks, as_json)
    _checked(run, "mobilize", "dem mobilize")
    store = _stages(outputs, "mobilize", {"case": run.model_dump(), "speed": v,
                                          "inertial_number": inertial})
    with _holding(outputs):
        store.open(resume)
        if reduction is not None and not as_json:
            typer.echo(f"dem mobilize: the column is reduced to R = {run.column.radius:g} mm, "
                       f"L = {run.column.length:g} mm ({reduction['reason']})", err=True)
        with progress(disable=as_json) as bar:
            progress_bar = Bar(bar, "DEM mobilize", _grains(run))
            result, slow = _push(runner, store, run, dict(threads=threads, speed=v,
                                                           inertial=inertial),
                                 check_speed, resume, progress_bar)
            result.reduction = reduction
            payload = result.to_dict()
            if n_seeds > 1:
                payload["seed_scatter"] = _mobilize_scatter(runner, run, n_seeds, payload,
                                                            reduction, threads, v, inertial,
                                                            progress_bar, store)
        payload["resumed"] = list(store.resumed)
        if slow is not None:
            payload.update(dem.speed_check(result, slow))
        if outputs.enabled:
            _write_packing(outputs, result.packing)
            ds = mobilize_dataset(result, c.name)
            outputs.write("dem-mobilize.nc", lambda path: write_series(path, ds))
            outputs.write("dem-mobilize.json", lambda path: write_json(path, payload))
        store.finish(keep_checkpoint)

    emit(payload, as_json, lambda: render_mobilize(payload, run, c.name, reduction, outputs))


def _push(runner, store, run, options: dict, check_speed: bool, resume: bool, on_block):
    """The push (read from the stored stages on --resume, else run and stored) and the
    half-speed push of --check-speed (or None)."""
    from granucol import dem

    packing = store.packing() if resume else None
    result = (store.push(dem.parameters(run, "mobilize"), packing)
              if packing is not None else None)
    if result is None:
        result = runner.mobilize_case(run, on_block=on_block, packing=packing,
                                      on_packing=store.save_packing, **options)
        store.save_push(result)
    slow = None
    if check_speed:
        slow = runner.mobilize_case(run, threads=options["threads"], speed=result.speed / 2,
                                    on_block=on_block, packing=result.packing)
    return result, slow


def _mobilize_scatter(runner, run, n: int, payload: dict, reduction, threads, speed,
                      inertial, on_block, store) -> dict:
    from granucol.dem.seeds import MOBILIZE_KEYS, mobilize_summary

    def one(other) -> dict:
        result = runner.mobilize_case(other, threads=threads, speed=speed, inertial=inertial,
                                      on_block=on_block)
        result.reduction = reduction
        return result.to_dict()

    return _scatter(run, n, payload, one, mobilize_summary, MOBILIZE_KEYS, store)


register_triaxial(dem_app)
register_coarse(dem_app)
