"""granucol's elastic FE against CalculiX (``ccx``) on the same meshes and loads.

Each problem is exported with :func:`granucol.export.export_problem`
(CalculiX dialect), run by ``ccx`` in a temporary folder, and read back from
the printed results of the ``.dat`` file (``*NODE PRINT`` reactions of the
faces and of the fixed tube layer, ``*EL PRINT`` stresses at the integration
points). CalculiX's results are turned into granucol's arrays and go through
granucol's own post-processing (:func:`granucol.fem.results.section_mean`),
so both sides are measured identically:

- CalculiX solves an axisymmetric model as a 2-degree wedge of 3D elements;
  its forces are those of the wedge (x 2 pi / sin(2 deg) for the full ring, x cos^2(1 deg)
  more where the deck's radii are r / cos(1 deg), the wedge correction:
  the wedge's end faces are triangles, 2e-4 smaller than sectors), its stresses
  Cartesian at points 1/sqrt(3) of the wedge angle off the mid-plane. The
  rotation-invariant parts are used: sigma_z = S_yy, the (r, theta) pair from
  the eigenvalues of the (xx, zz, xz) block (the one along x is sigma_r) and
  the shear tau_rz = -sign(S_xy) |(S_xy, S_yz)| (y = L - z flips its sign).
  Integration points 1-4 of the wedge element lie in its lower half and are
  granucol's Gauss points (r-, y-), (r+, y-), (r-, y+), (r+, y+).
- Wall pressure and friction stress at the wall nodes: both from the
  integration-point stresses by granucol's nodal recovery
  (:func:`granucol.fem.results.nodal_stress`); the totals of the wall forces:
  granucol's contact forces against the reaction of CalculiX's held tube
  layer (their node-by-node split differs, see docs/verification.md).

The comparisons are relative differences ``|calculix - granucol| / |granucol|``;
for profiles, the largest difference over the profile divided by the largest
granucol magnitude, with the values at that place. The denominator has a
floor, so that a quantity granucol finds zero or nearly is compared with its
natural scale, not with round-off: :data:`FLOOR` times the problem's load (its
applied stress, or that stress times the section for a force), and for the
wall shear and the wall friction force :data:`FRICTION_FLOOR` times the wall
normal stress or force (the wall friction with mu = 0, the wall shear of a
one-element mesh: their difference is read as one of the mobilized friction
coefficient tau / sigma_r, against 0.1).

Gravity. ccx's printed reaction of a held face (``*NODE PRINT, RF``) is the
internal force of its nodes, which includes the nodal gravity load of the
adjoining half row (:func:`gravity_at_face`): granucol's reaction is that
minus the load, so the comparison subtracts it.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.export import ContactSettings, export_problem
from granucol.export.tube import wedge_force_factor

#: ccx force on its 2-degree wedge -> force on the full ring of an uncorrected deck: the wedge's
#: nodes lie at (r cos 1 deg, +-r sin 1 deg), so its faces are triangles of area
#: r^2 sin(2 deg) / 2; a wedge-corrected deck's radii are r / cos(1 deg)
#: (:func:`granucol.export.tube.wedge_force_factor`)
WEDGE_FORCE_FACTOR = wedge_force_factor(1.0)
#: granucol Gauss point q (xi fastest, eta = z down) -> CalculiX integration point - 1
CCX_POINT_OF_GAUSS = np.array([2, 3, 0, 1])
#: small default meshes of the verification (ccx is slower and needs far more memory)
DEFAULT_MESHES = {"long-column": (8, 70), "uniaxial-strain": (10, 12), "mobilization": (12, 20)}
DEFAULT_LONG_COLUMN_LENGTH = 350.0
#: largest relative difference ``verify calculix`` accepts (``--tolerance``; the tests' bound)
TOLERANCE = 5.0e-4
#: smallest denominator of a relative difference, as a fraction of the problem's load
FLOOR = 1.0e-2
#: smallest denominator of the wall shear and friction force, a fraction of the normal one
FRICTION_FLOOR = 0.1


class CalculixMissing(InputError):
    """``ccx`` is not on the PATH (and GRANUCOL_CCX does not name it)."""


def ccx_executable() -> str:
    """Path of ``ccx``: ``$GRANUCOL_CCX`` or the PATH; raises :class:`CalculixMissing`."""
    name = os.environ.get("GRANUCOL_CCX") or "ccx"
    path = shutil.which(name)
    if path is None:
        raise CalculixMissing(
            f"'{name}' not found: install CalculiX (Debian/Ubuntu: apt-get install calculix-ccx) "
            "or set GRANUCOL_CCX", field="ccx")
    return path


@dataclass
class CcxRun:
    """Text of the .dat file, the solver's log, its wall time."""

    dat: str
    log: str
    seconds: float
    folder: Path | None = None


