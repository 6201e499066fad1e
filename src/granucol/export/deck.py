"""One granucol FE problem as one ABAQUS or CalculiX input deck.

Geometry and numbering. Nodes and elements keep granucol's numbering plus
one (decks count from 1). The deck's coordinates are those of an
axisymmetric ABAQUS/CalculiX model: ``x = r`` and ``y = L - z``, the height
above the bottom face (granucol's ``z`` is the depth below the loaded top),
so gravity acts in ``-y``. granucol's Q4 (local order (r-, z-), (r+, z-),
(r+, z+), (r-, z+)) is counter-clockwise in (r, z) and clockwise in (x, y):
the deck lists its corners as 3, 2, 1, 0, counter-clockwise in (x, y) as
CAX4 requires. Faces of a CAX4: S1 = bottom (y-), S2 = wall side (x+),
S3 = top (y+), S4 = axis side (x-).

Sets named after granucol's faces: NSET ``TOP``, ``BOTTOM``, ``WALL``,
``AXIS``, ``ALLNODES``; ELSET ``COLUMN``, ``TOP_ELEMENTS``,
``BOTTOM_ELEMENTS``, ``WALL_ELEMENTS``; surfaces ``TOP`` (S3), ``BOTTOM``
(S1), ``WALL`` (S2); the rigid tube ``TUBE``.

The rigid tube wall. ABAQUS: an analytical rigid surface (``*SURFACE,
TYPE=SEGMENTS`` from below the bottom to above the top along r = R, so its
normal, the direction vector turned 90 degrees counter-clockwise, points to
the axis) on a ``*RIGID BODY`` whose reference node is held; hard contact
(granucol's exact method). CalculiX: a layer of CAX4 elements
R <= r <= R + h on nodes of their own, every node held (a fixed element
layer); linear penalty contact (``*SURFACE BEHAVIOR,
PRESSURE-OVERCLOSURE=LINEAR``) and penalty friction (stick slope),
node-to-surface (or, ``ContactSettings(kind="surface-to-surface")``,
surface-to-surface) with the column's wall as slave. Both: ``*SURFACE
INTERACTION`` with ``*FRICTION`` mu. The tube reaches 10 % of L plus the
platen travel beyond both ends (:func:`tube_overhang`), so a column pushed by
the whole travel still slides on it.

Elements: CAX4 (``mesh.integration=full``, 2 x 2 Gauss points as granucol) or
CAX4R (``reduced``: one point; the solvers add hourglass control).

The wedge correction (CalculiX): radial coordinates written as r / cos(1 deg), so that the
chords of CalculiX's 2-degree wedge lie on granucol's radii (:mod:`granucol.export.tube`;
stated in the deck's comments).

Faces as granucol has them (:class:`granucol.fem.Face`): a traction is a
``*DLOAD`` pressure on the face elements, a platen or support a ``*BOUNDARY``
on u_y of the face nodes, a rough face a ``*BOUNDARY`` on u_r. A wall corner
node held by a support carries no friction in granucol: the deck holds its u_r
(zero overclosure, so no contact force). Every other wall corner, of a rough
face or of a moving platen, keeps u_r free: the wall holds it through contact
and friction acts, as in granucol (:func:`support_corners`). Loads granucol
ramps with its load parameter t ramp over the step
(the default of a static step); loads granucol holds constant
(``ramp=False``) carry ``AMPLITUDE=HOLD`` (1 from the step's start).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.export.inp import Deck
from granucol.export.materials import STANDARD_GRAVITY, write_material
from granucol.export.tube import (
    ContactSettings,
    calculix_contact_note,
    radial_scale,
    write_abaqus_tube,
    write_calculix_tube,
)

DIALECTS = ("abaqus", "calculix")
#: CCW (x = r, y = L - z) corner order of granucol's Q4 nodes
CAX4_ORDER = (3, 2, 1, 0)


@dataclass(frozen=True)
class StepSpec:
    """One ``*STEP``: granucol's load parameter from the previous step's end to ``t_end``."""

    name: str
    t_end: float
    increments: int = 10
    max_increments: int = 1000
    description: str = ""


@dataclass
class ExportedDeck:
    """The deck's text and what a reader needs to know about it."""

    text: str
    problem: str
    dialect: str
    n_nodes: int
    n_elements: int
    notes: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)


