"""The ANCF shell mesh of a windIO blade: skin, trailing-edge panel and shear webs (pure numpy).

Theory and choices: docs/windio.md ("The ANCF shell mesh"). In short:

Frame and planform
    Blade-root frame of the file: z along the pitch axis, x to the suction side, y to the TE. The
    section at span position s (windIO's non-dimensional arc along the reference axis) lies in the plane
    normal to z through the reference-axis point p(s) (prebend, sweep: a translation of the section):
    with chord c, twist theta (positive towards feather, the leading edge turned upwind, -x), pitch-axis
    offset o (LE to the reference axis along the chord) and an airfoil point (xa, ya) in chord units,
    chordwise u = c xa - o, normal v = c ya (+ section_offset_x), and
    r = p + [v cos(theta) + u sin(theta), -v sin(theta) + u cos(theta), 0].
    Chord, twist, offsets and the reference axis are PCHIP interpolants of the file's grids.

Element coordinates
    x runs around the section from the pressure-side TE corner over the LE to the suction-side TE
    corner (so n = r_x x r_y points out of the blade), y is the arc length S along the reference axis.
    A column of nodes i sits at non-dimensional surface arc nd_i(s) at every station; its element
    coordinate X_i is fixed (cumulative mean element arc lengths), so each element keeps (a, b) on all
    its edges. r_x = dr/dnd * dnd/dX, with nd(X) the PCHIP through the column positions of that station
    (C1 at the nodes); r_y = dr/dS at fixed X: chord, twist and reference axis differentiated as they
    are, the section's own span-wise slope (the column moving, the airfoil blend) limited so that the
    Hermite edge between two stations cannot overshoot (``limited_slopes``; exact slopes folded the
    surface where region boundaries kink their columns).

Region boundaries and nodes
    The keypoints of a station are the layer edges (start/end arcs of the shell layers) and the web
    attachments, interpolated linearly in s as the file's thicknesses, sorted; coincident ones (zero-width regions at the root or tip) are spread to at least
    ``min_gap`` of the arc. Each interval between keypoints gets a fixed number of elements (from its
    mean width along the span and the element count around the section), so every element lies in one
    region: one ply stack. ``layer_edges = "bonded"`` splits the skin at every interior keypoint column:
    the elements on its TE side get their own nodes there, tied by r and r_y and bonded (mesh.junctions),
    so the membrane strain across the boundary may jump with the laminate (``LAYER_EDGES``).

Trailing edge
    A flat TE panel (one element) from the suction-side corner to the pressure-side corner, tied to the
    skin by r and r_y (components 0-2, 6-8) and bonded (mesh.junctions): a flatback with corners. Where
    the file's TE gap is below ``te_min_width`` chords (sharp trailing edges, the circular root) the
    corners move onto the skin, symmetrically in nd, until the panel is that wide: the panel never
    degenerates and the topology is the same at every station.

Webs
    Flat plates between their two attachment points (the skin node columns of the web's keypoints) on
    the stations where the web's layers have thickness; their edge nodes are separate nodes tied to
    the skin nodes (r, r_y) and bonded to the skin element that starts at the attachment column.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, check_int, check_range
from .airfoil_sections import point_curve_distance as point_curve_distance_2d
from .mesh import Mesh, Tie
from .windio_surface import MIN_WIDTH_RATIO, BladeSurface, Keypoints, web_span_range

log = logging.getLogger(__name__)

EDGE_TIE_COMPONENTS = (0, 1, 2, 6, 7, 8)  # r, r_y: the junction edge runs along the span
FD_STEP = 1e-5  # in s, for r_y
#: smallest region (and TE panel) width over the station's thickest skin laminate (Keypoints); 0: off,
#: the default: at 1.0 the widened TE panel drops the pressure-side TE reinforcement there (docs/windio.md)
MIN_WIDTH_THICKNESS = 0.0
PART_IDS = {"skin": 0, "te_panel": 1}  # webs: 2, 3, ... in the file's order
#: the skin at its region boundaries (the keypoint columns: layer edges, web attachments), where the
#: laminate's offset and stiffness jump: "continuous", one node column shared by the elements on both
#: sides (r, r_x, r_y continuous, so the membrane strains too), or "bonded": the elements on the TE side
#: get their own node column, tied by r and r_y (the along-span edge) and kept at the angle by a bonded
#: junction, so r_x, and with it the membrane strain across the boundary, may jump as the shell's does
#: (docs/verification.md Sec. 1.4, "laminate jump")
LAYER_EDGES = ("continuous", "bonded")


@dataclass(frozen=True)
class WindioMeshOptions:
    """Resolution and choices of the windIO mesh (``[geometry]`` keys of the same names)."""

    sections: int = 20
    elements_around: int = 32
    element_size: float | None = None  # m, overrides elements_around when given
    elements_per_web: int = 3
    webs: bool = True
    te_min_width: float = 0.002  # chord fractions
    min_gap: float = 0.004  # nd arc
    min_width_ratio: float = MIN_WIDTH_RATIO  # smallest interval width along the span / its mean
    min_width_thickness: float = MIN_WIDTH_THICKNESS  # smallest width / the thickest skin laminate there
    thickness_at: str = "mean"  # or "centre": layer thickness averaged over the element span / at its centre
    te_panel_layers: str = "suction"  # or "skins": a flatback TE panel's stack (materials/windio_layup.py)
    te_filler: str = "none"  # or a material of the file: SONATA's TE filler as a ply (materials/windio_layup.py)
    layer_edges: str = "continuous"  # or "bonded": the skin split at its region boundaries (windio_mesh)

    def __post_init__(self):
        check_int("geometry.sections", self.sections, 1, 2000)
        check_int("geometry.elements_around", self.elements_around, 4, 2000)
        check_int("geometry.elements_per_web", self.elements_per_web, 1, 200)
        check_range("geometry.te_min_width", self.te_min_width, 0.0, 0.2, lo_open=True)
        check_range("geometry.min_gap", self.min_gap, 0.0, 0.05, lo_open=True)
        check_range("geometry.min_width_ratio", self.min_width_ratio, 0.0, 0.9)
        check_range("geometry.min_width_thickness", self.min_width_thickness, 0.0, 10.0)
        if self.element_size is not None:
            check_range("geometry.element_size", self.element_size, 0.0, 1e3, lo_open=True)
        if self.thickness_at not in ("centre", "mean"):
            raise InputError(f"geometry.thickness_at = {self.thickness_at!r} is not one of ['centre', 'mean']")
        if not isinstance(self.te_filler, str) or not self.te_filler:
            raise InputError(f"geometry.te_filler = {self.te_filler!r} must be 'none' or the name of a material of the file")
        if self.layer_edges not in LAYER_EDGES:
            raise InputError(f"geometry.layer_edges = {self.layer_edges!r} is not one of {list(LAYER_EDGES)}")
        if self.te_panel_layers not in ("suction", "skins"):
            raise InputError(f"geometry.te_panel_layers = {self.te_panel_layers!r} is not one of "
                             "['suction', 'skins']")


def span_stations(n: int, ends: list[float]) -> np.ndarray:
    """n + 1 stations in s, uniform, with the web ends moved onto the nearest interior station."""
    s = np.linspace(0.0, 1.0, n + 1)
    for e in ends:
        if 0.0 < e < 1.0:
            j = int(np.clip(np.argmin(np.abs(s - e)), 1, n - 1)) if n > 1 else None
            if j is not None:
                s[j] = e
    s = np.unique(s)
    if s.size != n + 1:
        log.info("windio mesh: %d span stations after placing the web ends", s.size)
    return s


def column_slopes(X: np.ndarray, nd: np.ndarray) -> np.ndarray:
    """(n,) dnd/dX at the columns: the mean slope over the two neighbouring elements,
    (nd_{i+1} - nd_{i-1}) / (X_{i+1} - X_{i-1}), one-sided at the ends. (A PCHIP derivative, the harmonic
    mean of the two slopes, nearly vanishes next to an element that is narrow at this station and bends
    the neighbour's Hermite edge into a cusp.)"""
    d = np.empty_like(nd)
    d[1:-1] = (nd[2:] - nd[:-2]) / (X[2:] - X[:-2])
    d[0] = (nd[1] - nd[0]) / (X[1] - X[0])
    d[-1] = (nd[-1] - nd[-2]) / (X[-1] - X[-2])
    return d


def limited_slopes(s: np.ndarray, v: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """(n_st, ...) span-wise slopes dv/ds at the stations: the exact derivative ``exact``, limited so that
    the cubic Hermite between two stations stays between their values (each component separately).

    Hyman's filter (1983, "Accurate monotonicity-preserving cubic interpolation", SIAM J. Sci. Stat.
    Comput. 4, 645) with the sufficient condition of Fritsch & Carlson (1980, SIAM J. Numer. Anal. 17,
    238): where the two neighbouring secants and the exact slope have one sign, the slope is at most 3
    times the smaller secant; where they differ in sign (a turning point at the station, or a component
    constant on one side) it is zero. At the first and last station the one secant bounds it. Unchanged
    wherever the stations resolve the curve (the exact slope within those bounds).

    s (n_st,) increasing; v, exact (n_st, ...) the station values and their exact derivatives."""
    s, v, exact = np.asarray(s, float), np.asarray(v, float), np.asarray(exact, float)
    if s.size < 2:
        return exact.copy()
    d = np.diff(v, axis=0) / np.diff(s).reshape((-1,) + (1,) * (v.ndim - 1))
    left = np.concatenate([d[:1], d])
    right = np.concatenate([d, d[-1:]])
    same = (left * right > 0.0) & (exact * right > 0.0)
    bound = 3.0 * np.minimum(np.abs(left), np.abs(right))
    return np.where(same, np.sign(exact) * np.minimum(np.abs(exact), bound), 0.0)


def section_nodes(surface: BladeSurface, kp: Keypoints, X: np.ndarray, s: float):
    """(r, r_x) (n_cols, 3) each: the skin node columns at span position s, r_x = dr/dnd dnd/dX."""
    nd = kp.columns(s)
    return surface.point(s, nd), surface.d_dnd(s, nd) * column_slopes(X, nd)[:, None]


def windio_mesh(bd, opt: WindioMeshOptions) -> Mesh:
    """The shell mesh of a :class:`~ancf_taichi.geometry.windio_blade.BladeDescription`.

    ``mesh.info``: ``part`` (n_elem,) 0 skin, 1 TE panel, 2 + w web w; ``skin`` (the same, for the
    viewers); ``element_s``, ``element_nd`` (n_elem,) the element centres (nd is -1 on webs); ``stations``
    (s of each station), ``station`` (n_nodes,) S of each node (m); ``columns`` (n_st, n_cols) nd of the
    skin columns; ``surface`` (BladeSurface); ``webs`` {name: (rows, ss column, ps column)}; ``span`` (m);
    ``turbine``.
    """
    if opt.te_filler != "none" and opt.te_filler not in bd.materials:  # before any work (the geometry verb too)
        raise InputError(f"geometry.te_filler = {opt.te_filler!r} is not 'none' or a material of the file "
                         f"{sorted(bd.materials)}")
    surface = BladeSurface(bd)
    webs = list(bd.webs) if opt.webs else []
    web_range = {}
    for w in webs:
        r = web_span_range(bd, w.name)
        if r is not None and r[1] > r[0]:
            web_range[w.name] = r
    webs = [w for w in webs if w.name in web_range]
    kp = Keypoints(surface, opt, webs)
    s_st = span_stations(opt.sections, [e for r in web_range.values() for e in r])
    L = surface.length
    S_st = s_st * L
    n_st = s_st.size
    n_cols = int(kp.offsets[-1]) + 1
    cols = np.array([kp.columns(s) for s in s_st])  # (n_st, n_cols)

    # fixed element coordinate X of each column: cumulative mean arc lengths
    arcs = []
    for s in np.linspace(0, 1, 11):
        cv = surface.curve(s)
        arcs.append(-np.diff(kp.columns(s)) * cv.arc_length * float(surface.chord(s)))
    a_skin = np.mean(arcs, axis=0)
    X = np.concatenate([[0.0], np.cumsum(a_skin)])

    def skin_nodes(s):
        return section_nodes(surface, kp, X, s)

    h = FD_STEP
    nodes = []
    node_S = []

    def add_nodes(e, S):
        start = sum(len(x) for x in nodes)
        nodes.append(e)
        node_S.append(np.full(len(e), S))
        return start + np.arange(len(e))

    skin_ids = np.zeros((n_st, n_cols), np.int64)
    panel_ids = np.zeros((n_st, 2), np.int64)
    skin_state = []
    # r_y = dr/dS at fixed X: d/ds of the section point to_blade(s, A(s)), A(s) = curve(s).points(nd(s)) the
    # column's point in chord units. Chord, twist and the reference axis (PCHIPs of the file's grids) are
    # differentiated as they are; A's derivative (the column moving around the section, the airfoil
    # blend changing the shape) is limited (limited_slopes): it has kinks and steep stretches shorter
    # than a span element (frozen or crossing region boundaries, the root's opening flatback), where the
    # Hermite edge with the exact slope overshoots the next column and folds the element
    # (docs/windio.md, "Span-wise slopes")
    A_st, dA_exact = [], []
    for s in s_st:
        sp, sm = min(s + h, 1.0), max(s - h, 0.0)
        A_st.append(surface.curve(s).points(kp.columns(s)))
        dA_exact.append((surface.curve(sp).points(kp.columns(sp)) - surface.curve(sm).points(kp.columns(sm)))
                        / (sp - sm))
    dA = limited_slopes(s_st, np.array(A_st), np.array(dA_exact))
    n_limited = int(np.count_nonzero(np.abs(dA - np.array(dA_exact)) > 1e-9 * (1.0 + np.abs(dA_exact))))
    log.info("windio mesh: %d of %d span-wise section slopes limited (monotone Hermite edges)",
             n_limited, dA.size)
    for j, s in enumerate(s_st):
        r, rx = skin_nodes(s)
        sp, sm = min(s + h, 1.0), max(s - h, 0.0)
        ry = ((surface.to_blade(sp, A_st[j]) - surface.to_blade(sm, A_st[j])) / (sp - sm)
              + surface.to_blade(s, dA[j], vector=True)) / L
        e = np.concatenate([r, rx, ry], axis=1)
        skin_ids[j] = add_nodes(e, S_st[j])
        skin_state.append((r, ry))
    a_panel = float(np.mean([np.linalg.norm(st[0][0] - st[0][-1]) for st in skin_state]))
    for j in range(n_st):
        r, ry = skin_state[j]
        P_ss, P_ps = r[-1], r[0]
        rx = (P_ps - P_ss) / a_panel
        e = np.stack([np.concatenate([P_ss, rx, ry[-1]]), np.concatenate([P_ps, rx, ry[0]])])
        panel_ids[j] = add_nodes(e, S_st[j])

    elements, size, part, el_s, el_nd = [], [], [], [], []
    ties, junctions = [], []
    # layer_edges = "bonded": the elements starting at a region boundary's column get a node column of
    # their own (left_ids), tied to the shared one by r and r_y and bonded to their neighbour below
    left_ids = skin_ids.copy()
    split = ([int(c) for c in np.unique(kp.offsets) if 0 < c < n_cols - 1]
             if opt.layer_edges == "bonded" else [])
    for c in split:  # node block j holds station j's skin nodes in column order
        left_ids[:, c] = add_nodes(np.stack([nodes[j][c] for j in range(n_st)]), S_st)
        ties += [Tie(node=int(left_ids[j, c]), master=int(skin_ids[j, c]), components=EDGE_TIE_COMPONENTS)
                 for j in range(n_st)]
    b = np.diff(S_st)
    skin_el = np.zeros((n_st - 1, n_cols - 1), np.int64)
    panel_el = np.zeros(n_st - 1, np.int64)
    for j in range(n_st - 1):
        sc = 0.5 * (s_st[j] + s_st[j + 1])
        cc = kp.columns(sc)
        for i in range(n_cols - 1):
            skin_el[j, i] = len(elements)
            elements.append((left_ids[j, i], skin_ids[j, i + 1], skin_ids[j + 1, i + 1], left_ids[j + 1, i]))
            size.append((a_skin[i], b[j]))
            part.append(PART_IDS["skin"])
            el_s.append(sc)
            el_nd.append(0.5 * (cc[i] + cc[i + 1]))
        panel_el[j] = len(elements)
        elements.append((panel_ids[j, 0], panel_ids[j, 1], panel_ids[j + 1, 1], panel_ids[j + 1, 0]))
        size.append((a_panel, b[j]))
        part.append(PART_IDS["te_panel"])
        el_s.append(sc)
        el_nd.append(0.0)
        junctions.append((panel_el[j], 0, skin_el[j, -1], 1))  # suction-side corner
        junctions.append((panel_el[j], 1, skin_el[j, 0], 0))   # pressure-side corner
        for c in split:
            junctions.append((skin_el[j, c - 1], 1, skin_el[j, c], 0))  # a region boundary (layer_edges)
    for j in range(n_st):
        ties.append(Tie(node=int(panel_ids[j, 0]), master=int(skin_ids[j, -1]), components=EDGE_TIE_COMPONENTS))
        ties.append(Tie(node=int(panel_ids[j, 1]), master=int(skin_ids[j, 0]), components=EDGE_TIE_COMPONENTS))

    web_info = {}
    n_w = opt.elements_per_web
    for w_index, w in enumerate(webs):
        s0, s1 = web_range[w.name]
        rows = np.nonzero((s_st >= s0 - 1e-12) & (s_st <= s1 + 1e-12))[0]
        if rows.size < 2:
            log.warning("web %s spans less than one span element at this resolution; left out", w.name)
            continue
        k_ss, k_ps = kp.web_keys[w.name]
        c_ss = {kp.column_of(s_st[j], k_ss) for j in rows}
        c_ps = {kp.column_of(s_st[j], k_ps) for j in rows}
        if len(c_ss) != 1 or len(c_ps) != 1:
            raise InputError(f"web {w.name!r} crosses a layer edge along the span (its attachment changes "
                             "order with the layer edges); such webs are not supported")
        c_ss, c_ps = c_ss.pop(), c_ps.pop()
        width = [np.linalg.norm(skin_state[j][0][c_ps] - skin_state[j][0][c_ss]) for j in rows]
        a_web = float(np.mean(width))
        ids = np.zeros((rows.size, n_w + 1), np.int64)
        xi = np.linspace(0.0, 1.0, n_w + 1)[:, None]
        for k, j in enumerate(rows):
            r, ry = skin_state[j]
            A, B = r[c_ss], r[c_ps]
            e = np.concatenate([(1 - xi) * A + xi * B, np.repeat(((B - A) / a_web)[None], n_w + 1, 0),
                                (1 - xi) * ry[c_ss] + xi * ry[c_ps]], axis=1)
            ids[k] = add_nodes(e, S_st[j])
            ties.append(Tie(node=int(ids[k, 0]), master=int(skin_ids[j, c_ss]), components=EDGE_TIE_COMPONENTS))
            ties.append(Tie(node=int(ids[k, -1]), master=int(skin_ids[j, c_ps]), components=EDGE_TIE_COMPONENTS))
        for k in range(rows.size - 1):
            j = rows[k]
            for i in range(n_w):
                el = len(elements)
                elements.append((ids[k, i], ids[k, i + 1], ids[k + 1, i + 1], ids[k + 1, i]))
                size.append((a_web / n_w, b[j]))
                part.append(2 + w_index)
                el_s.append(0.5 * (s_st[j] + s_st[j + 1]))
                el_nd.append(-1.0)
                if i == 0:
                    junctions.append((el, 0, skin_el[j, c_ss], 0))
                if i == n_w - 1:
                    junctions.append((el, 1, skin_el[j, c_ps], 0))
        web_info[w.name] = (rows, c_ss, c_ps)

    nodes = np.concatenate(nodes)
    for t in ties:  # the tied coordinates agree by construction; make them agree to the last bit
        nodes[t.node, list(t.components)] = nodes[t.master, list(t.components)]
    part = np.asarray(part, np.int64)
    tip = skin_el[-1]
    le_col = int(np.argmin(np.abs(cols[-1] - 0.5)))
    points = {"tip_te": (int(panel_el[-1]), 0.0, float(b[-1])),
              "tip_le": (int(tip[min(le_col, n_cols - 2)]), 0.0, float(b[-1])),
              "tip_mid": (int(tip[min(le_col, n_cols - 2)]), 0.0, float(b[-1]))}
    info = {"part": part, "skin": part, "element_s": np.asarray(el_s), "element_nd": np.asarray(el_nd),
            "stations": s_st, "station": np.concatenate(node_S), "columns": cols, "surface": surface,
            "keypoints": kp, "column_X": X, "webs": web_info, "span": L, "turbine": bd.turbine, "options": opt,
            "skin_grid": skin_ids, "skin_left_grid": left_ids, "split_columns": split, "panel_grid": panel_ids,
            "skin_elements": skin_el, "panel_elements": panel_el,
            "part_names": ["skin", "te_panel"] + [w.name for w in webs],
            # edge loads: the skin node column nearest the LE at the tip (x = 0 sides of the elements
            # starting there), root to tip: a span-wise line load (loads.edge, edge = "le")
            "edges": {"le": [(int(skin_el[j, min(le_col, n_cols - 2)]), "x_min") for j in range(skin_el.shape[0])]}}
    mesh = Mesh(nodes=nodes, elements=np.asarray(elements, np.int64), size=np.asarray(size, float),
                points=points,
                clamped=np.unique(np.concatenate([skin_ids[0], left_ids[0], panel_ids[0]])).astype(np.int64),
                ties=tuple(ties), junctions=np.asarray(junctions, np.int64).reshape(-1, 4), kind="windio",
                info=info)
    folded = np.nonzero(mesh.normal_alignment() <= 0.0)[0]
    if folded.size:
        log.warning("windio mesh: the reference surface folds inside %d element(s) (%s), the normal turns "
                    "over there", folded.size, ", ".join(f"{e} at s = {el_s[e]:.3f}" for e in folded[:6]))
    return mesh


def section_polyline(mesh: Mesh, s: float, per_element: int = 24) -> np.ndarray:
    """(n, 3) the ANCF section at span position s (any s, not only a station): the skin's Hermite edge
    curves through the node columns of s, PS corner -> LE -> SS corner, closed by the straight TE panel."""
    from .sections import hermite

    surface, kp, X = mesh.info["surface"], mesh.info["keypoints"], mesh.info["column_X"]
    r, rx = section_nodes(surface, kp, X, s)
    pts = [hermite(r[i], rx[i], r[i + 1], rx[i + 1], X[i + 1] - X[i],
                   np.linspace(0.0, X[i + 1] - X[i], per_element + 1)[:-1]) for i in range(len(X) - 1)]
    return np.concatenate(pts + [r[-1:], r[:1]])


def section_deviation(mesh: Mesh, bd) -> list[dict]:
    """At the span position of each of the file's airfoils, the distance of the file's airfoil points
    (scaled, offset and twisted as the file says) to the ANCF section (chord fractions): max and rms,
    with the blend weight there (0 or 1: the section is that airfoil) and the TE cut (nd)."""
    surface, kp = mesh.info["surface"], mesh.info["keypoints"]
    out = []
    for af in bd.airfoils:
        s = float(af.spanwise_position)
        if not np.isfinite(s):
            continue
        poly = surface.from_blade(s, section_polyline(mesh, s))
        d = point_curve_distance_2d(np.column_stack([af.x, af.y]), poly)
        a, b, w = surface.blend.weights(float(surface.blend.rthick(s)))
        out.append({"airfoil": af.name, "s": s, "max": float(d.max()), "rms": float(np.sqrt(np.mean(d**2))),
                    "blend": [surface.blend.airfoils[a].name, surface.blend.airfoils[b].name, w],
                    "te_cut_nd": surface.te_cut(s, kp.te_width(s))})
    return out
