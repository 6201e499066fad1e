"""``dem export``: the mobilization test as LAMMPS input scripts for a cluster.

The folder holds what a cluster needs to run the test with LAMMPS alone (no granucol on
the nodes): ``pour.data`` (the grains of the case's seed on their loose lattice, as the fill
starts them), ``in.fill`` (the fill: settle, cut to the column length, the packing fraction
of the bulk, the solid density from it, settle again; writes ``packing.data`` and
``packing.vars``), ``in.push`` (the history and the push of ``loading.direction``, the
stages of :mod:`granucol.dem.mobilize_test` as LAMMPS loops; writes ``stages.txt``,
``push-forces.txt`` and ``push-state.txt``), ``job.slurm`` (``srun lmp -in ...``),
``run-local.sh`` (the same with ``mpiexec``) and ``manifest.json`` (what ``dem collect``
needs to read the outputs back). With a packing given, ``packing.data`` and ``packing.vars``
are written here and the job runs only the push.

The commands are those of the live session (:mod:`granucol.dem.deck`), with the decisions
granucol takes in Python between blocks written as LAMMPS ``if``/``jump`` loops on group
functions (a stage ends when the kinetic energy of the grains falls below 1e-4 of their
weight times d, or at its longest time). The push runs to its full travel
(``max_displacement``) rather than stopping once F_mob is decided: ``dem collect`` applies
the same F_mob rule to the record. The largest overlap is LAMMPS's: the tube and bottom
overlaps exactly, a contact's as its normal force over kn (``compute pair/local force``,
which includes the damping force, exact at rest).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from granucol.dem import deck
from granucol.dem.bodies import DISC, PLATE, hex_disc
from granucol.dem.column import QUASI_STATIC_SKIN
from granucol.dem.engine import GRAVITY, MM, write_data_file
from granucol.dem.params import DemParameters

EVERY = 200  # steps per output, as the live session's blocks
#: the push's stopping rule (granucol.dem.mobilize_test and granucol.dem.plateau)
KEEP_PACE, STICK_SLIP, PLATEAU_TRAVEL, PLATEAU_RISE = 0.8, 0.005, 0.5, 0.02
SETTLE = 1e-4  # kinetic energy over weight x d of a settled column


def relax(name: str, p: DemParameters, max_time: float, min_time: float) -> str:
    """Blocks of EVERY steps until settled (after ``min_time`` s) or ``max_time`` s."""
    elapsed = "$(time-v_relax_t0)"
    settled = f"$(ke(grains)-{SETTLE:g}*mass(grains)*{GRAVITY}*{p.diameter * MM:.10g})"
    return f"""variable relax_t0 equal $(time)
run {EVERY} post no
label {name}
if "{elapsed} >= {max_time:g} || ({elapsed} >= {min_time:g} && {settled} < 0)" then &
  "jump SELF {name}_done"
run {EVERY} pre no post no
jump SELF {name}
label {name}_done
"""


def stage(name: str, top_force: str) -> str:
    """One line of stages.txt: the stage, its top force (N) and the averaged forces."""
    values = " ".join(f"$(f_averages[{k}]:%.15g)" for k in range(1, 6))
    return (
        f'print "stage {name} {top_force} {values} $(c_zbottom/{MM}:%.15g) '
        f'$(time:%.15g)" append stages.txt screen no\n'
    )


def probes(p: DemParameters, plane: bool) -> str:
    """What push-state.txt records at every output, reduced over all ranks; the overlap
    there is the walls' (the contacts' by :func:`contact_overlap`, at the end)."""
    plane_gap = (
        "variable plane_gap atom radius-z\ncompute plane_overlap grains reduce max v_plane_gap\n"
        if plane
        else ""
    )
    worst = "c_tube_overlap"
    if plane:
        worst = f"ternary({worst}>c_plane_overlap,{worst},c_plane_overlap)"
    return f"""compute ke grains ke
