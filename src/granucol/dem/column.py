"""A granular column in a tube as a LAMMPS session: grains, walls, a rigid plate.

Geometry (SI inside LAMMPS, mm outside): the tube axis is z, up; gravity
points down. Grains are atom type 1; a rigid plate (a disc of spheres
moved as one body by ``fix aveforce``, the dead weight on top of the
column, or moved at a constant speed by ``fix move``: the top piston) is
type 2; a rigid bottom disc of half-size spheres (held fixed, then by a
constant force: the support of the top push) is type 3. The bottom is a
flat ``wall/gran`` plane at z = 0 unless the disc replaces it. The
tube is ``fix wall/gran/region`` on a cylinder region moving along its axis
(:func:`granucol.dem.deck.tube`): pushing a column from the bottom with the
tube fixed is the same motion, seen from the piston, as the tube moving down
past a fixed bottom (Galilean invariance), so the piston is the fixed bottom
plane and the contact history of the bottom is never lost.

Contacts: ``pair_style granular`` with ``hooke`` normal, ``linear_history``
tangential (kt = 2/7 kn) and ``coeff_restitution`` damping, the same model
for the walls with the wall friction; ``gran/hooke/history`` is avoided
(LAMMPS documents a tangential-friction bug in it for 28Mar23 - Jun26).

Forces are read per wall from the ``contacts`` per-atom arrays of the
wall fixes and from ``fix store/force`` on the plate, averaged over each
output interval with ``fix ave/time`` (sampled every ``deck.AVERAGE_SAMPLE``
steps; read from memory, never a file).

MPI: on N ranks (``mpiexec -n N``, :mod:`granucol.dem.ranks`) the box is cut into N
slabs along the axis, balanced by atom count; every rank runs the same commands. What a
sample reads is reduced over the ranks by LAMMPS (computes, group functions), the largest
overlap is found by each rank for its own atoms against its own and ghost atoms, and the
grains' state is gathered from all ranks in atom-id order (:class:`granucol.dem.engine.
Session`). The commands are those of :mod:`granucol.dem.deck`.

A block of ``output_every`` steps is one ``run``; a sample reads a few global numbers and
the largest overlap (:func:`local_overlap`, the one number computed in Python: the
contact force of ``compute pair/local`` over kn would be LAMMPS's, but its ``single()``
calls change the sliding contacts' tangential history and so the run: a 30 mm fill of
the 12 mm tube measured that way every block settled to phi = 0.507 instead of 0.520); a
relaxation runs up to
:data:`RELAX_CHUNK` blocks per call, stopped by LAMMPS (``fix halt``) at the end of the
first block whose grains are at rest (before its ``min_time``, blocks up to it). ``skin``
(of the largest grain diameter) sets the neighbour skin: 0.2 for a fill, whose grains
fall, :data:`QUASI_STATIC_SKIN` for the pushes (lists as rarely rebuilt, fewer pairs).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granucol.dem import deck
from granucol.dem.bodies import DISC, GRAIN, PLATE, column_atoms
from granucol.dem.engine import GRAVITY, MM, Session, write_data_file
from granucol.dem.params import DemParameters

hooke = deck.hooke
#: blocks a relaxation runs per LAMMPS call (stopped earlier by fix halt once at rest)
RELAX_CHUNK = 10
#: neighbour skin of the quasi-static tests, a fraction of the largest grain diameter
QUASI_STATIC_SKIN = 0.05


@dataclass
class Packing:
    """Grains at rest in the tube (mm, kg/m^3), without contact history."""

    positions: np.ndarray
    diameters: np.ndarray
    solid_density: float
    height: float
    packing_fraction: float
    seed: int
    info: dict = field(default_factory=dict)

    @property
    def particles(self) -> int:
        return len(self.diameters)

    @property
    def masses_kg(self) -> np.ndarray:
        return self.solid_density * math.pi / 6.0 * (self.diameters * MM) ** 3

    @property
    def weight(self) -> float:
        """N."""
        return float(self.masses_kg.sum() * GRAVITY)

    def bulk_unit_weight(self, radius: float) -> float:
        """N/mm^3: weight over the volume of the column of height ``height``."""
        return self.weight / (math.pi * radius**2 * self.height)

    def below(self, height: float) -> Packing:
        """The grains whose centres lie below ``height`` (the top of the column removed)."""
        keep = self.positions[:, 2] <= height
        return Packing(self.positions[keep], self.diameters[keep], self.solid_density,
                       height, self.packing_fraction, self.seed, dict(self.info))


@dataclass
class Sample:
    """Forces on the grains averaged over one output interval (N, +z up) and the state."""

    time: float
    tube: float
    bottom: float
    plate: float
    top: float
    total: float
    weight: float
    momentum_rate: float
    kinetic_energy: float
    max_overlap: float  # over the mean diameter
    top_z: float  # mm: mean height of the marked top grains (or the plate)
    disc: float = 0.0  # the bottom disc on the grains
    bottom_z: float = 0.0  # mm: mean height of the marked bottom grains
    piston_z: float = 0.0  # mm: mean height of the plate (0 without one)


def _end_ids(positions: np.ndarray, depth: float) -> tuple[np.ndarray, np.ndarray]:
    """LAMMPS ids of the grains within ``depth`` (mm) of the top and of the bottom grain."""
    z0 = positions[:, 2] if len(positions) else np.zeros(0)
    cut = (z0.max() - depth) if len(z0) else 0.0
    low = (z0.min() + depth) if len(z0) else 0.0
    return np.nonzero(z0 >= cut)[0] + 1, np.nonzero(z0 <= low)[0] + 1


class Column:
    """Grains in the tube with a bottom plane (or a bottom disc); optionally a top plate."""

    def __init__(self, params: DemParameters, positions: np.ndarray, diameters: np.ndarray,
                 solid_density: float, *, plate: bool = False, disc: bool = False,
                 output_every: int = 200, threads: int = 1, box_top: float | None = None,
                 box_bottom: float | None = None, top_grains: float = 2.0,
                 skin: float | None = None):
        self.p = params
        self.solid_density = solid_density
        self.output_every = int(output_every)
        self.dt = params.timestep(solid_density)
        d = params.diameter
        self.has_plate, self.has_disc, self.has_plane = plate, disc, not disc
        self.n_grains = len(diameters)
        x, dia, types, self.n_plate, self.n_disc = column_atoms(params, positions, diameters,
                                                               plate, disc)
        top = box_top if box_top is not None else float(x[:, 2].max()) + 4 * d
        bottom = -2 * d if box_bottom is None else box_bottom
        half = params.radius + 2 * d
        box = (-half * MM, half * MM, -half * MM, half * MM, bottom * MM, top * MM)
        self.session = Session(threads=threads)
        self._read_data(x, dia, np.full(len(dia), solid_density), types, box)
        self._define_contacts()
        if skin is not None:
            self.session(f"neighbor {skin * params.d_max * MM:.8g} bin")
        if self.has_plane:
            self._define_plane()
        self.tube_velocity = 0.0
        self._define_tube(0.0)
        exclude = []
        if plate:
            exclude.append(f"{PLATE} {PLATE}")
            self._define_plate()
        if disc:
            exclude += [f"{DISC} {DISC}", f"{PLATE} {DISC}"]
            self._define_disc()
        for pair in exclude:
            self.session(f"neigh_modify exclude type {pair}")
        self.top_ids, self.bottom_ids = _end_ids(positions, top_grains * d)
        self.session(deck.probes(self.top_ids, self.bottom_ids))
        # a run ends at the first block end whose kinetic energy is below settle_below
        # (J; -1, never, outside a relaxation): blocks end where the runs end anyway
        self.session(f"variable settle_below equal -1\nvariable settle equal c_ke<v_settle_below"
                     f"\nfix settle all halt {self.output_every} v_settle > 0.5 error soft "
                     f"message no")
        self.session(deck.balance(self.session.size))
        self._define_averages()
        self.weight = self.session.variable("grain_mass") * GRAVITY
        self._last_momentum = 0.0
        self._last_time = self.session.time
        self._dirty = True

    # ---------------------------------------------------------------- setup
    def _read_data(self, x: np.ndarray, dia: np.ndarray, density: np.ndarray,
                   types: np.ndarray, box: tuple[float, ...]) -> None:
        """The atoms (mm in, SI in LAMMPS) through a data file that lives only for the read."""
        with tempfile.TemporaryDirectory() as tmp:
            data = Path(tmp) / "packing.data"
            write_data_file(data, x * MM, dia * MM, density, types, box)
            self.session(deck.box(str(data), self.session.size))

    def _define_contacts(self) -> None:
        """Neighbour lists, the grain contact law, the groups, time integration and gravity."""
        self.session(deck.contacts(self.p, self.dt))

    def _define_plane(self) -> None:
        self.session(deck.plane(self.p))

    def _define_plate(self) -> None:
        """The plate's force on the grains, then the plate as a dead load of zero."""
        self.session("""
        fix plate_store plate store/force
        compute fplate plate reduce sum f_plate_store[3]
        """)
        self.plate_mode = "none"
        self.plate_force = 0.0
        self.set_plate_force(0.0)

    def _define_disc(self) -> None:
        """The disc's force on the grains, then the disc held in place."""
        self.session("""
        fix disc_store disc store/force
        compute fdisc disc reduce sum f_disc_store[3]
        """)
        self.disc_mode = "none"
        self.hold_disc()

    # ------------------------------------------------------------- controls
    def _define_averages(self) -> None:
        self.session(deck.averages(self.output_every, self.has_plane, self.has_plate,
                                   self.has_disc))

    def _define_tube(self, velocity_mm_s: float) -> None:
        since = self.session.time if velocity_mm_s else 0.0
        self.session(deck.tube(self.p, velocity_mm_s, since))

    def set_tube_velocity(self, velocity_mm_s: float) -> None:
        """Move the tube along its axis (mm/s, + up); the wall contacts restart."""
        self.session(deck.averages_removed())
        self.session(deck.tube_removed(bool(self.tube_velocity)))
        self._define_tube(velocity_mm_s)
        self._define_averages()
        self.tube_velocity = velocity_mm_s
        self._dirty = True

    def remove_bottom(self) -> None:
        """Take the bottom plane away (the column then hangs on the wall)."""
        if not self.has_plane:
            return
        self.session(deck.averages_removed())
        self.session("unfix bottom")
        self.has_plane = False
        self._define_averages()
        self._dirty = True

    def _release_plate(self) -> None:
        for fix in {"dead": ("plate_force", "plate_fix"), "moving": ("plate_push",),
                    "none": ()}[self.plate_mode]:
            self.session(f"unfix {fix}")
        if self.plate_mode == "dead":
            self.session("unfix plate_move")
        self.plate_mode = "none"

    def set_plate_force(self, force: float) -> None:
        """The plate as a dead load (N, + up: a top weight is negative)."""
        self._release_plate()
        per_atom = force / self.n_plate
        self.session("fix plate_move plate nve")
        self.session(f"fix plate_force plate aveforce NULL NULL {per_atom:.10g}")
        self.session("fix plate_fix plate setforce 0.0 0.0 NULL")
        self.plate_mode = "dead"
        self.plate_force = force
        self._dirty = True

    def move_plate(self, velocity_mm_s: float) -> None:
        """The plate as a piston moving at a constant speed (mm/s, + up) from where it is."""
        self._release_plate()
        self.session("velocity plate set 0.0 0.0 0.0")
        self.session(f"fix plate_push plate move linear 0.0 0.0 {velocity_mm_s * MM:.10g}")
        self.plate_mode = "moving"
        self._dirty = True

    def _release_disc(self) -> None:
        for fix in {"held": ("disc_hold",), "force": ("disc_force", "disc_fix", "disc_move"),
                    "none": ()}[self.disc_mode]:
            self.session(f"unfix {fix}")
        self.disc_mode = "none"

    def hold_disc(self) -> None:
        """The bottom disc fixed in space (a rigid bottom)."""
        self._release_disc()
        self.session("velocity disc set 0.0 0.0 0.0")
        self.session("fix disc_hold disc move linear 0.0 0.0 0.0")
        self.disc_mode = "held"
        self._dirty = True

    def set_disc_force(self, force: float) -> None:
        """The bottom disc held by a constant force (N, + up: a support pushes up)."""
        self._release_disc()
        self.session("fix disc_move disc nve")
        self.session(f"fix disc_force disc aveforce NULL NULL {force / self.n_disc:.10g}")
        self.session("fix disc_fix disc setforce 0.0 0.0 NULL")
        self.disc_mode = "force"
        self._dirty = True

    def delete_above(self, height: float) -> None:
        """Remove the grains whose centres lie above ``height`` (mm)."""
        z = height * MM
        self.session(f"region above block INF INF INF INF {z:.10g} INF units box")
        self.session("group above region above")
        self.session("group above_grains intersect above grains")
        self.session("delete_atoms group above_grains compress no")
        self.session("group above delete")
        self.session("group above_grains delete")
        self.session("region above delete")
        self.weight = self.session.variable("grain_mass") * GRAVITY
        self._dirty = True

    # ------------------------------------------------------------ running
    def run_block(self) -> Sample:
        steps = self.output_every
        if self._dirty:
            self.session.lmp.command(f"run {steps} post no")
            self._dirty = False
        else:
            self.session.run(steps)
        return self.sample()

    def grain_masses(self) -> np.ndarray:
        """kg, every grain in atom-id order."""
        s = self.session
        return s.atoms("rmass")[s.atoms("type") == GRAIN]

    def sample(self) -> Sample:
        """The averaged forces and the state now, each reduced over all ranks by LAMMPS."""
        s = self.session
        vec = s.fix_vector("averages", 5)
        momentum = s.variable("grain_momentum")
        now = s.time
        interval = now - self._last_time if now > self._last_time else self.output_every * self.dt
        rate = (momentum - self._last_momentum) / interval
        self._last_momentum, self._last_time = momentum, now
        piston_z = s.compute_scalar("zplate") / MM if self.has_plate else 0.0
        top_z = piston_z if self.has_plate else s.compute_scalar("ztop") / MM
        return Sample(time=s.time, tube=float(vec[0]), bottom=float(vec[1]),
                      plate=-float(vec[2]), top=0.0, total=float(vec[4]), weight=self.weight,
                      momentum_rate=rate, kinetic_energy=s.compute_scalar("ke"),
                      max_overlap=self.max_overlap(), top_z=top_z, disc=-float(vec[3]),
                      bottom_z=s.compute_scalar("zbottom") / MM, piston_z=piston_z)

    def max_overlap(self) -> float:
        """Largest overlap of any contact (grain-grain, grain-wall, grain-plate) over d:
        each rank takes the contacts of its own atoms (with its ghost atoms, the neighbours
        owned by the next slab), LAMMPS the largest over the ranks."""
        s = self.session
        nlocal = s.lmp.extract_setting("nlocal")
        worst = local_overlap(s.local("x", ghosts=True) / MM, s.local("radius", ghosts=True) / MM,
                              s.local("type", ghosts=True), nlocal, self.p.radius,
                              self.has_plane)
        if nlocal:
            store = s.lmp.numpy.extract_atom("d_overlap")
            store[:nlocal] = 0.0
            store[0] = worst
        return s.compute_scalar("overlap") / self.p.diameter

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Grain positions (mm), diameters (mm) and velocities (mm/s)."""
        s = self.session
        grains = s.atoms("type") == GRAIN
        return (s.atoms("x")[grains] / MM, 2 * s.atoms("radius")[grains] / MM,
                s.atoms("v")[grains] / MM)

    def plate_state(self) -> tuple[np.ndarray, np.ndarray]:
        s = self.session
        plate = s.atoms("type") == PLATE
        return s.atoms("x")[plate] / MM, 2 * s.atoms("radius")[plate] / MM

    def settled(self, sample: Sample, tolerance: float = 1e-4) -> bool:
        """Kinetic energy per grain below ``tolerance`` m g d of a mean grain."""
        n = max(self.n_grains, 1)
        mg_d = self.weight / n * self.p.diameter * MM
        return sample.kinetic_energy / n < tolerance * mg_d

    def relax(self, max_time: float, min_time: float = 0.0, tolerance: float = 1e-4,
              on_block=None) -> Sample:
        """Run until the grains are at rest (:meth:`settled`, checked at the end of every
        block) or ``max_time`` (s) has passed, at least ``min_time``. Past ``min_time`` the
        blocks run :data:`RELAX_CHUNK` at a time, LAMMPS stopping the run (``fix halt``) at
        the first block end at rest: the same block as one check per block would stop at."""
        start = self.session.time
        block = self.output_every * self.dt
        sample = self.run_block()
        while True:
            if on_block is not None:
                on_block(sample)
            elapsed = self.session.time - start
            if elapsed >= max_time or (elapsed >= min_time and self.settled(sample, tolerance)):
                return sample
            if elapsed < min_time:  # not yet allowed to stop: blocks up to min_time
                left = max(1, math.ceil((min_time - elapsed) / block - 1e-9))
                sample = self._run_blocks(min(RELAX_CHUNK, left))
                continue
            left = max(1, math.ceil((max_time - elapsed) / block - 1e-9))
            sample = self._run_until_settled(min(RELAX_CHUNK, left), tolerance)

    def _run_blocks(self, blocks: int) -> Sample:
        """``blocks`` blocks in one run; the sample of the last."""
        steps = blocks * self.output_every
        self.session.lmp.command(f"run {steps} post no" if self._dirty
                                 else f"run {steps} pre no post no")
        self._dirty = False
        return self.sample()

    def _run_until_settled(self, blocks: int, tolerance: float) -> Sample:
        """Up to ``blocks`` blocks, halted by LAMMPS at the first block end with the kinetic
        energy below ``tolerance`` m g d per grain (in all: ``tolerance`` x weight x d)."""
        threshold = tolerance * self.weight * self.p.diameter * MM  # J
        self.session(f"variable settle_below equal {threshold:.10g}")
        try:
            return self._run_blocks(blocks)
        finally:
            # a halted run leaves LAMMPS's timer timed out: every later run would stop at once
            self.session("variable settle_below equal -1\ntimer timeout off")

    def close(self) -> None:
        self.session.close()

    def __enter__(self) -> Column:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def local_overlap(x: np.ndarray, r: np.ndarray, types: np.ndarray, nlocal: int, radius: float,
                  plane: bool) -> float:
    """Largest overlap (mm, >= 0) of the contacts of the first ``nlocal`` atoms (a rank's
    own; the rest are its ghosts): with each other, with the ghosts, with the tube of
    ``radius`` and, given ``plane``, with the bottom plane z = 0. The spheres of one rigid
    body (plate, disc) do not touch each other."""
    worst = 0.0
    if len(x) > 1 and nlocal:
        from scipy.spatial import cKDTree  # 0.26 s to import: only where grains are

        pairs = cKDTree(x).query_pairs(2.0 * r.max(), output_type="ndarray")
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            keep = ((i < nlocal) | (j < nlocal)) & ((types[i] == GRAIN) | (types[j] == GRAIN))
            i, j = i[keep], j[keep]
            if len(i):
                gap = np.linalg.norm(x[i] - x[j], axis=1) - r[i] - r[j]
                worst = max(worst, float(-gap.min()))
    own = types[:nlocal] == GRAIN
    xg, rg = x[:nlocal][own], r[:nlocal][own]
    if len(xg):
        worst = max(worst, float((np.hypot(xg[:, 0], xg[:, 1]) + rg - radius).max()))
        if plane:
            worst = max(worst, float((rg - xg[:, 2]).max()))
    return max(worst, 0.0)
