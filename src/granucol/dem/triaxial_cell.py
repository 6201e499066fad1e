"""A periodic cube of grains whose box LAMMPS deforms at rates granucol servo-controls.

The cell is the representative volume of the triaxial test (:mod:`granucol.dem.triaxial_test`):
no walls, periodic in x, y and z, no gravity. The grains and their contacts are the column's
(:func:`granucol.dem.column.hooke`: Hookean normal, ``linear_history`` tangential with
kt = 2/7 kn, damping by the coefficient of restitution), sized by the same
:class:`~granucol.dem.params.DemParameters`.

Deformation: ``fix deform ... remap v`` changes the box lengths at the velocities set for a
block of steps; the grains carry the affine streaming velocity u_i = (dL_i/dt / L_i)
(x_i - x_c,i) on top of their own, so that the tangential springs (integrated from the
relative velocities) see the imposed deformation, and a grain crossing a periodic face has
its velocity shifted by the face's velocity (``remap v``). When a block's rates change, the
change of the streaming field is added to every grain's velocity.

Stress: ``compute pressure NULL virial``, the contact virial sigma = (1/V) sum_c f_c (x) l_c
(compression-positive, MPa here), averaged over each block with ``fix ave/time``; the
kinetic part (the streaming and fluctuating velocities) is left out and is below 1e-4 of
the mean stress in a quasi-static test (reported as ``kinetic_ratio``).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np

from granucol.dem.column import hooke
from granucol.dem.engine import MM, Session, write_data_file
from granucol.dem.params import DemParameters

#: solid fraction of the random gas a sample starts from
GAS_FRACTION = 0.12


def random_gas(
    p: DemParameters, count: int, rng: np.random.Generator, fraction: float = GAS_FRACTION
) -> tuple[np.ndarray, np.ndarray, float]:
    """``count`` grains, diameters uniform in d (1 +- spread), placed at random without
    overlap in a periodic cube of solid ``fraction``: positions (mm), diameters (mm), side."""
    diameters = np.sort(p.diameter * (1.0 + p.spread * rng.uniform(-1.0, 1.0, count)))[::-1]
    side = float((np.pi / 6.0 * diameters**3).sum() / fraction) ** (1.0 / 3.0)
    x = np.empty((count, 3))
    for i, d in enumerate(diameters):
        for _ in range(10_000):
            trial = rng.uniform(0.0, side, 3)
            gap = x[:i] - trial
            gap -= side * np.round(gap / side)
            if (
                i == 0
                or (
                    np.einsum("ij,ij->i", gap, gap) >= (0.5 * (d + diameters[:i]) * 1.001) ** 2
                ).all()
            ):
                x[i] = trial
                break
        else:
            raise RuntimeError("random_gas: no room for a grain (solid fraction too high)")
    return x, diameters, side


class Cell:
    """The periodic cube in one LAMMPS session (SI inside, mm / MPa / s outside)."""

    def __init__(
        self,
        p: DemParameters,
        positions: np.ndarray,
        diameters: np.ndarray,
        side: float,
        solid_density: float,
        friction: float,
        block: int = 200,
    ):
        self.p = p
        self.block = int(block)
        self.dt = p.timestep(solid_density)
        self.solid_density = solid_density
        self.grain_volume = float((np.pi / 6.0 * diameters**3).sum())  # mm^3
        self.n = len(diameters)
        self.session = s = Session()
        self.rates = np.zeros(3)  # box length velocities dL/dt (mm/s) of the current block
        with tempfile.TemporaryDirectory() as tmp:
            data = Path(tmp) / "cell.data"
            write_data_file(
                data,
                positions * MM,
                diameters * MM,
                np.full(self.n, solid_density),
                np.ones(self.n, dtype=int),
                (0.0, side * MM, 0.0, side * MM, 0.0, side * MM),
            )
            s(f"""
            units si
            atom_style sphere
            atom_modify map array
            boundary p p p
            newton off
            comm_modify vel yes
            read_data {data}
            """)
        s(
            f"""
        neighbor {0.2 * p.d_max * MM:.8g} bin
        neigh_modify delay 0 every 1 check yes
        pair_style granular
        timestep {self.dt:.8g}
        fix integrate all nve/sphere
        fix momentum all momentum {self.block} linear 1 1 1
        compute stress all pressure NULL virial
        compute ke all ke
        fix stress all ave/time 1 {self.block} {self.block} c_stress[1] c_stress[2] \
