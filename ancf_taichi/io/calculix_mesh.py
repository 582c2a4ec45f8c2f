"""Shell mesh of an ANCF mesh's reference surface for CalculiX (overview: :mod:`ancf_taichi.io.calculix`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import check_choice, check_int, check_positive

ELEMENT_TYPES = ("S8R", "S4", "S4R")
#: collar material stiffness relative to the blade's
COLLAR_STIFFNESS = 100.0
#: default collar width relative to the first shell element's width at the root
COLLAR_WIDTH = 0.25


# -- shell mesh -------------------------------------------------------------------------------------------
@dataclass
class ShellModel:
    """The shell mesh of an ANCF mesh's reference surface and what the decks need of it.

    Attributes
    ----------
    nodes : (n_nodes, 3) float           node positions, m (deck node k + 1 is row k)
    elements : (n_elem, 4 or 8) int      blade shell elements, 0-based node rows
    element_type : str                   "S8R", "S4" or "S4R"
    source_element : (n_elem,) int       ANCF element each shell element comes from
    collar_elements : (n_collar, 4 or 8) int
    root : (k,) int                      nodes on the clamped edge
    held : (m,) int                      nodes whose translations are held (root and collar)
    points : dict                        ANCF named point -> nearest blade node
    point_offset : dict                  named point -> distance from the ANCF point to that node, m
    subdivisions : int                   s, shell elements per ANCF element edge
    grid : (n_anc_elem, S + 1, S + 1) int  node of every sample point (-1: unused centre point)
    hinges : (n_h, 2) int                pairs of coincident nodes with equal translations (junction
                                         "hinge"), held nodes left out
    x_grid : (n_anc_elem, S + 1, S + 1)  local x / a of every sample point (:func:`sample_grid`)
    info : dict                          tolerance, merged point count, ANCF mesh kind, ...
    """

    nodes: np.ndarray
    elements: np.ndarray
    element_type: str
    source_element: np.ndarray
    collar_elements: np.ndarray
    root: np.ndarray
    held: np.ndarray
    points: dict
    point_offset: dict
    subdivisions: int
    grid: np.ndarray
    hinges: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    info: dict = field(default_factory=dict)
    x_grid: np.ndarray | None = None

    @property
    def n_nodes(self) -> int:
        return int(self.nodes.shape[0])

    @property
    def n_elements(self) -> int:
        return int(self.elements.shape[0])

    @property
    def quadratic(self) -> bool:
        return self.elements.shape[1] == 8

    def area(self, elements=None) -> float:
        """Mid-surface area of the (blade) shell elements, m^2, by 3 x 3 Gauss on their shape functions."""
        el = self.elements if elements is None else elements
        total = 0.0
        for xi, eta, w in _gauss_2d(3):
            _, dN = _shell_shape(xi, eta, el.shape[1])
            X = self.nodes[el]  # (n_el, nn, 3)
            g1 = np.einsum("k,ekc->ec", dN[0], X)
            g2 = np.einsum("k,ekc->ec", dN[1], X)
            total += w * np.linalg.norm(np.cross(g1, g2), axis=1).sum()
        return float(total)


def _gauss_2d(n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    for i in range(n):
        for j in range(n):
            yield x[i], x[j], w[i] * w[j]


def _shell_shape(xi: float, eta: float, nn: int):
    """Shape functions (nn,) and derivatives (2, nn) of the 4-node bilinear or 8-node serendipity quad
    on [-1, 1]^2 in CalculiX/Abaqus node order."""
    cx = np.array([-1.0, 1.0, 1.0, -1.0])
    cy = np.array([-1.0, -1.0, 1.0, 1.0])
    if nn == 4:
        N = 0.25 * (1 + cx * xi) * (1 + cy * eta)
        dN = np.array([0.25 * cx * (1 + cy * eta), 0.25 * cy * (1 + cx * xi)])
        return N, dN
    N = np.zeros(8)
    dN = np.zeros((2, 8))
    for k in range(4):
        a, b = cx[k], cy[k]
        N[k] = 0.25 * (1 + a * xi) * (1 + b * eta) * (a * xi + b * eta - 1)
        dN[0, k] = 0.25 * a * (1 + b * eta) * (2 * a * xi + b * eta)
        dN[1, k] = 0.25 * b * (1 + a * xi) * (a * xi + 2 * b * eta)
    # mid-sides 5 (eta = -1), 6 (xi = 1), 7 (eta = 1), 8 (xi = -1)
    N[4] = 0.5 * (1 - xi**2) * (1 - eta)
    N[5] = 0.5 * (1 + xi) * (1 - eta**2)
    N[6] = 0.5 * (1 - xi**2) * (1 + eta)
    N[7] = 0.5 * (1 - xi) * (1 - eta**2)
    dN[:, 4] = [-xi * (1 - eta), -0.5 * (1 - xi**2)]
    dN[:, 5] = [0.5 * (1 - eta**2), -(1 + xi) * eta]
    dN[:, 6] = [-xi * (1 + eta), 0.5 * (1 - xi**2)]
    dN[:, 7] = [-0.5 * (1 - eta**2), -(1 - xi) * eta]
    return N, dN


class _UnionFind:
    def __init__(self, n):
        self.p = np.arange(n)

    def find(self, i):
        p = self.p
        root = i
        while p[root] != root:
            root = p[root]
        while p[i] != root:
            p[i], i = root, p[i]
        return root

    def union(self, i, j):
        ri, rj = self.find(i), self.find(j)
        if ri != rj:
            self.p[max(ri, rj)] = min(ri, rj)


def _node_classes(mesh, full_only: bool = False) -> np.ndarray:
    """(n_nodes,) class of every ANCF node: tied nodes (skin junctions) share the master's class.
    ``full_only``: only ties of all 9 coordinates (rigid junctions) count."""
    uf = _UnionFind(mesh.n_nodes)
    for t in mesh.ties:
        if not full_only or set(t.components) >= set(range(9)):
            uf.union(int(t.node), int(t.master))
    return np.array([uf.find(i) for i in range(mesh.n_nodes)])


def _edge_paths(S: int):
    """The four element edges as (ANCF local node pair, grid (j, i) path P -> Q in counter-clockwise order,
    inward direction as (+-1 along r_x, +-1 along r_y))."""
    r = np.arange(S + 1)
    z, f = np.zeros(S + 1, int), np.full(S + 1, S)
    return [
        ((0, 1), np.stack([z, r], 1), (0, 1)),          # y = 0: inward +r_y
        ((1, 2), np.stack([r, f], 1), (-1, 0)),         # x = a: inward -r_x
        ((2, 3), np.stack([f, r[::-1]], 1), (0, -1)),   # y = b: inward -r_y
        ((3, 0), np.stack([r[::-1], z], 1), (1, 0)),    # x = 0: inward +r_x
    ]


def _grid_gradients(mesh, S: int, x_grid=None):
    """(n_elem, S + 1, S + 1, 3) r_x and r_y of the reference surface on the sample grid [j, i]
    (``x_grid`` (n_elem, S + 1, S + 1): the local x of each grid point as a fraction of a; default
    uniform)."""
    from ..element.shape import shape_functions

    t = np.linspace(0.0, 1.0, S + 1)
    xi, eta = (v.reshape(-1) for v in np.meshgrid(t, t, indexing="xy"))
    e0 = mesh.element_coordinates()
    rx, ry = [], []
    for e in range(mesh.n_elements):
        a, b = mesh.size[e]
        ec = e0[e].reshape(12, 3)
        xe = xi if x_grid is None else x_grid[e].reshape(-1)
        rx.append(shape_functions(xe * a, eta * b, a, b, 1, 0) @ ec)
        ry.append(shape_functions(xe * a, eta * b, a, b, 0, 1) @ ec)
    sh = (mesh.n_elements, S + 1, S + 1, 3)
    return np.asarray(rx).reshape(sh), np.asarray(ry).reshape(sh)


#: points per element edge on which the arc length of a grid row is integrated (spacing = "arc")
ARC_SAMPLES = 64


def sample_grid(mesh, S: int, spacing: str = "parametric"):
    """The reference surface on an (S + 1) x (S + 1) grid per ANCF element.

    ``spacing = "parametric"``: equal steps of the element coordinates x and y (the VTK sampling);
    ``"arc"``: equal steps of y, and along each grid row (fixed y) equal steps of *arc length* in x.
    The ANCF parametrisation need not be uniform in arc length: on windIO meshes every column keeps one
    element coordinate X along the whole span and r_x is C1 across columns, so a narrow strip's row
    curve r(x) runs fast at one end and slow at the other (mid-side samples at 0.3 / 0.7 of the edge),
    and 8-node shells sampled at equal x come out too distorted for CalculiX's expansion into bricks
    ("nonpositive jacobian"). Arc spacing keeps the same surface and the same points on every shared
    edge (the edges x = 0, a keep their y samples; the edges y = 0, b are one cubic curve shared by both
    elements), so the shell mesh stays conforming.

    Returns
    -------
    points : (n_elem (S + 1)^2, 3), x fastest
    x_grid : (n_elem, S + 1, S + 1) local x / a of each grid point [e, j, i]
    """
    from ..element.shape import shape_functions

    spacing = check_choice("crosscheck.spacing", spacing, ("parametric", "arc"))
    t = np.linspace(0.0, 1.0, S + 1)
    n_el = mesh.n_elements
    x_grid = np.broadcast_to(t[None, None, :], (n_el, S + 1, S + 1)).copy()
    e0 = mesh.element_coordinates()
    if spacing == "arc":
        u = np.linspace(0.0, 1.0, ARC_SAMPLES + 1)
        uu, tt = (v.reshape(-1) for v in np.meshgrid(u, t, indexing="xy"))  # rows of fixed y
        for e in range(n_el):
            a, b = mesh.size[e]
            r = (shape_functions(uu * a, tt * b, a, b) @ e0[e].reshape(12, 3)).reshape(S + 1, ARC_SAMPLES + 1, 3)
            seg = np.linalg.norm(np.diff(r, axis=1), axis=2)
            arc = np.concatenate([np.zeros((S + 1, 1)), np.cumsum(seg, axis=1)], axis=1)
            for j in range(S + 1):
                x_grid[e, j] = np.interp(t * arc[j, -1], arc[j], u)
            x_grid[e, :, 0], x_grid[e, :, -1] = 0.0, 1.0
    eta = np.repeat(t, S + 1)
    pts = []
    for e in range(n_el):
        a, b = mesh.size[e]
        pts.append(shape_functions(x_grid[e].reshape(-1) * a, eta * b, a, b) @ e0[e].reshape(12, 3))
    return np.concatenate(pts), x_grid


def named_points(mesh, nodes: np.ndarray, elements: np.ndarray):
    """ANCF named point -> (nearest shell node of ``elements``, its distance m)."""
    from scipy.spatial import cKDTree

    from ..element.shape import shape_functions

    blade_nodes = np.unique(elements)
    tree = cKDTree(nodes[blade_nodes])
    e0 = mesh.element_coordinates()
    points, offset = {}, {}
    for name, (e, x, y) in mesh.points.items():
        a, b = mesh.size[e]
        p = shape_functions(x, y, a, b)[0] @ e0[e].reshape(12, 3)
        dist, k = tree.query(p)
        points[name] = int(blade_nodes[k])
        offset[name] = float(dist)
    return points, offset


def shell_mesh(mesh, subdivisions: int = 4, element: str = "S8R", tolerance: float | None = None,
               collar: float = COLLAR_WIDTH, junction: str = "merge", spacing: str = "parametric") -> ShellModel:
    """Shell mesh of the reference surface of an ANCF ``mesh`` (blade or plate), finer by ``subdivisions``.

    Parameters
    ----------
    mesh : Mesh
    subdivisions : int
        s, shell elements per ANCF element edge (1 .. 32).
    element : "S8R" (8 nodes, the surface sampled at 2 s per edge), "S4" or "S4R" (4 nodes, s per edge).
    tolerance : float, optional
        Merge distance of coincident sample points, m (default 1e-7 times the model's extent).
    collar : float
        Width of the held collar strip beyond the clamped edge, as a fraction of the adjacent shell
        element's width (0 < collar <= 1).
    junction : "merge" or "hinge"
        Points joined only by a partial ANCF tie (the trailing edge of joined skins: r and r_y tied,
        r_x free, a hinge) become one node ("merge"; CalculiX then makes the sharp edge a knot, a rigid
        joint) or two coincident nodes whose translations are made equal by ``*EQUATION`` ("hinge",
        ``ShellModel.hinges``).
    spacing : "parametric" or "arc"
        Where the shell nodes sit on each ANCF element (:func:`sample_grid`): equal steps of the element
        coordinates, or equal arc length along x (needed on windIO meshes).

    Returns
    -------
    ShellModel
    """
    s = check_int("crosscheck.subdivisions", subdivisions, 1, 32)
    element = check_choice("crosscheck.element", element, ELEMENT_TYPES)
    collar = check_positive("crosscheck.collar", collar)
    quadratic = element == "S8R"
    S = 2 * s if quadratic else s
    pts, x_grid = sample_grid(mesh, S, spacing)  # (n_elem (S+1)^2, 3), x fastest
    n_el, n_g = mesh.n_elements, (S + 1) ** 2
    extent = float(np.ptp(pts, axis=0).max())
    tol = 1e-7 * extent if tolerance is None else check_positive("crosscheck.tolerance", tolerance)

    # 1. merge coincident sample points of connected ANCF elements
    from scipy.spatial import cKDTree

    junction = check_choice("crosscheck.junction", junction, ("merge", "hinge"))
    owner = np.repeat(np.arange(n_el), n_g)
    cls = _node_classes(mesh)
    cls_full = _node_classes(mesh, full_only=True)
    el_cls = [set(cls[mesh.elements[e]].tolist()) for e in range(n_el)]
    el_full = [set(cls_full[mesh.elements[e]].tolist()) for e in range(n_el)]
    uf = _UnionFind(len(pts))
    n_rejected = 0
    hinge_pairs = []
    for i, j in cKDTree(pts).query_pairs(tol, output_type="ndarray"):
        ei, ej = owner[i], owner[j]
        if ei == ej or el_full[ei] & el_full[ej] or (junction == "merge" and el_cls[ei] & el_cls[ej]):
            uf.union(int(i), int(j))
        elif el_cls[ei] & el_cls[ej]:
            hinge_pairs.append((int(i), int(j)))
        else:
            n_rejected += 1
    rep = np.array([uf.find(i) for i in range(len(pts))])
    grid_rep = rep.reshape(n_el, S + 1, S + 1)  # [e, j, i]

    # 2. shell elements on the grid
    elements, source = [], []
    for e in range(n_el):
        g = grid_rep[e]
        for jj in range(s):
            for ii in range(s):
                if quadratic:
                    J, I = 2 * jj, 2 * ii
                    elements.append([g[J, I], g[J, I + 2], g[J + 2, I + 2], g[J + 2, I],
                                     g[J, I + 1], g[J + 1, I + 2], g[J + 2, I + 1], g[J + 1, I]])
                else:
                    elements.append([g[jj, ii], g[jj, ii + 1], g[jj + 1, ii + 1], g[jj + 1, ii]])
                source.append(e)
    elements = np.asarray(elements, dtype=np.int64)

    # 3. root: sample points on element edges whose two ANCF end nodes are clamped; collar beyond them
    clamped = set(np.asarray(mesh.clamped, dtype=np.int64).tolist())
    rx, ry = _grid_gradients(mesh, S, x_grid) if clamped else (None, None)
    extra_pts: list = []  # collar points (index len(pts) + k)
    root_pts, collar_el = set(), []
    seg = 2 if quadratic else 1
    for e in range(n_el if clamped else 0):
        a, b = mesh.size[e]
        for (n0, n1), path, (sx, sy) in _edge_paths(S):
            if int(mesh.elements[e, n0]) not in clamped or int(mesh.elements[e, n1]) not in clamped:
                continue
            ids = [int(grid_rep[e, j, i]) for j, i in path]
            root_pts.update(ids)
            # inward unit tangent and the adjacent shell element's width at each path point
            inward = np.array([sx * rx[e, j, i] + sy * ry[e, j, i] for j, i in path])
            width = np.linalg.norm(inward, axis=1) * (a if sx else b) / s
            d_hat = inward / np.linalg.norm(inward, axis=1, keepdims=True)
            delta = collar * width  # (S + 1,)
            base = pts[[int(e * n_g + j * (S + 1) + i) for j, i in path]]
            outer, middle = [], []
            for k in range(S + 1):
                outer.append(len(pts) + len(extra_pts))
                extra_pts.append(base[k] - delta[k] * d_hat[k])
                if quadratic:
                    middle.append(len(pts) + len(extra_pts))
                    extra_pts.append(base[k] - 0.5 * delta[k] * d_hat[k])
            for k in range(0, S, seg):
                P, Q = ids[k], ids[k + seg]
                if quadratic:
                    collar_el.append([outer[k], outer[k + 2], Q, P, outer[k + 1], middle[k + 2], ids[k + 1],
                                      middle[k]])
                else:
                    collar_el.append([outer[k], outer[k + 1], Q, P])
    # merge coincident collar points (neighbouring edges, the skins' common edges)
    all_pts = np.concatenate([pts, np.asarray(extra_pts).reshape(-1, 3)])
    rep_all = np.concatenate([rep, len(pts) + np.arange(len(extra_pts))])
    if extra_pts:
        ex = np.asarray(extra_pts)
        ufc = _UnionFind(len(ex))
        for i, j in cKDTree(ex).query_pairs(tol, output_type="ndarray"):
            ufc.union(int(i), int(j))
        rep_all[len(pts):] = len(pts) + np.array([ufc.find(i) for i in range(len(ex))])
    collar_el = rep_all[np.asarray(collar_el, dtype=np.int64)] if collar_el else np.zeros(
        (0, elements.shape[1]), dtype=np.int64)

    # 4. compact numbering: only points used by an element become nodes
    used = np.unique(np.concatenate([elements.reshape(-1), collar_el.reshape(-1)]))
    new = -np.ones(len(all_pts), dtype=np.int64)
    new[used] = np.arange(len(used))
    nodes = all_pts[used]
    elements = new[elements]
    collar_el = new[collar_el]
    grid = new[grid_rep]
    root = np.unique(new[np.asarray(sorted(root_pts), dtype=np.int64)]) if root_pts else np.zeros(0, np.int64)
    held = np.unique(np.concatenate([root, collar_el.reshape(-1)])) if len(collar_el) else root
    held_set = set(held.tolist())
    hinges = sorted({tuple(sorted((int(new[rep[i]]), int(new[rep[j]])))) for i, j in hinge_pairs})
    hinges = np.asarray([h for h in hinges if h[0] != h[1] and not (h[0] in held_set or h[1] in held_set)],
                        dtype=np.int64).reshape(-1, 2)

    # 5. named points -> nearest blade node
    points, offset = named_points(mesh, nodes, elements)
    info = {"tolerance": tol, "merged_points": int(len(pts) - len(np.unique(rep))),
            "coincident_unmerged_pairs": int(n_rejected), "ancf_kind": mesh.kind,
            "ancf_elements": int(n_el), "collar_width_fraction": collar, "grid_per_edge": S,
            "junction": junction, "spacing": spacing}
    return ShellModel(nodes=nodes, elements=elements, element_type=element, source_element=np.asarray(source),
                      collar_elements=collar_el, root=root, held=held, points=points, point_offset=offset,
                      subdivisions=s, grid=grid, hinges=hinges, info=info, x_grid=x_grid)
