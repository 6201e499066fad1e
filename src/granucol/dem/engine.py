"""The LAMMPS engine: loading it, one session per simulation, SI units inside.

granucol works in N, mm, MPa, s; the engine runs in LAMMPS ``units si``
(m, kg, N, s). Conversions happen here and nowhere else: ``MM`` turns mm
into m, ``unit_weight_si`` N/mm^3 into N/m^3.

The ``lammps`` wheel links ``libmpi.so.12`` from the ``mpich`` wheel, which
lies in the environment's ``lib`` folder, off the loader's path. It is
preloaded with ctypes (RTLD_GLOBAL) so that ``import lammps`` works without
``LD_LIBRARY_PATH``.
"""

from __future__ import annotations

import ctypes
import importlib
import importlib.metadata
import sys
from pathlib import Path
from typing import Any

import numpy as np

from granucol.errors import InputError

INSTALL_HINT = "the dem commands need LAMMPS: pip install 'granucol[dem]'"
#: mm -> m
MM = 1e-3
GRAVITY = 9.80665  # m/s^2

_lammps_module: Any = None


class LammpsMissing(InputError):
    """LAMMPS (or its MPI library) cannot be imported: the one line that installs it."""

    def __init__(self) -> None:
        super().__init__(INSTALL_HINT)


def _mpi_library() -> Path | None:
    try:
        dist = importlib.metadata.distribution("mpich")
    except importlib.metadata.PackageNotFoundError:
        dist = None
    if dist is not None:
        for file in dist.files or ():
            if file.name == "libmpi.so.12":
                return Path(str(dist.locate_file(file))).resolve()
    candidate = Path(sys.prefix) / "lib" / "libmpi.so.12"
    return candidate if candidate.exists() else None


def load_lammps() -> Any:
    """The ``lammps`` Python module, or :class:`LammpsMissing` (exit 2 with the install line)."""
    global _lammps_module
    if _lammps_module is not None:
        return _lammps_module
    library = _mpi_library()
    try:
        if library is not None:
            ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)
        module = importlib.import_module("lammps")
        probe = module.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        if not probe.has_package("GRANULAR"):
            probe.close()
            raise ImportError("LAMMPS without the GRANULAR package")
        probe.close()
    except (ImportError, OSError):
        raise LammpsMissing() from None
    _lammps_module = module
    return module


def available() -> bool:
    try:
        load_lammps()
    except LammpsMissing:
        return False
    return True


def version() -> int:
    module = load_lammps()
    lmp = module.lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        return int(lmp.version())
    finally:
        lmp.close()


