"""The rigid tube wall of an exported deck (see :mod:`granucol.export.deck`).

ABAQUS: an analytical rigid surface at r = R on a held rigid body, hard contact. CalculiX: a
fixed layer of CAX4 elements outside r = R and penalty contact, with the wedge correction of
the friction coefficient. Both reach ``overhang`` beyond the column's ends.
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
    d: Deck, problem: Any, material: Any, contact: ContactSettings, overhang: float
) -> dict[str, Any]:
    """A fixed CAX4 layer outside r = R and penalty contact with (wedge-corrected) friction."""
    mesh = problem.mesh
    mu = float(problem.wall.mu)
    kn, kt = contact.resolve(material.E, float(np.min(np.diff(mesh.z_lines))))
    wedge = math.cos(math.radians(WEDGE_HALF_ANGLE)) if contact.wedge_correction else 1.0
    mu_written = mu * wedge
    width = 0.1 * mesh.radius
    write_tube_layer(d, mesh, width, material.E, bool(problem.body_force), overhang)
    d.keyword("SURFACE INTERACTION", name="WALL_FRICTION")
    d.keyword("SURFACE BEHAVIOR", pressure__overclosure="LINEAR")
    d.data(kn)
    if contact.wedge_correction and mu:
        d.comment(f"wedge correction: mu = {mu:g} x cos(1 deg) = {mu_written:.8g} "
                  "(the 2-degree wedge widens the wall facets by 1/cos(1 deg))")
    if mu > 0:  # CalculiX rejects a zero friction coefficient: frictionless then
        d.keyword("FRICTION")
        d.data(mu_written, kt)
    d.keyword("CONTACT PAIR", interaction="WALL_FRICTION",
              type=contact.kind.upper().replace("-", " "))
    d.data("WALL", "TUBE")
    d.keyword("BOUNDARY")
    d.data("TUBE_NODES", 1, 2)
    return {"mu_written": mu_written, "normal_stiffness": kn, "stick_slope": kt,
            "wedge_correction": contact.wedge_correction, "tube_width": width,
            "contact": contact.kind}


def write_tube_layer(d: Deck, mesh: Any, width: float, E: float, weighted: bool,
                      overhang: float) -> None:
    """The CalculiX tube: CAX4 elements R <= r <= R + width on nodes of their own, surface S4.

    The layer reaches ``overhang`` beyond both ends (:func:`tube_overhang`).
    """
    L, R = mesh.length, mesh.radius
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
    mu_written = tube["mu_written"]
    wedge = (f"; wedge correction mu = {mu:g} cos(1 deg) = {mu_written:.6g}"
             if tube["wedge_correction"] and mu else "")
    return (f"CalculiX {tube['contact']} penalty contact: normal "
            f"{tube['normal_stiffness']:.4g} N/mm^3, stick slope "
            f"{tube['stick_slope']:.4g} N/mm^3" + wedge)