def _ids(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.int64) + 1


def write_problem(
    problem: Any,
    steps: list[StepSpec],
    dialect: str,
    title: str,
    material: Any,
    model: str,
    contact: ContactSettings | None = None,
    comments: list[str] | None = None,
) -> ExportedDeck:
    """The deck of a :class:`granucol.fem.Problem` (Q4 mesh) loaded along ``steps``.

    ``material`` is the case's ``material`` section and ``model`` the model
    name written (the cards of :mod:`granucol.export.materials`).
    """
    _check_exportable(problem, dialect)
    notes: list[str] = []
    info: dict[str, Any] = {}
    d = Deck()
    _write_heading(d, title, dialect, comments or [])
    element = element_type(problem.mesh)
    if element == "CAX4R":
        notes.append("mesh.integration=reduced: CAX4R (one point; ABAQUS and CalculiX add "
                     "hourglass control, granucol's one-point Q4 has none)")
        d.comment(notes[-1])
    scale = radial_scale(dialect, contact)
    info["radial_scale"] = scale
    if scale != 1.0:
        d.comment(f"wedge correction: every radial coordinate is r / cos(1 deg) = {scale:.10g} r "
                  "(CalculiX's 2-degree wedge puts its faces on chords, at r cos(1 deg) of its "
                  "nodes): the wedge then solves the axisymmetric problem of radius r; its "
                  "forces x 2 pi cos^2(1 deg) / sin(2 deg) are those of the full ring")
    _write_mesh(d, problem.mesh, element, scale)
    d.keyword("SOLID SECTION", elset="COLUMN", material="GRANULAR")
    d.data(1.0)
    note = write_material(d, "GRANULAR", material, model, dialect, problem.body_force)
    if note:
        notes.append(note)
    held, rough = _write_face_sets(d, problem)
    if problem.wall is not None:
        overhang = tube_overhang(problem)
        info["tube_overhang"] = overhang
        if dialect == "abaqus":
            info.update(write_abaqus_tube(d, problem, overhang))
        else:
            tube = write_calculix_tube(d, problem, material, contact or ContactSettings(),
                                       overhang, scale)
            info.update(tube)
            notes.append(calculix_contact_note(float(problem.wall.mu), tube))
    _write_model_boundaries(d, held, rough)
    _write_steps(d, problem, steps, dialect)
    mesh = problem.mesh
    return ExportedDeck(text=d.text(), problem=title, dialect=dialect, n_nodes=mesh.n_nodes,
                        n_elements=mesh.n_elements, notes=notes, info=info)


def element_type(mesh: Any) -> str:
    """CAX4 (full 2 x 2 Gauss points) or CAX4R (``mesh.integration=reduced``, one point)."""
    return "CAX4R" if mesh.rule.integration == "reduced" else "CAX4"


def platen_travel(problem: Any) -> float:
    """Largest prescribed axial displacement of a face (mm): how far the column can slide."""
    return max((abs(float(face.displacement)) for face in (problem.top, problem.bottom)
                if face.holds_uz), default=0.0)


def tube_overhang(problem: Any) -> float:
    """How far the rigid tube reaches beyond each end of the column (mm).

    10 % of L plus the platen travel: a column that slides by the whole travel
    stays on the tube (beyond its end a node has nothing to press on and the
    deck would silently lose wall friction).
    """
    return 0.1 * problem.mesh.length + platen_travel(problem)


def _check_exportable(problem: Any, dialect: str) -> None:
    """Refuse what a deck cannot state: other dialects and elements, extra dofs, mu(p)."""
    if dialect not in DIALECTS:
        raise InputError(f"must be abaqus or calculix, got {dialect!r}", field="dialect")
    if problem.mesh.rule.kind != "q4":
        raise InputError(f"the export writes CAX4 (q4) meshes, got {problem.mesh.rule.kind!r}",
                         field="mesh.element")
    if problem.initial_stress is not None or problem.prescribed is not None:
        raise InputError("initial stresses and extra prescribed dofs are not exported",
                         field="problem")
    if problem.wall is not None and callable(problem.wall.mu):
        raise InputError("a pressure-dependent mu(p) is not exported", field="wall.mu")


