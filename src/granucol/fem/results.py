"""User-facing quantities of a converged step, compression-positive (thesis ch. 6).

Inside the solver stresses are tension-positive; everything returned here
for people is converted with :mod:`granucol.signs`: wall pressure sigma_r,
wall friction stress tau (positive when it acts upwards on the column,
i.e. resists a downward motion, the Janssen sense of eq 2.6), the
cross-section mean of sigma_z, axial stresses on the axis. Displacements
keep the axes: u_r outwards, u_z downwards (+z is the depth below the
loaded end).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from granucol.fem.elements import gauss_1d
from granucol.fem.state import OPEN, SLIP, STATUS_NAMES, Result, StepResult
from granucol.fem.system import System
from granucol.signs import compression_from_tension


def wall_profile(system: System, step: StepResult) -> dict[str, Any]:
    """Per wall node (top first): z, pressure, friction stress, status, slip, u_z."""
    st = step.state
    area = system.wall_area
    wn = system.wall_nodes
    return {
        "z": system.mesh.nodes[wn, 1],
        "sigma_r": st.lam_n / area,
        "tau": -st.lam_t / area,
        "status": [STATUS_NAMES[s] for s in st.status],
        "status_code": st.status,
        "slip": st.slip,
        "u_z": st.u[2 * wn + 1],
        "u_r": st.u[2 * wn],
        "normal_force": st.lam_n,
        "friction_force": -st.lam_t,
        "area": area,
    }


def section_mean(system: System, stress: np.ndarray) -> dict[str, np.ndarray]:
    """Cross-section average of sigma_z (compression-positive) at every row of Gauss points.

    (1 / pi R^2) int_0^R sigma_z 2 pi r dr, integrated with the elements' own
    Gauss points (exact for the element fields of the rectangular mesh).
    """
    mesh, asm = system.mesh, system.asm
    order = mesh.rule.order
    _, w1 = gauss_1d(order)
    ne, nq = mesh.n_elements, asm.nq
    hz = np.diff(mesh.z_lines)
    row = np.arange(ne) // mesh.nr
    iy = np.arange(nq) // order
    line_w = asm.weights / (w1[iy][None, :] * 0.5 * hz[row][:, None])  # 2 pi r dr weights
    szz = stress[:, 1].reshape(ne, nq)
    # group by (element row, Gauss row)
    key = (row[:, None] * order + iy[None, :]).ravel()
    total = np.bincount(key, weights=(szz * line_w).ravel())
    z = np.bincount(key, weights=(asm.qp_z * line_w).ravel()) / np.bincount(
        key, weights=line_w.ravel()
    )
    area = np.pi * mesh.radius**2
    return {"z": z, "sigma_z_mean": compression_from_tension(total / area)}


def nodal_stress(system: System, stress: np.ndarray) -> np.ndarray:
    """Nodal (extrapolated, averaged) stresses (nn, 4), tension-positive.

    On the axis the symmetry conditions sigma_rz = 0 and sigma_rr = sigma_tt are
    imposed on the recovered values (the extrapolation does not know them).
    """
    out = system.asm.nodal_average(stress)
    axis = system.mesh.axis_nodes
    out[axis, 3] = 0.0
    mean = 0.5 * (out[axis, 0] + out[axis, 2])
    out[axis, 0] = mean
    out[axis, 2] = mean
    return out


def face_section(system: System, stress: np.ndarray, face: str = "top") -> dict[str, np.ndarray]:
    """Across the top (z = 0) or bottom face: r, sigma_z, sigma_r (compression-positive, nodal)."""
    nodes = system.mesh.top_nodes if face == "top" else system.mesh.bottom_nodes
    sn = nodal_stress(system, stress)
    return {
        "r": system.mesh.nodes[nodes, 0],
        "sigma_z": compression_from_tension(sn[nodes, 1]),
        "sigma_r": compression_from_tension(sn[nodes, 0]),
    }


def axis_profile(system: System, step: StepResult) -> dict[str, np.ndarray]:
    """On r = 0: z, sigma_z (compression-positive, nodal recovery) and u_z."""
    an = system.mesh.axis_nodes
    sn = nodal_stress(system, step.state.stress)
    return {
        "z": system.mesh.nodes[an, 1],
        "sigma_z": compression_from_tension(sn[an, 1]),
        "sigma_r": compression_from_tension(sn[an, 0]),
        "u_z": step.state.u[2 * an + 1],
    }


def sliding(system: System, step: StepResult) -> bool:
    """True when every wall node in contact slips: the column moves as a rigid body.

    Corner nodes held by a face count with their own status (a moving platen
    corner slips). Open nodes are ignored; at least one node must be closed.
    """
    st = step.state.status
    closed = st != OPEN
    return bool(np.any(closed) and np.all(st[closed] == SLIP))


def loading_end_sigma_z_mean(system: System, step: StepResult) -> float:
    """Mean axial stress at the loaded end: top force / (pi R^2), compression-positive (MPa)."""
    return step.reactions["top"] / (np.pi * system.mesh.radius**2)


def summary(result: Result, step: int = -1) -> dict[str, Any]:
    """The JSON summary of a run at one step (default the last converged one)."""
    sys_ = result.system
    st = result.steps[step]
    wall = wall_profile(sys_, st) if sys_.wall is not None else None
    sec = section_mean(sys_, st.state.stress)
    axis = axis_profile(sys_, st)
    out: dict[str, Any] = {
        "converged": result.converged,
        "message": result.message,
        "t": st.t,
        "steps": len(result.steps),
        "loading_end_sigma_z_mean": loading_end_sigma_z_mean(sys_, st),
        "section": {"z": sec["z"], "sigma_z_mean": sec["sigma_z_mean"]},
        "axis": {"z": axis["z"], "sigma_z": axis["sigma_z"], "u_z": axis["u_z"]},
        "reaction_top": st.reactions["top"],
        "reaction_bottom": st.reactions["bottom"],
        "wall_normal_force": st.reactions["wall_normal"],
        "wall_friction_force": st.reactions["wall_friction"],
        # the part of wall_friction_force at the face-corner wall nodes (in reaction_top/bottom)
        "top_corner_friction_force": st.reactions.get("top_corner_friction", 0.0),
        "bottom_corner_friction_force": st.reactions.get("bottom_corner_friction", 0.0),
        "weight": st.reactions["weight"],
        "force_balance_error": st.force_balance_error,
        "newton": [
            {"step": s.step, "t": s.t, "iterations": s.iterations, "residuals": s.residuals,
             "cutbacks": s.cutbacks, "force_balance_error": s.force_balance_error}
            for s in result.steps
        ],
    }  # fmt: skip
    if wall is not None:
        out["wall"] = {
            "z": wall["z"],
            "sigma_r": wall["sigma_r"],
            "tau": wall["tau"],
            "status": wall["status"],
            "slip": wall["slip"],
            "u_z": wall["u_z"],
        }
    return out
