"""Sparse assembly of element matrices (plate elements, junctions, any energy term with its own elements).

The element tangents come from the kernels as a dense (n_elem, m, m) block array; this module sums them
into one symmetric scipy CSR matrix, in the free coordinates when the constraint matrix B allows it.
"""
from __future__ import annotations

import numpy as np


class TangentAssembler:
    """Assembles (n_elem, m, m) element matrices into a symmetric scipy CSR matrix.

    ``element_dofs`` (n_elem, m): the full coordinates of each element's rows (m = 36 for the plate
    element; other energy terms, such as junctions, bring their own m). The COO -> CSR index pattern is
    computed once. With ``B`` (q = B q_free + q_fixed) whose rows hold at most one entry (free, tied with
    a factor, or fixed), the matrix is assembled directly in the free coordinates: K_red = B^T K B
    without forming K. Element matrices are symmetrised, (K_e + K_e^T)/2, since the exact Hessian is
    symmetric and the finite-difference one only nearly so.
    """

    def __init__(self, element_dofs: np.ndarray, n_dofs: int, B=None):
        element_dofs = np.asarray(element_dofs)
        ne, m = element_dofs.shape
        rows = np.repeat(element_dofs, m, axis=1).reshape(-1)  # (ne*m*m,) row of entry (e,i,j)
        cols = np.tile(element_dofs, (1, m)).reshape(-1)
        weight = None
        n = n_dofs
        self.general_B = None
        if B is not None and np.diff(B.tocsr().indptr).max(initial=0) > 1:
            # rows with several entries (the rotation clamp's combinations): assemble the full matrix,
            # then B^T K B
            self.general_B = B.tocsr()
            self._full = TangentAssembler(element_dofs, n_dofs, None)
            self.shape = (B.shape[1], B.shape[1])
            return
        if B is not None:
            B = B.tocsr()
            counts = np.diff(B.indptr)
            col_of = np.full(n_dofs, -1, dtype=np.int64)
            fac_of = np.zeros(n_dofs)
            has = counts == 1
            col_of[has] = B.indices[B.indptr[:-1][has]]
            fac_of[has] = B.data[B.indptr[:-1][has]]
            keep = (col_of[rows] >= 0) & (col_of[cols] >= 0)
            weight = fac_of[rows[keep]] * fac_of[cols[keep]]
            rows, cols = col_of[rows[keep]], col_of[cols[keep]]
            self.keep = keep
            n = B.shape[1]
        else:
            self.keep = None
        keys = rows.astype(np.int64) * n + cols
        uniq, inv = np.unique(keys, return_inverse=True)
        self.inverse = inv.reshape(-1)
        self.weight = weight
        self.indices = (uniq % n).astype(np.int32)
        self.indptr = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int32)
        self.nnz = uniq.size
        self.shape = (n, n)
        self.n_elem = ne

    def assemble(self, Ke: np.ndarray, symmetrise: bool = True):
        import scipy.sparse as sp

        if self.general_B is not None:
            K = self._full.assemble(Ke, symmetrise)
            return (self.general_B.T @ K @ self.general_B).tocsr()

        if symmetrise:
            Ke = 0.5 * (Ke + np.swapaxes(Ke, 1, 2))
        vals = Ke.reshape(-1)
        if self.keep is not None:
            vals = vals[self.keep] * self.weight
        data = np.bincount(self.inverse, weights=vals, minlength=self.nnz)
        return sp.csr_matrix((data, self.indices.copy(), self.indptr.copy()), shape=self.shape)
