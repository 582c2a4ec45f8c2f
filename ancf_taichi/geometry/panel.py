"""Circular cylindrical panels, for the verification of curved shells (docs/verification.md Sec. 1.4).

The panel's axis is the global x axis; the panel spans ``x in [0, length]`` and the polar angle
``theta in [-angle / 2, angle / 2]`` measured from the z axis, so a point of the mid-surface is
``r = (x, R sin theta, R cos theta)``. The element's parameters are x and the arc length ``s = R theta``:
node gradients ``r_x = e_x`` and ``r_s = (0, cos theta, -sin theta)``, and the element normal
``r_x x r_s`` points radially outward. Between the nodes the element's cubic Hermite interpolation
approximates the arc (docs/theory.md Sec. 1: geometry error falling like h^4).

The classical closed-form case is the panel with all four edges on *shear diaphragms* (Leissa 1973,
*Vibration of Shells*, NASA SP-288, Sec. 2.3; Soedel, *Vibrations of Shells and Plates*): on the curved
edges x = 0, L the radial and circumferential displacements vanish and the axial one is free; on the
straight edges theta = +-angle / 2 the radial and axial displacements vanish and the circumferential one is
free; no edge holds a rotation. :func:`shear_diaphragm_basis` gives the nodal displacements that meet
these conditions (sparse), for modal analysis (Z^T K Z, Z^T M Z): the radial condition on the straight edges is a
condition in a rotated frame, which the constant constraint matrix of ``geometry/constraints.py`` (held
coordinates and ties) does not express.
"""
from __future__ import annotations

import numpy as np

from ..errors import check_int, check_positive, check_range
from .constraints import null_space
from .mesh import Mesh, Tie


