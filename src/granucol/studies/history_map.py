"""The held-column map: held / not held and F_mob after a load history, FE and slice model.

A sweep (:mod:`granucol.studies.running`, resumable from its store) of the study method
``history-map`` (:func:`granucol.studies.history_pair.history_pair`) over the unloading
Poisson ratio ``material.nu``, ``history.preload``, ``history.release`` and
``column.length`` (and any other key, e.g. ``material.k0_nc``), on a case with a free
bottom (``history.bottom = "free"``) and the coarse 8 x 16 mesh (:data:`MAP_SETTINGS`; a
user's ``--set`` comes after them). :data:`MAP_GRID` is the grid of
``granucol mobilize history-map``: 40 cells, 14-16 s inline on a shared 2-core machine (FE
0.2-2 s a cell, the slice model 0.1-0.3 s). The report's map (:func:`generate`) is that grid
of the case's own cap and again of the cap shaped to ``material.k0_nc`` = 0.47
(:data:`MAP_K0_NC`; the command's ``--set material.k0_nc=0.47``). :data:`FULL_GRID` (320
cells) is the slow test's.

The report reads the bundled map (``granucol/studies/data/history-map.json``,
:func:`stored_map`) instead of computing it; :func:`regenerate` (``python -m
granucol.studies.history_map``) computes it again and writes it.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

__all__ = [
    "FULL_GRID",
    "MAP_GRID",
    "MAP_K0_NC",
    "MAP_SETTINGS",
    "generate",
    "map_case",
    "map_rows",
    "map_summary",
    "regenerate",
    "run_history_map",
    "stored_map",
    "stored_path",
]

METHOD = "history-map"
#: the map: unloading Poisson ratio x preload (MPa) x release x length (mm)
MAP_GRID: dict[str, tuple] = {
    "material.nu": (0.1, 0.15, 0.2, 0.25, 0.32),
    "history.preload": (0.05, 0.1),
    "history.release": (0.5, 1.0),
    "column.length": (150.0, 300.0),
}
#: the slow test's grid (320 cells)
FULL_GRID: dict[str, tuple] = {
    "material.nu": (0.1, 0.15, 0.2, 0.25, 0.32),
    "history.preload": (0.025, 0.05, 0.1, 0.2),
    "history.release": (0.25, 0.5, 0.75, 1.0),
    "column.length": (75.0, 150.0, 225.0, 300.0),
}
#: the maps computed besides the cap's own shape: the cap shaped to these oedometric
#: loading ratios (``material.k0_nc``; 0.47 = nu / (1 - nu) of the thesis's nu = 0.32)
MAP_K0_NC: tuple[float, ...] = (0.47,)
#: what every cell of the map shares (before the user's --set)
MAP_SETTINGS: dict[str, Any] = {"history.bottom": "free", "mesh.nr": 8, "mesh.nz": 16}
STORED = "history-map.json"


def map_case(case=None, overrides: Mapping[str, Any] | None = None):
    """The map's base case: ``case`` (default the reference case) with :data:`MAP_SETTINGS`
    and then ``overrides``."""
    from granucol.cases import load_case

    base = case if case is not None else load_case()
    return base.with_overrides({**MAP_SETTINGS, **dict(overrides or {})})


def run_history_map(
    case,
    grid: Mapping[str, Sequence] | None = None,
    *,
    store: str | Path | None = None,
    fresh: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    executor: str = "auto",
    on_progress: Callable[[int, int], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
):
    """The sweep of ``grid`` (default :data:`MAP_GRID`) on ``case`` as it is (make it with
    :func:`map_case`): a :class:`granucol.studies.StudyResult` of method ``history-map``."""
    from granucol.studies.running import run_study
    from granucol.studies.samples import sweep_samples

    grid = {k: list(v) for k, v in (grid or MAP_GRID).items()}
    samples = sweep_samples(grid, seed=case.uncertainty.seed)
    return run_study(
        "sweep",
        METHOD,
        case,
        samples,
        store=store,
        scheduler=scheduler,
        workers=workers,
        seed=case.uncertainty.seed,
        extra={"vary": grid},
        fresh=fresh,
        on_warning=on_warning,
        executor=executor,
        on_progress=on_progress,
    )


def map_rows(result) -> list[dict[str, Any]]:
    """One dict per cell: the varied keys, the outputs (None where a sample failed)."""
    return result.rows()


def _finite(v) -> bool:
    return v is not None and isinstance(v, int | float) and math.isfinite(v)


def map_summary(rows: Sequence[Mapping[str, Any]], nu_held_max: float = 0.2) -> dict[str, Any]:
    """Counts over the map and the FE / slice-model force ratio of the held cells.

    ``ratio_nu_le``: min and max of sigma_load_fem / sigma_load_slices over the cells held
    by both with ``material.nu <= nu_held_max``; ``ratio_all`` over every cell held by both.
    """
    ok = [r for r in rows if r.get("ok")]
    fem = [r for r in ok if r.get("fem_converged") == 1.0]
    held_both = [r for r in fem if r["held_fem"] == 1.0 and r["held_slices"] == 1.0]
    low = [
        r["fem_over_slices"] for r in held_both if r.get("material.nu", 0.0) <= nu_held_max + 1e-12
    ]
    every = [r["fem_over_slices"] for r in held_both]
    return {
        "cells": len(rows),
        "failed": len(rows) - len(ok),
        "fem_failed": len(ok) - len(fem),
        "held_fem": sum(r["held_fem"] == 1.0 for r in fem),
        "held_slices": sum(r["held_slices"] == 1.0 for r in ok),
        "held_agree": sum(r["held_agree"] == 1.0 for r in fem),
        "nu_held_max": nu_held_max,
        "ratio_nu_le": [min(low), max(low)] if low else None,
        "ratio_all": [min(every), max(every)] if every else None,
    }


def _computed(base, grid, on_progress) -> dict[str, Any]:
    result = run_history_map(base, grid, executor="inline", on_progress=on_progress)
    rows = [
        {k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in row.items()}
        for row in map_rows(result)
    ]
    return {"rows": rows, "summary": map_summary(rows)}


def generate(
    case=None,
    grid: Mapping[str, Sequence] | None = None,
    k0_nc: Sequence[float] = MAP_K0_NC,
    on_progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """The map's data as the report stores it (inline, no store): grid, settings, ``rows``
    and ``summary`` of the case's own cap, ``k0_nc_maps[str(k0)]`` (rows, summary) of the
    cap shaped to each ``k0_nc``, and the seconds it took."""
    from granucol import __version__

    start = time.perf_counter()
    base = map_case(case)
    grid = {k: list(v) for k, v in (grid or MAP_GRID).items()}
    data = _computed(base, grid, on_progress)
    maps = {
        f"{k0:g}": _computed(base.with_overrides({"material.k0_nc": k0}), grid, on_progress)
        for k0 in k0_nc
    }
    return {
        "case": base.name,
        "settings": dict(MAP_SETTINGS),
        "grid": grid,
        **data,
        "k0_nc_maps": maps,
        "seconds": time.perf_counter() - start,
        "granucol_version": __version__,
        "stored": False,
        "units": {
            "sigma_load": "MPa",
            "force": "N",
            "length": "mm",
            "preload": "MPa",
            "locked_in_wall_normal_force": "N",
        },
    }


def stored_path() -> Path:
    return Path(str(resources.files("granucol.studies") / "data" / STORED))


def stored_map() -> dict[str, Any]:
    """The bundled map (computed by :func:`regenerate`)."""
    data = json.loads(stored_path().read_text())
    data["stored"] = True
    return data


def regenerate(path: str | Path | None = None) -> Path:
    """Compute the map of :data:`MAP_GRID` on the reference case and write it atomically."""
    from granucol.io import atomic_path

    target = Path(path) if path is not None else stored_path()
    data = generate()
    target.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(target) as tmp:
        Path(tmp).write_text(json.dumps(data, indent=1) + "\n")
    return target


if __name__ == "__main__":  # python -m granucol.studies.history_map: refresh the stored map
    print(regenerate())
