"""The CalculiX shell mesh of a windIO blade: the ANCF mesh's nodes, the interiors from the blade surface.

:func:`ancf_taichi.io.calculix.shell_mesh` samples each ANCF element's reference surface. On windIO
meshes that surface cannot be meshed by CalculiX as it stands (docs/windio.md, "CalculiX composite
shells"):

- every node column keeps one element coordinate X along the whole span, so a strip that is narrow at
  one station runs fast at one end of its Hermite edges and slow at the other (8-node shells sampled at
  equal x get mid-side nodes at 0.3 / 0.7 of the edge);
- r_y is a central difference of the surface at fixed X; where a region boundary is frozen (a layer or
  web ends inside the span) the column's nd(s) has a kink there and r_y a chordwise component (up to
  27 % of |r_y| on the 15-MW blade), so the span edge of the Hermite element bulges sideways by ~ b / 8
  times that and the reference surface *folds* inside some elements (negative r_x x r_y . n: elements
  746 and 771 of the 15-MW blade at 30 x 24, at s = 0.82 next to the TE; since issue 15fold the mesh
  limits that slope, windio_mesh.limited_slopes, and no longer folds);
- the sampled shells are far longer than wide (3.5 cm x 2-6 m strips at the TE corners).

So the shell mesh here is the same *blade* surface with the same topology, not a sampling of the ANCF
interpolation:

- nodes on the windIO surface (:meth:`~ancf_taichi.geometry.windio_surface.BladeSurface.point`) at
  ``span`` sub-stations per ANCF span row (the ANCF stations among them) and, around the section, at
  the ANCF node columns (:meth:`~ancf_taichi.geometry.windio_surface.Keypoints.columns`, the region
  boundaries: every shell element lies inside one ANCF element and takes its laminate), each column
  interval cut into ``around`` shell elements (fewer where the interval is narrow: ``around`` times its
  width over the median, at least 1), equal steps of nd (the windIO arc) in between;
- the flat TE panel and the flat webs between the same corner / attachment nodes as the ANCF ones,
  their edges *merged* with the skin nodes (one node: CalculiX expands it with one normal per
  thickness/offset group and joins them by a knot, a rigid joint: the counterpart of the ANCF tie of
  r, r_y plus the bonded junction);
- the clamp: translations held on the root section's skin and panel nodes and on a collar strip
  continued beyond the root (as :func:`~ancf_taichi.io.calculix.shell_mesh`), the counterpart of the
  ANCF full clamp of every root node (r, r_x, r_y).

The ANCF nodes are points of both surfaces; between them the ANCF interpolation deviates from the
windIO surface (that difference is part of what the crosscheck measures).
"""
from __future__ import annotations

import numpy as np

from ..errors import InputError, check_choice, check_int, check_positive
from .calculix_mesh import COLLAR_WIDTH, ShellModel, named_points


