"""Writing FE results: VTK/XDMF for ParaView (meshio), netCDF (xarray), checkpoints.

ParaView files show the column upright: points are (r, -z, 0), so the loaded
end is at the top, and the displacement vector is (u_r, -u_z, 0). Stresses in
these files are tension-positive (the solver's convention, named
``*_tension``); the netCDF file carries both conventions' attributes.
"""

from __future__ import annotations

import json
import shutil
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from granucol.fem.fingerprint import describe_changes, fingerprint_hash
from granucol.fem.results import nodal_stress, section_mean, wall_profile
from granucol.fem.state import Result, SolverState, StepResult
from granucol.fem.system import System
from granucol.io import atomic_path, write_text

CELL_TYPES = {"q4": "quad", "q8": "quad8", "q9": "quad9"}
STRESS_NAMES = ("sigma_rr", "sigma_zz", "sigma_tt", "sigma_rz")


def _points(system: System) -> np.ndarray:
    n = system.mesh.nodes
    return np.column_stack([n[:, 0], -n[:, 1], np.zeros(n.shape[0])])


def _step_fields(system: System, step: StepResult) -> tuple[dict, dict]:
    mesh = system.mesh
    u = step.state.u.reshape(-1, 2)
    sn = nodal_stress(system, step.state.stress)
    point_data: dict[str, np.ndarray] = {
        "displacement": np.column_stack([u[:, 0], -u[:, 1], np.zeros(mesh.n_nodes)]),
        "u_r": u[:, 0],
        "u_z": u[:, 1],
    }
    for k, name in enumerate(STRESS_NAMES):
        point_data[f"{name}_tension"] = sn[:, k]
    ne, nq = mesh.n_elements, system.asm.nq
    se = step.state.stress.reshape(ne, nq, 4).mean(axis=1)
    cell: dict[str, list[np.ndarray]] = {
        f"{name}_tension": [se[:, k]] for k, name in enumerate(STRESS_NAMES)
    }
    names = list(getattr(system.problem.material, "state_names", []))
    st = step.state.state.reshape(ne, nq, -1)
    for k, name in enumerate(names):
        cell[f"state_{name}"] = [st[:, :, k].mean(axis=1)]
    return point_data, cell


def write_vtk(folder: str | Path, result: Result, prefix: str = "fem") -> list[Path]:
    """One ``.vtu`` per converged step (``prefix_step0001.vtu``) and a ``.pvd`` index."""
    import meshio

    sys_ = result.system
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cells = [(CELL_TYPES[sys_.mesh.rule.kind], sys_.mesh.elements)]
    written = []
    entries = []
    for step in result.steps:
        pd, cd = _step_fields(sys_, step)
        name = f"{prefix}_step{step.step:04d}.vtu"
        mesh = meshio.Mesh(_points(sys_), cells, point_data=pd, cell_data=cd)
        with atomic_path(folder / name) as tmp:
            meshio.write(tmp, mesh, file_format="vtu")
        written.append(folder / name)
        entries.append(f'    <DataSet timestep="{step.t:.10g}" file="{name}"/>')
    pvd = (
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        + "\n".join(entries)
        + "\n  </Collection>\n</VTKFile>\n"
    )
    written.append(write_text(folder / f"{prefix}.pvd", pvd))
    # a rerun with fewer steps must not leave the last run's later steps beside the index
    keep = {p.name for p in written}
    for old in folder.glob(f"{prefix}_step*.vtu"):
        if old.name not in keep:
            old.unlink()
    return written


def write_xdmf(path: str | Path, result: Result) -> Path:
    """An XDMF time series (HDF5 heavy data ``<name>.h5`` beside it) of every converged step.

    meshio puts the HDF5 file in the working directory under the bare name,
    so the writer runs inside the target folder.
    """
    import contextlib

    import meshio

    sys_ = result.system
    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    cells = [(CELL_TYPES[sys_.mesh.rule.kind], sys_.mesh.elements)]
    with contextlib.chdir(path.parent), meshio.xdmf.TimeSeriesWriter(path.name) as writer:
        writer.write_points_cells(_points(sys_), cells)
        for step in result.steps:
            pd, cd = _step_fields(sys_, step)
            writer.write_data(step.t, point_data=pd, cell_data=cd)
    return path