def _write_heading(d: Deck, title: str, dialect: str, comments: list[str]) -> None:
    d.keyword("HEADING")
    d.data(title)
    d.comment(f"written by granucol for {'ABAQUS/Standard' if dialect == 'abaqus' else 'CalculiX'}")
    d.comment("units: N, mm, MPa, s, t/mm^3; axisymmetric: x = r, y = L - z (height above "
              "the bottom face), gravity in -y")
    for text in comments:
        d.comment(text)


def _write_mesh(d: Deck, mesh: Any, element: str = "CAX4", scale: float = 1.0) -> None:
    """Nodes (x = scale r, y = L - z), CAX4 (or CAX4R) elements and the node, element and
    surface sets."""
    nn, ne = mesh.n_nodes, mesh.n_elements
    x = mesh.nodes[:, 0] * scale
    y = mesh.length - mesh.nodes[:, 1]
    d.keyword("NODE", nset="ALLNODES")
    d.rows((i + 1, x[i], y[i]) for i in range(nn))
    conn = mesh.elements[:, list(CAX4_ORDER)] + 1
    d.keyword("ELEMENT", type=element, elset="COLUMN")
    d.rows((e + 1, *conn[e]) for e in range(ne))
    row = np.arange(ne) // mesh.nr
    col = np.arange(ne) % mesh.nr
    sets = {
        "TOP": _ids(mesh.top_nodes),
        "BOTTOM": _ids(mesh.bottom_nodes),
        "WALL": _ids(mesh.wall_nodes),
        "AXIS": _ids(mesh.axis_nodes),
    }
    for name, members in sets.items():
        d.keyword("NSET", nset=name)
        d.labels(members)
    elsets = {
        "TOP_ELEMENTS": _ids(np.flatnonzero(row == 0)),
        "BOTTOM_ELEMENTS": _ids(np.flatnonzero(row == mesh.nz - 1)),
        "WALL_ELEMENTS": _ids(np.flatnonzero(col == mesh.nr - 1)),
    }
    for name, members in elsets.items():
        d.keyword("ELSET", elset=name)
        d.labels(members)
    for name, elset, face in (("TOP", "TOP_ELEMENTS", "S3"), ("BOTTOM", "BOTTOM_ELEMENTS", "S1"),
                              ("WALL", "WALL_ELEMENTS", "S2")):
        d.keyword("SURFACE", name=name, type="ELEMENT")
        d.data(elset, face)


def _write_face_sets(d: Deck, problem: Any) -> tuple[bool, bool]:
    """NSETs ``ROUGH`` (u_r held on rough faces) and ``HELD_CORNERS``; which were written."""
    mesh = problem.mesh
    held_corner = [int(n) for n in support_corners(problem)]
    rough_nodes: list[np.ndarray] = []
    for face, nodes in ((problem.top, mesh.top_nodes), (problem.bottom, mesh.bottom_nodes)):
        if face.rough:
            corner_in_contact = problem.wall is not None and int(nodes[-1]) not in held_corner
            rough_nodes.append(nodes[:-1] if corner_in_contact else nodes)
    if rough_nodes:
        d.keyword("NSET", nset="ROUGH")
        d.labels(_ids(np.unique(np.concatenate(rough_nodes))))
    if held_corner:
        d.keyword("NSET", nset="HELD_CORNERS")
        d.labels(_ids(np.array(sorted(set(held_corner)))))
    return bool(held_corner), bool(rough_nodes)


def _write_model_boundaries(d: Deck, held_corners: bool, rough: bool) -> None:
    """The HOLD amplitude and the conditions of every step: axis, held corners, rough faces."""
    d.keyword("AMPLITUDE", name="HOLD")
    d.data(0.0, 1.0, 1.0e6, 1.0)
    d.keyword("BOUNDARY")
    d.data("AXIS", 1, 1)
    if held_corners:
        d.data("HELD_CORNERS", 1, 1)
    if rough:
        d.data("ROUGH", 1, 1)


