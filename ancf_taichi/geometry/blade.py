"""Blade meshes: a NACA section swept along the span, tapered and twisted (paper Sec. 4, Eqs 20-25).

Frame: x along the root chord from the leading edge (LE, at the origin), y spanwise, z in the thickness
direction; the root section lies in the plane y = 0. With A = R_y(beta) diag(k, 1, k), k = c2 / c1,

    c2 = c1 - Ls tan(alpha)                                  (Eqs 21, 22: taper angle alpha)
    r_tip = [0, Ls, 0] + A r_root,  R_y = [[cos b, 0, -sin b], [0, 1, 0], [sin b, 0, cos b]]   (Eqs 24, 25)
    r(xi, eta) = (1 - eta) r_root(xi) + eta r_tip(xi),  eta = y / Ls                  (Eq. 20, ruled surface)

so the tip section is the root section scaled about the LE and rotated about the y axis. The nodes of
span station y_j = j Ls / n_sections carry

    r = (1 - eta_j) r_root + eta_j r_tip,  r_x = (1 - eta_j) r_x,root + eta_j A r_x,root,
    r_y = (r_tip - r_root) / Ls

(r_x is taken per unit of the *root* element coordinate on every station, so each chordwise element
keeps the length a of the root). The thin-plate element's basis contains {1, x, x^2, x^3} x {1, y}, so it
reproduces this ruled surface of cubic Hermite curves exactly; elements have size (a_i, Ls / n_sections).

Element topology (mesh.py)::

        y (span)
        ^   3 ------- 2        upper skin: local x runs LE -> TE, r_x x r_y points up (out)
        |   |         |        lower skin: local x runs TE -> LE, r_x x r_y points down (out);
        |   0 ------- 1 --> x              its stored r_x is MINUS the table-convention gradient

Skins: ``open`` keeps both skins disjoint, each with its own LE and TE nodes (like nodes 13 and 15 of
Tables 1 and 2). ``joined`` keeps separate, coincident nodes tied by exact relations (``mesh.ties``): at
the LE position, r_x and r_y (in the stored convention factor +1 on all 9 coordinates, i.e.
r_x,lower = -r_x,upper in the table convention), at the TE position and r_y only (a sharp TE, which
needs the closed trailing edge): a hinge by itself; ``mesh.junctions`` lists the TE edges, which the
model bonds by default (element/junction.py, ``geometry.junction``). The root section (y = 0) is
clamped.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError, check_range
from .mesh import Mesh, Tie
from .naca import NACA4
from .sections import Section, Skin, build_section

if TYPE_CHECKING:  # pragma: no cover
    from ..config import GeometryConfig

SKIN_IDS = {"upper": 0, "lower": 1}
LE_TIE_COMPONENTS = tuple(range(9))  # r, r_x, r_y
TE_TIE_COMPONENTS = (0, 1, 2, 6, 7, 8)  # r, r_y
TIE_TOLERANCE = 1e-9  # relative to the root chord


def rotation_y(beta_rad: float) -> np.ndarray:
    """(3, 3) rotation of Eq. 25 about the y axis by beta (rad)."""
    cb, sb = math.cos(beta_rad), math.sin(beta_rad)
    return np.array([[cb, 0.0, -sb], [0.0, 1.0, 0.0], [sb, 0.0, cb]])


def tip_chord(chord_root: float, span: float, taper_deg: float) -> float:
    """c2 = c1 - Ls tan(alpha) (Eqs 21, 22), m."""
    return chord_root - span * math.tan(math.radians(taper_deg))


def tip_transform(chord_root: float, span: float, taper_deg: float, twist_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(A (3, 3), offset (3,)) with r_tip = offset + A r_root (Eqs 24, 25)."""
    k = tip_chord(chord_root, span, taper_deg) / chord_root  # > 0: GeometryConfig checks the taper
    return rotation_y(math.radians(twist_deg)) @ np.diag([k, 1.0, k]), np.array([0.0, span, 0.0])


