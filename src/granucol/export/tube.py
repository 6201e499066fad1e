"""The rigid tube wall of an exported deck (see :mod:`granucol.export.deck`), and the wedge.

ABAQUS: an analytical rigid surface at r = R on a held rigid body, hard contact. CalculiX: a
fixed layer of CAX4 elements outside r = R and penalty contact. Both reach ``overhang``
beyond the column's ends.

The wedge correction (CalculiX). CalculiX solves an axisymmetric model as a 2-degree wedge of
3D elements, each node at (r cos 1 deg, +-r sin 1 deg). The wedge's faces in the r-theta plane
are chords: its wall facet lies at R cos(1 deg) from the axis, not at R, and so do all its
radial faces relative to its volume. Equilibrium, friction and stiffness together then act as
those of an axisymmetric column of radius R cos(1 deg): granucol's own mobilization force for
R cos(1 deg) differs from the one for R by +1.76e-4 at mu = 0.3 and +7.76e-4 at mu = 0.9, what
an uncorrected ccx deck gives (+1.76e-4, +7.7e-4; docs/verification.md). The correction
writes every radial coordinate of the CalculiX deck as r / cos(1 deg) (``radial_scale``), so
the chords lie where granucol's column has its radii; ccx's forces on the wedge are then scaled
to the full ring by 2 pi cos^2(1 deg) / sin(2 deg) (:func:`wedge_force_factor`). Writing mu
cos(1 deg) instead corrects the friction term alone, which is the whole effect only in
Janssen's one-dimensional limit (the force a function of mu L / R): it held at mu = 0.3 and
left half of the effect at mu = 0.9.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from granucol.errors import InputError
from granucol.export.inp import Deck

#: CalculiX contact pair types (``*CONTACT PAIR, TYPE=...``)
CONTACT_KINDS = ("node-to-surface", "surface-to-surface")
WEDGE_HALF_ANGLE = 1.0  # deg: CalculiX expands axisymmetric elements into a 2-degree wedge


def radial_scale(dialect: str, contact: ContactSettings | None) -> float:
    """The factor on every radial coordinate of a deck: 1 / cos(1 deg) for CalculiX with the
    wedge correction (the module docstring), else 1."""
    if dialect != "calculix" or not (contact or ContactSettings()).wedge_correction:
        return 1.0
    return 1.0 / math.cos(math.radians(WEDGE_HALF_ANGLE))


def wedge_force_factor(scale: float = 1.0) -> float:
    """ccx's force on its 2-degree wedge -> the force on granucol's full ring.

    The wedge's end faces are triangles of area r'^2 sin(2 deg) / 2 on the deck's radii
    r' = scale r, so a force per area of the ring needs 2 pi / (sin(2 deg) scale^2).
    """
    return 2.0 * math.pi / (math.sin(math.radians(2.0 * WEDGE_HALF_ANGLE)) * scale**2)


@dataclass(frozen=True)
class ContactSettings:
    """Penalty settings of the CalculiX deck (ABAQUS uses hard contact and its defaults).

    ``normal_stiffness`` (N/mm^3): slope of the linear pressure-overclosure law,
    ``None``: ``normal_factor`` E / h_wall with h_wall the smallest wall
    element. ``stick_slope`` (N/mm^3): tangential penalty, ``None``:
    ``stick_factor`` times the normal stiffness.
    """

    normal_stiffness: float | None = None
    stick_slope: float | None = None
    normal_factor: float = 1.0e4
    stick_factor: float = 1.0e-2
    wedge_correction: bool = True
    kind: str = "node-to-surface"

    def __post_init__(self) -> None:
        if self.kind not in CONTACT_KINDS:
            raise InputError(f"must be {' or '.join(CONTACT_KINDS)}, got {self.kind!r}",
                             field="contact")

    def resolve(self, E: float, h_wall: float) -> tuple[float, float]:
        kn = self.normal_stiffness or self.normal_factor * E / h_wall
        kt = self.stick_slope or self.stick_factor * kn
        if not (kn > 0 and kt > 0):
            raise InputError("penalty stiffnesses must be > 0", field="contact")
        return kn, kt


def write_abaqus_tube(d: Deck, problem: Any, overhang: float) -> dict[str, Any]:
    """An analytical rigid surface at r = R on a held rigid body, hard contact with friction.

    The surface reaches ``overhang`` beyond both ends (:func:`tube_overhang`).
    """
    mesh = problem.mesh
    L, R = mesh.length, mesh.radius
    mu = float(problem.wall.mu)
    ref = mesh.n_nodes + 1
    d.comment("rigid tube wall: analytical rigid surface at r = R on a held rigid body")
    d.keyword("NODE", nset="TUBE_REF")
    d.data(ref, R, 0.5 * L)
    d.keyword("SURFACE", type="SEGMENTS", name="TUBE")
    d.data("START", R, -overhang)
    d.data("LINE", R, L + overhang)
    d.keyword("RIGID BODY", analytical_surface="TUBE", ref_node=ref)
    d.keyword("SURFACE INTERACTION", name="WALL_FRICTION")
    if mu > 0:
        d.keyword("FRICTION")
        d.data(mu)
    d.keyword("SURFACE BEHAVIOR", pressure__overclosure="HARD")
    d.keyword("CONTACT PAIR", interaction="WALL_FRICTION")
    d.data("WALL", "TUBE")
    d.keyword("BOUNDARY")
    d.data("TUBE_REF", 1, 6)
    return {"mu_written": mu}


def write_calculix_tube(
    d: Deck, problem: Any, material: Any, contact: ContactSettings, overhang: float,
    scale: float = 1.0,
) -> dict[str, Any]:
    """A fixed CAX4 layer outside r = R and penalty contact with friction; radial coordinates
    times ``scale`` (:func:`radial_scale`)."""
    mesh = problem.mesh
    mu = float(problem.wall.mu)
    kn, kt = contact.resolve(material.E, float(np.min(np.diff(mesh.z_lines))))
    mu_written = mu
    width = 0.1 * mesh.radius
    write_tube_layer(d, mesh, width, material.E, bool(problem.body_force), overhang, scale)
    d.keyword("SURFACE INTERACTION", name="WALL_FRICTION")
    d.keyword("SURFACE BEHAVIOR", pressure__overclosure="LINEAR")
    d.data(kn)
    if mu > 0:  # CalculiX rejects a zero friction coefficient: frictionless then
        d.keyword("FRICTION")
        d.data(mu_written, kt)
    d.keyword("CONTACT PAIR", interaction="WALL_FRICTION",
              type=contact.kind.upper().replace("-", " "))
    d.data("WALL", "TUBE")
    d.keyword("BOUNDARY")
    d.data("TUBE_NODES", 1, 2)
    return {"mu_written": mu_written, "normal_stiffness": kn, "stick_slope": kt,
            "wedge_correction": contact.wedge_correction, "radial_scale": scale,
            "tube_width": width, "contact": contact.kind}


def write_tube_layer(d: Deck, mesh: Any, width: float, E: float, weighted: bool,
                     overhang: float, scale: float = 1.0) -> None:
    """The CalculiX tube: CAX4 elements R <= r <= R + width on nodes of their own, surface S4.

    The layer reaches ``overhang`` beyond both ends (:func:`tube_overhang`); its radial
    coordinates are written times ``scale``.
    """
    L, R = mesh.length, mesh.radius * scale
    width = width * scale
    yl = np.concatenate([[L + overhang], L - mesh.z_lines, [-overhang]])
    nz = yl.size
    inner = mesh.n_nodes + 1 + np.arange(nz)
    outer = inner + nz
    d.comment(f"rigid tube wall: a fixed CAX4 layer {R:g} <= r <= {R + width:g} mm, "
              f"{-overhang:g} <= y <= {L + overhang:g} mm, every node held")
    d.keyword("NODE", nset="TUBE_NODES")
    d.rows((int(inner[j]), R, yl[j]) for j in range(nz))
    d.rows((int(outer[j]), R + width, yl[j]) for j in range(nz))
    d.keyword("NSET", nset="TUBE_INNER")
    d.labels(inner)
    first = mesh.n_elements + 1
    d.keyword("ELEMENT", type="CAX4", elset="TUBE_ELEMENTS")
    # element j spans y_{j+1} .. y_j; CCW: inner-low, outer-low, outer-up, inner-up
    d.rows((first + j, int(inner[j + 1]), int(outer[j + 1]), int(outer[j]), int(inner[j]))
           for j in range(nz - 1))
    d.keyword("SOLID SECTION", elset="TUBE_ELEMENTS", material="TUBE")
    d.data(1.0)
    d.keyword("MATERIAL", name="TUBE")
    d.keyword("ELASTIC")
    d.data(1000.0 * E, 0.3)
    if weighted:
        d.keyword("DENSITY")  # unused (no load on the held layer), avoids a warning
        d.data(1.0e-9)
    d.keyword("SURFACE", name="TUBE", type="ELEMENT")
    d.data("TUBE_ELEMENTS", "S4")


def calculix_contact_note(mu: float, tube: dict[str, Any]) -> str:
    wedge = (f"; wedge correction: radial coordinates r / cos(1 deg) (x {tube['radial_scale']:.8g})"
             if tube["wedge_correction"] else "")
    return (f"CalculiX {tube['contact']} penalty contact: normal "
            f"{tube['normal_stiffness']:.4g} N/mm^3, stick slope "
            f"{tube['stick_slope']:.4g} N/mm^3" + wedge)
