"""Constraints as one constant matrix: q = B q_free + q_fixed (paper Sec. 3: connectivity B1 and
boundary conditions B2 in one).

* clamped nodes: all 9 coordinates held at the reference values (``root_clamp = "full"``, the paper's
  clamp), or r, the gradient along the clamped edge and the normal component of the gradient across it
  (``root_clamp = "rotation"``, the Kirchhoff clamp: the membrane strains at the edge stay free; the
  full clamp forces them to zero and stiffens the edge element, docs/span_convergence.md);
* ties (skin junctions): ``q[9 n + c] = factor * q[9 m + c]``, the slave row of B copies the master's;
* fixed components (reduced-order model, paper Sec. 7): single coordinates held at the reference.

Since B is constant, the reduced mass matrix B^T M B stays constant.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .mesh import Mesh

# components of the in-plane gradients dr1/dx, dr2/dx, dr1/dy, dr2/dy in the 9-vector [r, r_x, r_y]
REDUCED_ORDER_COMPONENTS = (3, 4, 6, 7)
ROOT_CLAMPS = ("full", "rotation")


@dataclass(frozen=True)
class Constraints:
    """q = B q_free + q_fixed.

    B : (n_dofs, n_free) sparse CSR with entries 0/±factor; q_fixed : (n_dofs,) reference values at the
    fixed coordinates, zero elsewhere; free_dofs : (n_free,) the full index that each free coordinate is
    (-1 for a combination of coordinates: the rotation clamp's in-plane directions of a cross-edge
    gradient, where rows of B hold two or three entries and ``restrict`` solves B^T B q = B^T q_full).
    """

    B: sp.csr_matrix
    q_fixed: np.ndarray
    free_dofs: np.ndarray
    _normal: object = field(default=None, repr=False, compare=False)  # factor of B^T B (general B)
    _single: object = field(default=None, init=False, repr=False, compare=False)
    _gather: object = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        # Rows of B with at most one entry (free, tied with a factor, or fixed; everything but the
        # rotation clamp): B q and B^T f as an index gather and a bincount, the same sums in the same
        # order as the sparse products without their per-call overhead (which dominates small models)
        B = self.B.tocsr()
        counts = np.diff(B.indptr)
        if counts.max(initial=0) <= 1:
            rows = np.nonzero(counts)[0]
            first = B.indptr[rows]
            cols, fac = B.indices[first].astype(np.intp), B.data[first]
            object.__setattr__(self, "_single", (rows, cols, fac))
            if rows.size == B.shape[1] and np.all(fac == 1.0) and np.array_equal(cols, np.arange(cols.size)):
                # no ties: each free coordinate is one full coordinate, in order (plates, clamped strips)
                object.__setattr__(self, "_gather", rows)

    @property
    def n_free(self) -> int:
        return int(self.B.shape[1])

    def expand(self, q_free: np.ndarray) -> np.ndarray:
        if self._single is None or not _real_vector(q_free):
            return self.B @ q_free + self.q_fixed
        q = self.q_fixed.copy()
        if self._gather is not None:  # q_fixed is zero at the free coordinates
            q[self._gather] = q_free
            return q
        rows, cols, fac = self._single
        q[rows] += fac * q_free[cols]
        return q

    def expand_rate(self, v_free: np.ndarray) -> np.ndarray:
        """Velocities and accelerations: the fixed part does not move."""
        if self._single is None or np.ndim(v_free) != 1:
            return self.B @ v_free
        rows, cols, fac = self._single
        v = np.zeros(self.q_fixed.shape, dtype=np.result_type(v_free, fac))
        v[rows] = fac * v_free[cols]
        return v

    def restrict(self, q: np.ndarray) -> np.ndarray:
        """The free coordinates of a full vector that satisfies the constraints."""
        if self._normal is None:
            return np.asarray(q)[self.free_dofs]
        return self._normal.solve(self.B.T @ (np.asarray(q, dtype=float) - self.q_fixed))

    def reduce_vector(self, f: np.ndarray) -> np.ndarray:
        """B^T f of a full vector f (n_dofs,): the generalised force on the free coordinates."""
        if self._single is None or not _real_vector(f):
            return self.B.T @ f
        if self._gather is not None:
            return f[self._gather].astype(float, copy=False)
        rows, cols, fac = self._single
        return np.bincount(cols, weights=fac * f[rows], minlength=self.B.shape[1])

    def reduce_matrix(self, K) -> sp.csr_matrix:
        return (self.B.T @ K @ self.B).tocsr()


def cross_edge_gradients(mesh: Mesh) -> dict:
    """Clamped node -> offset (3: r_x, 6: r_y) of its gradient across the clamped edge, from the elements
    with two nodes on the clamp: element sides 0-1 and 2-3 run along x (r_y crosses them), 1-2 and 3-0
    along y (r_x crosses them)."""
    root = set(int(nd) for nd in np.asarray(mesh.clamped, dtype=np.int64))
    cross = {}
    for el in np.asarray(mesh.elements):
        on = [k for k in range(4) if int(el[k]) in root]
        if len(on) != 2:
            continue
        c = 6 if tuple(sorted(on)) in ((0, 1), (2, 3)) else 3
        for k in on:
            cross[int(el[k])] = c
    return cross


def _real_vector(x) -> bool:
    """x is a 1-D real ndarray (the fast paths' case; np.ndim and np.iscomplexobj cost ~1.5 us a call,
    a tenth of a small model's force call)."""
    return isinstance(x, np.ndarray) and x.ndim == 1 and x.dtype.kind != "c"


def build_constraints(mesh: Mesh, reduced_order: bool = False, root_clamp: str = "full") -> Constraints:
    if root_clamp not in ROOT_CLAMPS:
        from ..errors import InputError

        raise InputError(f"geometry.root_clamp = {root_clamp!r} is not one of {list(ROOT_CLAMPS)}")
    n = mesh.n_dofs
    e0 = mesh.nodes.reshape(-1)
    status = np.full(n, -1, dtype=np.int64)  # -1 free, -2 fixed, >=0 tied to that full index
    factor = np.ones(n)
    cross = cross_edge_gradients(mesh) if root_clamp == "rotation" else {}
    for node in np.asarray(mesh.clamped, dtype=np.int64):
        status[9 * node: 9 * node + 9] = -2
        c = cross.get(int(node))
        if c is not None:
            status[9 * node + c: 9 * node + c + 3] = -1  # held below by n . r_c = 0 only
    for node, comp in np.asarray(mesh.fixed_components, dtype=np.int64).reshape(-1, 2):
        status[9 * node + comp] = -2
    if reduced_order:
        for node in range(mesh.n_nodes):
            for comp in REDUCED_ORDER_COMPONENTS:
                status[9 * node + comp] = -2
    for tie in mesh.ties:
        for comp in tie.components:
            i, j = 9 * tie.node + comp, 9 * tie.master + comp
            if status[i] == -2:
                continue  # a held coordinate stays held
            status[i] = j
            factor[i] = tie.factor
    # resolve chains of ties to their root (a master that is itself tied)
    for i in np.nonzero(status >= 0)[0]:
        j, f = status[i], factor[i]
        seen = 0
        while status[j] >= 0:
            f *= factor[j]
            j = status[j]
            seen += 1
            if seen > n:
                raise ValueError("cyclic ties in mesh")
        status[i], factor[i] = (j, f) if status[j] == -1 else (-2, 1.0)
    free = np.nonzero(status == -1)[0]
    col = np.full(n, -1, dtype=np.int64)
    col[free] = np.arange(free.size)
    rows, cols, vals = [free], [col[free]], [np.ones(free.size)]
    tied = np.nonzero(status >= 0)[0]
    rows.append(tied)
    cols.append(col[status[tied]])
    vals.append(factor[tied])
    B = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, free.size)
    )
    q_fixed = np.where(status == -2, e0, 0.0)
    base = Constraints(B=B, q_fixed=q_fixed, free_dofs=free)
    if not cross:
        return base
    return impose_conditions(base, normal_slope_conditions(mesh, cross))


