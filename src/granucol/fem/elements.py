"""Isoparametric quadrilaterals for axisymmetric solids (thesis 5.4.1, 6.1.2).

Reference square ``[-1, 1]^2``; local node order counter-clockwise, corners
first, then mid-sides (Q8, Q9), then the centre (Q9):

```
 3 --- 6 --- 2        xi  -> r
 |           |        eta -> z
 7     8     5
 |           |
 0 --- 4 --- 1
```

The thesis's element is the 4-node bilinear quad (ABAQUS CAX4); the 8-node
serendipity (CAX8) and 9-node Lagrange quads are the quadratic options.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
_MIDS = np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
NODE_COORDS = {
    "q4": _CORNERS,
    "q8": np.vstack([_CORNERS, _MIDS]),
    "q9": np.vstack([_CORNERS, _MIDS, [[0.0, 0.0]]]),
}
#: Gauss orders per element and integration scheme (points per direction).
GAUSS_ORDER = {
    ("q4", "full"): 2,
    ("q4", "reduced"): 1,
    ("q8", "full"): 3,
    ("q8", "reduced"): 2,
    ("q9", "full"): 3,
    ("q9", "reduced"): 2,
}
ELEMENT_TYPES = tuple(NODE_COORDS)
INTEGRATIONS = ("full", "reduced")


def gauss_1d(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre points and weights on [-1, 1]."""
    x, w = np.polynomial.legendre.leggauss(order)
    return x, w


def gauss_2d(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss rule on the square: points (nq, 2) with xi fastest, weights (nq,)."""
    x, w = gauss_1d(order)
    xi, eta = np.meshgrid(x, x, indexing="xy")
    wq = np.outer(w, w)
    return np.column_stack([xi.ravel(), eta.ravel()]), wq.ravel()


def _lagrange3(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1D quadratic Lagrange functions at -1, 0, 1 and their derivatives, (3, n)."""
    n = np.stack([0.5 * x * (x - 1.0), 1.0 - x * x, 0.5 * x * (x + 1.0)])
    d = np.stack([x - 0.5, -2.0 * x, x + 0.5])
    return n, d


def shape_functions(kind: str, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape functions N (n, nen) and derivatives dN/d(xi, eta) (n, nen, 2) at ``points`` (n, 2)."""
    xi = np.asarray(points[:, 0], dtype=float)
    eta = np.asarray(points[:, 1], dtype=float)
    if kind == "q4":
        xs, es = _CORNERS[:, 0], _CORNERS[:, 1]
        N = 0.25 * (1 + np.outer(xi, xs)) * (1 + np.outer(eta, es))
        dxi = 0.25 * xs[None, :] * (1 + np.outer(eta, es))
        deta = 0.25 * es[None, :] * (1 + np.outer(xi, xs))
        return N, np.stack([dxi, deta], axis=-1)
    if kind == "q9":
        # tensor product of 1D quadratics; index of -1, 0, 1 per node
        idx = {-1.0: 0, 0.0: 1, 1.0: 2}
        ix = np.array([idx[v] for v in NODE_COORDS["q9"][:, 0]])
        ie = np.array([idx[v] for v in NODE_COORDS["q9"][:, 1]])
        nx, dx = _lagrange3(xi)
        ne, de = _lagrange3(eta)
        N = (nx[ix] * ne[ie]).T
        dxi = (dx[ix] * ne[ie]).T
        deta = (nx[ix] * de[ie]).T
        return N, np.stack([dxi, deta], axis=-1)
    if kind == "q8":
        n_pts = xi.size
        N = np.empty((n_pts, 8))
        dxi = np.empty((n_pts, 8))
        deta = np.empty((n_pts, 8))
        for a, (xa, ea) in enumerate(NODE_COORDS["q8"]):
            if a < 4:
                p, q = 1 + xi * xa, 1 + eta * ea
                s = xi * xa + eta * ea - 1
                N[:, a] = 0.25 * p * q * s
                dxi[:, a] = 0.25 * xa * q * (s + p)
                deta[:, a] = 0.25 * ea * p * (s + q)
            elif xa == 0.0:
                N[:, a] = 0.5 * (1 - xi * xi) * (1 + eta * ea)
                dxi[:, a] = -xi * (1 + eta * ea)
                deta[:, a] = 0.5 * ea * (1 - xi * xi)
            else:
                N[:, a] = 0.5 * (1 + xi * xa) * (1 - eta * eta)
                dxi[:, a] = 0.5 * xa * (1 - eta * eta)
                deta[:, a] = -eta * (1 + xi * xa)
        return N, np.stack([dxi, deta], axis=-1)
    raise ValueError(f"unknown element type {kind!r}; expected one of {ELEMENT_TYPES}")


def edge_shape_functions(n_edge_nodes: int, s: np.ndarray) -> np.ndarray:
    """1D shape functions on an edge with 2 or 3 nodes (ends first, then middle), (n, k)."""
    if n_edge_nodes == 2:
        return np.column_stack([0.5 * (1 - s), 0.5 * (1 + s)])
    n, _ = _lagrange3(s)
    return np.column_stack([n[0], n[2], n[1]])


def edge_shape_derivatives(n_edge_nodes: int, s: np.ndarray) -> np.ndarray:
    if n_edge_nodes == 2:
        return np.column_stack([-0.5 * np.ones_like(s), 0.5 * np.ones_like(s)])
    _, d = _lagrange3(s)
    return np.column_stack([d[0], d[2], d[1]])


@dataclass(frozen=True)
class ElementRule:
    """An element type with its integration rule."""

    kind: str
    integration: str = "full"

    def __post_init__(self) -> None:
        if self.kind not in NODE_COORDS:
            raise ValueError(f"unknown element type {self.kind!r}; expected one of {ELEMENT_TYPES}")
        if self.integration not in INTEGRATIONS:
            raise ValueError(f"unknown integration {self.integration!r}; expected {INTEGRATIONS}")

    @property
    def n_nodes(self) -> int:
        return NODE_COORDS[self.kind].shape[0]

    @property
    def order(self) -> int:
        return GAUSS_ORDER[(self.kind, self.integration)]

    @property
    def edge_nodes(self) -> int:
        return 2 if self.kind == "q4" else 3

    def quadrature(self) -> tuple[np.ndarray, np.ndarray]:
        return gauss_2d(self.order)

    def extrapolation_matrix(self) -> np.ndarray:
        """(nen, nq) matrix taking integration-point values to element nodes.

        Least-squares fit of {1, xi, eta, xi eta} (or a constant for one point)
        through the points, evaluated at the nodes: exact for the bilinear
        part of a field, the usual stress recovery for quads.
        """
        pts, _ = self.quadrature()
        nodes = NODE_COORDS[self.kind]

        def basis(p: np.ndarray) -> np.ndarray:
            if pts.shape[0] == 1:
                return np.ones((p.shape[0], 1))
            return np.column_stack([np.ones(p.shape[0]), p[:, 0], p[:, 1], p[:, 0] * p[:, 1]])

        return basis(nodes) @ np.linalg.pinv(basis(pts))
