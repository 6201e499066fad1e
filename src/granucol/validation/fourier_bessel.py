"""granucol's FE long column against the exact Fourier-Bessel solution (thesis 6.1.1-6.1.2).

The FE model of :func:`granucol.fem.problems.long_column` and the series of
:mod:`granucol.fourier_bessel` are compared field by field over
0 <= z <= Lcyl (``column.length``, the 150 mm of Fig 6.3), on the mesh's node
lines, both compression-positive, u_z of both shifted so that
u_z(R, Lcyl) = 0 (6.1.1, eq 6.5); and along the depth: the section mean of
sigma_z (eq 2.12) and the wall stresses.

Two references. The Janssen-shear series (eq 3.91) is the thesis's
comparison (Figs 6.3-6.9); it solves a different wall condition than the FE's
Coulomb contact, so their difference does not vanish under refinement. The
series for the FE's own wall shear (``same_shear``) solves the same boundary
value problem as the FE model, so that difference is a discretization error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.fem.results import nodal_stress, section_mean, wall_profile
from granucol.fem.state import Result
from granucol.signs import compression_from_tension

STRESSES = ("sigma_r", "sigma_theta", "sigma_z", "tau_rz")
#: the corner region excluded from the wall max norms (fraction of Lcyl below the top)
CORNER_FRACTION = 0.02
#: the depths of the same-shear comparison, away from both ends (fractions of Lcyl)
SAME_SHEAR_RANGE = (0.05, 0.8)


def compare_fourier_bessel(case: Any, result: Result, depth: float | None = None) -> dict[str, Any]:
    """Field-by-field comparison of the FE solution with the exact Fourier-Bessel series.

    Over 0 <= z <= ``depth`` (default ``column.length``). Returns the grids
    ``r``, ``z``, both fields (``fe``, ``exact``) and their ``diff``, the
    ``section`` and ``wall`` profiles and the ``errors`` relative to sigma_0:
    section mean sigma_z and wall shear, with the corner region z < 2 % of
    Lcyl excluded from the wall max norms, and the ``same_shear`` errors.
    """
    from granucol import fourier_bessel as fb

    mesh = result.system.mesh
    lcyl = float(depth if depth is not None else case.column.length)
    if lcyl > mesh.length:
        raise InputError(
            f"must not exceed the FE column length {mesh.length:g} mm", field="column.length"
        )
    fbp = fb.from_case(case)
    sol = fb.solve(fbp)
    r_lines, z_lines, fe = fe_fields_on_lines(result, lcyl)
    exact = sol.fields_arrays(r_lines, z_lines)
    diff = {k: fe[k] - exact[k] for k in fe}
    section, wall = _profiles(result, sol, lcyl)
    s0 = case.loading.surcharge
    errors = {**_profile_errors(section, wall, lcyl, s0), **_field_errors(diff, s0)}
    errors["same_shear"] = _same_shear(fbp, result, lcyl, fe, r_lines, z_lines, s0)
    return {
        "r": r_lines,
        "z": z_lines,
        "fe": fe,
        "exact": exact,
        "diff": diff,
        "section": section,
        "wall": wall,
        "errors": errors,
        "length": lcyl,
    }


def fe_fields_on_lines(
    result: Result, lcyl: float
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The FE's nodal fields on the node lines ``r x z`` down to ``lcyl``.

    Stresses compression-positive (nodal recovery), u_z shifted so that the
    wall node nearest to z = ``lcyl`` is at rest; NaN where no node lies.
    """
    sys_, step = result.system, result.last
    mesh = sys_.mesh
    nodes = mesh.nodes
    sel = nodes[:, 1] <= lcyl + 1e-9
    r_lines = np.unique(np.round(nodes[sel, 0], 12))
    z_lines = np.unique(np.round(nodes[sel, 1], 12))
    index = {(round(r, 9), round(z, 9)): k for k, (r, z) in enumerate(nodes)}
    grid = np.array([[index.get((round(r, 9), round(z, 9)), -1) for z in z_lines] for r in r_lines])
    ok = grid >= 0
    g = np.where(ok, grid, 0)
    sn = nodal_stress(sys_, step.state.stress)
    u = step.state.u.reshape(-1, 2)
    k_ref = int(np.argmin(np.abs(nodes[mesh.wall_nodes, 1] - lcyl)))
    fe = {
        "sigma_r": compression_from_tension(sn[g, 0]),
        "sigma_theta": compression_from_tension(sn[g, 2]),
        "sigma_z": compression_from_tension(sn[g, 1]),
        "tau_rz": compression_from_tension(sn[g, 3]),
        "u_r": u[g, 0],
        "u_z": u[g, 1] - u[mesh.wall_nodes[k_ref], 1],
    }
    return r_lines, z_lines, {key: np.where(ok, v, np.nan) for key, v in fe.items()}