def run_ccx(deck: str, timeout: float = 600.0, keep: Path | None = None) -> CcxRun:
    """Run ``ccx`` on ``deck`` in a temporary folder (or ``keep``) with one thread."""
    exe = ccx_executable()
    with tempfile.TemporaryDirectory(prefix="granucol-ccx-") as tmp:
        folder = Path(keep) if keep is not None else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "job.inp").write_text(deck)
        env = {**os.environ, "OMP_NUM_THREADS": "1", "CCX_NPROC_STIFFNESS": "1",
               "CCX_NPROC_EQUATION_SOLVER": "1", "CCX_NPROC_RESULTS": "1"}
        start = time.perf_counter()
        try:
            proc = subprocess.run([exe, "-i", "job"], cwd=folder, env=env, capture_output=True,
                                  text=True, timeout=timeout, check=False)
        except subprocess.TimeoutExpired as exc:
            raise RuntimeError(f"ccx ran past {timeout:g} s") from exc
        seconds = time.perf_counter() - start
        log = proc.stdout + proc.stderr
        dat_path = folder / "job.dat"
        dat = dat_path.read_text() if dat_path.exists() else ""
        if proc.returncode != 0 or "*ERROR" in log or not dat.strip():
            lines = [ln.strip() for ln in log.splitlines() if "ERROR" in ln]
            raise RuntimeError("ccx failed: " + (lines[0] if lines else log.strip()[-300:]))
        return CcxRun(dat, log, seconds, Path(keep) if keep is not None else None)


# ------------------------------------------------------------------ .dat parsing

_HEADER = re.compile(
    r"^\s*(?P<what>total force|forces|displacements|stresses)\s*\((?P<cols>[^)]*)\)\s*"
    r"for set (?P<set>\S+) and time\s+(?P<time>\S+)", re.IGNORECASE)


@dataclass
class DatBlock:
    what: str
    set: str
    time: float
    rows: np.ndarray  # numbers, one row per printed line


def parse_dat(text: str) -> list[DatBlock]:
    """The printed blocks of a CalculiX .dat file (every increment, in order)."""
    blocks: list[DatBlock] = []
    current: DatBlock | None = None
    rows: list[list[float]] = []

    def close() -> None:
        if current is not None:
            current.rows = np.array(rows, dtype=float) if rows else np.zeros((0, 0))
            blocks.append(current)

    for line in text.splitlines():
        m = _HEADER.match(line)
        if m:
            close()
            current = DatBlock(m["what"].lower(), m["set"].upper(), float(m["time"]),
                               np.zeros((0, 0)))
            rows = []
            continue
        parts = line.split()
        if current is not None and parts:
            try:
                rows.append([float(p) for p in parts])
            except ValueError:
                continue
    close()
    return blocks


def last_block(blocks: list[DatBlock], what: str, set_: str) -> DatBlock:
    found = [b for b in blocks if b.what == what and b.set == set_.upper()]
    if not found:
        raise RuntimeError(f"no '{what}' printed for set {set_} in the .dat file")
    return found[-1]


def final_time(blocks: list[DatBlock]) -> float:
    return max((b.time for b in blocks), default=0.0)


