"""A windIO blade's section properties from the file's own layup over the file's own airfoil, by
thin-walled laminate theory (analyses/thin_walled_section.py), beside the file's 6x6 and the ANCF mesh's
sections (windio_checks.section_stiffness): docs/windio.md, "The file's layup integrated over the file's
section".

The section at span position s (no mesh, no element, no boundary spreading):

- outer mould line: the file's airfoils blended by relative thickness (geometry/airfoil_sections.py, the
  rule the mesh uses), scaled by the chord; coordinates (u along the chord from the reference axis to the
  TE, v normal to it towards the suction side), the file's section frame being x_s = v, y_s = u;
- skin: the nd arc cut at every shell layer's start and end arc at s (the file's values, anchors and
  widths resolved by the loader); each interval carries the layers that cover its middle, in the file's
  order from the outer mould line inward, with their thickness at s; laid inward of the outer mould line
  (``reference = "outer"``), each ply's area scaled by (1 - kappa d) (kappa from the airfoil spline);
- flatback: the straight TE segment between the file's two TE points (outside the nd arc) with
  ``te_panel`` = ``"suction"`` (the stack at nd = 0+, as the ANCF default), ``"skins"`` (the layers at
  both TE points) or ``"none"``;
- webs: straight walls between the web's attachment points, the web laminate centred on the line;
  ``web_attach = "inner"`` (default) ends them at the inner surface of the skin (moved inward along the
  skin's normal by its laminate thickness), ``"outer"`` at the outer mould line (as the ANCF mesh);
- the ply axial modulus rule ``modulus`` (thin_walled_section.axial_moduli), fibre angle from the span;
- ``te_filler`` (a material name, default none): the trailing-edge wedge beyond ``te_filler_span``
  filled with that material from nd = e to the TE and from 1 - e to the TE, e = min(0.05, 0.10 m /
  chord) (TE_FILLER_LENGTH: 0.10 m fitted to the glass_uni areas of SONATA's 2021 section meshes; the
  converter's code now has 0.15 m), closed by a straight line between the two points: what SONATA's windIO converter
  (SONATA/utl/converter_WT.py, ``span_adhesive = 0.5``, the last segment's filler ``'ud'`` with a
  glass_uni layup) builds behind a closing web, and which the file's layers do not contain. The
  skin's plies inside the wedge keep their own materials (they are holes of the filler).
"""
from __future__ import annotations

import logging

import numpy as np

from ..errors import InputError
from .thin_walled_section import Solid, Wall, free_depth, section_properties

log = logging.getLogger(__name__)

TE_PANEL_RULES = ("suction", "skins", "none")
TE_FILLER_SPAN = 0.5  # SONATA's span_adhesive
TRIM_WINDOW = 0.01  # nd: the own wall's stretch of the contour that a trimming ray ignores
TE_FILLER_ND = 0.05   # the wedge's extent in nd: min(TE_FILLER_ND, TE_FILLER_LENGTH / chord)
TE_FILLER_LENGTH = 0.10  # m: fitted to the glass_uni area of SONATA's section meshes (docs/windio.md); its converter now has 0.15
WEB_ATTACH = ("inner", "outer")
EDGE_ND = 1e-9


def _covers(a: float, b: float, nd: float) -> bool:
    return (a <= nd <= b) if a <= b else (nd >= a or nd <= b)


def shell_layers_at(bd, s: float, nd: float) -> list:
    """The shell layers (file order) whose arc covers nd at s and whose thickness there is positive."""
    out = []
    for ly in bd.layers:
        if ly.web is not None or ly.start_nd_arc is None or ly.end_nd_arc is None:
            continue
        if float(ly.thickness(s)) > 0.0 and _covers(float(ly.start_nd_arc(s)), float(ly.end_nd_arc(s)), nd):
            out.append(ly)
    return out


def _plies(bd, layers, s: float, exclude=()):
    from ..materials.windio_layup import windio_ply

    return tuple((windio_ply(bd.materials[ly.material]), float(ly.thickness(s)), float(ly.fiber_orientation(s)))
                 for ly in layers if ly.name not in exclude)