variable momentum equal vcm(grains,z)*mass(grains)
compute zplate plate reduce ave z
compute ztop top reduce ave z
compute zbottom bottom reduce ave z
variable tube_gap atom sqrt(x*x+y*y)+radius-{p.radius * MM:.10g}
compute tube_overlap grains reduce max v_tube_gap
{plane_gap}variable overlap equal {worst}
variable weight equal mass(grains)*{GRAVITY}
thermo_style custom step time c_ke c_ztop c_zbottom c_zplate
thermo 0
"""


def contact_overlap(p: DemParameters) -> str:
    """The largest contact overlap at the end of the push, as its normal force over kn:
    ``compute pair/local force`` calls the pair style's ``single()``, which changes a sliding
    contact's tangential history (a fill read so at every block settles looser: phi 0.507
    against 0.520), so it is read once, after the last output."""
    return (
        "compute pairs all pair/local force\ncompute pair_max all reduce max c_pairs "
        "inputs local\nthermo_style custom step c_pair_max\nrun 0 post no\n"
        f'print "contacts $(c_pair_max/{p.stiffness * 1e3:.10g}:%.15g)" append stages.txt '
        "screen no\n"
    )


def _data_box(p: DemParameters, z: np.ndarray, bottom: float, top: float) -> tuple:
    half = (p.radius + 2 * p.diameter) * MM
    return (-half, half, -half, half, bottom * MM, top * MM)


def pour(p: DemParameters, folder: Path) -> dict:
    """pour.data: the grains of the fill's start (granucol.dem.packing.fill), and its numbers."""
    from granucol.dem.packing import (
        _DENSITY_PER_UNIT_WEIGHT,
        PHI_GUESS,
        grains_for,
        initial_positions,
    )

    rng = np.random.default_rng(p.seed)
    count = grains_for(p, p.length)
    x, diameters = initial_positions(p, count, rng)
    density = p.unit_weight * _DENSITY_PER_UNIT_WEIGHT / PHI_GUESS
    box = _data_box(p, x[:, 2], -2 * p.diameter, float(x[:, 2].max()) + 4 * p.diameter)
    write_data_file(
        folder / "pour.data",
        x * MM,
        diameters * MM,
        np.full(count, density),
        np.ones(count, int),
        box,
    )
    fall = math.sqrt(2 * float(x[:, 2].max()) * MM / GRAVITY)
    return {"poured": count, "density": density, "fall": fall, "timestep": p.timestep(density)}


def fill_script(p: DemParameters, start: dict) -> str:
    """in.fill: granucol.dem.packing.fill as LAMMPS commands."""
    from granucol.dem.packing import _DENSITY_PER_UNIT_WEIGHT

    dmax, area = p.d_max * MM, p.area * MM**2
    gamma = p.unit_weight * _DENSITY_PER_UNIT_WEIGHT
    clip = "ternary((z+radius-{0})<0,0,ternary((z+radius-{0})>2*radius,2*radius,z+radius-{0}))"
    walls = deck.balance(2) + deck.plane(p) + deck.tube(p)
    low = (
        f"{1.5 * dmax:.10g}"  # the slab of packing_fraction: d_max .. max(top - 2 d_max, 1.5 d_max)
    )
    slab_hi = f"ternary(c_surface-{2 * dmax:.10g}>{low},c_surface-{2 * dmax:.10g},{low})"
    return f"""# granucol dem export: the fill (seed {p.seed}, {start["poured"]} grains poured)
{deck.box("pour.data", "*")}{deck.contacts(p, start["timestep"])}{walls}
group top empty
group bottom empty
{probes(p, True)}{deck.averages(EVERY, True, False, False)}
velocity grains create 1e-4 {p.seed} dist gaussian mom yes rot no
{relax("settle", p, 3.0, 1.5 * start["fall"])}
region above block INF INF INF INF {(p.length - 0.5 * p.diameter) * MM:.10g} INF units box
group above region above
group above_grains intersect above grains
delete_atoms group above_grains compress no
group above delete
group above_grains delete
region above delete
variable surface atom z+radius
compute surface grains reduce max v_surface
thermo_style custom step time c_surface
run 0 post no
variable slab_hi equal $({slab_hi})
variable hlo atom {clip.format(f"{dmax:.10g}")}
variable hhi atom {clip.format("v_slab_hi")}
variable cap atom PI*(v_hlo^2*(3*radius-v_hlo)-v_hhi^2*(3*radius-v_hhi))/3
variable solid atom 4*PI*radius^3/3
compute slab grains reduce sum v_cap
compute solid grains reduce sum v_solid
thermo_style custom step time c_slab c_solid
run 0 post no
variable phi equal $(c_slab/({area:.10g}*(v_slab_hi-{dmax:.10g})):%.15g)
variable density equal $({gamma:.10g}/v_phi:%.15g)
variable height equal $(c_solid/(v_phi*{area:.10g})/{MM}:%.15g)
set group grains density ${{density}}
{relax("settle_again", p, 1.5, 0.05)}
thermo_style custom step time c_surface
run 0 post no
write_data packing.data nocoeff nofix
print "variable density equal ${{density}}" file packing.vars screen no
print "variable phi equal ${{phi}}" append packing.vars screen no
print "variable height equal ${{height}}" append packing.vars screen no
print "variable poured equal {start["poured"]}" append packing.vars screen no
print "variable fill_steps equal $(step)" append packing.vars screen no
"""


