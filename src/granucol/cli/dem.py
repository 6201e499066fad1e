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

    from granucol.io import hold_folder

    stack = contextlib.ExitStack()
    stack.enter_context(option_names({"resume": "--resume", "ranks": "--ranks"}))
    if outputs.folder is not None:
        stack.enter_context(hold_folder(outputs.folder))
    return stack


def _stages(outputs: Outputs, command: str, inputs: dict):
    from granucol.dem.checkpoint import Stages

    return Stages(outputs.folder, command, inputs)


class _Bar:
    def __init__(self, bar, label: str):
        self.bar, self.label = bar, label
        self.task = bar.add_task(label, total=None)

    def __call__(self, sample) -> None:
        self.bar.update(self.task, advance=1, description=(
            f"{self.label}: t = {sample.time:.3f} s, bottom {sample.bottom:.4g} N"))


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
                                              on_block=_Bar(bar, "DEM fill"))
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
                  f"{payload['seconds']:.1f} s" + _resumed_note(payload))
        print_written(outputs)

    emit(payload, as_json, render)


def _resumed_note(payload: dict) -> str:
    done = payload.get("resumed") or []
    return f" (resumed: {', '.join(done)} read from --out)" if done else ""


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
                    ranks: RanksOption = None) -> None:
    """The Janssen test: apparent mass against fill height, fitted Janssen length and mu K."""
    import numpy as np

    from granucol.dem.outputs import samples_dataset, write_series, write_snapshot
    from granucol.io import write_json

    if not 3 <= stages <= 100:
        raise InputError(f"must lie in [3, 100], got {stages}", field="--stages")
    c, outputs = _prepare(case, set_, out, threads, resume)
    runner = _engine(c, ranks)
    _checked(c, "janssen", "dem janssen")
    store = _stages(outputs, "janssen", {"case": c.model_dump(), "stages": stages})
    snapshots: list = []
    with _holding(outputs):
        store.open(resume)
        packing = store.packing() if resume else None
        with progress(disable=as_json) as bar:
            result = runner.janssen_case(c, stages=stages, threads=threads,
                                         on_block=_Bar(bar, "DEM Janssen"),
                                         snapshot=lambda i, x, d: snapshots.append((i, x, d)),
                                         packing=packing, on_packing=store.save_packing)
        payload = result.to_dict()
        payload["resumed"] = list(store.resumed)
        if outputs.enabled:
            _write_packing(outputs, result.packing)
            for i, x, d in snapshots:
                outputs.write(f"janssen-stage-{i:02d}.vtu",
                              lambda path, x=x, d=d: write_snapshot(path, x, d))
            samples = result.samples
            ds = samples_dataset(samples, np.arange(len(samples)), "output",
                                 {"test": "dem janssen", "case": c.name})
            outputs.write("dem-janssen.nc", lambda path: write_series(path, ds))
            outputs.write("dem-janssen.json", lambda path: write_json(path, payload))
        store.finish(keep_checkpoint)

    def render() -> None:
        con = console()
        lo, hi = payload["mu_K_ci"]
        cf = payload["closed_form"]
        con.print(f"DEM Janssen test of '{c.name}': {payload['particles']} grains, "
                  f"R = {c.column.radius:g} mm, d = {c.dem.diameter:g} mm")
        con.print(f"  Janssen length {payload['janssen_length']:.4g} mm, mu K = "
                  f"{payload['mu_K']:.4f} [{lo:.4f}, {hi:.4f}] (95 %); closed form with "
                  f"K = {cf['K']:.4f}, mu = {cf['mu']:g}: mu K = {cf['mu_K_assumed']:.4f}")
        con.print(f"{'height [mm]':>12} {'mass [g]':>10} {'apparent [g]':>13}")
        curve = payload["curve"]
        for h, m, a in zip(curve["height"], curve["mass"], curve["apparent_mass"], strict=True):
            con.print(f"{h:12.2f} {m:10.3f} {a:13.3f}")
        con.print(f"  force balance {payload['force_balance_error']:.1e} (engine), "
                  f"{payload['static_balance_error']:.1e} (static); max overlap "
                  f"{100 * payload['max_overlap']:.2f} % of d; unit weight "
                  f"{payload['unit_weight_source']}" + _resumed_note(payload))
        print_written(outputs)

    emit(payload, as_json, render)