def _profiles(result: Result, sol: Any, lcyl: float) -> tuple[dict[str, Any], dict[str, Any]]:
    """Section mean sigma_z and wall stresses along the depth, FE and exact."""
    sys_, step = result.system, result.last
    sec = section_mean(sys_, step.state.stress)
    zs = sec["z"][sec["z"] <= lcyl]
    section = {"z": zs, "fe": sec["sigma_z_mean"][: zs.size], "exact": sol.mean_sigma_z(zs)}
    profile = wall_profile(sys_, step)
    zw = profile["z"]
    wsel = zw <= lcyl + 1e-9
    exact = sol.wall(zw[wsel], ("sigma_r", "tau_rz"))
    wall = {
        "z": zw[wsel],
        "tau_fe": profile["tau"][wsel],
        "tau_exact": exact["tau_rz"],
        "sigma_r_fe": profile["sigma_r"][wsel],
        "sigma_r_exact": exact["sigma_r"],
    }
    return section, wall


def _max_rel(a: np.ndarray, b: np.ndarray, scale: float) -> float:
    return float(np.max(np.abs(a - b)) / scale) if a.size else float("nan")


def _profile_errors(
    section: dict[str, Any], wall: dict[str, Any], lcyl: float, s0: float
) -> dict[str, float]:
    """Section mean sigma_z (relative to sigma_0 and locally) and wall stresses.

    The wall stresses away from the corner, relative to the largest exact value (the wall
    shear of a frictionless wall, which has none, relative to sigma_0).
    """
    away = wall["z"] >= CORNER_FRACTION * lcyl
    tau_fe, tau_fb = wall["tau_fe"][away], wall["tau_exact"][away]
    sr_fe, sr_fb = wall["sigma_r_fe"][away], wall["sigma_r_exact"][away]
    # a frictionless wall has no shear: its errors are then relative to sigma_0
    tau_scale = float(np.max(np.abs(wall["tau_exact"]))) or s0
    return {
        "section_sigma_z_mean_max_rel": _max_rel(section["fe"], section["exact"], s0),
        "section_sigma_z_mean_max_rel_local": float(
            np.max(np.abs(section["fe"] / section["exact"] - 1.0))
        ),
        "wall_tau_max_rel": _max_rel(tau_fe, tau_fb, tau_scale),
        "wall_tau_l2_rel": float(np.linalg.norm(tau_fe - tau_fb)
                                 / (float(np.linalg.norm(tau_fb))
                                    or s0 * np.sqrt(max(tau_fb.size, 1)))),
        "wall_sigma_r_max_rel": _max_rel(
            sr_fe, sr_fb, float(np.max(np.abs(wall["sigma_r_exact"])))
        ),
    }


def _field_errors(diff: dict[str, np.ndarray], s0: float) -> dict[str, Any]:
    """Max and rms of the stress differences over sigma_0; max displacement differences."""
    return {
        "fields_max_abs_over_sigma0": {
            k: float(np.nanmax(np.abs(diff[k])) / s0) for k in STRESSES
        },
        "fields_rms_over_sigma0": {
            k: float(np.sqrt(np.nanmean(diff[k] ** 2)) / s0) for k in STRESSES
        },
        "u_z_max_abs_mm": float(np.nanmax(np.abs(diff["u_z"]))),
        "u_r_max_abs_mm": float(np.nanmax(np.abs(diff["u_r"]))),
    }


def _same_shear(
    fbp: Any,
    result: Result,
    lcyl: float,
    fe: dict[str, np.ndarray],
    r_lines: np.ndarray,
    z_lines: np.ndarray,
    s0: float,
) -> dict[str, float]:
    """FE against the exact series for the FE's own wall shear: a true discretization error.

    The Fourier-Bessel solution with the nodal FE wall friction (linear between nodes,
    ``max(terms, 200)`` terms) solves the same boundary value problem as the FE model
    (top sigma_0 with u_r = 0, u_r(R) = 0, the same tau(R, z)), so their difference goes
    to zero under mesh refinement, unlike the difference to the Janssen-shear series
    (a different wall condition). Compared away from both ends: 5 %..80 % of Lcyl.
    """
    from granucol import fourier_bessel as fb

    wall = wall_profile(result.system, result.last)
    zw, tau = wall["z"], wall["tau"]

    def shear(z: np.ndarray) -> np.ndarray:
        return np.interp(z, zw, tau)

    problem = fbp.with_(terms=max(int(fbp.terms), 200))
    sol = fb.solve(problem, shear=shear, breakpoints=zw[zw < problem.sampling_length])
    lo, hi = SAME_SHEAR_RANGE
    zsel = (z_lines >= lo * lcyl) & (z_lines <= hi * lcyl)
    exact = sol.fields_arrays(r_lines, z_lines[zsel])
    out: dict[str, float] = {"terms": float(problem.terms)}
    for key in ("sigma_r", "sigma_z", "tau_rz"):
        d = fe[key][:, zsel] - exact[key]
        out[f"{key}_max_over_sigma0"] = float(np.nanmax(np.abs(d)) / s0)
        out[f"{key}_rms_over_sigma0"] = float(np.sqrt(np.nanmean(d**2)) / s0)
    uz = fe["u_z"][:, zsel]
    uz_ex = exact["u_z"]
    d = (uz - uz[-1:, :1]) - (uz_ex - uz_ex[-1:, :1])  # same reference point (R, first z)
    out["u_z_max_abs_mm"] = float(np.nanmax(np.abs(d)))
    out["u_z_rms_mm"] = float(np.sqrt(np.nanmean(d**2)))
    return out
