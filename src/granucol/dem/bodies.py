"""The atoms of a column: the grains, the rigid top plate and the rigid bottom disc.

The plate and the disc are discs of spheres (atom types PLATE and DISC) that LAMMPS moves
as one body each (:mod:`granucol.dem.column`).
"""

from __future__ import annotations

import math

import numpy as np

from granucol.dem.params import DemParameters

GRAIN, PLATE, DISC = 1, 2, 3


def hex_disc(radius: float, spacing: float) -> np.ndarray:
    """Centres (x, y) of a disc of spheres: a hexagonal lattice inside ``radius - spacing``
    and a ring at ``radius - spacing / 2``, so that no grain passes the rim."""
    points = []
    rows = int(radius / (spacing * math.sqrt(3) / 2)) + 2
    for j in range(-rows, rows + 1):
        y = j * spacing * math.sqrt(3) / 2
        shift = 0.5 * spacing * (j % 2)
        for i in range(-rows - 1, rows + 2):
            x = i * spacing + shift
            if math.hypot(x, y) <= radius - 1.5 * spacing:
                points.append((x, y))
    ring_r = radius - 0.5 * spacing
    n_ring = max(3, int(2 * math.pi * ring_r / spacing))
    for k in range(n_ring):
        a = 2 * math.pi * k / n_ring
        points.append((ring_r * math.cos(a), ring_r * math.sin(a)))
    return np.array(points)


def column_atoms(params: DemParameters, positions: np.ndarray, diameters: np.ndarray, plate: bool,
           disc: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int]:
    """Positions, diameters and types of the grains followed by the plate's and the disc's
    spheres; with the number of plate and disc spheres.

    The plate lies just above the highest grain, the disc (half-size spheres) just below
    the lowest.
    """
    d = params.diameter
    grains_x = np.asarray(positions, float)
    grains_d = np.asarray(diameters, float)
    x, dia, types = grains_x, grains_d, np.full(len(grains_d), GRAIN)
    n_plate = n_disc = 0
    if plate:
        spots = hex_disc(params.radius, d)
        z_plate = float((grains_x[:, 2] + grains_d / 2).max() + d / 2 + 0.02 * d)
        x = np.vstack([x, np.column_stack([spots, np.full(len(spots), z_plate)])])
        dia = np.concatenate([dia, np.full(len(spots), d)])
        types = np.concatenate([types, np.full(len(spots), PLATE)])
        n_plate = len(spots)
    if disc:
        small = 0.5 * d
        spots = hex_disc(params.radius, small)
        z_disc = float((grains_x[:, 2] - grains_d / 2).min() - small / 2)
        x = np.vstack([x, np.column_stack([spots, np.full(len(spots), z_disc)])])
        dia = np.concatenate([dia, np.full(len(spots), small)])
        types = np.concatenate([types, np.full(len(spots), DISC)])
        n_disc = len(spots)
    return x, dia, types, n_plate, n_disc