def windio_section_walls(bd, s: float, surface=None, samples: int = 2400, te_panel: str = "suction",
                         web_attach: str = "inner", exclude=(), te_filler: str | None = None,
                         te_filler_span: float = TE_FILLER_SPAN, trim: bool = True) -> tuple[list, dict]:
    """The walls of the blade's section at s in the (u, v) frame (module docstring), m, and a dict with
    the chord, the reference axis offset and the intervals (nd range, layer names).

    ``samples`` segments around the whole nd arc (at least 6 per interval); ``exclude`` layer names to
    leave out (for the diagnostics); ``te_filler`` a material of the file filling the TE wedge beyond
    ``te_filler_span`` (module docstring); ``trim``: each skin ply is cut off at half the free depth
    along the inward normal to the opposite side of the outer mould line (where the two sides'
    laminates would overlap near a sharp TE or in a thin tip section they meet in the middle instead;
    False lets them overlap, each counted in full)."""
    from ..geometry.windio_surface import BladeSurface

    if te_panel not in TE_PANEL_RULES:
        raise InputError(f"te_panel = {te_panel!r} is not one of {list(TE_PANEL_RULES)}")
    if web_attach not in WEB_ATTACH:
        raise InputError(f"web_attach = {web_attach!r} is not one of {list(WEB_ATTACH)}")
    if not 0.0 <= s <= 1.0:
        raise InputError(f"s = {s} is outside the allowed range [0, 1]")
    surface = surface or BladeSurface(bd)
    cv = surface.curve(s)
    c, oy, ox = float(surface.chord(s)), float(surface.offset_y(s)), float(surface.offset_x(s))

    def uv(nd):
        p = cv.points(nd)
        return np.column_stack([c * p[:, 0] - oy, c * p[:, 1] + ox])

    def kappa(nd):
        x1, y1, x2, y2 = cv.x(nd, 1), cv.y(nd, 1), cv.x(nd, 2), cv.y(nd, 2)
        return (x1 * y2 - y1 * x2) / (x1 * x1 + y1 * y1) ** 1.5 / c

    cuts = {0.0, 1.0}
    fill = None
    if te_filler is not None:
        if te_filler not in bd.materials:
            raise InputError(f"te_filler = {te_filler!r} is not a material of the file {sorted(bd.materials)}")
        if s > te_filler_span:
            fill = min(TE_FILLER_ND, TE_FILLER_LENGTH / c)
            cuts.update((fill, 1.0 - fill))
    for ly in bd.layers:
        if ly.web is None and ly.start_nd_arc is not None and float(ly.thickness(s)) > 0.0:
            cuts.update(float(np.clip(f(s), 0.0, 1.0)) for f in (ly.start_nd_arc, ly.end_nd_arc))
    cuts = np.array(sorted(cuts))
    cuts = cuts[np.concatenate([[True], np.diff(cuts) > 1e-12])]
    walls, intervals, holes = [], [], []
    contour_nd = np.linspace(0.0, 1.0, 4001)
    contour = uv(contour_nd)  # closed through the TE gap
    for a, b in zip(cuts[:-1], cuts[1:]):
        layers = [ly for ly in shell_layers_at(bd, s, 0.5 * (a + b)) if ly.name not in exclude]
        intervals.append({"nd": (float(a), float(b)), "layers": [ly.name for ly in layers]})
        if not layers:
            continue
        n = max(6, int(np.ceil(samples * (b - a))))
        nd = np.linspace(a, b, n + 1)
        pts = uv(nd)
        depth = None
        if trim:
            mid = 0.5 * (pts[1:] + pts[:-1])
            d = np.diff(pts, axis=0)
            nrm = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
            depth = 0.5 * free_depth(mid, nrm, contour, skip=1e-6 * c, point_param=0.5 * (nd[1:] + nd[:-1]),
                                     contour_param=contour_nd, window=TRIM_WINDOW)
        walls.append(Wall(pts, _plies(bd, layers, s), "left", kappa(0.5 * (nd[1:] + nd[:-1])),
                          name=_region_name(layers), max_depth=depth))
        if fill is not None and (b <= fill + 1e-12 or a >= 1.0 - fill - 1e-12):
            holes.append(walls[-1])
    gap = uv(np.array([1.0, 0.0]))
    if te_panel != "none" and np.hypot(*(gap[1] - gap[0])) > 1e-6:
        ss = shell_layers_at(bd, s, EDGE_ND)
        if te_panel == "skins":
            ps = {ly.name for ly in shell_layers_at(bd, s, 1.0 - EDGE_ND)}
            ss = [ly for ly in ss if ly.name in ps]
        plies = _plies(bd, ss, s, exclude)
        if plies:
            walls.append(Wall(gap, plies, "left", np.zeros(1), name="te_panel"))
            holes.append(walls[-1])
    if fill is not None:
        from ..materials.windio_layup import windio_ply

        poly = np.vstack([uv(np.linspace(fill, 0.0, 200)), uv(np.linspace(1.0, 1.0 - fill, 200))])
        walls.append(Solid(poly, windio_ply(bd.materials[te_filler]), tuple(holes), name="te_filler"))
    for web in bd.webs:
        layers = [ly for ly in bd.layers if ly.web == web.name and float(ly.thickness(s)) > 0.0
                  and ly.name not in exclude]
        if not layers or web.start_nd_arc is None or web.end_nd_arc is None:
            continue
        nd = np.array([float(web.start_nd_arc(s)), float(web.end_nd_arc(s))])
        p = uv(nd)
        if web_attach == "inner":
            t = cv.tangent(nd)
            inward = np.column_stack([-t[:, 1], t[:, 0]]) / np.hypot(t[:, 0], t[:, 1])[:, None]
            depth = [sum(float(ly.thickness(s)) for ly in shell_layers_at(bd, s, x)) for x in nd]
            p = p + inward * np.asarray(depth)[:, None]
        walls.append(Wall(p, _plies(bd, layers, s), "centre", np.zeros(1), name=web.name))
    return walls, {"s": float(s), "chord": c, "offset_y": oy, "offset_x": ox, "intervals": intervals,
                   "te_filler_nd": fill}


