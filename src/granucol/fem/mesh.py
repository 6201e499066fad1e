"""Structured meshes of the column cross-section (r, z) in [0, R] x [0, L].

``z`` is the depth below the loaded end: z = 0 is the top face (where the
surcharge or the platen acts), z = L the bottom face, and gravity acts in
+z. ``r = 0`` is the axis, ``r = R`` the rigid tube wall. The thesis's meshes
(6.1.2, 6.2.1) are uniform 50 x 350 and 20 x 25 4-node quads; grading puts
smaller elements towards the wall and the loaded end, where the stresses
are singular at the corner (r, z) = (R, 0) (6.1.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granucol.fem.elements import ElementRule


def graded_coordinates(length: float, n: int, grade: float, fine_at_end: bool) -> np.ndarray:
    """n + 1 coordinates on [0, length], geometric sizes with largest/smallest = ``grade``.

    The smallest element is at 0, or at ``length`` when ``fine_at_end``.
    """
    if n < 1:
        raise ValueError("need at least one element")
    if grade < 1.0:
        raise ValueError("grade must be >= 1 (ratio of the largest to the smallest element)")
    if n == 1 or grade == 1.0:
        x = np.linspace(0.0, length, n + 1)
    else:
        q = grade ** (1.0 / (n - 1))
        h = q ** np.arange(n)
        x = np.concatenate([[0.0], np.cumsum(h)])
        x *= length / x[-1]
    if fine_at_end:
        x = length - x[::-1]
    x[0], x[-1] = 0.0, length
    return x


@dataclass(frozen=True)
class Mesh:
    """Nodes (nn, 2) as (r, z); elements (ne, nen) in the local order of :mod:`elements`.

    Elements are numbered row by row from the top, r fastest: element
    ``j * nr + i`` spans [r_i, r_i+1] x [z_j, z_j+1].
    """

    nodes: np.ndarray
    elements: np.ndarray
    rule: ElementRule
    radius: float
    length: float
    nr: int
    nz: int
    r_lines: np.ndarray
    z_lines: np.ndarray
    top_edges: np.ndarray = field(repr=False)
    bottom_edges: np.ndarray = field(repr=False)
    wall_edges: np.ndarray = field(repr=False)

    @property
    def n_nodes(self) -> int:
        return self.nodes.shape[0]

    @property
    def n_elements(self) -> int:
        return self.elements.shape[0]

    @property
    def n_dofs(self) -> int:
        return 2 * self.n_nodes

    def _on(self, coord: int, value: float) -> np.ndarray:
        scale = max(self.radius, self.length)
        return np.flatnonzero(np.abs(self.nodes[:, coord] - value) <= 1e-12 * scale)

    @property
    def axis_nodes(self) -> np.ndarray:
        """Nodes on r = 0, sorted by z."""
        n = self._on(0, 0.0)
        return n[np.argsort(self.nodes[n, 1])]

    @property
    def wall_nodes(self) -> np.ndarray:
        """Nodes on r = R, sorted by z (top first)."""
        n = self._on(0, self.radius)
        return n[np.argsort(self.nodes[n, 1])]

    @property
    def top_nodes(self) -> np.ndarray:
        n = self._on(1, 0.0)
        return n[np.argsort(self.nodes[n, 0])]

    @property
    def bottom_nodes(self) -> np.ndarray:
        n = self._on(1, self.length)
        return n[np.argsort(self.nodes[n, 0])]


def _with_midpoints(lines: np.ndarray) -> np.ndarray:
    """Grid lines with the mid-side lines of quadratic elements between them."""
    out = np.empty(2 * lines.size - 1)
    out[0::2] = lines
    out[1::2] = 0.5 * (lines[:-1] + lines[1:])
    return out


def structured_mesh(
    radius: float,
    length: float,
    nr: int,
    nz: int,
    element: str = "q4",
    integration: str = "full",
    grade_r: float = 1.0,
    grade_z: float = 1.0,
) -> Mesh:
    """Structured mesh of (0, R) x (0, L); finest at the wall and at the loaded end z = 0.

    ``grade_r`` / ``grade_z``: ratio of the largest to the smallest element
    size in r / z (1 = uniform, the thesis's meshes).
    """
    if radius <= 0 or length <= 0:
        raise ValueError("radius and length must be > 0")
    if nr < 1 or nz < 1:
        raise ValueError("nr and nz must be >= 1")
    rule = ElementRule(element, integration)
    r_lines = graded_coordinates(radius, nr, grade_r, fine_at_end=True)
    z_lines = graded_coordinates(length, nz, grade_z, fine_at_end=False)
    quadratic = element != "q4"
    rr, zz = (_with_midpoints(r_lines), _with_midpoints(z_lines)) if quadratic else (r_lines,
                                                                                    z_lines)
    mr, mz = rr.size, zz.size
    grid_r, grid_z = np.meshgrid(rr, zz, indexing="xy")  # (mz, mr)
    gid = np.arange(mr * mz).reshape(mz, mr)
    keep = np.ones((mz, mr), dtype=bool)
    if element == "q8":  # no centre nodes
        keep[1::2, 1::2] = False
    new_id = -np.ones(mr * mz, dtype=np.int64)
    new_id[keep.ravel()] = np.arange(int(keep.sum()))
    nodes = np.column_stack([grid_r[keep], grid_z[keep]])

    i = np.arange(nr)[None, :]
    j = np.arange(nz)[:, None]
    s = 2 if quadratic else 1
    c0, r0 = s * i, s * j  # lower-left grid index (column in r, row in z)

    def g(dr: int, dz: int) -> np.ndarray:
        return new_id[gid[r0 + dz, c0 + dr]].ravel()

    # local order: corners (r-, z-), (r+, z-), (r+, z+), (r-, z+), then mid-sides, centre
    if element == "q4":
        conn = [g(0, 0), g(1, 0), g(1, 1), g(0, 1)]
    else:
        conn = [g(0, 0), g(2, 0), g(2, 2), g(0, 2), g(1, 0), g(2, 1), g(1, 2), g(0, 1)]
        if element == "q9":
            conn.append(g(1, 1))
    elements = np.column_stack(conn).astype(np.int64)
    if np.any(elements < 0):  # pragma: no cover - construction invariant
        raise AssertionError("mesh construction referenced a removed node")

    def edges(line: np.ndarray) -> np.ndarray:
        """Edges along a grid line of global grid ids: (n_edges, 2 or 3) ends first."""
        ids = new_id[line]
        if quadratic:
            return np.column_stack([ids[0:-1:2], ids[2::2], ids[1::2]])
        return np.column_stack([ids[:-1], ids[1:]])

    return Mesh(
        nodes=nodes,
        elements=elements,
        rule=rule,
        radius=float(radius),
        length=float(length),
        nr=nr,
        nz=nz,
        r_lines=r_lines,
        z_lines=z_lines,
        top_edges=edges(gid[0, :]),
        bottom_edges=edges(gid[-1, :]),
        wall_edges=edges(gid[:, -1]),
    )
