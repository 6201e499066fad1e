"""``dem collect``: the outputs of an exported job read back into a :class:`MobilizeTest`.

The job (:mod:`granucol.dem.cluster`) leaves ``packing.data`` and ``packing.vars`` (the
packing), ``stages.txt`` (one line per stage of the history with its averaged forces, the
state at the start of the push, the last step), ``push-forces.txt`` (the forces on the
grains averaged over each output interval, ``fix ave/time``) and ``push-state.txt`` (the
state at every output). The samples are rebuilt as the live session takes them
(:class:`granucol.dem.column.Sample`), the push's displacement, slip and forces as
:mod:`granucol.dem.mobilize_test` forms them, and the onset of sliding and F_mob by the
same rules, so that ``to_dict()`` is the JSON of ``dem mobilize``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from granucol.dem.column import Packing, Sample
from granucol.dem.engine import MM
from granucol.dem.params import DemParameters
from granucol.errors import InputError

FORMAT = "granucol dem export 1"


def read_vars(path: Path) -> dict[str, float]:
    """The ``variable NAME equal VALUE`` lines of a LAMMPS include file."""
    out = {}
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[0] == "variable":
            out[parts[1]] = float(parts[3])
    return out


def read_data(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Types, diameters (mm) and positions (mm) of an ``atom_style sphere`` data file (from
    granucol or ``write_data``), in atom-id order."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("Atoms"))
    rows = []
    for line in lines[start + 1 :]:
        text = line.split("#")[0].strip()
        if not text:
            if rows:
                break
            continue
        rows.append([float(v) for v in text.split()[:7]])
    table = np.array(sorted(rows))
    return table[:, 1].astype(int), table[:, 2] / MM, table[:, 4:7] / MM


def _table(path: Path) -> np.ndarray:
    rows = [
        [float(v) for v in line.split()]
        for line in path.read_text().splitlines()
        if line.strip() and not line.startswith("#")
    ]
    return np.array(rows).reshape(len(rows), -1)


def read_stages(path: Path) -> dict:
    """stages.txt: the stages (name, top force, the five averaged forces, the bottom
    grains' height, the time), the push's start, the last step and whether it held."""
    out: dict = {"stages": [], "push": None, "done": None, "held": True, "contacts": 0.0}
    for line in path.read_text().splitlines():
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            continue
        if parts[0] == "stage":
            out["stages"].append((parts[1].replace("_", " "), [float(v) for v in parts[2:]]))
        elif parts[0] == "push":
            out["push"] = [float(v) for v in parts[1:]]
        elif parts[0] == "done":
            out["done"] = int(parts[1])
        elif parts[0] == "held":
            out["held"] = False
        elif parts[0] == "contacts":
            out["contacts"] = float(parts[1])
    return out


def _missing(folder: Path, names) -> None:
    lost = [n for n in names if not (folder / n).exists()]
    if lost:
        raise InputError(
            f"{folder} has no {', '.join(lost)}: has the job run to its end?", field="folder"
        )


def packing_of(folder: Path, p: DemParameters) -> Packing:
    values = read_vars(folder / "packing.vars")
    types, diameters, positions = read_data(folder / "packing.data")
    grains = types == 1
    return Packing(
        positions[grains],
        diameters[grains],
        values["density"],
        values["height"],
        values["phi"],
        p.seed,
        {"steps": int(values.get("fill_steps", 0)), "grains_poured": int(values.get("poured", 0))},
    )


def _samples(
    folder: Path, p: DemParameters, plate: bool, momentum0: float, dt: float, every: int
) -> list[Sample]:
    forces = _table(folder / "push-forces.txt")
    state = {int(row[0]): row[1:] for row in _table(folder / "push-state.txt")}
    samples, last = [], momentum0
    for step, tube, bottom, plate_f, disc_f, total in forces:
        now, momentum, ke, zplate, ztop, zbottom, overlap, weight = state[int(step)]
        piston_z = zplate / MM if plate else 0.0
        samples.append(
            Sample(
                time=now,
                tube=tube,
                bottom=bottom,
                plate=-plate_f,
                top=0.0,
                total=total,
                weight=weight,
                momentum_rate=(momentum - last) / (every * dt),
                kinetic_energy=ke,
                max_overlap=overlap / (p.diameter * MM),
                top_z=piston_z if plate else ztop / MM,
                disc=-disc_f,
                bottom_z=zbottom / MM,
                piston_z=piston_z,
            )
        )
        last = momentum
    return samples


def _history(manifest: dict, p: DemParameters, stages: list, held: bool) -> list[dict]:
    area = p.area
    out = []
    for name, (top_force, tube, bottom, _plate, disc, _total, _zb, _t) in stages:
        entry = {
            "stage": name,
            "top_force": top_force,
            "bottom_reaction": bottom - disc,
            "wall_friction_force": tube,
            "top_stress": top_force / area,
        }
        if name == "support":
            entry["support_force"] = manifest["push"]["support"] * area
        if name == "bottom removed":
            before = [s for s in stages if s[0] != "bottom removed"][-1][1][6]
            entry.update(bottom_drop=before - stages[-1][1][6], held=held)
        out.append(entry)
    return out


def result(folder: Path):
    """The :class:`~granucol.dem.mobilize_test.MobilizeTest` of the finished job in
    ``folder`` (exit 2 naming what is missing)."""
    from granucol.dem.mobilize_test import MobilizeTest, sliding_onset

    _missing(folder, ["manifest.json", "packing.vars", "packing.data", "stages.txt"])
    manifest = json.loads((folder / "manifest.json").read_text())
    if manifest.get("format") != FORMAT:
        raise InputError(f"{folder}/manifest.json is not one of dem export", field="folder")
    p = DemParameters(**manifest["params"])
    push = manifest["push"]
    packing = packing_of(folder, p)
    record = read_stages(folder / "stages.txt")
    history = _history(manifest, p, record["stages"], record["held"])
    down = push["direction"] == "down"
    top_force = (push["support"] or 0.0) * p.area if down else push["top_stress"] * p.area
    common = {
        "params": p,
        "packing": packing,
        "top_force": top_force,
        "history": history,
        "direction": push["direction"],
    }
    if not record["held"]:
        return MobilizeTest(
            **common,
            speed=push["speed"] or 0.0,
            displacement=np.zeros(1),
            piston=np.zeros(1),
            wall=np.zeros(1),
            top=np.zeros(1),
            slip=np.zeros(1),
            samples=[],
            onset=None,
            steps=0,
            timestep=0.0,
            held=False,
        )
    _missing(folder, ["push-forces.txt", "push-state.txt"])
    if record["push"] is None or record["done"] is None:
        raise InputError(f"{folder}/stages.txt: the push did not finish", field="folder")
    t0, ztop0, zbottom0, zplate0, momentum0, speed_si, dt = record["push"]
    samples = _samples(folder, p, push["plate"], momentum0, dt, manifest["output_every"])
    last = samples[-1]  # the contacts' overlap, read once at the end (export.contact_overlap)
    last.max_overlap = max(last.max_overlap, record["contacts"] / (p.diameter * MM))
    speed = speed_si / MM
    u = np.array([speed * (s.time - t0) for s in samples])
    if down:
        slip = zbottom0 / MM - np.array([s.bottom_z for s in samples])
        piston = np.array([-s.plate for s in samples])
        wall = np.array([s.tube for s in samples])
        top = np.array([s.disc + s.bottom for s in samples])
    else:
        z0 = (zplate0 if push["plate"] else ztop0) / MM
        slip = np.array([s.top_z for s in samples]) - z0 + u
        piston = np.array([s.bottom for s in samples])
        wall = np.array([-s.tube for s in samples])
        top = np.array([-s.plate for s in samples])
    onset = sliding_onset(
        u, slip, 0.005 * p.diameter, min_run=min(0.1 * p.diameter, u[-1] / 4), force=piston
    )
    return MobilizeTest(
        **common,
        speed=speed,
        displacement=u,
        piston=piston,
        wall=wall,
        top=top,
        slip=slip,
        samples=samples,
        onset=onset,
        steps=record["done"],
        timestep=dt,
    )