def _region_name(layers) -> str:
    names = {ly.name for ly in layers}
    for key in ("Spar_Cap", "TE_reinforcement", "LE_reinforcement", "filler"):
        hit = sorted(n for n in names if key in n)
        if hit:
            return hit[0] if key != "filler" else "panels"
    return "skin"


def file_section(bd, s: float) -> dict:
    """The file's section at s (linear between its stations): EA = K33 (N), the condensed bending tensor
    [[EI_flap, EI_fe], [EI_fe, EI_edge]] in the section frame (beam_reference.section_bending), its
    principal values (ascending), the tension centre (x_s, y_s) = (-K35, K34) / K33 (m, about the
    reference axis), mass per length, centre of mass (cm_x, cm_y) and i_flap, i_edge."""
    from .beam_reference import file_elastic, section_bending

    ep = file_elastic(bd, "the file's section")
    K = np.array([[np.interp(s, ep.stiffness_grid, ep.stiffness[:, i, j]) for j in range(6)] for i in range(6)])
    D = section_bending(K[None], "condensed")[0]
    ig = ep.inertia_grid
    return {"s": float(s), "EA": float(K[2, 2]), "D": D, "principal": np.linalg.eigvalsh(D),
            "tension_centre": np.array([-K[2, 4], K[2, 3]]) / K[2, 2],
            "mass": float(np.interp(s, ig, ep.mass)),
            "mass_centre": np.array([np.interp(s, ig, ep.cm_x), np.interp(s, ig, ep.cm_y)]),
            "i_flap": float(np.interp(s, ig, ep.i_flap)), "i_edge": float(np.interp(s, ig, ep.i_edge))}


def windio_section(bd, s: float, surface=None, modulus: str = "laminate", curvature: bool = True,
                   **walls_kw) -> dict:
    """Thin-walled properties of the file's section at s (module docstring), in the file's section frame
    (x_s to the suction side, y_s to the TE, about the reference axis): EA (N), D = [[EI_flap, EI_fe],
    [EI_fe, EI_edge]] about the elastic centre (N m^2; EI_flap = int E x_s^2, EI_edge = int E y_s^2),
    its principal values (ascending), the elastic centre, mass per length (kg/m), centre of mass and
    i_flap = int rho x_s^2, i_edge = int rho y_s^2 about it (kg m), each region's share of EI_edge."""
    walls, info = windio_section_walls(bd, s, surface, **walls_kw)
    sp = section_properties(walls, modulus, curvature)
    swap = lambda M: np.array([[M[1, 1], M[0, 1]], [M[0, 1], M[0, 0]]])  # (u, v) -> (x_s, y_s) = (v, u)
    return {"s": float(s), "EA": sp.EA, "D": swap(sp.EI), "principal": sp.principal,
            "elastic_centre": sp.centre[::-1].copy(), "mass": sp.mass, "mass_centre": sp.mass_centre[::-1].copy(),
            "i_flap": float(sp.mass_inertia[1, 1]), "i_edge": float(sp.mass_inertia[0, 0]),
            "edge_by_region": {k: float(np.asarray(v["EI"])[0, 0]) for k, v in sp.parts.items()},
            "flap_by_region": {k: float(np.asarray(v["EI"])[1, 1]) for k, v in sp.parts.items()},
            "materials": {k: v.copy() for k, v in sp.materials.items()}, "info": info, "walls": walls}