def normal_slope_conditions(mesh: Mesh, cross: dict) -> list:
    """The rotation clamp's conditions n . r_c = 0, one per clamped node (n the reference unit normal
    there, r_c its cross-edge gradient, ``cross`` from ``cross_edge_gradients``; n . R_c = 0 holds in
    the reference), each a dict {full index: coefficient} for ``impose_conditions``."""
    out = []
    for nd, c in cross.items():
        X = mesh.nodes[nd]
        normal = np.cross(X[3:6], X[6:9])
        normal /= np.linalg.norm(normal)
        out.append({9 * nd + c + comp: float(normal[comp]) for comp in range(3)})
    return out


def null_space(C: np.ndarray) -> np.ndarray:
    """(k, n) orthonormal rows spanning the null space of the dense (m, n) matrix C, by SVD: the right
    singular vectors beyond its numerical rank (singular values above 1e-10 of the largest)."""
    _, sv, vt = np.linalg.svd(C)
    rank = int((sv > 1e-10 * sv[0]).sum())
    return vt[rank:]


def impose_conditions(c: Constraints, conditions) -> Constraints:
    """The constraints with the homogeneous linear conditions sum_i a_i q[i] = 0 added, each a dict
    {full index i: a_i} (the reference configuration must satisfy them).

    B = B1 Z: Z spans the free coordinates of B1 that satisfy them. Each group of columns coupled by the
    conditions (one node's gradient components, and those of the nodes tied to it: both skins at a sharp
    trailing edge) gets an orthonormal null-space basis from the SVD of its conditions; the other columns
    stay as they are. Rows of the new B may hold several entries, so ``restrict`` solves
    B^T B q = B^T (q_full - q_fixed).
    """
    import scipy.sparse.linalg as spla

    B1 = c.B.tocsr()
    n_free = B1.shape[1]
    rows = []  # the conditions on the columns of B1: {column: coefficient}
    for cond in conditions:
        row: dict = {}
        for i, a in cond.items():
            r = B1.getrow(i)
            for j, v in zip(r.indices, r.data):
                row[int(j)] = row.get(int(j), 0.0) + a * v
        row = {j: v for j, v in row.items() if abs(v) > 1e-14}
        if row:
            rows.append(row)
    # groups of columns coupled through the conditions (union-find)
    parent = {}

    def find(j):
        while parent.setdefault(j, j) != j:
            parent[j] = parent[parent[j]]
            j = parent[j]
        return j

    for row in rows:
        cols = list(row)
        for j in cols:  # every column of a condition joins a group (a one-column condition fixes it)
            parent[find(j)] = find(cols[0])
    groups: dict = {}
    for j in parent:
        groups.setdefault(find(j), set()).add(j)
    touched = set(parent)
    keep = np.array([j for j in range(n_free) if j not in touched], dtype=np.int64)
    ri, ci, vals = list(keep), list(range(keep.size)), [1.0] * keep.size
    col = keep.size
    for grp in groups.values():
        grp = sorted(grp)
        C = np.array([[row.get(j, 0.0) for j in grp] for row in rows if any(j in row for j in grp)])
        for z in null_space(C):
            for i, j in enumerate(grp):
                if abs(z[i]) > 1e-15:
                    ri.append(j)
                    ci.append(col)
                    vals.append(z[i])
            col += 1
    Z = sp.csr_matrix((vals, (ri, ci)), shape=(n_free, col))
    B = (B1 @ Z).tocsr()
    free_new = np.concatenate([np.asarray(c.free_dofs)[keep], np.full(col - keep.size, -1, dtype=np.int64)])
    return Constraints(B=B, q_fixed=c.q_fixed, free_dofs=free_new, _normal=spla.splu((B.T @ B).tocsc()))