def _write_steps(d: Deck, problem: Any, steps: list[StepSpec], dialect: str) -> None:
    """One ``*STEP`` per :class:`StepSpec`: face loads, gravity, printed output."""
    t_prev = 0.0
    for k, step in enumerate(steps):
        period = 1.0
        d.comment(f"step {k + 1}: {step.description or step.name} "
                  f"(granucol load parameter t from {t_prev:g} to {step.t_end:g})")
        if dialect == "abaqus":
            d.keyword("STEP", name=step.name, inc=step.max_increments, nlgeom="NO")
        else:
            d.keyword("STEP", inc=step.max_increments)
        d.keyword("STATIC")
        d.data(period / step.increments, period, period * 1e-5, period / step.increments)
        _face_loads(d, problem, step.t_end, first=(k == 0))
        if problem.body_force:
            ramp = problem.ramp_body_force
            if ramp or k == 0:
                value = (step.t_end if ramp else 1.0) * STANDARD_GRAVITY
                d.keyword("DLOAD", amplitude=None if ramp else "HOLD")
                d.data("COLUMN", "GRAV", value, 0.0, -1.0, 0.0)
        _outputs(d, dialect, problem.wall is not None)
        d.keyword("END STEP")
        t_prev = step.t_end


def support_corners(problem: Any) -> np.ndarray:
    """Wall corner nodes held axially by a support (a face that holds u_z and does not move).

    granucol gives them no friction (a stuck node's friction is indeterminate
    and goes to the support); the deck holds their u_r, so they carry no
    contact force. Corners of a moving platen slide on the wall with Coulomb
    friction in granucol and stay in contact in the deck (their u_r free even
    on a rough face: the wall holds it).
    """
    if problem.wall is None:
        return np.zeros(0, dtype=np.int64)
    mesh = problem.mesh
    out = [int(nodes[-1]) for face, nodes in ((problem.top, mesh.top_nodes),
                                              (problem.bottom, mesh.bottom_nodes))
           if face.holds_uz and float(face.displacement) == 0.0]
    return np.array(sorted(set(out)), dtype=np.int64)


def _face_loads(d: Deck, problem: Any, t: float, first: bool) -> None:
    """Pressures and platen displacements of both faces at granucol's load parameter ``t``."""
    for face, nset, elset, label, sign in (
        (problem.top, "TOP", "TOP_ELEMENTS", "P3", -1.0),
        (problem.bottom, "BOTTOM", "BOTTOM_ELEMENTS", "P1", +1.0),
    ):
        if not (face.ramp or first):
            continue  # a held load stays as the first step set it
        amp = None if face.ramp else "HOLD"
        scale = t if face.ramp else 1.0
        if face.holds_uz:
            d.keyword("BOUNDARY", amplitude=amp)
            # a platen moves into the column: down (-y) on top, up (+y) at the bottom
            d.data(nset, 2, 2, sign * scale * float(face.displacement))
        elif face.pressure:
            d.keyword("DLOAD", amplitude=amp)
            d.data(elset, label, scale * face.pressure)


def _outputs(d: Deck, dialect: str, has_wall: bool) -> None:
    """Printed (.dat) results the verification reads, and field output for viewers."""
    for nset in ("TOP", "BOTTOM"):
        d.keyword("NODE PRINT", nset=nset, totals="YES")
        d.data("RF")
    d.keyword("NODE PRINT", nset="WALL")
    d.data("U")
    if has_wall and dialect == "calculix":
        d.keyword("NODE PRINT", nset="TUBE_INNER", totals="YES")
        d.data("RF")
    d.keyword("EL PRINT", elset="COLUMN")
    d.data("S")
    if dialect == "calculix":
        d.keyword("NODE FILE")
        d.data("U", "RF")
        d.keyword("EL FILE")
        d.data("S")
    else:
        d.keyword("OUTPUT", field=True, variable="PRESELECT")
        if has_wall:
            d.keyword("CONTACT PRINT")
            d.data("CSTRESS")
