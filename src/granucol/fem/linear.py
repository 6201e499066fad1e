"""Sparse direct solvers behind one function, chosen by measurement.

``"band"`` (LAPACK's banded LU with partial pivoting, ``dgbsv``, through scipy) is what
``"auto"`` picks for the slender structured meshes of a column, whose dofs can be ordered
into a narrow band (:class:`BandLayout`, :func:`band_worthwhile`); ``"superlu"`` (scipy,
always present) for the rest, and the fallback.
``"umfpack"`` (scikit-umfpack), ``"pardiso"`` (pypardiso) and
``"cholmod"`` (scikit-sparse; symmetric positive definite systems only,
i.e. no slipping friction, whose row coupling makes the matrix
unsymmetric) are used when installed and asked for, or picked by
``"auto"`` in the order of :data:`AUTO_ORDER` (measured in
benchmarks/bench_fem.py; see docs/fem.md).
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

SOLVERS = ("auto", "superlu", "band", "umfpack", "pardiso", "cholmod")
AUTO_ORDER = ("superlu", "pardiso", "umfpack")
#: the largest band storage (bytes) "auto" accepts
BAND_MAX_BYTES = 256 * 2**20
#: below this many multiply-adds (n kl (kl + ku)) "auto" takes the band even where the band
#: is wider than sqrt(n); measured, benchmarks/bench_fem.py section 3
BAND_MAX_WORK = 8e8


@dataclass(frozen=True, eq=False)
class BandLayout:
    """A fixed CSR pattern in LAPACK's band storage: the dof order that narrows the band,
    the half bandwidths and, for every stored entry, its slot in that storage.

    LAPACK's ``ab`` is (2 kl + ku + 1, n) in Fortran order with ``A[i, j]`` at
    ``ab[kl + ku + i - j, j]`` (the first kl rows are room for the pivoting's fill);
    ``slots`` index the C-ordered (n, 2 kl + ku + 1) array that is its transpose.
    """

    perm: np.ndarray  # position in the band order -> dof
    kl: int
    ku: int
    slots: np.ndarray  # CSR entry -> flat slot in the band storage
    indptr: np.ndarray
    indices: np.ndarray

    @property
    def n(self) -> int:
        return int(self.perm.size)

    @property
    def ldab(self) -> int:
        return 2 * self.kl + self.ku + 1

    @property
    def nbytes(self) -> int:
        return 8 * self.ldab * self.n

    def matches(self, A: sp.csr_matrix) -> bool:
        """Whether ``A`` has exactly this pattern (equal index arrays)."""
        if A.shape != (self.n, self.n) or A.nnz != self.slots.size:
            return False
        return bool(np.array_equal(A.indptr, self.indptr)
                    and np.array_equal(A.indices, self.indices))  # fmt: skip


def band_layout(indptr: np.ndarray, indices: np.ndarray,
                orders: Sequence[np.ndarray] = ()) -> BandLayout:  # fmt: skip
    """The layout of a CSR pattern in the narrowest band of the candidate dof orders.

    Candidates: the pattern's own order and ``orders`` (each a permutation: position -> dof;
    the mesh's node orders, say), or reverse Cuthill-McKee where none are given (on the
    column meshes it is wider than the order across the short side: 105 against 55 at
    75 x 25; and scipy.sparse.csgraph imports scipy.sparse.linalg, 60 ms).
    """
    n = indptr.size - 1
    rows = np.repeat(np.arange(n), np.diff(indptr))
    cols = np.asarray(indices, dtype=np.int64)
    if cols.size and not (0 <= cols.min() and cols.max() < n):
        raise ValueError(f"column indices outside 0..{n - 1}: not a square pattern")
    candidates = [np.arange(n), *(np.asarray(o, dtype=np.int64) for o in orders)]
    for perm in candidates[1:]:
        if not np.array_equal(np.sort(perm), np.arange(n)):
            raise ValueError("each dof order must be a permutation of the dofs")
    if len(candidates) == 1:
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        pattern = sp.csr_matrix((np.ones(cols.size), cols, indptr), shape=(n, n))
        candidates.append(reverse_cuthill_mckee(pattern, symmetric_mode=False).astype(np.int64))
    best = None
    for perm in candidates:
        pos = np.empty(n, dtype=np.int64)
        pos[perm] = np.arange(n)
        d = pos[rows] - pos[cols]
        kl, ku = int(max(d.max(initial=0), 0)), int(max(-d.min(initial=0), 0))
        if best is None or kl + ku < best[1] + best[2]:
            best = (perm, kl, ku, pos)
    perm, kl, ku, pos = best
    slots = pos[cols] * (2 * kl + ku + 1) + (kl + ku + pos[rows] - pos[cols])
    return BandLayout(perm, kl, ku, slots, indptr, indices)


def band_worthwhile(layout: BandLayout) -> bool:
    """Whether ``"auto"`` takes the band: it fits :data:`BAND_MAX_BYTES` and is narrow
    (kl <= sqrt(n)) or cheap (n kl (kl + ku) <= :data:`BAND_MAX_WORK`).

    Measured against SuperLU (MMD(A^T + A)) on Newton-like matrices of structured Q4
    meshes, one BLAS thread (benchmarks/bench_fem.py, section 3b): 0.20-0.82 of SuperLU's
    time where this holds (75 x 25: 3.6 ms against 8.1 ms, 50 x 350: 87 ms against 171 ms),
    0.99-1.19 on the 100 x 100 and 150 x 150 squares, where it does not.
    """
    work = layout.n * layout.kl * (layout.kl + layout.ku)
    narrow = layout.kl <= math.sqrt(layout.n) or work <= BAND_MAX_WORK
    return layout.nbytes <= BAND_MAX_BYTES and narrow


def solve_band(layout: BandLayout, A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
    """Solve A x = b by LAPACK's banded LU (``dgbsv``, partial pivoting) in ``layout``; A real,
    with exactly the layout's pattern (:meth:`BandLayout.matches`: no duplicate entries)."""
    from scipy.linalg import lapack

    ab_t = np.zeros((layout.n, layout.ldab))
    ab_t.ravel()[layout.slots] = A.data
    perm = layout.perm
    _, _, x, info = lapack.dgbsv(layout.kl, layout.ku, ab_t.T, b[perm],
                                 overwrite_ab=1, overwrite_b=1)  # fmt: skip
    if info > 0:
        raise RuntimeError(f"Factor is exactly singular (band LU, pivot {info})")
    if info < 0:
        raise ValueError(f"dgbsv: illegal argument {-info}")
    out = np.empty_like(x)
    out[perm] = x
    return out