def to_dataset(result: Result, attrs: dict[str, Any] | None = None):
    """xarray Dataset of every converged step: nodal, integration-point, wall, reactions."""
    import xarray as xr

    sys_ = result.system
    mesh = sys_.mesh
    steps = result.steps
    names = list(getattr(sys_.problem.material, "state_names", []))
    t = np.array([s.t for s in steps])
    u = np.stack([s.state.u.reshape(-1, 2) for s in steps])
    sq = np.stack([s.state.stress for s in steps])
    stq = np.stack([s.state.state for s in steps])
    sn = np.stack([nodal_stress(sys_, s.state.stress) for s in steps])
    data: dict[str, Any] = {
        "u_r": (("step", "node"), u[:, :, 0], {"units": "mm", "positive": "outwards"}),
        "u_z": (("step", "node"), u[:, :, 1], {"units": "mm", "positive": "downwards (+z)"}),
        "stress_node": (("step", "node", "component"), sn,
                        {"units": "MPa", "convention": "tension-positive"}),
        "stress_qp": (("step", "qp", "component"), sq,
                      {"units": "MPa", "convention": "tension-positive"}),
        "state_qp": (("step", "qp", "state_variable"), stq),
        "iterations": (("step",), np.array([s.iterations for s in steps])),
        "force_balance_error": (("step",), np.array([s.force_balance_error for s in steps])),
    }  # fmt: skip
    for key in ("top", "bottom", "wall_normal", "wall_friction", "weight"):
        data[f"reaction_{key}"] = (
            ("step",),
            np.array([s.reactions[key] for s in steps]),
            {"units": "N", "convention": "compression-positive (see fem.state.StepResult)"},
        )
    coords: dict[str, Any] = {
        "step": np.array([s.step for s in steps]),
        "t": ("step", t),
        "component": list(STRESS_NAMES),
        "state_variable": names,
        "node_r": ("node", mesh.nodes[:, 0], {"units": "mm"}),
        "node_z": ("node", mesh.nodes[:, 1], {"units": "mm", "positive": "depth"}),
        "qp_r": ("qp", sys_.asm.qp_r.ravel(), {"units": "mm"}),
        "qp_z": ("qp", sys_.asm.qp_z.ravel(), {"units": "mm"}),
    }
    if sys_.wall is not None:
        walls = [wall_profile(sys_, s) for s in steps]
        coords["wall_z"] = ("wall", walls[0]["z"], {"units": "mm"})
        for key, unit in (("sigma_r", "MPa"), ("tau", "MPa"), ("slip", "mm"), ("u_z", "mm")):
            data[f"wall_{key}"] = (
                ("step", "wall"),
                np.stack([w[key] for w in walls]),
                {"units": unit, "convention": "compression-positive"},
            )
        data["wall_status"] = (
            ("step", "wall"),
            np.stack([w["status_code"] for w in walls]),
            {"flag_values": "0 1 2", "flag_meanings": "open stick slip"},
        )
    secs = [section_mean(sys_, s.state.stress) for s in steps]
    coords["section_z"] = ("section", secs[0]["z"], {"units": "mm"})
    data["section_sigma_z_mean"] = (
        ("step", "section"),
        np.stack([s["sigma_z_mean"] for s in secs]),
        {"units": "MPa", "convention": "compression-positive"},
    )
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        {
            "element": mesh.rule.kind,
            "integration": mesh.rule.integration,
            "nr": mesh.nr,
            "nz": mesh.nz,
            "radius_mm": mesh.radius,
            "length_mm": mesh.length,
            "converged": int(result.converged),
            "message": result.message,
            "z_axis": "depth below the loaded end",
        }
    )
    if attrs:
        ds.attrs.update(
            {k: (json.dumps(v) if isinstance(v, dict) else v) for k, v in attrs.items()}
        )
    return ds