@dem_app.command("mobilize")
def mobilize_command(case: CaseOption = DEFAULT_CASE, set_: SetOption = None,
                     as_json: JsonOption = False, out: OutOption = None,
                     threads: ThreadsOption = 1,
                     speed: Annotated[str | None, typer.Option(
                         "--speed", help="Push speed, e.g. '4 mm/s' (a plain number: mm/s; "
                         "default: from --inertial-number)")] = None,
                     inertial: Annotated[float, typer.Option(
                         "--inertial-number", help="Target inertial number of the push.")] = 1e-3,
                     check_speed: Annotated[bool, typer.Option(
                         "--check-speed", help="Push the same packing again at half the speed "
                         "(quasi-static check).")] = False,
                     resume: ResumeOption = False,
                     keep_checkpoint: KeepCheckpointOption = False,
                     ranks: RanksOption = None) -> None:
    """Push the column (loading.direction: up, Fig 4.14, or down); force at the onset of sliding."""
    from granucol import dem
    from granucol.dem.outputs import samples_dataset, write_series
    from granucol.io import write_json

    v = quantity_option(speed, "speed", "--speed")  # mm/s ("4 mm/s", "0.4 cm/s", "4")
    if speed is not None and not (v is not None and v > 0):
        raise InputError(f"must be > 0, got {speed!r}", field="--speed")
    if not 0 < inertial <= 0.1:
        raise InputError(f"must lie in (0, 0.1], got {inertial:g}", field="--inertial-number")
    c, outputs = _prepare(case, set_, out, threads, resume)
    runner = _engine(c, ranks)
    run, reduction = dem.reduced_case(c)
    _checked(run, "mobilize", "dem mobilize")
    store = _stages(outputs, "mobilize", {"case": run.model_dump(), "speed": v,
                                          "inertial_number": inertial})
    with _holding(outputs):
        store.open(resume)
        if reduction is not None and not as_json:
            typer.echo(f"dem mobilize: the column is shortened to L = {run.column.length:g} mm "
                       f"({reduction['reason']})", err=True)
        packing = store.packing() if resume else None
        result = (store.push(dem.parameters(run, "mobilize"), packing)
                  if packing is not None else None)
        with progress(disable=as_json) as bar:
            if result is None:
                result = runner.mobilize_case(run, threads=threads, speed=v,
                                              inertial=inertial,
                                              on_block=_Bar(bar, "DEM mobilize"),
                                              packing=packing, on_packing=store.save_packing)
                store.save_push(result)
            slow = None
            if check_speed:
                slow = runner.mobilize_case(run, threads=threads, speed=result.speed / 2,
                                            on_block=_Bar(bar, "DEM mobilize (half speed)"),
                                            packing=result.packing)
        result.reduction = reduction
        payload = result.to_dict()
        payload["resumed"] = list(store.resumed)
        if slow is not None:
            payload.update(dem.speed_check(result, slow))
        if outputs.enabled:
            _write_packing(outputs, result.packing)
            ds = samples_dataset(result.samples, result.displacement, "displacement",
                                 {"test": "dem mobilize", "case": c.name,
                                  "push_speed_mm_s": result.speed})
            outputs.write("dem-mobilize.nc", lambda path: write_series(path, ds))
            outputs.write("dem-mobilize.json", lambda path: write_json(path, payload))
        store.finish(keep_checkpoint)

    emit(payload, as_json, lambda: _render_mobilize(payload, run, c.name, reduction, outputs))


def _render_mobilize(payload: dict, run, case_name: str, reduction, outputs: Outputs) -> None:
    con = console()
    lo, hi = payload["stick_slip_band"]
    far = (f"pushed up, top weight {payload['top_force']:.4g} N"
           if payload["direction"] == "up" else
           f"pushed down, bottom support {payload['support_force']:.4g} N"
           if run.history.bottom == "support" else "pushed down, free bottom")
    con.print(f"DEM mobilization of '{case_name}' ({far}): {payload['particles']} grains, "
              f"L = {payload['height']:.1f} mm, weight {payload['weight']:.4g} N")
    if reduction is not None:
        con.print(f"  reduced: column.length {reduction['column.length'][0]:g} -> "
                  f"{reduction['column.length'][1]:g} mm ({reduction['reason']})")
    if not payload["held"]:
        con.print("  the column is not held: it slid out when its bottom was taken "
                  "away (F_mob = 0)")
    state = "onset of continuous sliding" if payload["sliding"] else "NO continuous sliding"
    con.print(f"  F_mob = {payload['force']:.4g} N ({state}), sigma_load = "
              f"{payload['sigma_load']:.4g} MPa, stick-slip band [{lo:.4g}, {hi:.4g}] N, "
              f"max {payload['force_max']:.4g} N")
    con.print(f"  push {payload['speed']:.3g} mm/s, inertial number "
              f"{payload['inertial_number']:.2e}, max overlap "
              f"{100 * payload['max_overlap']:.2f} % of d, static balance "
              f"{payload['static_balance_error']:.1e}" + _resumed_note(payload))
    if "force_half_speed" in payload:
        con.print(f"  half speed: F_mob = {payload['force_half_speed']:.4g} N "
                  f"({100 * payload['speed_effect']:+.1f} %), inertial number "
                  f"{payload['inertial_number_half_speed']:.2e}")
    print_written(outputs)