def packing_files(packing, p: DemParameters, folder: Path, poured: int | None = None) -> None:
    """packing.data and packing.vars of a packing granucol holds (a fill done here)."""
    n = packing.particles
    z = packing.positions[:, 2]
    box = _data_box(p, z, -2 * p.diameter, float(z.max()) + 4 * p.diameter)
    write_data_file(
        folder / "packing.data",
        packing.positions * MM,
        packing.diameters * MM,
        np.full(n, packing.solid_density),
        np.ones(n, int),
        box,
    )
    lines = [
        f"variable density equal {packing.solid_density:.15g}",
        f"variable phi equal {packing.packing_fraction:.15g}",
        f"variable height equal {packing.height:.15g}",
        f"variable poured equal {poured or packing.info.get('grains_poured', n)}",
        f"variable fill_steps equal {packing.info.get('steps', 0)}",
    ]
    (folder / "packing.vars").write_text("\n".join(lines) + "\n")


def bodies(kind: int, p: DemParameters, z_expr: str) -> tuple[str, int]:
    """create_atoms lines of the plate (d spheres) or the disc (d/2 spheres) at z_expr (m)."""
    size = p.diameter if kind == PLATE else 0.5 * p.diameter
    spots = hex_disc(p.radius, size) * MM
    lines = [
        f"create_atoms {kind} single {x:.10g} {y:.10g} ${{{z_expr}}} units box" for x, y in spots
    ]
    lines.append(f"set type {kind} diameter {size * MM:.10g}")
    lines.append(f"set type {kind} density ${{density}}")
    return "\n".join(lines) + "\n", len(spots)


_UNDO_PLATE = {
    "dead": "unfix plate_force\nunfix plate_fix\nunfix plate_move\n",
    "moving": "unfix plate_push\n",
    "none": "",
}


def plate_force(force: str, n: int, mode: str) -> str:
    """The plate as a dead load of ``force`` N (+ up, a LAMMPS expression), replacing
    what it was (``mode``), as Column.set_plate_force."""
    return (
        f"{_UNDO_PLATE[mode]}fix plate_move plate nve\n"
        f"fix plate_force plate aveforce NULL NULL $(({force})/{n}:%.15g)\n"
        f"fix plate_fix plate setforce 0.0 0.0 NULL\n"
    )


def plate_move(velocity: str, mode: str) -> str:
    """The plate as a piston at ``velocity`` m/s, as Column.move_plate."""
    return (
        f"{_UNDO_PLATE[mode]}velocity plate set 0.0 0.0 0.0\n"
        f"fix plate_push plate move linear 0.0 0.0 {velocity}\n"
    )


def _bodies(p: DemParameters, push: dict) -> tuple[str, int, int]:
    """The plate above the highest grain, the disc below the lowest (Column's bodies)."""
    d = p.diameter * MM
    if not (push["plate"] or push["disc"]):
        return "", 0, 0
    text = (
        "variable surface atom z+radius\nvariable underside atom z-radius\n"
        "compute surface all reduce max v_surface\ncompute underside all reduce min "
        "v_underside\nthermo_style custom step c_surface c_underside\nrun 0 post no\n"
        f"variable z_plate equal $(c_surface+{0.52 * d:.10g})\n"
        f"variable z_disc equal $(c_underside-{0.25 * d:.10g})\n"
        "thermo_style custom step\nuncompute surface\nuncompute underside\n"
    )
    n_plate = n_disc = 0
    lines = ""
    if push["plate"]:
        plate, n_plate = bodies(PLATE, p, "z_plate")
        lines += plate
    if push["disc"]:
        disc, n_disc = bodies(DISC, p, "z_disc")
        lines += disc
    push["files"]["bodies.in"] = lines  # an include: the loops' jumps rewind in.push only
    return text + "include bodies.in\n", n_plate, n_disc