def cylindrical_panel_mesh(length: float, radius: float, angle: float, nx: int, ny: int,
                           split_at: tuple = ()) -> Mesh:
    """Panel of ``nx`` (axial) by ``ny`` (around) equal elements, ``angle`` in radians (0, pi].

    ``split_at``: interior node columns j (0 < j < ny, along the axis) split as a windIO skin's region
    boundaries are by ``layer_edges = "bonded"`` (docs/theory.md Sec. 12.1): the elements from column j
    on get their own nodes there, tied to the shared ones by r and r_x (the line runs along x) and
    bonded to their neighbour (``mesh.junctions``).

    ``info``: ``edge_nodes`` (x_min, x_max: the curved edges, split copies included; y_min, y_max: the
    straight ones), ``theta`` (ny + 1,) the node columns' polar angles, ``rotation`` (the identity: the
    plies' default fibre direction is the axis, as on a plate), ``radius``, ``angle``, ``length``,
    ``width`` (the arc R angle).
    """
    length = check_positive("panel length", length)
    radius = check_positive("panel radius", radius)
    angle = check_range("panel angle (rad)", angle, 0.0, np.pi, lo_open=True)
    nx = check_int("panel nx", nx, 1)
    ny = check_int("panel ny", ny, 1)
    theta = np.linspace(-angle / 2, angle / 2, ny + 1)
    x = np.linspace(0.0, length, nx + 1)
    X, T = np.meshgrid(x, theta, indexing="ij")  # node (i, j) is row i (ny + 1) + j
    X, T = X.reshape(-1), T.reshape(-1)
    nodes = np.zeros((X.size, 9))
    nodes[:, 0], nodes[:, 1], nodes[:, 2] = X, radius * np.sin(T), radius * np.cos(T)
    nodes[:, 3] = 1.0
    nodes[:, 7], nodes[:, 8] = np.cos(T), -np.sin(T)
    node_id = np.arange(X.size).reshape(nx + 1, ny + 1)
    left_id = node_id.copy()  # the nodes an element starting at column j uses there
    ties = []
    splits = sorted(set(int(c) for c in split_at))
    for j in splits:
        if not 0 < j < ny:
            raise ValueError(f"split_at column {j} is not an interior column (0 < j < {ny})")
        left_id[:, j] = nodes.shape[0] + np.arange(nx + 1)
        nodes = np.vstack([nodes, nodes[node_id[:, j]]])
        ties += [Tie(node=int(c), master=int(m), components=(0, 1, 2, 3, 4, 5))
                 for c, m in zip(left_id[:, j], node_id[:, j])]
    ei, ej = (a.reshape(-1) for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    elements = np.stack([left_id[ei, ej], left_id[ei + 1, ej], node_id[ei + 1, ej + 1], node_id[ei, ej + 1]],
                        axis=1).astype(np.int64)
    junctions = np.array([(i * ny + j - 1, 3, i * ny + j, 2) for j in splits for i in range(nx)],
                         dtype=np.int64).reshape(-1, 4)
    size = np.tile([length / nx, radius * angle / ny], (nx * ny, 1))
    edge_nodes = {"x_min": np.unique(np.concatenate([node_id[0, :], left_id[0, :]])),
                  "x_max": np.unique(np.concatenate([node_id[nx, :], left_id[nx, :]])),
                  "y_min": node_id[:, 0], "y_max": node_id[:, ny]}
    return Mesh(nodes=nodes, elements=elements, size=size, ties=tuple(ties), junctions=junctions, kind="plate",
                info={"edge_nodes": edge_nodes, "theta": theta, "rotation": np.eye(3),
                      "origin": np.zeros(3), "radius": radius, "angle": angle, "length": length,
                      "width": radius * angle})


def shear_diaphragm_conditions(mesh: Mesh) -> np.ndarray:
    """(n_conditions, n_dofs) rows C with C d = 0 for the nodal displacements d of a panel whose four
    edges are shear diaphragms (module docstring). Per node of a curved edge: the y and z components of
    r and of the along-edge gradient r_s. Per node of a straight edge at angle theta, with the radial
    unit vector n = (0, sin theta, cos theta): n . r, n . r_x, and the x components of r and r_x (the
    edge keeps its length: u_x = 0 along it)."""
    en, theta = mesh.info["edge_nodes"], mesh.info["theta"]
    rows = []

    def row(entries):
        r = np.zeros(mesh.n_dofs)
        for i, a in entries:
            r[i] = a
        rows.append(r)

    for edge in ("x_min", "x_max"):
        for nd in en[edge]:
            for c in (1, 2, 7, 8):
                row([(9 * nd + c, 1.0)])
    for edge, t in (("y_min", theta[0]), ("y_max", theta[-1])):
        n = (0.0, np.sin(t), np.cos(t))
        for nd in en[edge]:
            for base in (0, 3):
                row([(9 * nd + base + k, n[k]) for k in range(3)])
                row([(9 * nd + base, 1.0)])
    return np.array(rows)


def shear_diaphragm_basis_free(mesh: Mesh, B) -> np.ndarray:
    """(n_free, k) orthonormal basis of the free coordinates (q = B q_free + q_fixed, a model's
    constraints: a split panel's ties) whose displacements meet the shear diaphragms: the null space of
    C B by SVD. Dense: for verification meshes."""
    CB = shear_diaphragm_conditions(mesh) @ B
    return null_space(CB.toarray() if hasattr(CB, "toarray") else np.asarray(CB)).T.copy()


def shear_diaphragm_basis(mesh: Mesh):
    """(n_dofs, n_free) sparse orthonormal basis Z of the displacements allowed by the shear diaphragms:
    the conditions of :func:`shear_diaphragm_conditions` act node by node, so Z is block diagonal, one
    block per node, the null space of that node's rows by SVD (a corner's repeated conditions are
    dependent rows, which the rank test absorbs)."""
    import scipy.sparse as sp

    C = shear_diaphragm_conditions(mesh)
    node_of_row = np.argmax(np.abs(C), axis=1) // 9
    rows, cols, vals = [], [], []
    col = 0
    for nd in range(mesh.n_nodes):
        Cn = C[node_of_row == nd][:, 9 * nd: 9 * nd + 9]
        block = np.eye(9) if Cn.shape[0] == 0 else null_space(Cn).T
        r, c = np.nonzero(np.abs(block) > 1e-15)
        rows.append(9 * nd + r)
        cols.append(col + c)
        vals.append(block[r, c])
        col += block.shape[1]
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(mesh.n_dofs, col))