# ------------------------------------------------------------------ checkpoints


def _step_meta(step: StepResult) -> dict[str, Any]:
    return {
        "step": step.step,
        "t": step.t,
        "dt": step.dt,
        "iterations": step.iterations,
        "residuals": step.residuals,
        "reactions": step.reactions,
        "cutbacks": step.cutbacks,
    }


def write_checkpoint(
    folder: str | Path,
    system: System,
    step: StepResult,
    components: Mapping[str, str] | None = None,
) -> Path:
    """Save one converged step (``step_NNNN.npz``) and what identifies the run.

    ``components`` are the run's :meth:`System.fingerprint_components` (with
    its load path and options; default: those of the problem alone); they are
    stored in ``checkpoint.json`` beside their hash, so that a refused resume
    can name what changed.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    comps = dict(components) if components is not None else system.fingerprint_components()
    path = folder / f"step_{step.step:04d}.npz"
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(_step_meta(step))), **step.state.arrays())
    info = {"fingerprint": fingerprint_hash(comps), "last_step": step.step, "components": comps}
    write_text(folder / "checkpoint.json", json.dumps(info, indent=1) + "\n")
    return path


def clear_checkpoint(folder: str | Path) -> None:
    """Remove a checkpoint folder (a finished run's, or before a fresh run)."""
    folder = Path(folder)
    if folder.is_dir():
        shutil.rmtree(folder)


def read_checkpoint(
    folder: str | Path, system: System, components: Mapping[str, str] | None = None
) -> list[StepResult]:
    """Every saved step, in order; refuses (exit 2) a checkpoint of a different run.

    ``components`` as for :func:`write_checkpoint`; the message names the
    inputs that differ.
    """
    from granucol.errors import InputError

    folder = Path(folder)
    info_path = folder / "checkpoint.json"
    if not info_path.exists():
        raise InputError(f"no checkpoint in {folder}", field="folder")
    try:
        info = json.loads(info_path.read_text())
        last_step = int(info["last_step"])
    except (OSError, ValueError, KeyError, TypeError) as exc:  # a folder, a damaged file
        raise InputError(f"unreadable checkpoint {info_path} ({exc})", field="folder") from None
    comps = dict(components) if components is not None else system.fingerprint_components()
    if info.get("fingerprint") != fingerprint_hash(comps):
        stored = info.get("components")
        if not isinstance(stored, dict):
            raise InputError(
                f"the checkpoint in {folder} was written by an older granucol and cannot be "
                "checked; run without --resume",
                field="folder",
            )
        raise InputError(
            f"the checkpoint in {folder} belongs to a different problem or run: changed "
            f"{describe_changes(stored, comps)}",
            field="folder",
        )
    steps = []
    for p in sorted(folder.glob("step_*.npz")):
        try:
            with np.load(p, allow_pickle=False) as d:
                meta = json.loads(str(d["meta"]))
                state = SolverState.from_arrays({k: d[k] for k in d.files if k != "meta"})
            if state.step > last_step:
                continue
            steps.append(_step_result(meta, state))
        except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as exc:
            raise InputError(f"unreadable checkpoint file {p} ({exc!r})", field="folder") from None
    return steps


def _step_result(meta: dict, state: SolverState) -> StepResult:
    return StepResult(
        step=meta["step"],
        t=meta["t"],
        dt=meta["dt"],
        state=state,
        iterations=meta["iterations"],
        residuals=meta["residuals"],
        reactions=meta["reactions"],
        force_balance_error=meta["reactions"]["force_balance_error"],
        cutbacks=meta["cutbacks"],
    )
