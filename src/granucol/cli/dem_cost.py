"""``--dry-run`` of the dem commands: the grains, steps and core-hours of a case, run nothing."""

from __future__ import annotations

from typing import Annotated

import typer

from granucol.cli.common import console, emit

DryRunOption = Annotated[
    bool,
    typer.Option(
        "--dry-run",
        help="Print the grain count, the steps and the estimated core-hours of the case (and "
        "of its column with the real grains, dem.real_diameter) from the measured "
        "throughput; run nothing.",
    ),
]


def dry_run(case, mode: str, ranks: int, as_json: bool, stages: int = 8) -> None:
    """Print :func:`granucol.dem.limits.cost` of ``case`` and of its real grains."""
    from granucol.dem.limits import (
        FILL_RATE,
        PUSH_RATE,
        check_width,
        cost,
        estimate,
    )

    check_width(case)
    ours = cost(case, mode, stages)
    ours["memory_bytes"] = estimate(case, mode)["memory_bytes"]
    real_case = case.with_overrides({"dem.diameter": f"{case.dem.real_diameter} mm"})
    real = cost(real_case, mode, stages)
    real["memory_bytes"] = estimate(real_case, mode)["memory_bytes"]
    payload = {
        "dry_run": True,
        "mode": mode,
        "ranks": ranks,
        **ours,
        "wall_hours": ours["core_hours"] / ranks,
        "real_grains": real,
        "rates": {"fill": FILL_RATE, "test": PUSH_RATE},
        "units": {
            "diameter": "mm",
            "fill_timestep": "s",
            "push_timestep": "s",
            "push_speed": "mm/s",
            "core_hours": "h of one core at the rates (particle-steps per second)",
            "wall_hours": "h on the ranks, at perfect scaling",
            "memory_bytes": "B",
        },
    }

    def render() -> None:
        con = console()
        test = "push" if mode == "mobilize" else "Janssen test"
        for label, c in (
            (f"'{case.name}', d = {ours['diameter']:g} mm", ours),
            (f"the real grains, d = {real['diameter']:g} mm", real),
        ):
            hours = {ranks: c["core_hours"] / ranks, 64: c["core_hours"] / 64}
            on = ", ".join(f"{h:.3g} h on {n} rank{'s' if n > 1 else ''}" for n, h in hours.items())
            con.print(
                f"{label}: {c['grains']:,} grains ({c['particles']:,} particles), fill "
                f"{c['fill_steps']:,} steps, {test} {c['push_steps']:,} steps; "
                f"{c['core_hours']:.3g} core-hours ({on}), memory "
                f"{c['memory_bytes'] / 2**30:.3g} GiB"
            )
        bound = "; the push at most (its stages at their longest, its full travel)"
        con.print(
            f"  at {FILL_RATE:.2g} (fill) and {PUSH_RATE:.2g} ({test}) particle-steps per "
            f"second per core, measured{bound if mode == 'mobilize' else ''}"
        )

    emit(payload, as_json, render)
