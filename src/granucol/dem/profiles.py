"""What the wall sees, and the stresses inside the column, binned along the tube's axis.

LAMMPS measures, in horizontal slices of height ``bin`` (mm) fixed in the box, averaged
over each output interval (``fix ave/chunk``, sampled every ``PROFILE_EVERY`` steps):

- the wall's radial stress sigma_r(z): the outward normal forces the grains of the slice
  press on the tube, -(f_x x + f_y y) / r of the tube's contact force on each grain, over
  the wall area 2 pi R dz;
- the wall shear tau(z): the axial force of the tube on those grains (+ up) over 2 pi R dz;
- the axial stress sigma_z(z) of the section (compression positive): the grains' contact
  virial (``compute stress/atom``, pair part: half of each contact to each grain) summed
  over the slice and divided by its volume pi R^2 dz, as Landry et al. (2003) average the
  particle stresses in slices of their packings. A tube contact adds nothing to it (its
  branch vector from the grain's centre to the wall is horizontal), gravity neither; the
  contacts with the bottom plane are not in it (fix forces), so the lowest slice falls short;
- the grains whose centres lie in the slice, their mass and solid volume (a packing
  fraction by centres, coarser than the exact slab cut of
  :func:`granucol.dem.packing.packing_fraction`).

The coordination number (contacts per grain, ``compute contact/atom``: spheres that touch,
the tube and the bottom plane not counted) is read once per state where asked, binned the
same way. K = sigma_r / sigma_z of the wall and the section (Landry et al. 2003) is thus
measured apart from the wall friction tau / sigma_r, whose product is the mu K of Janssen's
law (thesis eq 2.12).

Every quantity is a sum over atoms reduced by LAMMPS over all MPI ranks; Python reads the
bins' columns (one call each) and converts to MPa.

"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granucol.dem.engine import GRAVITY, MM

#: steps between the samples of a profile within one output interval
PROFILE_EVERY = 40
#: the columns of ``fix profile`` after the bin centre and the grain count (per-grain averages)
VALUES = ("wall_normal", "wall_shear", "stress_zz", "mass", "volume")
#: slices of one mean grain diameter
BIN_DIAMETERS = 1.0


def commands(
    radius: float, box_bottom: float, bin_mm: float, output_every: int, every: int = PROFILE_EVERY
) -> str:
    """The variables, computes and ``fix profile`` (LAMMPS ``units si``; mm in). Needs the
    tube ``fix tube`` (its ``contacts`` array: flag, force, contact point, radius) and the
    group ``grains``."""
    every = max(1, min(every, output_every))
    while output_every % every:
        every -= 1
    samples = output_every // every
    bins = (
        f"compute prof_bins grains chunk/atom bin/1d z {box_bottom * MM:.10g} "
        f"{bin_mm * MM:.10g} units box nchunk once"
    )
    values = "v_prof_normal v_prof_shear c_prof_stress[3] v_prof_mass v_prof_volume"
    reads = "".join(
        f"variable profile_{k} vector f_profile[{k}]\n" for k in range(1, 3 + len(VALUES))
    )
    return f"""
variable prof_normal atom -(f_tube[2]*x+f_tube[3]*y)/sqrt(x*x+y*y+1e-30)
variable prof_shear atom f_tube[4]
variable prof_volume atom 4.0/3.0*PI*radius^3
variable prof_mass atom mass
compute prof_stress grains stress/atom NULL pair
{bins}
fix profile grains ave/chunk {every} {samples} {output_every} prof_bins {values} norm all
{reads}"""


def read_profile(lmp) -> np.ndarray:
    """The raw bins of ``fix profile``: rows = bins; columns = centre (m), grains, then the
    per-grain averages of :data:`VALUES` (SI)."""
    from lammps import LMP_VAR_VECTOR

    columns = [
        np.array(lmp.numpy.extract_variable(f"profile_{k}", vartype=LMP_VAR_VECTOR), float)
        for k in range(1, 3 + len(VALUES))
    ]
    return np.column_stack(columns)


def coordination_commands() -> str:
    """Contacts per grain binned like the profile (read on demand by :func:`binned_contacts`)."""
    return """
