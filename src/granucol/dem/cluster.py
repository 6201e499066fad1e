"""A cluster job of ``dem mobilize``: the folder ``dem export`` writes, and ``dem collect``.

:func:`export_case` writes the LAMMPS decks (:mod:`granucol.dem.export`), the data files,
a Slurm batch script and ``manifest.json``; the job runs ``lmp`` alone. :func:`collect`
reads the job's outputs (``packing.data``, ``packing.vars``, ``stages.txt``,
``push-forces.txt``, ``push-state.txt``) back into the :class:`MobilizeTest` that ``dem
mobilize`` returns, whose ``to_dict()`` is the same JSON (:mod:`granucol.dem.collect`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from granucol.dem import export
from granucol.dem.params import parameters, test_top_stress

#: the push's default travel: 0.03 L + 1.5 d (granucol.dem.mobilize_test.mobilize_test)
TRAVEL_PER_LENGTH, TRAVEL_GRAINS = 0.03, 1.5
SLIDE = 0.1  # least push after the onset of sliding, in grain diameters (mobilize_test)


def push_settings(case, speed: float | None, inertial: float) -> dict:
    """What the push of ``case`` does, as mobilize_case runs it (mm, MPa, mm/s)."""
    p = parameters(case, "mobilize")
    h = case.history
    direction = case.loading.direction
    support = case.loading.support if h.bottom == "support" else None
    top = test_top_stress(case)
    stages = ([("preload", h.preload)] if h.preload > 0 else []) + [("top weight", top)]
    return {
        "direction": direction,
        "plate": direction == "down" or top > 0 or h.preload > 0,
        "disc": direction == "down" and support is not None,
        "stages": stages,
        "top_stress": top,
        "support": support,
        "preload": h.preload,
        "release": h.release,
        "speed": speed,
        "inertial_number": inertial,
        "pressure": max(p.expected_stress / 8, 1e-9) * 1e6,
        "max_displacement": f"{TRAVEL_PER_LENGTH}*v_height+{TRAVEL_GRAINS * p.diameter:g}",
    }


def slurm_script(name: str, ranks: int, nodes: int, hours: float, fill: bool) -> str:
    """``job.slurm``: the fill (unless the packing is given) and the push, ``srun lmp``."""
    minutes = max(10, math.ceil(hours * 60))
    steps = (['srun "$LMP" -in in.fill -log log.fill'] if fill else []) + [
        'srun "$LMP" -in in.push -log log.push'
    ]
    return "\n".join(
        [
            "#!/bin/bash",
            f"#SBATCH --job-name=granucol-{name}",
            f"#SBATCH --nodes={nodes}",
            f"#SBATCH --ntasks={ranks}",
            f"#SBATCH --time={minutes // 60:02d}:{minutes % 60:02d}:00",
            "#SBATCH --output=slurm-%j.out",
            "set -euo pipefail",
            'cd "${SLURM_SUBMIT_DIR:-.}"',
            "LMP=${LMP:-lmp}  # a LAMMPS with the GRANULAR package",
            *steps,
            "# then, where granucol is installed: granucol dem collect THIS_FOLDER",
            "",
        ]
    )


def local_script(ranks: int, fill: bool) -> str:
    steps = (['mpiexec -n "$N" "$LMP" -in in.fill -log log.fill'] if fill else []) + [
        'mpiexec -n "$N" "$LMP" -in in.push -log log.push'
    ]
    return "\n".join(
        [
            "#!/bin/sh",
            "set -e",
            'cd "$(dirname "$0")"',
            f"N=${{N:-{ranks}}}",
            "LMP=${LMP:-lmp}",
            *steps,
            "",
        ]
    )


def export_case(
    case,
    folder: Path,
    *,
    ranks: int = 1,
    nodes: int = 1,
    packing=None,
    speed: float | None = None,
    inertial: float | None = None,
    hours: float | None = None,
) -> dict:
    """Write the job of ``case``'s ``dem mobilize`` into ``folder``; the manifest."""
    from granucol.dem.limits import cost

    folder.mkdir(parents=True, exist_ok=True)
    p = fill_p = parameters(case, "mobilize")  # mobilize_case fills with these too
    files = ["in.push", "job.slurm", "run-local.sh", "manifest.json"]
    if packing is None:  # the job fills: in.fill writes packing.data and packing.vars
        start = export.pour(fill_p, folder)
        (folder / "in.fill").write_text(export.fill_script(fill_p, start))
        files += ["pour.data", "in.fill"]
    else:
        export.packing_files(packing, p, folder)
        files += ["packing.vars", "packing.data"]
    push = push_settings(case, speed, case.dem.inertial_number if inertial is None else inertial)
    scripts, n_plate, n_disc = export.push_script(p, push)
    for name, text in scripts.items():
        (folder / name).write_text(text)
    files += [name for name in scripts if name != "in.push"]
    estimate = cost(case, "mobilize")
    hours = hours if hours is not None else 2 * estimate["core_hours"] / max(ranks, 1) + 0.25
    (folder / "job.slurm").write_text(slurm_script(case.name, ranks, nodes, hours, packing is None))
    (folder / "run-local.sh").write_text(local_script(ranks, packing is None))
    (folder / "run-local.sh").chmod(0o755)
    manifest = {
        "format": "granucol dem export 1",
        "case": case.model_dump(),
        "params": dataclasses.asdict(p),
        "push": push,
        "output_every": export.EVERY,
        "plate_spheres": n_plate,
        "disc_spheres": n_disc,
        "ranks": ranks,
        "nodes": nodes,
        "fill": packing is None,
        "estimate": estimate,
        "files": sorted(files),
    }
    export.write_manifest(folder, manifest)
    return manifest
