"""Vectorized axisymmetric element computations and sparse assembly.

Axisymmetric small-strain kinematics (thesis 5.4.1; Bathe 1996, 5.3):
strain vector (eps_rr, eps_zz, eps_tt, gamma_rz) with
eps_rr = du_r/dr, eps_zz = du_z/dz, eps_tt = u_r / r,
gamma_rz = du_r/dz + du_z/dr (engineering shear), and the volume element
2 pi r dr dz, so that every nodal force is a total force in N over the full
circumference. Degrees of freedom: ``2 * node`` is u_r, ``2 * node + 1`` is u_z.

The CSR sparsity pattern is built once; each assembly only scatters the
element matrices into the fixed ``data`` array with :func:`numpy.bincount`.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np
import scipy.sparse as sp

from granucol.compiled import compiled
from granucol.fem import linear
from granucol.fem.elements import (
    edge_shape_derivatives,
    edge_shape_functions,
    gauss_1d,
    shape_functions,
)
from granucol.fem.mesh import Mesh

TWO_PI = 2.0 * np.pi


def kernel() -> ModuleType | None:
    """The compiled stiffness loop (:mod:`._kernel_assembly`), or None for the numpy
    reference (numba missing, or ``GRANUCOL_NUMBA=0``: :func:`granucol.compiled.compiled`)."""
    return compiled("granucol.fem._kernel_assembly")


def weak_points(tangent: np.ndarray, limit: float) -> np.ndarray:
    """Points whose tangent (npts, 4, 4) has every |entry| below ``limit``: by the compiled
    pass where there is one, else in numpy (``max |D_ij| < limit``; a nan is never weak)."""
    loops = kernel()
    if loops is not None and tangent.dtype == np.float64 and tangent.shape[1:] == (4, 4):
        return loops.weak_points(tangent, limit)  # one pass, no temporaries
    return np.abs(tangent).reshape(tangent.shape[0], -1).max(axis=1) < limit


class Assembler:
    """Precomputed B matrices, integration weights and the sparsity pattern of a mesh."""

    def __init__(self, mesh: Mesh):
        self.mesh = mesh
        rule = mesh.rule
        pts, w = rule.quadrature()
        N, dN = shape_functions(rule.kind, pts)  # (nq, nen), (nq, nen, 2)
        X = mesh.nodes[mesh.elements]  # (ne, nen, 2)
        J = np.einsum("qak,eal->eqkl", dN, X)  # J_kl = d x_l / d xi_k
        det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
        if np.any(det <= 0):
            raise ValueError("mesh has inverted or degenerate elements")
        inv = np.empty_like(J)
        inv[..., 0, 0] = J[..., 1, 1] / det
        inv[..., 1, 1] = J[..., 0, 0] / det
        inv[..., 0, 1] = -J[..., 0, 1] / det
        inv[..., 1, 0] = -J[..., 1, 0] / det
        dNdx = np.einsum("eqlk,qak->eqal", inv, dN)  # (ne, nq, nen, 2)
        r = np.einsum("qa,ea->eq", N, X[..., 0])
        z = np.einsum("qa,ea->eq", N, X[..., 1])
        ne, nq, nen = dNdx.shape[0], dNdx.shape[1], dNdx.shape[2]
        B = np.zeros((ne, nq, 4, 2 * nen))
        B[:, :, 0, 0::2] = dNdx[..., 0]
        B[:, :, 1, 1::2] = dNdx[..., 1]
        B[:, :, 2, 0::2] = N[None, :, :] / r[:, :, None]
        B[:, :, 3, 0::2] = dNdx[..., 1]
        B[:, :, 3, 1::2] = dNdx[..., 0]
        self.N = N
        self.B = B
        self.weights = TWO_PI * r * det * w[None, :]  # (ne, nq): dV = 2 pi r dA
        self.qp_r = r
        self.qp_z = z
        self.n_qp = ne * nq
        self.nq = nq
        self.dofs = np.empty((ne, 2 * nen), dtype=np.int64)
        self.dofs[:, 0::2] = 2 * mesh.elements
        self.dofs[:, 1::2] = 2 * mesh.elements + 1
        self.n_dofs = mesh.n_dofs
        self._build_pattern()
        self._build_strain_operator()
        self._band: linear.BandLayout | None = None

    # ------------------------------------------------------------ pattern
    def _build_pattern(self) -> None:
        """CSR pattern from the node graph (nen^2 pairs per element, not (2 nen)^2).

        Dof rows 2n and 2n+1 of node n hold the columns 2m, 2m+1 of every
        neighbour m in increasing order, so the slot of entry (2n+i, 2m+j) is
        4 nptr[n] + 2 i deg(n) + 2 (q - nptr[n]) + j with q the node-pair slot.
        """
        elements = self.mesh.elements
        nn = self.mesh.n_nodes
        nen = elements.shape[1]
        a = np.repeat(elements, nen, axis=1).ravel()
        b = np.tile(elements, (1, nen)).ravel()
        unique, inverse = np.unique(a * nn + b, return_inverse=True)
        rows_n = unique // nn
        deg = np.bincount(rows_n, minlength=nn)
        nptr = np.concatenate([[0], np.cumsum(deg)])
        q = inverse.reshape(elements.shape[0], nen, nen)  # node-pair slot per (a, b)
        n_of = elements[:, :, None]
        base = 4 * nptr[n_of] + 2 * (q - nptr[n_of])  # (ne, nen, nen)
        # element dof order: (2 a + i, 2 b + j)
        slot = np.empty((elements.shape[0], nen, 2, nen, 2), dtype=np.int64)
        for i in range(2):
            for j in range(2):
                slot[:, :, i, :, j] = base + 2 * i * deg[n_of] + j
        self._scatter = slot.reshape(elements.shape[0], -1).ravel()
        self._nnz = 4 * unique.size
        cols_n = unique % nn
        # column indices: for each node row, neighbours' (2m, 2m+1), repeated for i = 0, 1
        indices = np.empty(self._nnz, dtype=np.int32)
        dof_rows = np.repeat(np.arange(2 * nn), np.repeat(2 * deg, 2))
        node_of_row = dof_rows // 2
        pos = np.arange(self._nnz) - (4 * nptr[node_of_row] + (dof_rows % 2) * 2 * deg[node_of_row])
        indices[:] = 2 * cols_n[nptr[node_of_row] + pos // 2] + pos % 2
        self._indices = indices
        indptr = np.zeros(2 * nn + 1, dtype=np.int64)
        indptr[1:] = np.cumsum(np.repeat(2 * deg, 2))
        self._indptr = indptr.astype(np.int32)

    def _build_strain_operator(self) -> None:
        """The strain operator as one sparse matrix (n_qp * 4, n_dofs) and its transpose:
        strains and internal forces are then two sparse products, not einsums over B."""
        ne, nq, nc, nd = self.B.shape
        rows = np.broadcast_to(np.arange(ne * nq * nc).reshape(ne, nq, nc, 1), self.B.shape)
        cols = np.broadcast_to(self.dofs[:, None, None, :], self.B.shape)
        keep = self.B != 0.0
        shape = (ne * nq * nc, self.n_dofs)
        self._strain_op = sp.csr_matrix((self.B[keep], (rows[keep], cols[keep])), shape=shape)
        self._strain_op_t = self._strain_op.T.tocsr()

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """CSR matrix on the fixed pattern from element matrices (ne, nd, nd)."""
        values = np.bincount(self._scatter, weights=data.ravel(), minlength=self._nnz)
        return sp.csr_matrix(
            (values, self._indices.copy(), self._indptr.copy()), shape=(self.n_dofs,) * 2
        )

    def band_layout(self) -> linear.BandLayout:
        """The pattern in LAPACK's band storage (made once): the narrower of the node
        orders along r first and along z first (or the mesh's own).
        A slender column numbered across its short side has a narrow band (75 x 25 Q4:
        kl = 55 of 3,952 dofs)."""
        if self._band is None:
            nodes = self.mesh.nodes
            orders = []
            for primary, secondary in ((0, 1), (1, 0)):
                node_order = np.lexsort((nodes[:, secondary], nodes[:, primary]))
                orders.append(np.stack([2 * node_order, 2 * node_order + 1], axis=1).ravel())
            self._band = linear.band_layout(self._indptr, self._indices, orders)
        return self._band

    # ------------------------------------------------------------ fields
    def strain(self, u: np.ndarray) -> np.ndarray:
        """Strain at every integration point, (ne * nq, 4) in (rr, zz, tt, rz)."""
        return (self._strain_op @ u).reshape(-1, 4)

    def internal_force(self, stress: np.ndarray) -> np.ndarray:
        """f_int = sum_e int B^T sigma dV (N), from stresses (ne * nq, 4)."""
        weighted = stress.reshape(-1, 4) * self.weights.reshape(-1, 1)
        return self._strain_op_t @ weighted.ravel()

    def stiffness(self, tangent: np.ndarray, compiled: bool = True) -> sp.csr_matrix:
        """K = sum_e int B^T D B dV from tangents (ne * nq, 4, 4).

        ``compiled``: by the numba loop where numba is installed (importing numba costs
        about 0.5 s: a stiffness assembled once is cheaper in numpy).
        """
        compiled = kernel() if compiled else None
        if compiled is None:
            return self.stiffness_reference(tangent)
        D = np.ascontiguousarray(tangent, dtype=float).reshape(-1, 4, 4)
        data = compiled.stiffness_data(self.B, self.weights, D, self._scatter, self._nnz)
        return sp.csr_matrix((data, self._indices.copy(), self._indptr.copy()),
                             shape=(self.n_dofs,) * 2)

    def stiffness_reference(self, tangent: np.ndarray) -> sp.csr_matrix:
        """:meth:`stiffness` in numpy: element matrices by einsum, scattered by bincount."""
        ne, nq = self.B.shape[0], self.nq
        D = tangent.reshape(ne, nq, 4, 4)
        DB = D @ self.B  # (ne, nq, 4, nd)
        BtW = np.swapaxes(self.B, 2, 3) * self.weights[:, :, None, None]
        Ke = np.einsum("eqai,eqib->eab", BtW, DB, optimize=True)
        return self.matrix(Ke)

    def body_force(self, unit_weight: float) -> np.ndarray:
        """Nodal forces of a body force ``unit_weight`` (N/mm^3) acting in +z (down)."""
        fe = np.einsum("qa,eq->ea", self.N, self.weights) * unit_weight
        f = np.zeros(self.n_dofs)
        np.add.at(f, 2 * self.mesh.elements + 1, fe)
        return f

    def volume(self) -> float:
        return float(self.weights.sum())

    # ------------------------------------------------------------ edges
    def edge_integrals(self, edges: np.ndarray) -> np.ndarray:
        """int N_a 2 pi r ds over each edge for each edge node: (n_edges, k)."""
        k = edges.shape[1]
        s, w = gauss_1d(4)
        Ne = edge_shape_functions(k, s)  # (ns, k)
        dNe = edge_shape_derivatives(k, s)
        X = self.mesh.nodes[edges]  # (n_edges, k, 2)
        dx = np.einsum("sa,eal->esl", dNe, X)
        jac = np.linalg.norm(dx, axis=-1)  # (n_edges, ns)
        r = np.einsum("sa,ea->es", Ne, X[..., 0])
        return np.einsum("sa,es,s->ea", Ne, TWO_PI * r * jac, w)

    def nodal_areas(self, edges: np.ndarray) -> np.ndarray:
        """Consistent tributary area (mm^2) of every node of the mesh on these edges."""
        a = np.zeros(self.mesh.n_nodes)
        np.add.at(a, edges, self.edge_integrals(edges))
        return a

    def pressure_load(self, edges: np.ndarray, pressure: float, direction: float) -> np.ndarray:
        """Nodal z-forces of a uniform normal pressure on a face z = const.

        ``pressure`` compression-positive (MPa); ``direction`` +1 pushes in +z
        (a load on the top face), -1 in -z (the bottom face).
        """
        f = np.zeros(self.n_dofs)
        np.add.at(f, 2 * edges + 1, direction * pressure * self.edge_integrals(edges))
        return f

    # ------------------------------------------------------------ recovery
    def nodal_average(self, qp_values: np.ndarray) -> np.ndarray:
        """Integration-point values (ne * nq, m) extrapolated to nodes and averaged."""
        mesh = self.mesh
        E = mesh.rule.extrapolation_matrix()  # (nen, nq)
        v = qp_values.reshape(mesh.n_elements, self.nq, -1)
        ve = np.einsum("aq,eqm->eam", E, v)
        out = np.zeros((mesh.n_nodes, v.shape[-1]))
        count = np.zeros(mesh.n_nodes)
        np.add.at(out, mesh.elements, ve)
        np.add.at(count, mesh.elements, 1.0)
        return out / count[:, None]