def available() -> list[str]:
    out = ["superlu", "band"]
    if importlib.util.find_spec("scikits") and importlib.util.find_spec("scikits.umfpack"):
        out.append("umfpack")
    if importlib.util.find_spec("pypardiso"):
        out.append("pardiso")
    if importlib.util.find_spec("sksparse"):
        out.append("cholmod")
    return out


def resolve(name: str, band: BandLayout | None = None) -> str:
    """The solver a name stands for; ``"auto"``: ``"band"`` where ``band`` is given and
    :func:`band_worthwhile`, else the first installed of :data:`AUTO_ORDER`."""
    if name not in SOLVERS:
        raise ValueError(f"unknown linear solver {name!r}; expected one of {SOLVERS}")
    have = available()
    if name == "auto":
        if band is not None and band_worthwhile(band):
            return "band"
        return next(s for s in AUTO_ORDER if s in have)
    if name not in have:
        raise ValueError(f"linear solver {name!r} is not installed (available: {have})")
    return name


def solve(A: sp.spmatrix, b: np.ndarray, name: str = "superlu", symmetric: bool = False,
          band: BandLayout | None = None) -> np.ndarray:
    """Solve A x = b with the named direct solver (already resolved); ``"band"`` in the
    layout ``band`` where A has its pattern, else in a layout made for A."""
    if not (sp.issparse(A) and A.format == "csr"):
        A = sp.csr_matrix(A)
    if A.shape[0] != A.shape[1]:
        raise ValueError(f"A must be square, got {A.shape}")
    real = np.isrealobj(A.data) and np.isrealobj(b)
    if name == "band" and real:  # LAPACK's dgbsv is real: a complex system goes to SuperLU
        if A.shape[0] == 0:
            return np.zeros(0)
        if band is None or not band.matches(A):
            A = A.copy()
            A.sum_duplicates()  # the layout holds one slot per entry (SuperLU sums them)
            band = band_layout(A.indptr, A.indices)
        return solve_band(band, A, b)
    if name == "pardiso":
        import pypardiso

        return pypardiso.spsolve(A, b)
    import scipy.sparse.linalg as spla  # here: the band path needs none of it (60 ms)

    if name == "umfpack":
        return spla.spsolve(A.tocsc(), b, use_umfpack=True)
    if name == "cholmod" and symmetric:
        from sksparse.cholmod import cholesky

        return cholesky(A.tocsc())(b)
    # SuperLU. The FE matrices are structurally symmetric (the slip row coupling
    # keeps the pattern), so the minimum-degree ordering of A^T + A with a weak
    # diagonal-pivoting threshold fills in half as much as COLAMD and factors
    # three times faster (50 x 350 Q4: 0.15 s against 0.48 s, benchmarks/bench_fem.py).
    # SuperLU factors CSC: the CSR arrays of A are the CSC arrays of A^T, so A^T is
    # factored (no conversion) and the transposed system solved.
    transposed = sp.csc_matrix((A.data, A.indices, A.indptr), shape=A.shape[::-1])
    lu = spla.splu(
        transposed,
        permc_spec="MMD_AT_PLUS_A",
        diag_pivot_thresh=0.01,
        options={"SymmetricMode": symmetric},
    )
    return lu.solve(b, trans="T")