def windio_shell_mesh(mesh, around: int = 2, span: int = 2, element: str = "S8R",
                      collar: float = COLLAR_WIDTH) -> ShellModel:
    """Shell mesh of a windIO ANCF ``mesh``'s blade (module docstring).

    Parameters
    ----------
    mesh : Mesh
        ``kind = "windio"`` (:func:`ancf_taichi.geometry.windio_mesh.windio_mesh`).
    around : int
        Shell elements per ANCF element around the section (1 .. 32; narrow column intervals get fewer).
    span : int
        Shell elements per ANCF span row (1 .. 64).
    element : "S8R" or "S4" ("S4R" too, not recommended: ``ancf_taichi.io.calculix``).
    collar : float
        Width of the held collar strip beyond the root, as a fraction of the first shell row's length.

    Returns
    -------
    ShellModel (``grid`` and ``x_grid`` None: loads on the shell grid, aerodynamic and edge, are not
    supported on this mesh)
    """
    if mesh.kind != "windio":
        raise InputError(f"windio_shell_mesh needs a windIO mesh (geometry.kind = \"windio\"), got {mesh.kind!r}")
    around = check_int("crosscheck.subdivisions", around, 1, 32)
    span = check_int("crosscheck.span_subdivisions", span, 1, 64)
    element = check_choice("crosscheck.element", element, ("S8R", "S4", "S4R"))
    collar = check_positive("crosscheck.collar", collar)
    info = mesh.info
    surface, kp, s_st = info["surface"], info["keypoints"], np.asarray(info["stations"], float)
    skin_el, panel_el = np.asarray(info["skin_elements"]), np.asarray(info["panel_elements"])
    part = np.asarray(info["part"])
    n_rows, n_int = skin_el.shape  # span rows, column intervals
    q = 2 if element == "S8R" else 1  # grid steps per shell element edge

    # sub-stations: P grid steps per ANCF row
    P = span * q
    s_grid = np.concatenate([np.linspace(s_st[j], s_st[j + 1], P + 1)[:-1] for j in range(n_rows)] + [s_st[-1:]])
    n_l = s_grid.size

    # shell elements per column interval, from the ANCF element widths (element coordinate a)
    a_col = mesh.size[skin_el[0], 0]
    n_i = np.clip(np.rint(around * a_col / np.median(a_col)).astype(int), 1, around)
    m_of_col = np.concatenate([[0], np.cumsum(n_i * q)])  # grid index of each column
    n_m = int(m_of_col[-1]) + 1

    nodes: list = []

    def new_nodes(pts):
        start = sum(len(x) for x in nodes)
        nodes.append(np.asarray(pts, float).reshape(-1, 3))
        return start + np.arange(len(nodes[-1]))

    # skin grid [l, m]
    skin = np.zeros((n_l, n_m), np.int64)
    skin_pos = np.zeros((n_l, n_m, 3))
    for l, s in enumerate(s_grid):
        cols = kp.columns(float(s))
        nd = np.concatenate([np.linspace(cols[i], cols[i + 1], n_i[i] * q + 1)[:-1] for i in range(n_int)]
                            + [cols[-1:]])
        skin_pos[l] = surface.point(float(s), nd)
        skin[l] = new_nodes(skin_pos[l])

    elements, source = [], []

    def quads(G, e_of_cell, rows, cols_):
        """Shell elements on the node grid G[l, m] over grid lines rows x cols_ (index arrays with steps
        of q), each from ANCF element e_of_cell(l0, m0)."""
        for l0 in rows[:-1:q] if q == 2 else rows[:-1]:
            for m0 in cols_[:-1:q] if q == 2 else cols_[:-1]:
                if q == 2:
                    elements.append([G[l0, m0], G[l0, m0 + 2], G[l0 + 2, m0 + 2], G[l0 + 2, m0],
                                     G[l0, m0 + 1], G[l0 + 1, m0 + 2], G[l0 + 2, m0 + 1], G[l0 + 1, m0]])
                else:
                    elements.append([G[l0, m0], G[l0, m0 + 1], G[l0 + 1, m0 + 1], G[l0 + 1, m0]])
                source.append(int(e_of_cell(l0, m0)))

    col_of_m = np.searchsorted(m_of_col, np.arange(n_m), side="right") - 1
    quads(skin, lambda l0, m0: skin_el[l0 // P, col_of_m[m0]], np.arange(n_l), np.arange(n_m))

    # TE panel: flat, from the suction-side corner (last column) to the pressure-side one (column 0)
    n_p = around * q
    panel = np.zeros((n_l, n_p + 1), np.int64)
    t = np.linspace(0.0, 1.0, n_p + 1)[1:-1, None]
    for l in range(n_l):
        A, B = skin_pos[l, -1], skin_pos[l, 0]
        panel[l, 0], panel[l, -1] = skin[l, -1], skin[l, 0]
        panel[l, 1:-1] = new_nodes((1 - t) * A + t * B)
    quads(panel, lambda l0, m0: panel_el[l0 // P], np.arange(n_l), np.arange(n_p + 1))

    # webs: flat plates between their attachment columns, on their rows
    for w_index, (name, (rows, c_ss, c_ps)) in enumerate(info["webs"].items()):
        web_el = np.nonzero(part == 2 + w_index)[0]
        n_w = web_el.size // (len(rows) - 1)
        web_el = web_el.reshape(len(rows) - 1, n_w)
        j0 = int(rows[0])
        ls = np.arange(j0 * P, int(rows[-1]) * P + 1)
        n_g = n_w * around * q
        G = np.zeros((ls.size, n_g + 1), np.int64)
        t = np.linspace(0.0, 1.0, n_g + 1)[1:-1, None]
        for k, l in enumerate(ls):
            A, B = skin_pos[l, m_of_col[c_ss]], skin_pos[l, m_of_col[c_ps]]
            G[k, 0], G[k, -1] = skin[l, m_of_col[c_ss]], skin[l, m_of_col[c_ps]]
            G[k, 1:-1] = new_nodes((1 - t) * A + t * B)
        quads(G, lambda l0, m0: web_el[l0 // P, m0 // (around * q)], np.arange(ls.size), np.arange(n_g + 1))

    pts = np.concatenate(nodes)
    elements = np.asarray(elements, np.int64)

    # root and collar: the root section's skin and panel nodes, continued beyond the root along -r_s
    root_line = np.concatenate([skin[0], panel[0, 1:-1]])
    root_next = np.concatenate([skin[1], panel[1, 1:-1]])
    d = pts[root_line] - pts[root_next]  # outward (away from the blade) along the span
    length = np.linalg.norm(d, axis=1, keepdims=True)
    d_hat = d / length
    # the first shell row's length is q grid steps
    delta = collar * q * length
    outer = len(pts) + np.arange(root_line.size)
    extra = [pts[root_line] + delta * d_hat]
    middle = None
    if q == 2:
        middle = len(pts) + root_line.size + np.arange(root_line.size)
        extra.append(pts[root_line] + 0.5 * delta * d_hat)
    pts = np.concatenate([pts] + extra)
    pos = {int(n): k for k, n in enumerate(root_line)}
    collar_el = []
    for G in (skin, panel):
        line = G[0]
        for m0 in range(0, line.size - 1, q):
            P0, Q0 = pos[int(line[m0])], pos[int(line[m0 + q])]
            if q == 2:
                M0 = pos[int(line[m0 + 1])]
                collar_el.append([outer[P0], outer[Q0], line[m0 + 2], line[m0], outer[M0], middle[Q0],
                                  line[m0 + 1], middle[P0]])
            else:
                collar_el.append([outer[P0], outer[Q0], line[m0 + 1], line[m0]])
    collar_el = np.asarray(collar_el, np.int64)
    root = np.unique(root_line)
    held = np.unique(np.concatenate([root, collar_el.reshape(-1)]))

    points, offset = named_points(mesh, pts, elements)
    info_out = {"ancf_kind": mesh.kind, "ancf_elements": int(mesh.n_elements), "collar_width_fraction": collar,
                "junction": "merge", "spacing": "windio_surface", "span_subdivisions": span,
                "around_per_interval": n_i.tolist(), "sub_stations": s_grid.tolist(), "merged_points": 0,
                "coincident_unmerged_pairs": 0, "grid_per_edge": None}
    return ShellModel(nodes=pts, elements=elements, element_type=element, source_element=np.asarray(source),
                      collar_elements=collar_el, root=root, held=held, points=points, point_offset=offset,
                      subdivisions=around, grid=None, info=info_out)