def ccx_stresses(blocks: list[DatBlock], n_elements: int, n_gauss: int = 4) -> np.ndarray:
    """CalculiX integration-point stresses of the column as granucol's (n_qp, 4) array.

    Tension-positive, granucol's order (rr, zz, tt, rz) with z down (module docstring).
    """
    b = last_block(blocks, "stresses", "COLUMN")
    rows = b.rows
    elem = rows[:, 0].astype(int) - 1
    ip = rows[:, 1].astype(int) - 1
    sel = (elem < n_elements) & (ip < n_gauss)
    s = np.full((n_elements, n_gauss, 6), np.nan)
    s[elem[sel], ip[sel]] = rows[sel, 2:8]
    s = s[:, CCX_POINT_OF_GAUSS]  # granucol's Gauss order
    sxx, syy, szz, sxy, sxz, syz = (s[..., k] for k in range(6))
    mean = 0.5 * (sxx + szz)
    half = np.sqrt((0.5 * (sxx - szz)) ** 2 + sxz**2)
    sign = np.where(sxx >= szz, 1.0, -1.0)
    out = np.empty((n_elements, n_gauss, 4))
    out[..., 0] = mean + sign * half
    out[..., 1] = syy
    out[..., 2] = mean - sign * half
    out[..., 3] = -np.where(sxy >= 0, 1.0, -1.0) * np.hypot(sxy, syz)
    if np.isnan(out).any():
        raise RuntimeError("ccx printed no stress at some integration points")
    return out.reshape(-1, 4)


# ------------------------------------------------------------------ comparisons


@dataclass
class Comparison:
    quantity: str
    granucol: float
    calculix: float
    relative_difference: float
    unit: str = ""
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {"quantity": self.quantity, "granucol": self.granucol, "calculix": self.calculix,
                "relative_difference": self.relative_difference, "unit": self.unit,
                "note": self.note}


def _scalar(name: str, g: float, c: float, unit: str, note: str = "",
            floor: float = 0.0) -> Comparison:
    """``|c - g| / max(|g|, floor)`` (``floor`` in the quantity's unit, module docstring)."""
    den = max(abs(g), abs(floor), 1e-300)
    return Comparison(name, float(g), float(c), float(abs(c - g) / den), unit, note)


def _profile(name: str, g: np.ndarray, c: np.ndarray, unit: str, note: str,
             floor: float = 0.0) -> Comparison:
    d = np.abs(c - g)
    k = int(np.argmax(d))
    den = max(float(np.max(np.abs(g))), abs(floor), 1e-300)
    return Comparison(name, float(g[k]), float(c[k]), float(d[k] / den), unit, note)


def gravity_at_face(mesh: Any, unit_weight: float, face: str) -> float:
    """Nodal gravity load (N, full ring, downward) on the nodes of the ``top`` or ``bottom`` face.

    For the consistent load of a bilinear element on a rectangle in (r, z) the
    shape functions of one edge's two nodes sum to (1 -+ eta) / 2 whatever r, so
    that edge's nodes carry exactly half the weight of the element's ring:
    gamma pi R^2 h / 2 for the row of height h next to the face.
    """
    if not unit_weight:
        return 0.0
    z = np.asarray(mesh.z_lines, dtype=float)
    h = z[1] - z[0] if face == "top" else z[-1] - z[-2]
    return float(unit_weight * np.pi * mesh.radius**2 * h / 2.0)


@dataclass
class ProblemComparison:
    problem: str
    comparisons: list[Comparison]
    seconds_granucol: float
    seconds_calculix: float
    mesh: tuple[int, int]
    deck_info: dict[str, Any] = field(default_factory=dict)


def _elastic_case(case: Any, problem: str, mesh: tuple[int, int] | None) -> Any:
    over: dict[str, Any] = {"material.model": "elastic"}
    nr, nz = mesh or DEFAULT_MESHES[problem]
    if case.mesh.nr is None:
        over["mesh.nr"] = nr
    if case.mesh.nz is None:
        over["mesh.nz"] = nz
    if case.mesh.element != "q4":
        raise InputError("the CalculiX comparison uses q4 (CAX4) meshes", field="mesh.element")
    if case.mesh.integration != "full":
        raise InputError("the CalculiX comparison uses full integration (CAX4, 2 x 2 points): "
                         "set mesh.integration=full", field="mesh.integration")
    return case.with_overrides(over)


def _wall_stresses(system: Any, stress: np.ndarray) -> dict[str, np.ndarray]:
    """sigma_r and tau_rz at the wall nodes (compression-positive) by granucol's stress recovery."""
    from granucol.fem.results import nodal_stress
    from granucol.signs import compression_from_tension

    sn = nodal_stress(system, stress)
    wn = system.wall_nodes
    return {"z": system.mesh.nodes[wn, 1], "sigma_r": compression_from_tension(sn[wn, 0]),
            "tau": compression_from_tension(sn[wn, 3])}