def _setup(p: DemParameters, push: dict) -> tuple[str, int, int]:
    """in.push up to the history: the packing, the box, the plate and disc, contacts, walls,
    the marked end grains, the probes and the push speed."""
    d = p.diameter * MM
    low = (
        f"-(v_max_displacement+{4 * p.diameter:.10g})"
        if push["disc"]
        else (f"{-2 * p.diameter:.10g}")
    )
    text = f"""# granucol dem export: the push ({push["direction"]})
{deck.box("packing.data", "*")}include packing.vars
velocity all set 0.0 0.0 0.0
variable max_displacement equal $({push["max_displacement"]}:%.15g)
change_box all z final $(({low})*{MM}) $(bound(all,zmax)+{6 * d:.10g}) units box
"""
    body, n_plate, n_disc = _bodies(p, push)
    text += body
    mass = f"v_density*PI/6*{p.d_min * MM:.10g}^3"  # DemParameters.timestep
    text += f"variable timestep_s equal $(PI*sqrt(0.5*{mass}/{p.stiffness * 1e3:.10g})/25:%.8g)\n"
    text += deck.contacts(p, "${timestep_s}") + deck.balance(2)
    text += f"neighbor {QUASI_STATIC_SKIN * p.d_max * MM:.8g} bin\n"  # as the live push
    text += (deck.plane(p) if not push["disc"] else "") + deck.tube(p)
    pairs = ([f"{PLATE} {PLATE}"] if push["plate"] else []) + (
        [f"{DISC} {DISC}", f"{PLATE} {DISC}"] if push["disc"] else []
    )
    text += "".join(f"neigh_modify exclude type {pair}\n" for pair in pairs)
    text += f"""region top_r block INF INF INF INF $(bound(grains,zmax)-{2 * d:.10g}) INF units box
region bottom_r block INF INF INF INF INF $(bound(grains,zmin)+{2 * d:.10g}) units box
group top_r region top_r
group top intersect top_r grains
group bottom_r region bottom_r
group bottom intersect bottom_r grains
"""
    if push["plate"]:
        text += (
            "fix plate_store plate store/force\ncompute fplate plate reduce sum "
            "f_plate_store[3]\n" + plate_force("0.0", n_plate, "none")
        )
    if push["disc"]:
        text += (
            "fix disc_store disc store/force\ncompute fdisc disc reduce sum "
            "f_disc_store[3]\nvelocity disc set 0.0 0.0 0.0\n"
            "fix disc_hold disc move linear 0.0 0.0 0.0\n"
        )
    text += probes(p, not push["disc"])
    text += deck.averages(EVERY, not push["disc"], push["plate"], push["disc"])
    if push["speed"]:
        text += f"variable speed equal {push['speed'] * MM:.15g}\n"
    else:  # granucol.dem.mobilize_test.default_speed
        rate = f"{push['inertial_number']:.15g}*sqrt({push['pressure']:.15g}/v_density)"
        text += f"variable speed equal $({rate}:%.15g)\n"
    return text, n_plate, n_disc


def _record(p: DemParameters, plane: bool, plate: bool, disc: bool, push: dict) -> str:
    """The push: its outputs, its start, then blocks (push.loop) until the force has not
    risen by more than PLATEAU_RISE over PLATEAU_TRAVEL d of push while the far end kept
    pace with the push (its slip at least KEEP_PACE of it, to STICK_SLIP d), or to the full
    travel. ``dem collect`` reads F_mob and the onset from the record by granucol's rules;
    the record covers them (F_mob's plateau starts no later than where this one does)."""
    d = p.diameter * MM
    if push["direction"] == "down":  # the plate pushes down; the bottom grains follow
        piston, slip = "f_averages[3]", "(v_push_z0-c_zbottom)"
        z0 = "$(c_zbottom)"
    else:  # the tube slides down; the top (the plate if there is one) rises with the grains
        top = "c_zplate" if plate else "c_ztop"
        piston, slip = "f_averages[2]", f"({top}-v_push_z0+v_push_u)"
        z0 = f"$({top})"
    since = "(v_push_u-v_ref_u)"
    calm = (
        f"($({since}) >= {PLATEAU_TRAVEL * d:.10g} && $({slip}-v_ref_s) >= "
        f"$({KEEP_PACE}*{since}-{STICK_SLIP * d:.10g})) || "
        f"$(v_push_u) >= $(v_max_displacement*{MM})"
    )
    reference = (
        f'"variable ref_f equal $({piston})" "variable ref_u equal $(v_push_u)" '
        f'"variable ref_s equal $({slip})"'
    )
    push["files"]["push.loop"] = (
        f"label block\nrun {EVERY} pre no post no\n"
        f'if "$({piston}) > $({1 + PLATEAU_RISE:g}*v_ref_f)" then {reference}\n'
        f'if "{calm}" then "jump SELF push_end"\n'
        "jump SELF block\nlabel push_end\n"
    )
    return (
        deck.averages(EVERY, plane, plate, disc, "push-forces.txt")
        + "variable now equal time\n"
        + f"fix state all ave/time {EVERY} 1 {EVERY} v_now v_momentum c_ke c_zplate c_ztop "
        f'c_zbottom v_overlap v_weight file push-state.txt format " %.15g"\n'
        + 'print "push $(time:%.15g) $(c_ztop:%.15g) $(c_zbottom:%.15g) '
        '$(c_zplate:%.15g) $(v_momentum:%.15g) $(v_speed:%.15g) $(dt:%.15g)" '
        "append stages.txt screen no\n"
        f"variable push_z0 equal {z0}\nvariable push_t0 equal $(time)\n"
        "variable push_u equal v_speed*(time-v_push_t0)\n"
        f"run {EVERY}\n"
        f"variable ref_f equal $({piston})\nvariable ref_u equal $(v_push_u)\n"
        f"variable ref_s equal $({slip})\n"
        "include push.loop\n"
        'print "done $(step)" append stages.txt screen no\n' + contact_overlap(p)
    )