def stored_skin(skin: Skin, side: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(r, r_x, a, station) of a skin in the element's own direction: lower skin reversed, r_x negated."""
    if side == "upper":
        return skin.r, skin.r_x, skin.length, skin.station
    return skin.r[::-1], -skin.r_x[::-1], skin.length[::-1], skin.station[::-1]


def section_of(g: "GeometryConfig") -> Section:
    """The root section of a blade case (closed TE when ``g.trailing_edge == 'closed'``)."""
    foil = NACA4.from_designation(g.naca, closed_te=(g.trailing_edge == "closed"))
    return build_section(g.section_model, foil, g.chord, g.elements_per_skin)


def blade_mesh(g: "GeometryConfig") -> Mesh:
    """Blade mesh of a validated :class:`~ancf_taichi.config.GeometryConfig` (``kind = 'blade'``).

    Nodes are numbered station by station (j = 0 .. n_sections), upper skin (LE -> TE) then lower skin
    (TE -> LE) on each; elements span element by span element, upper then lower skin.

    ``mesh.info`` holds: ``skin`` (n_elem,) 0 upper / 1 lower; ``station`` (n_nodes,) span coordinate y_j
    of each node, m (``station_index`` its j); ``chord_station`` (n_nodes,) camber station xi of each node;
    ``node_grid``/``element_grid`` {skin: (n_sections + 1, n_nodes_skin) / (n_sections, n_el_skin)} ids in
    stored order; ``section`` (the root :class:`Section`, table convention); ``section_model``,
    ``airfoil``, ``chord_root``, ``chord_tip``, ``span``, ``taper_deg``, ``twist_deg``, ``skins``,
    ``tip_transform`` (A, offset).
    """
    if g.kind != "blade":
        raise InputError(f"geometry.kind = {g.kind!r}: blade_mesh needs kind = 'blade'")
    section = section_of(g)
    c1, span, n_sec = float(g.chord), float(g.span), int(g.sections)
    A, offset = tip_transform(c1, span, g.taper_deg, g.twist_deg)
    eta = np.arange(n_sec + 1) / n_sec  # (n_sec + 1,)
    b = span / n_sec

    nodes, station, station_index, chord_station = [], [], [], []
    node_grid = {}
    skins = {side: stored_skin(section.skin(side), side) for side in ("upper", "lower")}
    n_per_station = sum(len(s[0]) for s in skins.values())
    for side, (r, _, _, _) in skins.items():
        start = 0 if side == "upper" else len(skins["upper"][0])
        node_grid[side] = start + np.arange(n_sec + 1)[:, None] * n_per_station + np.arange(len(r))[None, :]
    tips = {side: (offset + r @ A.T, rx @ A.T) for side, (r, rx, _, _) in skins.items()}  # Eqs 24, 25
    for j in range(n_sec + 1):
        for side, (r, rx, _, xi) in skins.items():
            r_tip, rx_tip = tips[side]
            e = np.zeros((len(r), 9))
            e[:, 0:3] = (1 - eta[j]) * r + eta[j] * r_tip  # Eq. 20
            e[:, 3:6] = (1 - eta[j]) * rx + eta[j] * rx_tip
            e[:, 6:9] = (r_tip - r) / span
            nodes.append(e)
            station.append(np.full(len(r), j * span / n_sec))  # y_j = j Ls / n_sections
            station_index.append(np.full(len(r), j))
            chord_station.append(xi)
    nodes = np.concatenate(nodes)

    elements, size, skin_of = [], [], []
    grids = {s: [] for s in skins}
    for j in range(n_sec):
        for side, (_, _, a, _) in skins.items():
            ng = node_grid[side]
            row = []
            for i in range(len(a)):
                row.append(len(elements))
                elements.append((ng[j, i], ng[j, i + 1], ng[j + 1, i + 1], ng[j + 1, i]))
                size.append((a[i], b))
                skin_of.append(SKIN_IDS[side])
            grids[side].append(row)
    element_grid = {s: np.asarray(v, dtype=np.int64) for s, v in grids.items()}

    ties = _junction_ties(node_grid, g.skins)
    _check_and_impose_ties(nodes, ties, c1)

    up_el, up_nodes = element_grid["upper"], node_grid["upper"]
    a_up = skins["upper"][2]
    mid_el, mid_x = _element_at_chord_fraction(section.upper, 0.5 * c1)
    points = {
        "tip_le": (int(up_el[-1, 0]), 0.0, b),
        "tip_te": (int(up_el[-1, -1]), float(a_up[-1]), b),
        "tip_mid": (int(up_el[-1, mid_el]), mid_x, b),
    }
    info = {
        "skin": np.asarray(skin_of, dtype=np.int64),
        "station": np.concatenate(station),
        "station_index": np.concatenate(station_index).astype(np.int64),
        "chord_station": np.concatenate(chord_station),
        "node_grid": node_grid,
        "element_grid": element_grid,
        "section": section,
        "section_model": g.section_model,
        "airfoil": g.naca,
        "chord_root": c1,
        "chord_tip": tip_chord(c1, span, g.taper_deg),
        "span": span,
        "taper_deg": float(g.taper_deg),
        "twist_deg": float(g.twist_deg),
        "skins": g.skins,
        "tip_transform": (A, offset),
    }
    return Mesh(nodes=nodes, elements=np.asarray(elements, dtype=np.int64), size=np.asarray(size, float),
                points=points, clamped=np.concatenate([up_nodes[0], node_grid["lower"][0]]).astype(np.int64),
                ties=ties, junctions=_trailing_edge_junctions(element_grid, g.skins), kind="blade", info=info)


def _trailing_edge_junctions(element_grid: dict, skins: str) -> np.ndarray:
    """(n_sections, 4) junction edges of joined skins at the sharp trailing edge: the upper skin's last
    element (side x_max, code 1) and the lower skin's first (side x_min, code 0) of every span element.
    The LE tie shares r_x as well (a smooth junction): no junction edge there."""
    if skins == "open":
        return np.zeros((0, 4), dtype=np.int64)
    up, lo = element_grid["upper"], element_grid["lower"]
    n = up.shape[0]
    return np.stack([up[:, -1], np.ones(n, np.int64), lo[:, 0], np.zeros(n, np.int64)], axis=1).astype(np.int64)


def _junction_ties(node_grid: dict, skins: str) -> tuple:
    """LE and TE ties of joined skins; the upper-skin node is the master."""
    if skins == "open":
        return ()
    up, lo = node_grid["upper"], node_grid["lower"]
    ties = []
    for j in range(up.shape[0]):
        ties.append(Tie(node=int(lo[j, -1]), master=int(up[j, 0]), components=LE_TIE_COMPONENTS, factor=1.0))
        ties.append(Tie(node=int(lo[j, 0]), master=int(up[j, -1]), components=TE_TIE_COMPONENTS, factor=1.0))
    return tuple(ties)


def _check_and_impose_ties(nodes: np.ndarray, ties: tuple, chord: float) -> None:
    """Raise if a tie does not hold for the reference coordinates; then make it hold to the last bit."""
    for t in ties:
        comp = list(t.components)
        gap = np.abs(nodes[t.node, comp] - t.factor * nodes[t.master, comp]).max()
        if gap > TIE_TOLERANCE * max(chord, 1.0):
            raise InputError(
                f"skin junction of node {t.node} to node {t.master} is off by {gap:.3g} in the reference "
                "configuration; joined skins need a closed trailing edge (geometry.trailing_edge = 'closed')"
            )
        nodes[t.node, comp] = t.factor * nodes[t.master, comp]


def _element_at_chord_fraction(upper: Skin, x_target: float) -> tuple[int, float]:
    """(element, local x) on the upper skin (table convention = stored) where the root abscissa is
    x_target (m): the first crossing along the Hermite edge curves, refined by bisection (the crossing is
    bracketed on a 1/256 sub-interval; bisection, not scipy.optimize, whose import alone cost more than
    the default case's whole mesh set-up). An abscissa at or before the LE gives the LE, one beyond the
    TE node's gives the TE.
    """
    if x_target <= upper.r[0, 0]:
        return 0, 0.0
    for i in range(upper.n_elements):
        a = upper.length[i]
        xs = np.linspace(0.0, a, 257)
        f = upper.curve(i, xs)[:, 0] - x_target
        hit = np.nonzero(f >= 0.0)[0]
        if hit.size:
            k = int(hit[0])
            if k == 0:
                return i, 0.0
            lo, hi = float(xs[k - 1]), float(xs[k])  # f(lo) < 0 <= f(hi)
            while hi - lo > 1e-14 * max(a, 1.0):
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:  # the interval is down to adjacent floats
                    break
                if upper.curve(i, mid)[0, 0] - x_target >= 0.0:
                    hi = mid
                else:
                    lo = mid
            return i, 0.5 * (lo + hi)
    return upper.n_elements - 1, float(upper.length[-1])


def chord_line(mesh_or_geometry, fraction: float) -> list[tuple[int, float, float]]:
    """A spanwise line at chord fraction f on the upper skin, e.g. for a line load (paper Eqs 38, 39).

    The point at root abscissa x = f c1 of the upper ANCF curve maps, through Eqs 20-25, onto the point at
    chord fraction f of every station (the ruled surface keeps the element parameter), so the line is
    the same local x in each span element.

    Parameters
    ----------
    mesh_or_geometry : Mesh (blade) or GeometryConfig
    fraction : float
        Chord fraction f in [0, 1], measured along the root chord from the LE.

    Returns
    -------
    list of (element, x, b), one per span element j = 0 .. n_sections - 1 (root to tip): the line runs
    along local y from 0 to b at local x of that upper-skin element.
    """
    f = check_range("loads.aero.line", fraction, 0.0, 1.0)
    mesh = mesh_or_geometry if isinstance(mesh_or_geometry, Mesh) else blade_mesh(mesh_or_geometry)
    if mesh.kind != "blade":
        raise InputError(f"chord_line needs a blade mesh, got kind = {mesh.kind!r}")
    section = mesh.info["section"]
    i, x = _element_at_chord_fraction(section.upper, f * section.chord)
    grid = mesh.info["element_grid"]["upper"]
    return [(int(grid[j, i]), x, float(mesh.size[grid[j, i], 1])) for j in range(grid.shape[0])]