def wall_total(system: Any, step: Any, which: str) -> float:
    """Total wall normal force or upward friction force on the column (N).

    Support corners are left out: their normal force is a support reaction in
    CalculiX's deck (:func:`granucol.export.deck.support_corners`).
    """
    from granucol.export.deck import support_corners
    from granucol.fem.results import wall_profile

    w = wall_profile(system, step)
    keep = ~np.isin(system.wall_nodes, support_corners(system.problem))
    values = w["normal_force"] if which == "normal" else w["friction_force"]
    return float(np.sum(np.asarray(values)[keep]))


def _total_y(blocks: list[DatBlock], set_: str, scale: float = 1.0) -> float:
    """ccx's total y force on a node set, for the full ring (deck radii ``scale`` r)."""
    return float(last_block(blocks, "total force", set_).rows[0, 1]) * wedge_force_factor(scale)


def face_reaction_y(blocks: list[DatBlock], set_: str, mesh: Any, unit_weight: float,
                    scale: float = 1.0) -> float:  # fmt: skip
    """ccx's reaction (N, full ring, +y) on a held face less the nodal gravity load there.

    ccx prints the internal force, R + f_gravity with f_gravity = -G in y
    (:func:`gravity_at_face`), so R = RF + G. ``scale``: the deck's radial scale
    (``deck.info["radial_scale"]``).
    """
    face = "top" if set_.upper() == "TOP" else "bottom"
    return _total_y(blocks, set_, scale) + gravity_at_face(mesh, unit_weight, face)


def compare_static(case: Any, problem: str, contact: ContactSettings,
                   mesh: tuple[int, int] | None = None, keep: Path | None = None,
                   length: float | None = None) -> ProblemComparison:
    """long-column or elastic uniaxial-strain: profiles, wall stresses and face forces."""
    from granucol.fem import problems as fp
    from granucol.fem import solve
    from granucol.fem.results import section_mean

    c = _elastic_case(case, problem, mesh)
    start = time.perf_counter()
    if problem == "long-column":
        L = length or DEFAULT_LONG_COLUMN_LENGTH
        setup = fp.long_column(c, length=L)
    else:
        L = length or fp.UNIAXIAL_LENGTH
        setup = fp.uniaxial_strain(c, model="elastic", length=L)
    result = solve(setup.problem, setup.path)
    result.raise_if_failed()
    seconds_g = time.perf_counter() - start
    system, step = result.system, result.last
    deck = export_problem(c, problem, "calculix", model="elastic", length=L, contact=contact)
    run = run_ccx(deck.text, keep=keep)
    blocks = parse_dat(run.dat)
    if abs(final_time(blocks) - 1.0) > 1e-9:
        raise RuntimeError(f"ccx stopped at step time {final_time(blocks):g} of 1")
    stress_c = ccx_stresses(blocks, system.mesh.n_elements)
    sec_g = section_mean(system, step.state.stress)
    sec_c = section_mean(system, stress_c)
    wall_g = _wall_stresses(system, step.state.stress)
    wall_c = _wall_stresses(system, stress_c)
    scale = float(deck.info.get("radial_scale", 1.0))
    tube = last_block(blocks, "total force", "TUBE_INNER").rows[0] * wedge_force_factor(scale)
    mesh_ = system.mesh
    area = np.pi * mesh_.radius**2
    gamma = float(c.material.unit_weight)
    load = FLOOR * abs(step.reactions["top"]) / area  # MPa: of the surcharge or platen stress
    normal = wall_total(system, step, "normal")
    p = problem
    out = [
        _profile(f"{p}: section mean sigma_z", sec_g["sigma_z_mean"], sec_c["sigma_z_mean"],
                 "MPa", "Gauss-point rows, worst row", load),
        _profile(f"{p}: wall sigma_r", wall_g["sigma_r"], wall_c["sigma_r"], "MPa",
                 "wall nodes (nodal stress recovery), worst node over the largest", load),
        _profile(f"{p}: wall tau", wall_g["tau"], wall_c["tau"], "MPa",
                 "wall nodes (nodal stress recovery), worst node over the largest",
                 FRICTION_FLOOR * float(np.max(np.abs(wall_g["sigma_r"])))),
        _scalar(f"{p}: wall normal force", normal, -tube[0], "N",
                "granucol: contact forces; ccx: reaction of the held tube layer", load * area),
        _scalar(f"{p}: wall friction force", wall_total(system, step, "friction"), tube[1], "N",
                "upward on the column", FRICTION_FLOOR * abs(normal)),
        _scalar(f"{p}: bottom reaction / area", step.reactions["bottom"] / area,
                face_reaction_y(blocks, "BOTTOM", mesh_, gamma, scale) / area, "MPa",
                "ccx: RF less the nodal gravity load of the face" if gamma else "", load),
    ]
    if problem == "uniaxial-strain":
        out.append(_scalar(f"{p}: loading-end sigma_z mean", step.reactions["top"] / area,
                           -face_reaction_y(blocks, "TOP", mesh_, gamma, scale) / area, "MPa",
                           floor=load))
    mesh_used = (system.mesh.nr, system.mesh.nz)
    return ProblemComparison(problem, out, seconds_g, run.seconds, mesh_used, deck.info)


