"""Axisymmetric finite elements of the column with Coulomb friction on the rigid tube wall.

Thesis 5.4.1 (incremental FE procedure), 6.1.2 (long elastic column), 6.2
(uniaxial strain test), 6.3.2b (mobilization by FEM). Modules:

- :mod:`.mesh` structured graded meshes; :mod:`.elements` Q4, Q8, Q9 quads
- :mod:`.assembly` vectorized element integrals, sparse pattern built once
- :mod:`.problem` faces, rigid platen, :class:`WallContact`, :class:`Problem`
- :mod:`.state` load path, solver options, converged states and results
- :mod:`.system` the discrete system: loads, Dirichlet sets, evaluation, reactions
- :mod:`.contact` the wall laws: exact Coulomb (active set) and penalty
- :mod:`.newton` one increment: Newton-Raphson with a line search
- :mod:`.stepping` adaptive load stepping with cut-back: :func:`iter_solve`, :func:`solve`
- :mod:`.results` wall, section, axis fields and reactions (compression-positive)
- :mod:`.output` VTK/XDMF (meshio), netCDF (xarray), checkpoints
- :mod:`.problems` the thesis's long-column and uniaxial-strain problems
"""

from granucol.fem.contact import ContactLaw, ExactCoulomb, PenaltyCoulomb
from granucol.fem.mesh import Mesh, structured_mesh
from granucol.fem.problem import Face, Problem, WallContact
from granucol.fem.state import (
    OPEN,
    SLIP,
    STATUS_NAMES,
    STICK,
    LoadPath,
    NewtonFailure,
    Result,
    SolverCounters,
    SolverOptions,
    SolverState,
    StepResult,
)
from granucol.fem.stepping import iter_solve, solve
from granucol.fem.system import System

__all__ = [
    "OPEN",
    "SLIP",
    "STATUS_NAMES",
    "STICK",
    "ContactLaw",
    "ExactCoulomb",
    "Face",
    "LoadPath",
    "Mesh",
    "NewtonFailure",
    "PenaltyCoulomb",
    "Problem",
    "Result",
    "SolverCounters",
    "SolverOptions",
    "SolverState",
    "StepResult",
    "System",
    "WallContact",
    "iter_solve",
    "solve",
    "structured_mesh",
]
