"""Sparse direct solvers behind one function, chosen by measurement.

``"superlu"`` (scipy, always present) is the default and the fallback.
``"umfpack"`` (scikit-umfpack), ``"pardiso"`` (pypardiso) and
``"cholmod"`` (scikit-sparse; symmetric positive definite systems only,
i.e. no slipping friction, whose row coupling makes the matrix
unsymmetric) are used when installed and asked for, or picked by
``"auto"`` in the order of :data:`AUTO_ORDER` (measured in
benchmarks/bench_fem.py; see docs/fem.md).
"""

from __future__ import annotations

import importlib.util

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

SOLVERS = ("auto", "superlu", "umfpack", "pardiso", "cholmod")
AUTO_ORDER = ("superlu", "pardiso", "umfpack")


def available() -> list[str]:
    out = ["superlu"]
    if importlib.util.find_spec("scikits") and importlib.util.find_spec("scikits.umfpack"):
        out.append("umfpack")
    if importlib.util.find_spec("pypardiso"):
        out.append("pardiso")
    if importlib.util.find_spec("sksparse"):
        out.append("cholmod")
    return out


def resolve(name: str) -> str:
    if name not in SOLVERS:
        raise ValueError(f"unknown linear solver {name!r}; expected one of {SOLVERS}")
    have = available()
    if name == "auto":
        return next(s for s in AUTO_ORDER if s in have)
    if name not in have:
        raise ValueError(f"linear solver {name!r} is not installed (available: {have})")
    return name


def solve(A: sp.spmatrix, b: np.ndarray, name: str = "superlu", symmetric: bool = False):
    """Solve A x = b with the named direct solver (already resolved)."""
    A = sp.csr_matrix(A)
    if name == "pardiso":
        import pypardiso

        return pypardiso.spsolve(A, b)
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