def _history_up(p: DemParameters, push: dict, n_plate: int) -> str:
    text = ""
    area = p.area
    if push["plate"]:
        for name, stress in push["stages"]:
            label = name.replace(" ", "_")
            text += plate_force(f"-{stress * area:.15g}", n_plate, "dead")
            text += relax(label, p, 0.5, 0.05) + stage(label, f"{stress * area:.15g}")
    else:
        text += relax("rest", p, 0.2, 0.02)
    text += deck.averages_removed() + deck.tube_removed(False)
    text += "variable tube_since equal $(time)\n"
    text += deck.tube(p, motion="-v_speed*(time-v_tube_since)")
    return text + _record(p, True, push["plate"], False, push)


def _history_down(p: DemParameters, push: dict, n_plate: int, n_disc: int) -> str:
    area, d = p.area, p.diameter
    layer = f"ternary(v_height>{d:.10g},v_height,{d:.10g})"  # seating_force: one layer
    text = f"variable seat equal $(mass(grains)*{GRAVITY}/{layer}*{d:.10g}:%.15g)\n"
    text += plate_force("-v_seat", n_plate, "dead")
    text += relax("seat", p, 0.3, 0.03) + stage("seat", "${seat}")
    preload = push["preload"] * area
    if preload > 0:
        residual = (1.0 - push["release"]) * preload
        text += plate_force(f"-{preload:.15g}", n_plate, "dead")
        text += relax("preload", p, 0.5, 0.05) + stage("preload", f"{preload:.15g}")
        text += plate_force(
            f"-ternary({residual:.15g}>v_seat,{residual:.15g},v_seat)", n_plate, "dead"
        )
        text += relax("release", p, 0.5, 0.05) + stage("release", f"{residual:.15g}")
    text += "variable before_bottom equal $(c_zbottom)\n" + plate_move("0.0", "dead")
    if push["disc"]:
        force = push["support"] * area
        text += (
            "unfix disc_hold\nfix disc_move disc nve\n"
            f"fix disc_force disc aveforce NULL NULL {force / n_disc:.15g}\n"
            "fix disc_fix disc setforce 0.0 0.0 NULL\n"
        )
        text += relax("support", p, 0.3, 0.03) + stage("support", "$(f_averages[3]:%.15g)")
    else:
        text += deck.averages_removed() + "unfix bottom\n"
        text += deck.averages(EVERY, False, True, False)
        text += relax("bottom_removed", p, 0.3, 0.05)
        text += stage("bottom_removed", "$(f_averages[3]:%.15g)")
        settled = f"ke(grains)-{SETTLE:g}*mass(grains)*{GRAVITY}*{d * MM:.10g}"
        text += (
            f'if "$(v_before_bottom-c_zbottom) >= {0.5 * d * MM:.10g} || $({settled}) '
            '>= 0" then "print \'held 0\' append stages.txt screen no" "quit 0"\n'
        )
    text += plate_move("$(-v_speed)", "moving")
    return text + deck.averages_removed() + _record(p, not push["disc"], True, push["disc"], push)


def push_script(p: DemParameters, push: dict) -> tuple[dict[str, str], int, int]:
    """in.push (granucol.dem.mobilize_test's history and push as LAMMPS commands) and the
    files it includes, by name; with the number of plate and disc spheres."""
    push = {**push, "files": {}}
    text, n_plate, n_disc = _setup(p, push)
    text += 'print "# granucol dem export stages" file stages.txt screen no\n'
    if push["direction"] == "up":
        text += _history_up(p, push, n_plate)
    else:
        text += _history_down(p, push, n_plate, n_disc)
    return {"in.push": text, **push["files"]}, n_plate, n_disc


def write_manifest(folder: Path, manifest: dict) -> None:
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
