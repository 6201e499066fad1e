"""Axisymmetric finite elements of the column with Coulomb friction on the rigid tube wall.

Thesis 5.4.1 (incremental FE procedure), 6.1.2 (long elastic column), 6.2
(uniaxial strain test), 6.3.2b (mobilization by FEM). Modules:

- :mod:`.mesh` structured graded meshes; :mod:`.elements` Q4, Q8, Q9 quads
- :mod:`.assembly` vectorized element integrals, sparse pattern built once
- :mod:`.problem` faces, rigid platen, :class:`WallContact`, :class:`Problem`
- :mod:`.solver` Newton-Raphson with line search, cut-back, exact/penalty contact
- :mod:`.results` wall, section, axis fields and reactions (compression-positive)
- :mod:`.output` VTK/XDMF (meshio), netCDF (xarray), checkpoints
- :mod:`.problems` the thesis's long-column and uniaxial-strain problems
"""

from granucol.fem.mesh import Mesh, structured_mesh
from granucol.fem.problem import Face, Problem, WallContact
from granucol.fem.solver import (
    OPEN,
    SLIP,
    STATUS_NAMES,
    STICK,
    LoadPath,
    Result,
    SolverOptions,
    SolverState,
    StepResult,
    System,
    iter_solve,
    solve,
)

__all__ = [
    "OPEN",
    "SLIP",
    "STATUS_NAMES",
    "STICK",
    "Face",
    "LoadPath",
    "Mesh",
    "Problem",
    "Result",
    "SolverOptions",
    "SolverState",
    "StepResult",
    "System",
    "WallContact",
    "iter_solve",
    "solve",
    "structured_mesh",
]
