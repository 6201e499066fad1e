"""The LAMMPS commands of a column, as text: one source for the live session
(:class:`granucol.dem.column.Column`) and the exported input scripts (``dem export``).

Every function returns commands in LAMMPS ``units si`` (m, kg, N, s) from granucol's
parameters (mm, N, MPa); nothing here runs LAMMPS.

The tube is ``fix wall/gran/region`` on a ``region cylinder`` along z, inside (``side
in``). Its motion along the axis is the region's ``move`` by an equal-style variable: the
wall's contact velocity is the region's velocity (LAMMPS takes it from the change of the
displacement over a step), so a tube sliding at a constant speed is the same wall as the
``zcylinder ... shear z`` of ``fix wall/gran`` (same contact forces to the last digit on a
grain rolling along it), without that style.
"""

from __future__ import annotations

import numpy as np

from granucol.dem.bodies import DISC, GRAIN, PLATE
from granucol.dem.engine import GRAVITY, MM
from granucol.dem.params import DemParameters

#: steps between load balancing of the slabs along z (several ranks only)
BALANCE_EVERY = 1000
#: steps between the samples of the averaged forces: every step's reductions cost 10 % of a
#: push (4.23e6 against 3.84e6 particle-steps/s, 773 grains), every fifth's nothing measurable
AVERAGE_SAMPLE = 5


def hooke(p: DemParameters, mu: float, rolling: float = 0.0) -> str:
    """The contact law (grains and walls): Hookean normal, linear history tangential; with
    ``rolling`` > 0 a rolling resistance (``rolling sds``: a spring of the tangential
    stiffness on the relative rolling displacement, undamped, slipping at ``rolling`` times
    the normal force, i.e. a torque of at most rolling Fn R_eff)."""
    kn = p.stiffness * 1e3  # N/mm -> N/m
    kt = p.tangential_stiffness * 1e3
    roll = f" rolling sds {kt:.8g} 0.0 {rolling:.8g}" if rolling > 0 else ""
    return (
        f"hooke {kn:.8g} {p.restitution:.8g} tangential linear_history {kt:.8g} 1.0 "
        f"{mu:.8g}{roll} damping coeff_restitution"
    )


def box(data_file: str, ranks: int | str = 1) -> str:
    """Units, atom style and the atoms of ``data_file``; on several ranks the box is cut
    into ``ranks`` slabs along the column's axis (``processors 1 1 N``; ``"*"``: as many
    as the job has ranks)."""
    slabs = f"processors 1 1 {ranks}\n" if ranks != 1 else ""
    return (
        f"units si\natom_style sphere\natom_modify map array\nboundary f f f\n"
        f"newton off\ncomm_modify vel yes\n{slabs}read_data {data_file}\n"
    )


def contacts(p: DemParameters, dt: float | str) -> str:
    """Neighbour lists, the grain contact law, the groups, time integration and gravity
    (``dt`` in s, or a LAMMPS expression such as ``"${timestep_s}"``)."""
    dt = dt if isinstance(dt, str) else f"{dt:.8g}"
    return f"""
neighbor {0.2 * p.d_max * MM:.8g} bin
neigh_modify delay 0 every 1 check yes
pair_style granular
pair_coeff * * {hooke(p, p.particle_friction, p.rolling_friction)}
group grains type {GRAIN}
group plate type {PLATE}
group disc type {DISC}
timestep {dt}
fix integrate grains nve/sphere
fix gravity grains gravity {GRAVITY} vector 0 0 -1
variable zero equal 0.0
thermo_modify lost ignore
"""


def balance(ranks: int) -> str:
    """Slabs of equal atom counts along z, kept so while the grains settle (several ranks)."""
    if ranks <= 1:
        return ""
    return (
        f"balance 1.05 shift z 20 1.02\n"
        f"fix balance all balance {BALANCE_EVERY} 1.05 shift z 20 1.02\n"
    )


def plane(p: DemParameters) -> str:
    """The bottom: a flat wall at z = 0 (its force on the grains ``f_bottom[4]``)."""
    return (
        f"fix bottom grains wall/gran granular {hooke(p, p.wall_friction)} zplane 0.0 NULL "
        f"contacts\n"
    )


