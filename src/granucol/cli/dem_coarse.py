"""``granucol dem coarse-grain``: the case's column at several grain diameters and seeds, and
the extrapolation of mu K, F_mob and the wall stress rise to the real grains."""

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
    console,
    emit,
    option_names,
    print_written,
    progress,
    quantity_option,
    resolve_case,
    study_progress,
)
from granucol.cli.study import WorkersOption
from granucol.errors import InputError

#: the store of finished samples inside --out (a rerun computes only what is missing)
STORE = "coarse-graining-samples"


def _diameters(text: str) -> list[float]:
    values = []
    for item in text.split(","):
        value = quantity_option(item.strip(), "length", "--diameters")
        if value is None or not value > 0:
            raise InputError(f"must be grain diameters > 0, e.g. '6,4.5,3' (mm), got {text!r}",
                             field="--diameters")
        values.append(value)
    return values


def coarse_grain_command(
    case: CaseOption = DEFAULT_CASE,
    set_: SetOption = None,
    as_json: JsonOption = False,
    out: OutOption = None,
    diameters: Annotated[
        str, typer.Option("--diameters", help="Grain diameters, comma-separated (mm, units "
                          "allowed: '6,4.5,3' or '6 mm,0.45 cm').")
    ] = "6,4.5,3",
    seeds: Annotated[
        int, typer.Option("--seeds", help="Packings per diameter (seeds dem.seed, +1, ...).")
    ] = 2,
    executor: Annotated[
        str, typer.Option("--executor", help="auto | inline | processes | dask (the "
                          "studies' executors: samples side by side on the cores).")
    ] = "auto",
    workers: WorkersOption = None,
    fresh: Annotated[
        bool, typer.Option("--fresh", help="Recompute the samples stored in OUT.")
    ] = False,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Print the grains and core-hours of each "
                           "diameter and of the study (an upper bound); run nothing.")
    ] = False,
) -> None:
    """Coarse-graining study: the case's R and L pushed at each grain diameter on several
    packings; per diameter the seed scatter, per quantity the line in d and its value at
    dem.real_diameter with a 95 % interval, and the real grains' cost."""
    from granucol.dem.engine import load_lammps
    from granucol.io import write_json
    from granucol.studies.coarse_graining import coarse_graining, study_samples

    c = resolve_case(case, set_)
    values = _diameters(diameters)
    if workers is not None and not 1 <= workers <= 1024:
        raise InputError(f"must lie in [1, 1024], got {workers}", field="--workers")
    from granucol.studies.running import EXECUTORS

    if executor not in EXECUTORS:
        raise InputError(f"must be one of {', '.join(EXECUTORS)}, got {executor!r}",
                         field="--executor")
    names = {"diameters": "--diameters", "seeds": "--seeds"}
    if dry_run:  # prices what dem.grain_limit would refuse, as the other --dry-run do
        from granucol.studies.coarse_graining import study_cost

        with option_names(names):
            cost = study_cost(c, values, seeds, workers)
        return emit(cost, as_json, lambda: _render_cost(cost))
    with option_names(names):
        study_samples(c, values, seeds)  # every diameter checked (fits, grain limit) first
    load_lammps()  # exit 2 with the install line before --out is touched
    outputs = Outputs(out)
    store = None
    if outputs.enabled:
        store = outputs.path(STORE)
        if fresh and store.exists():
            import shutil

            shutil.rmtree(store)
    from granucol.io import save_figure, write_csv

    with outputs.held():  # a second run into OUT exits 2 naming this one
        with progress(disable=as_json, forks=True) as bar:
            task = bar.add_task("DEM coarse graining", total=len(values) * seeds)
            payload = coarse_graining(c, values, seeds, store=store, executor=executor,
                                      workers=workers, on_progress=study_progress(bar, task))
        if outputs.enabled:
            from granucol.plots.dem import coarse_graining as figure

            rows = payload["samples"]
            columns = {name: [float(r[name]) for r in rows] for name in (rows[0] if rows else {})}
            outputs.write("coarse-graining.json", lambda path: write_json(path, payload))
            if rows:
                outputs.write("coarse-graining.csv", lambda path: write_csv(path, columns))
                outputs.write("coarse-graining.png",
                              lambda path: save_figure(path, figure(payload)))
    emit(payload, as_json, lambda: _render(payload, outputs))


def _f(value, spec: str) -> str:
    """A number for the table (NaN, or None from a stored JSON: "-", right-aligned)."""
    width = "".join(ch for ch in spec.split(".")[0] if ch.isdigit())
    if value is None or value != value:
        return "-".rjust(int(width or 0))
    return format(value, spec)


def _render(d: dict, outputs: Outputs) -> None:
    con = console()
    mu_r = d.get("rolling_friction") or 0.0
    grains = f", rolling resistance {mu_r:g}" if mu_r else ""
    con.print(f"DEM coarse graining of '{d['case']}': R = {d['radius']:g} mm, L = "
              f"{d['length']:g} mm, pushed {d['direction']}, {d['seeds']} packing(s) per "
              f"diameter, inertial number {d['inertial_number']:g}{grains}")
    con.print(f"{'d [mm]':>7} {'grains':>7} {'mu K eff':>9} {'F_mob [N]':>10} "
              f"{'rise':>6} {'K':>6} {'s':>7}")
    for row in d["per_diameter"]:
        con.print(f"{row['diameter']:7.3g} {_f(row['particles'], '7.0f')} "
                  f"{_f(row['mu_K_effective']['mean'], '9.4f')} "
                  f"{_f(row['force']['mean'], '10.4g')} "
                  f"{_f(row['wall_radial_stress_rise']['mean'], '6.3f')} "
                  f"{_f(row['K_before']['mean'], '6.3f')} {_f(row['seconds'], '7.0f')}")
    con.print(f"at d = {d['real_diameter']:g} mm (line in d, 95 % interval):")
    for key, line in d["extrapolation"].items():
        lo, hi = line["ci95"]
        s_lo, s_hi = line["slope_ci95"]
        con.print(f"  {key}: {_f(line['value'], '.4g')} [{_f(lo, '.4g')}, {_f(hi, '.4g')}], "
                  f"slope {_f(line['slope'], '.3g')} per mm [{_f(s_lo, '.3g')}, "
                  f"{_f(s_hi, '.3g')}]")
    real = d["real_grains"]
    con.print(f"the real grains: {real['grains']:,} grains, {real['core_hours']:.3g} "
              f"core-hours ({real['core_hours'] / 64:.3g} h on 64 ranks at perfect scaling)")
    for f in d["failed"]:
        con.print(f"  failed: d = {f['diameter']:g} mm, seed {f['seed']}: {f['error']}")
    print_written(outputs)


def _render_cost(d: dict) -> None:
    con = console()
    for row in d["per_diameter"]:
        con.print(f"d = {row['diameter']:g} mm: {row['grains']:,} grains, "
                  f"{row['core_hours_per_sample']:.3g} core-hours a packing, "
                  f"{row['core_hours']:.3g} for {d['seeds']}")
    con.print(f"the study: {d['samples']} samples, {d['core_hours']:.3g} core-hours, "
              f"{d['wall_hours']:.3g} h on {d['workers']} processes (at most: the push "
              "at its full travel)")


def register(app: typer.Typer) -> None:
    app.command("coarse-grain")(coarse_grain_command)
