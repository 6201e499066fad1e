"""CSR positions of the wall dofs' rows and columns in the Newton matrix's fixed pattern.

The contact laws change the Newton matrix in place on the pattern the assembler fixes: the
slip rows' combination (:func:`row_slots`), the penalty law's coupling entry
(:func:`csr_position`) and the dilating wall's elimination of u_r (:func:`column_slots`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from granucol.fem.assembly import Assembler


def csr_position(asm: Assembler, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The CSR position of each entry (rows[k], cols[k])."""
    indptr, indices = asm._indptr, asm._indices
    out = np.empty(rows.size, dtype=np.int64)
    for k, (r, c) in enumerate(zip(rows, cols, strict=True)):
        a, b = indptr[r], indptr[r + 1]
        out[k] = a + int(np.searchsorted(indices[a:b], c))
    return out


def row_slots(asm: Assembler, nodes: np.ndarray) -> tuple[np.ndarray, ...]:
    """CSR positions of the u_r and u_z rows of each node and their owner index."""
    indptr = asm._indptr
    rs, zs, owner = [], [], []
    for k, n in enumerate(nodes):
        a0, a1 = indptr[2 * n], indptr[2 * n + 1]
        b0, b1 = indptr[2 * n + 1], indptr[2 * n + 2]
        if a1 - a0 != b1 - b0:  # pragma: no cover - pattern invariant
            raise AssertionError("u_r and u_z rows of a node differ in pattern")
        rs.append(np.arange(a0, a1))
        zs.append(np.arange(b0, b1))
        owner.append(np.full(a1 - a0, k))
    if not rs:
        return tuple(np.zeros(0, dtype=np.int64) for _ in range(3))
    return np.concatenate(rs), np.concatenate(zs), np.concatenate(owner)


def column_slots(asm: Assembler, nodes: np.ndarray) -> tuple[np.ndarray, ...]:
    """CSR positions of the u_r and u_z columns of each node (in every row of the u_r
    column's pattern, which the u_z column shares) and their owner index."""
    indptr, indices = asm._indptr, asm._indices
    rs, zs, owner = [], [], []
    for k, n in enumerate(nodes):
        rows = indices[indptr[2 * n] : indptr[2 * n + 1]]  # the pattern is symmetric
        for i in rows:
            a, b = indptr[i], indptr[i + 1]
            pos = a + int(np.searchsorted(indices[a:b], 2 * n))
            if indices[pos + 1] != 2 * n + 1:  # pragma: no cover - pattern invariant
                raise AssertionError("u_r and u_z columns of a node differ in pattern")
            rs.append(pos)
            zs.append(pos + 1)
            owner.append(k)
    as_array = [np.asarray(x, dtype=np.int64) for x in (rs, zs, owner)]
    return as_array[0], as_array[1], as_array[2]