def tube(
    p: DemParameters, velocity_mm_s: float = 0.0, since: float = 0.0, motion: str | None = None
) -> str:
    """The tube of radius R, moving along its axis at ``velocity_mm_s`` (+ up) from the
    simulated time ``since`` (s) on, or by ``motion`` (a LAMMPS expression of its
    displacement, m); its force on each grain ``f_tube[2:4]``."""
    move = head = ""
    if motion is None and velocity_mm_s:
        motion = f"{velocity_mm_s * MM:.10g}*(time-{since:.10g})"
    if motion is not None:
        move = " move NULL NULL v_tube_z"
        head = f"variable tube_z equal {motion}\n"
    return (
        f"{head}region tube cylinder z 0 0 {p.radius * MM:.10g} INF INF side in{move} "
        f"units box\nfix tube grains wall/gran/region granular "
        f"{hooke(p, p.wall_friction)} region tube contacts\n"
    )


def tube_removed(moving: bool) -> str:
    """Undo :func:`tube` (its wall contacts are lost); ``moving``: it had a motion."""
    tail = "variable tube_z delete\n" if moving else ""
    return f"unfix tube\nregion tube delete\n{tail}"


def id_ranges(ids: np.ndarray) -> str:
    """Atom ids as LAMMPS ranges ("1:40 52 60:71"), for ``group ID id ...``."""
    ids = np.unique(np.asarray(ids, int))
    if not len(ids):
        return ""
    breaks = np.nonzero(np.diff(ids) != 1)[0]
    starts = np.concatenate([[ids[0]], ids[breaks + 1]])
    ends = np.concatenate([ids[breaks], [ids[-1]]])
    return " ".join(str(a) if a == b else f"{a}:{b}" for a, b in zip(starts, ends, strict=True))


def probes(top_ids: np.ndarray, bottom_ids: np.ndarray) -> str:
    """Global quantities every sample reads, reduced over all ranks by LAMMPS: the kinetic
    energy of the grains, their weight and momentum (group functions),
    the mean heights of the marked top and bottom grains and of the plate, and the largest
    per-atom overlap ``d_overlap`` (filled by each rank for its own atoms)."""
    text = """
compute ke grains ke
variable grain_mass equal mass(grains)
variable grain_momentum equal vcm(grains,z)*mass(grains)
compute zplate plate reduce ave z
fix overlap_store all property/atom d_overlap
variable overlap atom d_overlap
compute overlap all reduce max v_overlap
"""
    for name, ids in (("top", top_ids), ("bottom", bottom_ids)):
        ranges = id_ranges(ids)
        text += f"group {name} id {ranges}\n" if ranges else f"group {name} empty\n"
        text += f"compute z{name} {name} reduce ave z\n"
    return text


def averages(
    every: int,
    plane: bool,
    plate: bool,
    disc: bool,
    file: str | None = None,
    sample: int | None = None,
) -> str:
    """``fix averages``: the forces on the grains of the tube, the bottom plane, the plate
    and the disc (``v_zero`` for what is not there) and the sum of all forces on them,
    averaged over each output interval of ``every`` steps, sampled every ``sample`` steps
    (default :data:`AVERAGE_SAMPLE`; a divisor of ``every``). The grains' forces are one
    reduction per sample (``compute fgrains``: one sum over the ranks for the three)."""
    sample = max(1, min(AVERAGE_SAMPLE if sample is None else sample, every))
    while every % sample:
        sample -= 1
    grains = "f_tube[4] f_bottom[4] fz" if plane else "f_tube[4] fz"
    last = 3 if plane else 2
    terms = [
        "c_fgrains[1]",
        "c_fgrains[2]" if plane else "v_zero",
        "c_fplate" if plate else "v_zero",
        "c_fdisc" if disc else "v_zero",
        f"c_fgrains[{last}]",
    ]
    out = f' file {file} format " %.15g"' if file else ""
    return (
        f"compute fgrains grains reduce sum {grains}\n"
        f"fix averages all ave/time {sample} {every // sample} {every} {' '.join(terms)}{out}\n"
    )


def averages_removed() -> str:
    """Undo :func:`averages` (before a wall it reads is taken away or replaced)."""
    return "unfix averages\nuncompute fgrains\n"