class Session:
    """One LAMMPS instance on every MPI rank of the process's world (one rank when started
    plainly; N ranks under ``mpiexec -n N``, each rank running the same commands in the same
    order). ``threads`` > 1 turns on ``package omp``.

    Queries are global: :meth:`atoms` gathers every atom from every rank, ordered by atom
    id (the same order on any number of ranks); :meth:`variable` evaluates an equal-style
    variable (group functions reduce over all ranks); :meth:`local` reads this rank's own
    atoms (and its ghosts) for work that is split between the ranks."""

    def __init__(self, threads: int = 1):
        module = load_lammps()
        args = ["-log", "none", "-screen", "none", "-nocite"]
        if threads > 1:
            args += ["-sf", "omp", "-pk", "omp", str(threads)]
        self.module = module
        self.lmp = module.lammps(cmdargs=args)
        self.steps = 0
        self.rank = int(self.lmp.extract_setting("world_rank"))
        self.size = int(self.lmp.extract_setting("world_size"))

    # ------------------------------------------------------------ commands
    def __call__(self, text: str) -> None:
        for line in text.strip().splitlines():
            line = line.strip()
            if line and not line.startswith("#"):
                self.lmp.command(line)

    def run(self, steps: int) -> None:
        self.lmp.command(f"run {int(steps)} pre no post no")
        self.steps += int(steps)

    def setup_run(self) -> None:
        """A zero-step run with setup: builds neighbour lists and initial forces."""
        self.lmp.command("run 0 post no")

    def close(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------- queries
    def local(self, name: str, ghosts: bool = False) -> np.ndarray:
        """This rank's atoms' ``name`` (a copy), its ghost atoms after them if ``ghosts``."""
        n = self.lmp.extract_setting("nlocal")
        if ghosts:
            n += self.lmp.extract_setting("nghost")
        value = self.lmp.numpy.extract_atom(name, nelem=n) if n else None
        if value is None:
            width = _ATOM_WIDTH.get(name, 1)
            dtype = np.int64 if name in _INTEGER_ATOMS else float
            return np.zeros((0, width) if width > 1 else 0, dtype)
        return np.array(value[:n], copy=True)

    def atoms(self, name: str) -> np.ndarray:
        """``name`` of every atom, from all ranks, ordered by atom id."""
        if self.size == 1:
            return self.local(name)[np.argsort(self.local("id"), kind="stable")]
        ids = self._gather("id")
        return self._gather(name)[np.argsort(ids, kind="stable")]

    def _gather(self, name: str) -> np.ndarray:
        width = _ATOM_WIDTH.get(name, 1)
        integer = name in _INTEGER_ATOMS
        data = self.lmp.gather_atoms_concat(name, 0 if integer else 1, width)
        values = np.ctypeslib.as_array(data).copy()
        return values.reshape(-1, width) if width > 1 else values

    def variable(self, name: str) -> float:
        """An equal-style variable, evaluated now (the same value on every rank)."""
        return float(self.lmp.extract_variable(name, None, self.module.LMP_VAR_EQUAL))

    def compute_scalar(self, name: str) -> float:
        """A global scalar compute (reduced over all ranks)."""
        mod = self.module
        return float(self.lmp.extract_compute(name, mod.LMP_STYLE_GLOBAL, mod.LMP_TYPE_SCALAR))

    def fix_array(self, fix_id: str) -> np.ndarray:
        """A per-atom fix array of this rank's atoms."""
        mod = self.module
        value = self.lmp.numpy.extract_fix(fix_id, mod.LMP_STYLE_ATOM, mod.LMP_TYPE_ARRAY)
        n = self.lmp.extract_setting("nlocal")
        return np.array(value[:n], copy=True)

    def fix_vector(self, fix_id: str, length: int) -> np.ndarray:
        mod = self.module
        return np.array([self.lmp.extract_fix(fix_id, mod.LMP_STYLE_GLOBAL,
                                              mod.LMP_TYPE_VECTOR, i) for i in range(length)])

    @property
    def time(self) -> float:
        return float(self.lmp.get_thermo("time"))


#: per-atom properties of more than one value, and the integer ones
_ATOM_WIDTH = {"x": 3, "v": 3, "f": 3, "omega": 3, "torque": 3}
_INTEGER_ATOMS = {"id", "type", "mask", "image", "molecule"}


def write_data_file(path: Path, x_m: np.ndarray, diameter_m: np.ndarray,
                    density: np.ndarray, types: np.ndarray, box: tuple[float, ...]) -> None:
    """A LAMMPS data file (atom_style sphere): the packing without contact history."""
    xlo, xhi, ylo, yhi, zlo, zhi = box
    lines = ["granucol packing", "", f"{len(x_m)} atoms", "3 atom types", "",
             f"{xlo:.10g} {xhi:.10g} xlo xhi", f"{ylo:.10g} {yhi:.10g} ylo yhi",
             f"{zlo:.10g} {zhi:.10g} zlo zhi", "", "Atoms # sphere", ""]
    for i in range(len(x_m)):
        lines.append(f"{i + 1} {int(types[i])} {diameter_m[i]:.12g} {density[i]:.12g} "
                     f"{x_m[i, 0]:.12g} {x_m[i, 1]:.12g} {x_m[i, 2]:.12g}")
    path.write_text("\n".join(lines) + "\n")