def compare_mobilization(case: Any, contact: ContactSettings, mesh: tuple[int, int] | None = None,
                         keep: Path | None = None, steps: int = 20,
                         path: str = "proportional") -> ProblemComparison:
    """Elastic mobilization force: granucol's platen onset against ccx's end-of-step force.

    ``path="proportional"``: support, weight and platen ramped together (the
    CalculiX default); ``"granucol"``: support held, platen pushed past the
    onset (converges with ``contact.kind="surface-to-surface"``).
    """
    from granucol.fem.problems import mesh_from_case
    from granucol.mobilization import MOBILIZATION_MESH, fem_mobilization

    c = _elastic_case(case, "mobilization", mesh)
    start = time.perf_counter()
    g = fem_mobilization(c)
    seconds_g = time.perf_counter() - start
    deck = export_problem(c, "mobilization", "calculix", model="elastic", path=path,
                          steps=steps, contact=contact)
    run = run_ccx(deck.text, keep=keep)
    blocks = parse_dat(run.dat)
    if abs(final_time(blocks) - 1.0) > 1e-9:
        raise RuntimeError(f"ccx stopped at step time {final_time(blocks):g} of 1")
    area = np.pi * c.column.radius**2
    loaded = "TOP" if c.loading.direction == "down" else "BOTTOM"
    sign = -1.0 if loaded == "TOP" else 1.0
    mesh_ = mesh_from_case(c, c.column.length, MOBILIZATION_MESH)
    sigma_c = sign * face_reaction_y(blocks, loaded, mesh_, float(c.material.unit_weight),
                                     float(deck.info.get("radial_scale", 1.0))) / area
    end = ("the proportional ramp" if path == "proportional"
           else "the platen's travel, support held")
    out = [_scalar("mobilization: sigma_load (F_mob / area)", g.sigma_load, sigma_c, "MPa",
                   f"granucol: onset of sliding (platen, support held); ccx: end of {end}",
                   FLOOR * c.loading.support)]
    mesh_used = (g.mesh[0], g.mesh[1])
    return ProblemComparison("mobilization", out, seconds_g, run.seconds, mesh_used, deck.info)


def verify(case: Any, problems: tuple[str, ...] = ("long-column", "mobilization"),
           contact: ContactSettings | None = None,
           meshes: dict[str, tuple[int, int]] | None = None,
           keep: Path | None = None, path: str = "proportional") -> list[ProblemComparison]:
    """Run every requested comparison (raises :class:`CalculixMissing` without ccx).

    ``path``: the mobilization deck's loading path (:func:`compare_mobilization`).
    """
    ccx_executable()
    contact = contact or ContactSettings()
    out = []
    for p in problems:
        m = (meshes or {}).get(p)
        folder = keep / p if keep is not None else None
        if p == "mobilization":
            out.append(compare_mobilization(case, contact, m, folder, path=path))
        elif p in ("long-column", "uniaxial-strain"):
            out.append(compare_static(case, p, contact, m, folder))
        else:
            raise InputError(f"must be long-column, uniaxial-strain or mobilization, got {p!r}",
                             field="problems")
    return out