def thin_walled_elastic(bd, grid=None, surface=None, mass: str = "file", **section_kw):
    """The blade's ElasticProperties with the stiffness of :func:`windio_section` at each station of
    ``grid`` (default: the file's stiffness grid), for beam_reference.blade_beam: K33 = EA, the bending
    block about the elastic centre (K55 = EI_flap, K44 = EI_edge, K45 = -EI_fe, the sign of
    beam_reference.section_bending), no extension-bending coupling (the condensation removes it anyway),
    shear and torsion (K11, K22, K12, K66) from the file. ``mass = "file"`` keeps the file's mass per length
    (the beams then differ in stiffness only), ``"section"`` takes the section's (and its grid)."""
    from dataclasses import replace

    from ..geometry.windio_surface import BladeSurface
    from .beam_reference import file_elastic

    ep = file_elastic(bd, "the beams of the sections")
    if mass not in ("file", "section"):
        raise InputError(f"mass = {mass!r} is not one of ['file', 'section']")
    surface = surface or BladeSurface(bd)
    grid = np.asarray(ep.stiffness_grid if grid is None else grid, float)
    K = np.zeros((grid.size, 6, 6))
    m = np.zeros(grid.size)
    for i, s in enumerate(grid):
        sec = windio_section(bd, float(s), surface, **section_kw)
        for j in (0, 1, 5):
            K[i, j, j] = np.interp(s, ep.stiffness_grid, ep.stiffness[:, j, j])
        K[i, 0, 1] = K[i, 1, 0] = np.interp(s, ep.stiffness_grid, ep.stiffness[:, 0, 1])  # K12 (shear coupling)
        K[i, 2, 2] = sec["EA"]
        K[i, 4, 4], K[i, 3, 3] = sec["D"][0, 0], sec["D"][1, 1]
        K[i, 3, 4] = K[i, 4, 3] = -sec["D"][0, 1]
        m[i] = sec["mass"]
    out = replace(ep, stiffness_grid=grid, stiffness=K)
    if mass == "section":
        z = np.zeros_like(m)
        out = replace(out, inertia_grid=grid, mass=m, cm_x=z, cm_y=z, i_edge=z, i_flap=z, i_plr=z, i_cp=z)
    return out


def te_filler_depth(bd, s: float, nd, surface=None) -> np.ndarray:
    """(n,) thickness (m) of the TE filler under the skin at the arc positions ``nd`` of the section at s:
    the cavity from the laminate's inner surface to the middle of the section (half the free depth
    along the inward normal less the file's laminate thickness there, not negative), inside the filler's
    extent nd < e or nd > 1 - e beyond ``TE_FILLER_SPAN`` (module docstring), 0 elsewhere. Filled from
    both sides to the middle, this is the wedge behind SONATA's closing web (the Solid of
    :func:`windio_section_walls`, to within its closing line)."""
    from ..geometry.windio_surface import BladeSurface

    nd = np.atleast_1d(np.asarray(nd, float))
    out = np.zeros(nd.shape)
    if s <= TE_FILLER_SPAN:
        return out
    surface = surface or BladeSurface(bd)
    cv = surface.curve(s)
    c = float(surface.chord(s))
    e = min(TE_FILLER_ND, TE_FILLER_LENGTH / c)
    inside = (nd < e) | (nd > 1.0 - e)
    if not np.any(inside):
        return out
    grid = np.linspace(0.0, 1.0, 4001)
    contour = c * cv.points(grid)
    p = c * cv.points(nd[inside])
    t = cv.tangent(nd[inside])
    n = np.column_stack([-t[:, 1], t[:, 0]]) / np.hypot(t[:, 0], t[:, 1])[:, None]
    free = free_depth(p, n, contour, skip=1e-6 * c, point_param=nd[inside], contour_param=grid, window=TRIM_WINDOW)
    lam = np.array([sum(float(ly.thickness(s)) for ly in shell_layers_at(bd, s, x)) for x in nd[inside]])
    out[inside] = np.maximum(0.0, np.where(np.isfinite(free), 0.5 * free, 0.0) - lam)
    return out


def te_filler_area(bd, s: float, nd0: float, nd1: float, surface=None, samples: int = 41) -> float:
    """Area (m^2) of :func:`te_filler_depth` over the skin from nd0 to nd1 at s (trapezoid in arc length)."""
    from ..geometry.windio_surface import BladeSurface

    surface = surface or BladeSurface(bd)
    nd = np.linspace(nd0, nd1, samples)
    ds = float(surface.chord(s)) * surface.curve(s).arc_length * (nd[1] - nd[0])
    return float(np.trapezoid(te_filler_depth(bd, s, nd, surface), dx=ds))