compute prof_contacts grains contact/atom
compute prof_contacts_binned grains reduce/chunk prof_bins sum c_prof_contacts
"""


def binned_contacts(lmp) -> np.ndarray:
    """Contacts of the grains of each bin, now."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    value = lmp.numpy.extract_compute("prof_contacts_binned", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)
    return np.array(value, float)


@dataclass
class Profile:
    """One state's slices (mm, MPa, N). ``z`` the bin centres; forces on the grains."""

    z: np.ndarray
    grains: np.ndarray  # grains with their centre in the slice (time-averaged count)
    wall_normal: np.ndarray  # N, outward on the tube
    wall_shear: np.ndarray  # N, axial force of the tube on the grains (+ up)
    axial: np.ndarray  # N mm: -sum of the grains' zz virial (compression positive)
    mass: np.ndarray  # kg
    volume: np.ndarray  # mm^3 of solid
    radius: float
    bin: float
    contacts: np.ndarray | None = None

    @classmethod
    def from_raw(
        cls, raw: np.ndarray, radius: float, bin_mm: float, contacts: np.ndarray | None = None
    ) -> Profile:
        n = raw[:, 1]
        return cls(
            z=raw[:, 0] / MM,
            grains=n,
            wall_normal=n * raw[:, 2],
            wall_shear=n * raw[:, 3],
            axial=-n * raw[:, 4] / MM,
            mass=n * raw[:, 5],
            volume=n * raw[:, 6] / MM**3,
            radius=radius,
            bin=bin_mm,
            contacts=contacts,
        )

    @classmethod
    def mean(cls, profiles: list[Profile]) -> Profile:
        """The average of several outputs' profiles (same bins)."""
        first = profiles[0]

        def avg(name):
            return np.mean([getattr(q, name) for q in profiles], axis=0)

        return cls(
            z=first.z,
            grains=avg("grains"),
            wall_normal=avg("wall_normal"),
            wall_shear=avg("wall_shear"),
            axial=avg("axial"),
            mass=avg("mass"),
            volume=avg("volume"),
            radius=first.radius,
            bin=first.bin,
            contacts=profiles[-1].contacts,
        )

    @classmethod
    def concatenate(cls, profiles: list[Profile]) -> Profile:
        """The slices of several states one after the other (to pool them)."""
        first = profiles[0]

        def cat(name):
            return np.concatenate([getattr(q, name) for q in profiles])

        contacts = None
        if all(q.contacts is not None for q in profiles):
            contacts = np.concatenate([q.contacts for q in profiles])
        return cls(
            z=cat("z"),
            grains=cat("grains"),
            wall_normal=cat("wall_normal"),
            wall_shear=cat("wall_shear"),
            axial=cat("axial"),
            mass=cat("mass"),
            volume=cat("volume"),
            radius=first.radius,
            bin=first.bin,
            contacts=contacts,
        )

    # ------------------------------------------------------------ stresses (MPa)
    @property
    def wall_area(self) -> float:
        return 2.0 * math.pi * self.radius * self.bin

    @property
    def slice_volume(self) -> float:
        return math.pi * self.radius**2 * self.bin

    @property
    def sigma_r(self) -> np.ndarray:
        return self.wall_normal / self.wall_area

    @property
    def tau(self) -> np.ndarray:
        return self.wall_shear / self.wall_area

    @property
    def sigma_z(self) -> np.ndarray:
        return self.axial / self.slice_volume

    @property
    def packing_fraction(self) -> np.ndarray:
        return self.volume / self.slice_volume

    @property
    def occupied(self) -> np.ndarray:
        """The bins that hold grains, as a mask."""
        return self.grains > 0.5

    def section_force(self, top_force: float = 0.0) -> np.ndarray:
        """N, compression positive, at each bin's lower edge, from the equilibrium of the
        grains above it: their weight, minus the wall's upward force on them, plus a
        downward ``top_force`` on the top (N(z) = W(>z) - T(>z) + F_top)."""
        weight = self.mass * GRAVITY
        above = np.cumsum((weight - self.wall_shear)[::-1])[::-1]
        return above + top_force

    def interior(self, ends: float) -> np.ndarray:
        """Occupied bins whose centres lie more than ``ends`` (mm) from the lowest and the
        highest occupied bin centre."""
        occupied = self.occupied
        if not occupied.any():
            return occupied
        z = self.z[occupied]
        return occupied & (self.z > z.min() + ends) & (self.z < z.max() - ends)

    def lateral_ratio(self, mask: np.ndarray) -> float:
        """K = sigma_r / sigma_z over the bins of ``mask``: the least-squares slope through
        the origin, sum(sigma_r sigma_z) / sum(sigma_z^2)."""
        sz, sr = self.sigma_z[mask], self.sigma_r[mask]
        den = float((sz**2).sum())
        return float((sr * sz).sum() / den) if den > 0 else math.nan

    def wall_friction(self, mask: np.ndarray) -> float:
        """The mobilized wall friction sum(|tau|) / sum(sigma_r) over the bins of ``mask``."""
        normal = float(self.wall_normal[mask].sum())
        return float(np.abs(self.wall_shear[mask].sum()) / normal) if normal > 0 else math.nan

    def coordination(self, mask: np.ndarray) -> float:
        """Contacts per grain over the bins of ``mask`` (nan where not read)."""
        if self.contacts is None:
            return math.nan
        grains = float(self.grains[mask].sum())
        return float(self.contacts[mask].sum() / grains) if grains > 0 else math.nan

    def to_dict(self) -> dict:
        """The occupied bins as lists (mm, MPa)."""
        m = self.occupied
        out = {
            "z": self.z[m].tolist(),
            "grains": self.grains[m].tolist(),
            "sigma_r": self.sigma_r[m].tolist(),
            "tau": self.tau[m].tolist(),
            "sigma_z": self.sigma_z[m].tolist(),
            "packing_fraction": self.packing_fraction[m].tolist(),
        }
        if self.contacts is not None:
            grains = np.maximum(self.grains[m], 1e-12)
            out["coordination_number"] = (self.contacts[m] / grains).tolist()
        return out

    def to_record(self) -> dict:
        """Every column, for a checkpoint; :meth:`from_record` reads it back."""
        record = {
            k: getattr(self, k).tolist()
            for k in ("z", "grains", "wall_normal", "wall_shear", "axial", "mass", "volume")
        }
        record.update(
            radius=self.radius,
            bin=self.bin,
            contacts=None if self.contacts is None else self.contacts.tolist(),
        )
        return record

    @classmethod
    def from_record(cls, record: dict) -> Profile:
        arrays = {
            k: np.array(record[k], float)
            for k in ("z", "grains", "wall_normal", "wall_shear", "axial", "mass", "volume")
        }
        contacts = record.get("contacts")
        return cls(
            **arrays,
            radius=float(record["radius"]),
            bin=float(record["bin"]),
            contacts=None if contacts is None else np.array(contacts, float),
        )


def stress_rise(before: Profile, after: Profile) -> float:
    """The wall's mean radial stress after over before (the total outward force ratio)."""
    normal = float(before.wall_normal.sum())
    return float(after.wall_normal.sum() / normal) if normal > 0 else math.nan


class Probes:
    """The profile of a live :class:`granucol.dem.column.Column`: defines the commands on
    it (after its tube) and reads one :class:`Profile` per output."""

    def __init__(self, column, bin_mm: float | None = None):
        self.column = column
        p = column.p
        self.bin = BIN_DIAMETERS * p.diameter if bin_mm is None else bin_mm
        boxlo = column.session.lmp.extract_box()[0]
        column.session(commands(p.radius, boxlo[2] / MM, self.bin, column.output_every))
        column.session(coordination_commands())

    def profile(self, contacts: bool = False) -> Profile:
        """The last output interval's profile; with ``contacts``, the contacts now."""
        lmp = self.column.session.lmp
        counted = binned_contacts(lmp) if contacts else None
        return Profile.from_raw(read_profile(lmp), self.column.p.radius, self.bin, counted)
