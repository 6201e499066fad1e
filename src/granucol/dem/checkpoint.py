"""Stage results of a DEM command kept in ``--out``, so that a killed run continues.

A ``dem`` command with ``--out OUT`` keeps what each finished stage produced in
``OUT/checkpoint-dem-<command>/``, every file written atomically (a kill leaves the last
finished stage or nothing, never half a file):

- ``checkpoint.json``: the inputs that decide the stored results (the case as run and the
  command's options), written when the run starts;
- ``packing.npz``: the packing after the fill (positions, diameters, solid density, height,
  packing fraction, seed and the fill's information);
- ``push.json`` (``dem mobilize``): the push at the command's speed, every output of it
  and the wall's profiles before the push, at the onset and at F_mob, so that
  ``--check-speed`` continues with the half-speed push;
- ``seed-<n>.json`` (``--seeds``): the numbers of each further seed's finished run.

``--resume`` continues from them: a stage that is stored is read instead of run. The test
after a stored fill starts from the stored packing exactly as an uninterrupted run starts
from the packing it holds in memory (the positions are stored as float64), so a resumed run
gives the same result as an uninterrupted one. A stage that was running when the run was
killed is run again from its start (a Janssen test's stages and the blocks of a push share
one LAMMPS state with its contact history, which no file here keeps). A stored
``checkpoint.json`` whose inputs differ refuses the resume (exit 2 naming the keys that
changed); without ``--resume`` a run clears the folder first. A finished run removes it,
unless ``--keep-checkpoint``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from granucol.errors import InputError


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot store {type(value).__name__}")


def _normalised(inputs: Mapping[str, Any]) -> dict[str, Any]:
    return json.loads(json.dumps(inputs, default=_plain, sort_keys=True))


def _flat(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for key, value in data.items():
            out.update(_flat(value, f"{prefix}{key}."))
        return out
    return {prefix.rstrip("."): data}


def changed_keys(stored: Mapping[str, Any], now: Mapping[str, Any]) -> list[str]:
    """Dotted keys whose values differ between two input records."""
    a, b = _flat(dict(stored)), _flat(dict(now))
    return sorted(k for k in set(a) | set(b) if a.get(k, math.nan) != b.get(k, math.nan))


class Stages:
    """The stored stages of one ``dem`` command in ``OUT/checkpoint-dem-<command>``."""

    def __init__(self, out: Path | None, command: str, inputs: Mapping[str, Any]):
        self.folder = None if out is None else Path(out) / f"checkpoint-dem-{command}"
        self.inputs = _normalised({"command": f"dem {command}", **inputs})
        self.resumed: list[str] = []  # the stages read instead of run

    # ------------------------------------------------------------ the folder
    def open(self, resume: bool) -> None:
        """Check a resume against the stored inputs, or clear the folder for a fresh run."""
        from granucol.io import write_json

        if resume:
            if self.folder is None:
                raise InputError("needs --out (the stored stages live in OUT)", field="resume")
            info = self.folder / "checkpoint.json"
            if not info.exists():
                raise InputError(f"no stored DEM stages in {self.folder}", field="resume")
            try:
                stored = json.loads(info.read_text(encoding="utf-8"))["inputs"]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise InputError(f"unreadable {info} ({exc})", field="resume") from None
            changed = changed_keys(stored, self.inputs)
            if changed:
                shown = ", ".join(changed[:6]) + (", ..." if len(changed) > 6 else "")
                raise InputError(f"the stages in {self.folder} belong to a different run: "
                                 f"changed {shown}; run without --resume", field="resume")
            return
        self.clear()
        if self.folder is not None:
            write_json(self.folder / "checkpoint.json", {"inputs": self.inputs})

    def clear(self) -> None:
        if self.folder is not None and self.folder.is_dir():
            shutil.rmtree(self.folder)

    def finish(self, keep: bool) -> None:
        """A finished run's stages are no longer needed (unless asked to keep them)."""
        if not keep:
            self.clear()

    def _file(self, name: str) -> Path | None:
        if self.folder is None:
            return None
        path = self.folder / name
        return path if path.exists() else None

    # ------------------------------------------------------------ the packing
    def save_packing(self, packing) -> None:
        from granucol.io import atomic_path

        if self.folder is None:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        with atomic_path(self.folder / "packing.npz") as tmp, open(tmp, "wb") as handle:
            np.savez(handle, positions=packing.positions, diameters=packing.diameters,
                     solid_density=packing.solid_density, height=packing.height,
                     packing_fraction=packing.packing_fraction, seed=packing.seed,
                     info=json.dumps(packing.info, default=_plain))

    def packing(self):
        """The stored packing, or None."""
        from granucol.dem.column import Packing

        path = self._file("packing.npz")
        if path is None:
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                packing = Packing(np.array(data["positions"]), np.array(data["diameters"]),
                                  float(data["solid_density"]), float(data["height"]),
                                  float(data["packing_fraction"]), int(data["seed"]),
                                  json.loads(str(data["info"])))
        except (OSError, ValueError, KeyError) as exc:
            raise InputError(f"unreadable stored packing {path} ({exc})",
                             field="resume") from None
        self.resumed.append("fill")
        return packing

    # ------------------------------------------------------------ a push
    def save_push(self, result, name: str = "push") -> None:
        from granucol.io import write_text

        if self.folder is None:
            return
        record = {
            "speed": result.speed, "top_force": result.top_force,
            "displacement": result.displacement, "piston": result.piston,
            "wall": result.wall, "top": result.top, "slip": result.slip,
            "samples": [dataclasses.asdict(s) for s in result.samples],
            "onset": result.onset, "steps": result.steps, "timestep": result.timestep,
            "history": result.history, "direction": result.direction, "held": result.held,
            "seconds": getattr(result, "seconds", math.nan),
            "profiles": {k: q.to_record() for k, q in result.profiles.items()},
            "wall_normal": result.wall_normal,
            "plateau_travel": result.plateau_travel, "plateau_rise": result.plateau_rise,
        }
        write_text(self.folder / f"{name}.json", json.dumps(record, default=_plain) + "\n")

    def push(self, params, packing, name: str = "push"):
        """The stored push (a :class:`~granucol.dem.mobilize_test.MobilizeTest`), or None."""
        from granucol.dem.column import Sample
        from granucol.dem.mobilize_test import MobilizeTest
        from granucol.dem.profiles import Profile

        path = self._file(f"{name}.json")
        if path is None:
            return None
        try:
            r = json.loads(path.read_text(encoding="utf-8"))
            result = MobilizeTest(
                params=params, packing=packing, speed=r["speed"], top_force=r["top_force"],
                displacement=np.array(r["displacement"], float),
                piston=np.array(r["piston"], float), wall=np.array(r["wall"], float),
                top=np.array(r["top"], float), slip=np.array(r["slip"], float),
                samples=[Sample(**s) for s in r["samples"]], onset=r["onset"],
                steps=r["steps"], timestep=r["timestep"], history=r["history"],
                direction=r["direction"], held=r["held"],
                seconds=float(r.get("seconds") or math.nan),
                profiles={k: Profile.from_record(q) for k, q in r.get("profiles", {}).items()},
                wall_normal=np.array(r.get("wall_normal", []), float),
                plateau_travel=float(r.get("plateau_travel", math.nan)),
                plateau_rise=float(r.get("plateau_rise", 0.02)))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise InputError(f"unreadable stored push {path} ({exc})", field="resume") from None
        self.resumed.append(name)
        return result

    # ------------------------------------------------------------ small records
    def save_record(self, name: str, record: Mapping[str, Any]) -> None:
        """A finished stage's numbers (e.g. another seed's summary) as ``<name>.json``."""
        from granucol.io import write_text

        if self.folder is None:
            return
        self.folder.mkdir(parents=True, exist_ok=True)
        write_text(self.folder / f"{name}.json", json.dumps(dict(record), default=_plain) + "\n")

    def record(self, name: str) -> dict | None:
        """The stored ``<name>.json`` (listed in ``resumed``), or None."""
        path = self._file(f"{name}.json")
        if path is None:
            return None
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(f"unreadable stored stage {path} ({exc})", field="resume") from None
        self.resumed.append(name)
        return record
