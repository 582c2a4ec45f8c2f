"""CalculiX (Abaqus-format) decks of a case, and readers of the ``.dat`` and ``.frd`` files ``ccx`` writes.

The independent reference for the ANCF blade is a conventional shell model of the *same* mid-surface:

1. **Surface.** Every ANCF element is sampled on its (S + 1) x (S + 1) local grid with
   :func:`ancf_taichi.io.vtk.sample_surface` (the reference surface r = S(x, y) e0, Eq. 15), S = s for
   4-node shells and S = 2 s for 8-node ones (the odd grid lines give the mid-side nodes), so every
   ANCF element becomes s x s shell elements::

        ANCF element (s = 2), S8R          grid point (i, j), i along x, j along y
        o---o---o---o---o                  corner nodes: i, j even
        |       |       |                  mid-side nodes: i + j odd
        o   x   o   x   o   x: (odd, odd), the 9th point of each 3 x 3 block, not used
        |       |       |
        o---o---o---o---o   S8R node order 1-4 corners counter-clockwise (normal r_x x r_y, outward),
                            5-8 mid-sides of edges 1-2, 2-3, 3-4, 4-1

2. **Conforming mesh.** Sample points closer than ``tolerance`` (default 1e-7 of the model size) are
   merged into one node when their ANCF elements are connected: they share a node or are joined by a
   tie (``mesh.ties``: the leading and trailing edges of joined skins). Coincident points of elements
   that the ANCF model keeps apart (``skins = "open"``) stay separate nodes.

3. **Clamp.** CalculiX expands shells into one layer of bricks (S8R -> C3D20R, S4 -> C3D8I). A
   translational boundary condition on a shell node acts on the mean of its expanded nodes, so a row of
   such nodes is a *hinge*; rotational conditions turn the nodes into "knots" (rigid bodies with mean
   rotation constraints), reported to disturb the reaction output. So the root is clamped by holding
   the translations of the root nodes *and* of a short collar strip continued beyond the root (width
   ``collar`` x the first shell element's width, ``COLLAR_STIFFNESS`` times stiffer): the bent strip
   between two held rows supplies the moment. The strip lies outside the blade, so the span is not
   shortened; it carries no gravity.

4. **Loads.** Gravity as ``*DLOAD ... GRAV`` on the blade elements; the aerodynamic line load of
   :mod:`ancf_taichi.loads.aero` (paper Eqs 38, 39) as consistent nodal forces of the shell elements
   that the load line crosses, int N^T f dy with the same per-unit-span force f(y) as the ANCF load;
   point loads at the shell node nearest the named point; plate edge loads spread consistently along
   the edge nodes.

5. **Steps**, one deck per analysis: linear static (``*STATIC``, no NLGEOM), nonlinear static
   (``*STEP, NLGEOM``; one step per load level, each continuing from the last), ``*FREQUENCY`` and
   nonlinear ``*DYNAMIC`` (NLGEOM, HHT alpha, loads applied suddenly at t = 0).

Element choice: **S8R** (default). In CalculiX 2.20 an S4R becomes one C3D8R brick through the thickness
whose hourglass modes are not controlled in bending: a 40 x 4 S4R cantilever strip deflects 10 times
the beam value and worse on refining. The S8R (C3D20R) is CalculiX's recommended shell; it reproduces
P L^3 / (3 E I) within 2 % on a 20 x 2 strip. ``S4`` (C3D8I, incompatible modes) is also written, for
comparison.

Known traps kept in view (docs/validation.md): nodes where the skins meet at an angle (a sharp
trailing edge) get several normals and become knots, i.e. rigid joints (the ANCF trailing-edge tie
holds r and r_y only: a hinge about the edge); the consistent gravity load that falls on held nodes is
left out of the reaction forces ccx reports (``ShellModel.applied_load`` keeps the full resultant);
ccx has no arc-length method, so a static run stops at a limit point.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, check_choice, check_int, check_positive

ELEMENT_TYPES = ("S8R", "S4", "S4R")
#: collar material stiffness relative to the blade's
COLLAR_STIFFNESS = 100.0
#: default collar width relative to the first shell element's width at the root
COLLAR_WIDTH = 0.25
CCX_INSTALL_HINT = ("CalculiX is not installed (no 'ccx' on PATH); on Debian/Ubuntu install it with "
                    "'apt-get install -y calculix-ccx'")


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
    info = {"tolerance": tol, "merged_points": int(len(pts) - len(np.unique(rep))),
            "coincident_unmerged_pairs": int(n_rejected), "ancf_kind": mesh.kind,
            "ancf_elements": int(n_el), "collar_width_fraction": collar, "grid_per_edge": S,
            "junction": junction, "spacing": spacing}
    return ShellModel(nodes=nodes, elements=elements, element_type=element, source_element=np.asarray(source),
                      collar_elements=collar_el, root=root, held=held, points=points, point_offset=offset,
                      subdivisions=s, grid=grid, hinges=hinges, info=info, x_grid=x_grid)


# -- loads ------------------------------------------------------------------------------------------------
@dataclass
class ShellLoads:
    """Loads of a case on a shell mesh: gravity (m/s^2) on the blade elements and nodal forces (N)."""

    gravity: np.ndarray
    nodal: dict  # node row -> (3,) force, N
    resultants: dict  # "gravity", "aero", "point", "edge" -> (3,) N

    @property
    def applied_load(self) -> np.ndarray:
        """(3,) resultant of all loads at load factor 1, N."""
        return np.sum(list(self.resultants.values()), axis=0) if self.resultants else np.zeros(3)


def _add(nodal: dict, node: int, f) -> None:
    nodal[int(node)] = nodal.get(int(node), np.zeros(3)) + np.asarray(f, dtype=float)


def aero_line_force(mesh, cfg, y_local, elem: int, x: float):
    """(n, 3) aerodynamic force per unit span (N/m) at local points (x, y_local) of ``elem`` on the load
    line: :func:`ancf_taichi.loads.aero.line_force_per_span`, the formula the ANCF model uses."""
    from ..element.shape import shape_functions
    from ..loads.aero import line_force_per_span

    y_local = np.atleast_1d(np.asarray(y_local, dtype=float))
    a, b = mesh.size[elem]
    r = shape_functions(np.full_like(y_local, x), y_local, a, b) @ mesh.element_coordinates()[elem].reshape(12, 3)
    return line_force_per_span(mesh, cfg, r)[0]


def _aero_nodal(mesh, smesh: ShellModel, cfg, nodal: dict, gauss: int = 4) -> np.ndarray:
    """Consistent nodal forces int N^T f dy of the line load over the shell elements it crosses."""
    from ..geometry.blade import chord_line

    if smesh.info.get("spacing", "parametric") != "parametric":
        raise InputError("loads.aero on a CalculiX shell mesh needs crosscheck spacing = \"parametric\" "
                         f"(got {smesh.info['spacing']!r}): the load line is placed by element coordinates")
    s = smesh.subdivisions
    S = smesh.info["grid_per_edge"]
    seg = S // s  # grid points per shell element edge minus one (2 for S8R)
    gp, gw = np.polynomial.legendre.leggauss(gauss)
    total = np.zeros(3)
    for elem, x, b in chord_line(mesh, cfg.line):
        a = mesh.size[elem, 0]
        u = x / a * s  # in shell elements along x
        ii = min(int(math.floor(u)), s - 1)
        xi = 2.0 * (u - ii) - 1.0
        for jj in range(s):
            eta_pts = gp
            y_loc = (jj + 0.5 * (eta_pts + 1.0)) * b / s
            f = aero_line_force(mesh, cfg, y_loc, elem, x)  # (g, 3) per unit span
            g = smesh.grid[elem]
            J, I = seg * jj, seg * ii
            if seg == 2:
                conn = [g[J, I], g[J, I + 2], g[J + 2, I + 2], g[J + 2, I], g[J, I + 1], g[J + 1, I + 2],
                        g[J + 2, I + 1], g[J + 1, I]]
            else:
                conn = [g[J, I], g[J, I + 1], g[J + 1, I + 1], g[J + 1, I]]
            for k in range(len(gp)):
                N, _ = _shell_shape(xi, gp[k], len(conn))
                fk = gw[k] * 0.5 * (b / s) * f[k]  # dy = (b / s) / 2 d(eta)
                for node, Nn in zip(conn, N):
                    if Nn != 0.0:
                        _add(nodal, node, Nn * fk)
                total += fk
    return total


def _edge_nodal(mesh, smesh: ShellModel, edge: str, force, nodal: dict) -> np.ndarray:
    """A total force spread uniformly per unit reference length along a plate edge, consistently."""
    from ..loads.concentrated import edge_length

    force = np.asarray(force, dtype=float)
    L0 = edge_length(mesh, edge)
    S = smesh.info["grid_per_edge"]
    seg = S // smesh.subdivisions
    weights = [1 / 6, 4 / 6, 1 / 6] if seg == 2 else [0.5, 0.5]
    paths = {side: path for (_, path, _), side in zip(_edge_paths(S), ("y_min", "x_max", "y_max", "x_min"))}
    for elem, side in mesh.info["edges"][edge]:
        path = paths[side]
        pts = smesh.nodes[[smesh.grid[elem, j, i] for j, i in path]]
        for k in range(0, S, seg):
            length = np.linalg.norm(np.diff(pts[k:k + seg + 1], axis=0), axis=1).sum()
            for m, wgt in enumerate(weights):
                j, i = path[k + m]
                _add(nodal, smesh.grid[elem, j, i], wgt * length / L0 * force)
    return force


def shell_mass(smesh: ShellModel, material) -> float:
    """Mass of the blade shell elements from their area, kg: rho t A of the isotropic ``material``, or
    sum of areal density times area where ``smesh.info["areal_density"]`` (per shell element, laminated
    skins) is set."""
    rho_a = smesh.info.get("areal_density")
    if rho_a is None:
        return material.rho * material.thickness * smesh.area()
    return float(sum(r * smesh.area(smesh.elements[k:k + 1]) for k, r in enumerate(rho_a)))


def shell_loads(case, mesh, smesh: ShellModel) -> ShellLoads:
    """The loads of ``case.loads`` on the shell mesh (load factor 1)."""
    loads = case.loads
    nodal: dict = {}
    res = {}
    g = np.asarray(loads.gravity, dtype=float)
    if np.any(g):
        res["gravity"] = shell_mass(smesh, case.material) * g
    if loads.aero is not None:
        res["aero"] = _aero_nodal(mesh, smesh, loads.aero, nodal)
    if loads.point:
        res["point"] = np.zeros(3)
        for p in loads.point:
            if p.point not in smesh.points:
                raise InputError(f"point {p.point!r} is not a named point of this mesh; known: "
                                 f"{sorted(smesh.points)}")
            _add(nodal, smesh.points[p.point], p.force)
            res["point"] = res["point"] + np.asarray(p.force, dtype=float)
    if loads.edge:
        if smesh.grid is None:
            raise InputError("loads.edge on this CalculiX shell mesh is not supported (it has no ANCF "
                             "sample grid: windIO blades)")
        res["edge"] = np.zeros(3)
        for e in loads.edge:
            res["edge"] = res["edge"] + _edge_nodal(mesh, smesh, e.edge, e.force, nodal)
    return ShellLoads(gravity=g, nodal=nodal, resultants=res)


# -- decks ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Step:
    """One analysis of a deck.

    kind : "static", "frequency" or "dynamic"
    nlgeom : geometric nonlinearity (static; dynamic steps are always NLGEOM)
    levels : static load factors, one ``*STEP`` each (continuing from the last); results at each end
    n_modes : frequency
    t_end, dt, alpha : dynamic: duration (s), largest time increment (s), HHT alpha in [-1/3, 0]
    level : dynamic: load factor of the suddenly applied loads
    """

    kind: str = "static"
    nlgeom: bool = False
    levels: tuple = (1.0,)
    n_modes: int = 6
    t_end: float = 2.0
    dt: float = 0.01
    alpha: float = -0.05
    level: float = 1.0

    def __post_init__(self):
        check_choice("step kind", self.kind, ("static", "frequency", "dynamic"))
        if self.kind == "static":
            if not self.levels or any(float(x) <= 0 for x in self.levels):
                raise InputError(f"static load levels {self.levels!r} must be positive")
        check_int("n_modes", self.n_modes, 1, 1000)
        check_positive("t_end", self.t_end)
        check_positive("dt", self.dt)


def _fmt(x: float) -> str:
    return f"{float(x):.12g}"


def _id_lines(ids, per_line: int = 16) -> list:
    ids = [str(int(i) + 1) for i in ids]
    return [", ".join(ids[k:k + per_line]) + "," for k in range(0, len(ids), per_line)]


# -- composite sections -----------------------------------------------------------------------------------
#: transverse properties a ply may leave out, for the expanded (3-D) shells: E3 = E2, nu13 = nu12,
#: G13 = G12, nu23 = NU23_DEFAULT, G23 = E2 / (2 (1 + nu23)) (transversely isotropic about the fibre)
NU23_DEFAULT = 0.3


def _material_lines(name: str, m) -> list:
    """``*MATERIAL`` of a ply (materials.Ply): isotropic, or ``TYPE=ENGINEERING CONSTANTS``."""
    L = [f"*MATERIAL, NAME={name}"]
    if m.is_isotropic:
        L += ["*ELASTIC", f"{_fmt(m.E1)}, {_fmt(m.nu12)}"]
    else:
        nu23 = NU23_DEFAULT if m.nu23 is None else m.nu23
        E3 = m.E2 if m.E3 is None else m.E3
        nu13 = m.nu12 if m.nu13 is None else m.nu13
        G13 = m.G12 if m.G13 is None else m.G13
        G23 = m.E2 / (2.0 * (1.0 + nu23)) if m.G23 is None else m.G23
        L += ["*ELASTIC, TYPE=ENGINEERING CONSTANTS",
              ", ".join(_fmt(x) for x in (m.E1, m.E2, E3, m.nu12, nu13, nu23, m.G12, G13)) + ",",
              f"{_fmt(G23)}"]
    return L + ["*DENSITY", _fmt(m.rho)]


def shell_frames(smesh: ShellModel, ref_dirs: np.ndarray) -> np.ndarray:
    """(n_shell, 3, 3) rows e1, e2, n at each blade shell element's centre: n from the element's node
    order (outward, as the ANCF element's), e1 the reference direction of its ANCF element projected on
    the element, e2 = n x e1 (the laminate frame of materials/regions.py, sampled per shell element)."""
    nn = smesh.elements.shape[1]
    _, dN = _shell_shape(0.0, 0.0, nn)
    X = smesh.nodes[smesh.elements]  # (n_el, nn, 3)
    g1, g2 = np.einsum("k,ekc->ec", dN[0], X), np.einsum("k,ekc->ec", dN[1], X)
    n = np.cross(g1, g2)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    d = np.asarray(ref_dirs, float)[smesh.source_element]
    e1 = d - np.sum(d * n, axis=1, keepdims=True) * n
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return np.stack([e1, np.cross(n, e1), n], axis=1)


#: deepest fraction of the local radius of curvature the laminate may reach inward of the meshed surface
#: in CalculiX's expansion (``fitted_offsets``)
MAX_INWARD_DEPTH = 0.5


def convex_curvature(smesh: ShellModel) -> np.ndarray:
    """(n_shell,) largest curvature (1/m) of each blade shell element's edges that bends *towards* its
    outward normal (a convex surface, on which a laminate laid inward converges): 8 (s . n) / L^2 of the
    edges' mid-side nodes (s: the mid node's distance from the chord, L the chord); 0 for 4-node
    elements and concave edges."""
    if not smesh.quadratic:
        return np.zeros(smesh.n_elements)
    X = smesh.nodes[smesh.elements]
    _, dN = _shell_shape(0.0, 0.0, 8)
    n = np.cross(np.einsum("k,ekc->ec", dN[0], X), np.einsum("k,ekc->ec", dN[1], X))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    kappa = np.zeros(smesh.n_elements)
    for a, b, m in ((0, 1, 4), (1, 2, 5), (2, 3, 6), (3, 0, 7)):
        sag = np.einsum("ec,ec->e", X[:, m] - 0.5 * (X[:, a] + X[:, b]), n)
        L2 = np.sum((X[:, b] - X[:, a]) ** 2, axis=1)
        kappa = np.maximum(kappa, 8.0 * sag / L2)
    return kappa


def fitted_offsets(smesh: ShellModel, laminates: list, max_depth: float = MAX_INWARD_DEPTH):
    """(n_shell,) CalculiX OFFSET of each blade shell element: the laminate's own (0.5 - z_ref / h: on
    windIO blades 0.5, all of it inward of the outer mould line) except where that puts the inner face
    deeper than ``max_depth`` times the local radius of a convex surface (:func:`convex_curvature`):
    there the laminate cannot lie inward of the surface without folding (CalculiX stops with
    "nonpositive jacobian"; the ANCF laminate, integrated on the reference surface with its curvature
    factor limited to 1/h, does not see it), and the offset is moved outward just enough,
    OFFSET = max_depth / (h kappa) - 0.5 (not below -0.5). Returns (offsets, changed mask)."""
    h = np.array([laminates[int(e)].thickness for e in smesh.source_element])
    own = np.array([0.5 - laminates[int(e)].z_reference / laminates[int(e)].thickness
                    for e in smesh.source_element])
    kappa = convex_curvature(smesh)
    depth = (0.5 + own) * h * kappa  # inner face depth / radius
    fit = np.maximum(-0.5, max_depth / np.maximum(h * kappa, 1e-300) - 0.5)
    changed = depth > max_depth
    return np.where(changed, np.minimum(own, fit), own), changed


def composite_lines(smesh: ShellModel, laminates: list, ref_dirs: np.ndarray, offset: str = "laminate") -> list:
    """``*MATERIAL``, ``*ORIENTATION`` and ``*SHELL SECTION, COMPOSITE`` cards of the blade elements.

    ``laminates``: one materials.Laminate per *ANCF* element, ``ref_dirs`` (n_ancf, 3) their fibre
    reference directions. Per shell element: an ELSET, one rectangular orientation per distinct ply
    angle (local x along the fibre, cos t e1 + sin t e2, local y = n x x, so local z is the outward
    normal: +theta right-handed about the outward normal, as on the ANCF side), and a composite section
    whose layers are the plies in *reverse* order (CalculiX's layer 1 lies on the negative-normal side;
    the layup lists plies from the outer reference surface inward) with OFFSET = 0.5 - z_top / h (0.5:
    the meshed outer surface is the laminate's top face, the plies lie inward; notes in
    docs/validation.md). No ``*NORMAL`` cards (ccx 2.20 crashes on them with composite sections).
    ``offset = "mid"`` writes OFFSET = 0 (the laminate centred on the meshed surface; diagnosis only);
    ``"fitted"``: :func:`fitted_offsets` (the laminate's own offset except where it cannot fit inward of
    a tightly curved convex surface).
    """
    mats: dict = {}
    for lam in laminates:
        for p in lam.plies:
            mats.setdefault(p.material.name, p.material)
    mat_id = {name: f"PLY_{k + 1}" for k, name in enumerate(mats)}
    L = ["** composite plies: " + ", ".join(f"{mat_id[n]} = {n}" for n in mats)]
    for name, m in mats.items():
        L += _material_lines(mat_id[name], m)
    frames = shell_frames(smesh, ref_dirs)
    if offset == "fitted":
        offsets, changed = fitted_offsets(smesh, laminates)
        smesh.info["offset_fitted_elements"] = int(changed.sum())
        L.append(f"** {int(changed.sum())} elements with an offset moved outward (laminate deeper than "
                 f"{MAX_INWARD_DEPTH} of the local radius)")
    for k in range(smesh.n_elements):
        lam = laminates[int(smesh.source_element[k])]
        e1, e2, _ = frames[k]
        ors = {}
        for p in lam.plies:
            if p.angle_deg in ors:
                continue
            t = np.radians(p.angle_deg)
            a = np.cos(t) * e1 + np.sin(t) * e2
            b = -np.sin(t) * e1 + np.cos(t) * e2
            ors[p.angle_deg] = f"OR{k + 1}_{len(ors) + 1}"
            L += [f"*ORIENTATION, NAME={ors[p.angle_deg]}, SYSTEM=RECTANGULAR",
                  ", ".join(_fmt(x) for x in np.concatenate([a, b]))]
        off = {"laminate": 0.5 - lam.z_reference / lam.thickness, "mid": 0.0}.get(offset)
        off = offsets[k] if off is None else off
        L += [f"*ELSET, ELSET=C{k + 1}", f"{k + 1},",
              f"*SHELL SECTION, ELSET=C{k + 1}, COMPOSITE, OFFSET={_fmt(off)}"]
        L += [f"{_fmt(p.thickness)}, , {mat_id[p.material.name]}, {ors[p.angle_deg]}"
              for p in reversed(lam.plies)]
    return L


def deck_text(smesh: ShellModel, material, loads: ShellLoads, steps, heading: str = "ancf_taichi", *,
              laminates: list | None = None, ref_dirs: np.ndarray | None = None,
              offset: str = "laminate") -> str:
    """The ``.inp`` text: the model once, then ``steps`` (a list of :class:`Step`).

    Sets: NALL, BLADE (elements), COLLAR, ROOT, HELD (root and collar, translations held), TIP (the
    named points' nodes), LOADED (nodes with concentrated loads). Output per step: ``*NODE PRINT`` U of
    TIP, total RF of HELD, the blade's total mass (``*EL PRINT`` EMAS, static steps) and ``*NODE FILE`` U.
    """
    et = smesh.element_type
    L = ["*HEADING", heading, "** written by ancf_taichi.io.calculix: " +
         f"{smesh.n_elements} {et} from {smesh.info['ancf_elements']} ANCF elements, "
         f"s = {smesh.subdivisions}, collar {len(smesh.collar_elements)} elements", "*NODE, NSET=NALL"]
    L += [f"{k + 1}, {_fmt(x)}, {_fmt(y)}, {_fmt(z)}" for k, (x, y, z) in enumerate(smesh.nodes)]
    L.append(f"*ELEMENT, TYPE={et}, ELSET=BLADE")
    L += [f"{k + 1}, " + ", ".join(str(int(n) + 1) for n in c) for k, c in enumerate(smesh.elements)]
    n0 = smesh.n_elements
    if len(smesh.collar_elements):
        L.append(f"*ELEMENT, TYPE={et}, ELSET=COLLAR")
        L += [f"{n0 + k + 1}, " + ", ".join(str(int(n) + 1) for n in c)
              for k, c in enumerate(smesh.collar_elements)]
    for name, ids in (("ROOT", smesh.root), ("HELD", smesh.held),
                      ("TIP", sorted(set(smesh.points.values()))), ("LOADED", sorted(loads.nodal))):
        if len(ids):
            L.append(f"*NSET, NSET={name}")
            L += _id_lines(ids)
    for name, node in smesh.points.items():
        L += [f"*NSET, NSET={name.upper()}", f"{node + 1},"]
    E, nu, rho, t = material.E, material.nu, material.rho, material.thickness
    if laminates is None:
        L += ["*MATERIAL, NAME=BLADE_MAT", "*ELASTIC", f"{_fmt(E)}, {_fmt(nu)}", "*DENSITY", _fmt(rho),
              "*SHELL SECTION, ELSET=BLADE, MATERIAL=BLADE_MAT", _fmt(t)]
    else:  # the collar: isotropic, 100 x the stiffest ply modulus, the root laminates' mean thickness
        L += composite_lines(smesh, laminates, ref_dirs, offset)
        root_lams = [laminates[int(e)] for e in np.unique(smesh.source_element)]
        E = max(p.material.E1 for lam in root_lams for p in lam.plies)
        nu = 0.3
        t = float(np.mean([lam.thickness for lam in root_lams]))
        rho = float(np.mean([lam.areal_density for lam in root_lams])) / t
    if len(smesh.collar_elements):
        L += ["*MATERIAL, NAME=COLLAR_MAT", "*ELASTIC", f"{_fmt(COLLAR_STIFFNESS * E)}, {_fmt(nu)}",
              "*DENSITY", _fmt(rho), "*SHELL SECTION, ELSET=COLLAR, MATERIAL=COLLAR_MAT", _fmt(t)]
    if len(smesh.held):
        L += ["*BOUNDARY", "HELD, 1, 3"]
    if len(smesh.hinges):
        L.append("** hinge joints: coincident nodes with equal translations, rotations free")
        L.append("*EQUATION")
        for n1, n2 in smesh.hinges:
            for c in (1, 2, 3):
                L += ["2", f"{n1 + 1}, {c}, 1., {n2 + 1}, {c}, -1."]
    g = np.asarray(loads.gravity, dtype=float)
    gmag = float(np.linalg.norm(g))
    steps = list(steps)
    if any(st.kind == "dynamic" for st in steps):
        t_end = max(st.t_end for st in steps if st.kind == "dynamic")
        L += ["*AMPLITUDE, NAME=SUDDEN", f"0., 1., {_fmt(10 * t_end)}, 1."]

    def load_lines(factor: float, amplitude: str | None = None) -> list:
        amp = f", AMPLITUDE={amplitude}" if amplitude else ""
        out = []
        if gmag > 0:
            out += [f"*DLOAD, OP=NEW{amp}",
                    f"BLADE, GRAV, {_fmt(factor * gmag)}, " + ", ".join(_fmt(c / gmag) for c in g)]
        if loads.nodal:
            out.append(f"*CLOAD, OP=NEW{amp}")
            for node in sorted(loads.nodal):
                for c in range(3):
                    f = factor * loads.nodal[node][c]
                    if f != 0.0:
                        out.append(f"{node + 1}, {c + 1}, {_fmt(f)}")
        return out

    def outputs(emas: bool, frequency: int | None = None, file_frequency: int | None = None) -> list:
        fr = f", FREQUENCY={frequency}" if frequency else ""
        ffr = f", FREQUENCY={file_frequency}" if file_frequency else ""
        out = [f"*NODE FILE, OUTPUT=2D{ffr}", "U"]
        if smesh.points:
            out += [f"*NODE PRINT, NSET=TIP{fr}", "U"]
        if len(smesh.held):
            out += [f"*NODE PRINT, NSET=HELD, TOTALS=ONLY{fr}", "RF"]
        if emas:
            out += ["*EL PRINT, ELSET=BLADE, TOTALS=ONLY", "EMAS"]
        return out

    for st in steps:
        if st.kind == "frequency":
            L += ["*STEP", "*FREQUENCY", f"{st.n_modes}", "*NODE FILE, OUTPUT=2D", "U", "*END STEP"]
        elif st.kind == "static":
            levels = [float(x) for x in st.levels] if st.nlgeom else [float(st.levels[0])]
            for k, lam in enumerate(levels):
                if st.nlgeom:
                    L += ["*STEP, NLGEOM, INC=1000", "*STATIC", "0.25, 1., 1e-6, 0.5"]
                else:
                    L += ["*STEP", "*STATIC"]
                L += load_lines(lam) + outputs(k == 0) + ["*END STEP"]
        else:
            n_inc = max(1, int(round(st.t_end / st.dt)))
            dt = st.t_end / n_inc
            # automatic increments no longer than dt (ccx cuts them where Newton struggles)
            L += [f"*STEP, NLGEOM, INC={100 * n_inc}", f"*DYNAMIC, ALPHA={_fmt(st.alpha)}",
                  f"{_fmt(dt)}, {_fmt(st.t_end)}, {_fmt(dt * 1e-4)}, {_fmt(dt)}"]
            L += load_lines(st.level, "SUDDEN") + outputs(False, 1, max(1, n_inc // 20)) + ["*END STEP"]
    return "\n".join(L) + "\n"


def write_deck(path, smesh: ShellModel, material, loads: ShellLoads, steps, heading: str = "ancf_taichi",
               **composite) -> Path:
    """Write :func:`deck_text` to ``path`` (atomically) and return the path (``composite``: laminates
    and ref_dirs, see :func:`deck_text`)."""
    from .results import _atomic_write_bytes

    path = Path(path)
    _atomic_write_bytes(path, deck_text(smesh, material, loads, steps, heading, **composite).encode("ascii"))
    return path


# -- running ccx ------------------------------------------------------------------------------------------
def find_ccx(executable: str | None = None) -> str | None:
    """Path of the CalculiX executable, or None: ``executable`` when given (and nothing else), else $CCX,
    else ``ccx`` on PATH."""
    if executable:
        return shutil.which(executable)
    for cand in (os.environ.get("CCX"), "ccx"):
        if cand:
            p = shutil.which(cand)
            if p:
                return p
    return None


class CalculixError(RuntimeError):
    """ccx stopped with an error; ``log`` holds the tail of its output."""

    def __init__(self, message, log=""):
        super().__init__(message)
        self.log = log


def run_ccx(deck, *, executable: str | None = None, threads: int = 2, timeout: float | None = None,
            check: bool = True) -> dict:
    """Run ``ccx -i JOB`` in the deck's folder.

    Returns {"returncode", "wall_s", "log" (path of the captured output), "error" (first *ERROR line or
    "")}. With ``check``, a failed run raises :class:`CalculixError`; the ``.dat`` then still holds the
    steps that converged (a nonlinear static run stops at a limit point: ccx has no arc length).
    """
    import time

    exe = find_ccx(executable)
    if exe is None:
        raise FileNotFoundError(CCX_INSTALL_HINT)
    deck = Path(deck)
    env = dict(os.environ, OMP_NUM_THREADS=str(int(threads)), CCX_NPROC_EQUATION_SOLVER=str(int(threads)))
    t0 = time.perf_counter()
    proc = subprocess.run([exe, "-i", deck.stem], cwd=deck.parent, env=env, capture_output=True, text=True,
                          timeout=timeout)
    wall = time.perf_counter() - t0
    log_path = deck.with_suffix(".log")
    log_path.write_text(proc.stdout + proc.stderr)
    err = next((ln.strip() for ln in (proc.stdout + proc.stderr).splitlines() if "*ERROR" in ln), "")
    out = {"returncode": proc.returncode, "wall_s": wall, "log": str(log_path), "error": err}
    if check and (proc.returncode != 0 or err):
        raise CalculixError(f"ccx failed on {deck.name}: {err or 'exit status ' + str(proc.returncode)}",
                            (proc.stdout + proc.stderr)[-3000:])
    return out


# -- readers ----------------------------------------------------------------------------------------------
_HEADER = re.compile(r"^\s*(?P<what>[a-z][a-z .]*?)\s*\((?P<comp>[^)]*)\)\s*for set\s+(?P<set>\S+)\s+"
                     r"and time\s+(?P<time>\S+)")
_HEADER_NOCOMP = re.compile(r"^\s*(?P<what>total mass|mass|total [a-z ]+?)\s+for set\s+(?P<set>\S+)\s+"
                            r"and time\s+(?P<time>\S+)")


def _float(tok: str) -> float:
    try:
        return float(tok)
    except ValueError:  # ccx writes e.g. 1.234-100 for tiny exponents
        m = re.match(r"^([+-]?\d*\.?\d+)([+-]\d+)$", tok)
        return float(f"{m.group(1)}e{m.group(2)}") if m else float("nan")


@dataclass
class DatBlock:
    """One printed block of a ``.dat`` file: quantity, set, total time, and rows."""

    what: str
    components: tuple
    set: str
    time: float
    rows: dict  # node or element id -> values (tuple); totals: key "total"


@dataclass
class DatResults:
    """Contents of a ccx ``.dat`` file: printed blocks in file order and the eigenvalue tables."""

    blocks: list
    eigen: list  # per *FREQUENCY step: (n_modes, 4) rows [eigenvalue, omega rad/s, f Hz, imaginary]

    def select(self, what: str, set_name: str) -> list:
        """Blocks of one quantity (prefix, case-insensitive: "displacements", "total force") and set."""
        what = what.lower()
        return [b for b in self.blocks if b.what.lower().startswith(what) and b.set.upper() == set_name.upper()]

    @property
    def frequencies_hz(self) -> np.ndarray:
        """Frequencies (Hz) of the last *FREQUENCY step."""
        return np.asarray(self.eigen[-1])[:, 2] if self.eigen else np.zeros(0)

    def history(self, node: int, set_name: str = "TIP", what: str = "displacements"):
        """(times (n,), values (n, 3)) of one node (deck id, 1-based) over the blocks of a set."""
        ts, vs = [], []
        for b in self.select(what, set_name):
            if node in b.rows:
                ts.append(b.time)
                vs.append(b.rows[node])
        return np.asarray(ts), np.asarray(vs, dtype=float).reshape(-1, 3)


def read_dat(path) -> DatResults:
    """Parse a CalculiX ``.dat`` file (``*NODE PRINT``, ``*EL PRINT`` blocks and eigenvalue output)."""
    lines = Path(path).read_text(errors="replace").splitlines()
    blocks, eigen = [], []
    k = 0
    while k < len(lines):
        ln = lines[k]
        m = _HEADER.match(ln) or _HEADER_NOCOMP.match(ln)
        if m:
            what = m.group("what").strip()
            comp = tuple(c.strip() for c in m.groupdict().get("comp", "").split(",")) if "comp" in m.groupdict() \
                and m.group("comp") is not None else ()
            t = _float(m.group("time"))
            rows = {}
            k += 1
            while k < len(lines) and not lines[k].strip():
                k += 1
            while k < len(lines) and lines[k].strip():
                tok = lines[k].split()
                if _HEADER.match(lines[k]) or _HEADER_NOCOMP.match(lines[k]):
                    break
                if what.startswith("total") or len(tok) == len(comp) or (not comp and len(tok) == 1):
                    rows["total"] = tuple(_float(x) for x in tok)
                else:
                    try:
                        key = int(tok[0])
                    except ValueError:
                        break
                    n_id = 2 if len(tok) > 1 + max(len(comp), 1) and comp and what.startswith(("stress", "strain")) else 1
                    rows[key] = tuple(_float(x) for x in tok[n_id:])
                k += 1
            blocks.append(DatBlock(what, comp, m.group("set"), t, rows))
            continue
        if "E I G E N V A L U E   O U T P U T" in ln:
            table = []
            k += 1
            while k < len(lines) and not re.match(r"^\s*\d+\s+\S+", lines[k]):
                k += 1
            while k < len(lines) and re.match(r"^\s*\d+\s+\S+", lines[k]):
                tok = lines[k].split()
                table.append([_float(x) for x in tok[1:5]])
                k += 1
            eigen.append(table)
            continue
        k += 1
    return DatResults(blocks=blocks, eigen=eigen)


@dataclass
class FrdResults:
    """Nodes and nodal result blocks of a ccx ``.frd`` file (ASCII)."""

    nodes: dict  # id -> (3,)
    blocks: list  # dicts: name, step, time, components, values {id: (k,)}

    def select(self, name: str) -> list:
        return [b for b in self.blocks if b["name"].upper() == name.upper()]


def read_frd(path) -> FrdResults:
    """Parse the ASCII ``.frd`` of ``*NODE FILE``: the node block (2C) and result blocks (100C, e.g. DISP).

    Fixed-width records: ``-1`` + id (I10) + values (E12.5 each); ``-4`` name, ``-5`` component, ``-3``
    end of block.
    """
    nodes, blocks = {}, []
    cur = None
    mode = None
    step = 0
    with open(path, errors="replace") as fh:
        for ln in fh:
            tok0 = ln.split(None, 1)
            key = tok0[0] if tok0 else ""
            if key == "2C":
                mode = "nodes"
                continue
            if key == "1PSTEP":
                tok = ln.split()
                step = int(tok[-1]) if tok[-1].isdigit() else step
                continue
            if ln.lstrip().startswith("100CL"):
                tok = ln.split()
                time = _float(tok[2]) if len(tok) > 2 else float("nan")
                cur = {"name": "", "step": step, "time": time, "components": [], "values": {}}
                mode = "result"
                continue
            if key == "-4" and cur is not None:
                cur["name"] = ln.split()[1]
                continue
            if key == "-5" and cur is not None:
                cur["components"].append(ln.split()[1])
                continue
            if key == "-3":
                if mode == "result" and cur is not None:
                    blocks.append(cur)
                cur, mode = None, None
                continue
            if key == "-1" and mode in ("nodes", "result"):
                nid = int(ln[3:13])
                body = ln[13:].rstrip()
                vals = [_float(body[i:i + 12]) for i in range(0, len(body), 12)]
                if mode == "nodes":
                    nodes[nid] = np.asarray(vals[:3])
                else:
                    cur["values"][nid] = np.asarray(vals)
    return FrdResults(nodes=nodes, blocks=blocks)