c_stress[3] c_stress[4] c_stress[5] c_stress[6] c_ke
        """.replace("\\\n", "")
        )
        self.set_friction(friction)

    def set_friction(self, friction: float) -> None:
        """The grains' Coulomb friction (the contacts keep their history)."""
        self.friction = float(friction)
        self.session(f"pair_coeff * * {hooke(self.p, self.friction, self.p.rolling_friction)}")

    # ------------------------------------------------------------------ state
    @property
    def lengths(self) -> np.ndarray:
        """Box lengths (mm)."""
        lo, hi = self.session.lmp.extract_box()[:2]
        return (np.array(hi) - np.array(lo)) / MM

    @property
    def volume(self) -> float:
        return float(self.lengths.prod())

    @property
    def solid_fraction(self) -> float:
        return self.grain_volume / self.volume

    def stress(self) -> np.ndarray:
        """Block-averaged contact stress (MPa, compression-positive): xx, yy, zz, xy, xz, yz."""
        return self.session.fix_vector("stress", 6) * 1e-6

    def kinetic_ratio(self) -> float:
        """Block-averaged kinetic energy density over the mean stress."""
        ke = float(self.session.fix_vector("stress", 7)[6])
        mean = float(self.stress()[:3].mean()) * 1e6
        return ke / (self.volume * MM**3) / mean if mean > 0 else math.inf

    def coordination(self) -> float:
        """Mean contacts per grain (the rattlers included), from the overlaps."""
        return 2.0 * len(self.contacts()[0]) / self.n

    def contacts(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pairs in contact (i, j), their overlaps (mm) and branch vectors j - i (mm)."""
        from scipy.spatial import cKDTree

        s = self.session
        lo = np.array(s.lmp.extract_box()[0]) / MM
        side = self.lengths
        x = np.mod(s.atoms("x") / MM - lo, side)
        r = s.atoms("radius") / MM
        tree = cKDTree(x, boxsize=side)
        pairs = tree.query_pairs(2.0 * r.max(), output_type="ndarray")
        i, j = pairs[:, 0], pairs[:, 1]
        branch = x[j] - x[i]
        branch -= side * np.round(branch / side)
        overlap = r[i] + r[j] - np.linalg.norm(branch, axis=1)
        keep = overlap > 0
        return pairs[keep], overlap[keep], branch[keep]

    # -------------------------------------------------------------- deforming
    def run(self, rates: np.ndarray) -> None:
        """One block at the box length velocities ``rates`` (mm/s, + extension); every run
        is one block long, so that each ends with a full average of the stress."""
        rates = np.asarray(rates, dtype=float)
        self._stream(rates)
        s = self.session
        moving = [
            f"{axis} vel {rate * MM:.10g}"
            for axis, rate in zip("xyz", rates, strict=True)
            if rate != 0.0
        ]
        if moving:
            s(f"fix box all deform 1 {' '.join(moving)} remap v")
        s.lmp.command(f"run {self.block} post no")
        s.steps += self.block
        if moving:
            s("unfix box")

    def _stream(self, rates: np.ndarray) -> None:
        """Add the change of the affine streaming velocity to the grains' velocities."""
        lengths = self.lengths
        change = (rates - self.rates) / lengths  # 1/s
        self.rates = rates.copy()
        if not change.any():
            return
        lmp = self.session.lmp
        n = lmp.extract_setting("nlocal")
        x = lmp.numpy.extract_atom("x")[:n]
        v = lmp.numpy.extract_atom("v")[:n]
        m = lmp.numpy.extract_atom("rmass")[:n, None]
        centre = (m * x).sum(axis=0) / m.sum()  # about the centre of mass: no net momentum
        v += (x - centre) * change  # in place, the engine's own array

    def close(self) -> None:
        self.session.close()

    def __enter__(self) -> Cell:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def virial_pressure(cell: Cell) -> float:
    """Mean stress (MPa) from the geometry alone: the normal contact forces kn delta
    (Hookean) on the branch vectors, p = sum_c kn delta_c |l_c| / (3 V); the tangential
    forces are normal to l_c and add nothing to the trace."""
    _, overlap, branch = cell.contacts()
    length = np.linalg.norm(branch, axis=1)
    return float((cell.p.stiffness * overlap * length).sum() / (3.0 * cell.volume))
