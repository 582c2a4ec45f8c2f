"""The windIO blade as an ANCF shell mesh: sections against the file's airfoils, planform read back,
region boundaries, mass against the file's inertia data (numpy only, no Taichi)."""
import logging

import numpy as np
import pytest

pytest.importorskip("windIO")

from ancf_taichi.geometry.airfoil_sections import AirfoilBlend, CoordinateAirfoil, point_curve_distance
from ancf_taichi.geometry.naca import NACA4
from ancf_taichi.geometry.windio_blade import load_blade
from ancf_taichi.geometry.mesh import Mesh
from ancf_taichi.geometry.sections import hermite
from ancf_taichi.geometry.windio_mesh import (WindioMeshOptions, limited_slopes, section_deviation,
                                               section_polyline, windio_mesh)
from ancf_taichi.materials.windio_layup import (curved_section_arrays, element_areas, element_curvatures,
                                                 element_laminates)

log = logging.getLogger(__name__)


@pytest.fixture(scope="module")
def iea15():
    return load_blade("IEA-15-240-RWT")


@pytest.fixture(scope="module")
def mesh15(iea15):
    return windio_mesh(iea15, WindioMeshOptions(sections=20, elements_around=32))


def _naca_points(t, n=161):
    """Closed NACA 00tt points, windIO order (TE -> suction -> LE -> pressure -> TE), from the
    analytic formula (naca.py, closed TE)."""
    foil = NACA4(0.0, 0.0, t, closed_te=True)
    prof = foil.profile(n)  # TE -> lower -> LE -> upper -> TE
    return prof[::-1, 0], prof[::-1, 1], foil


def test_coordinate_airfoil_reproduces_the_analytic_naca_surface():
    x, y, foil = _naca_points(0.15)
    af = CoordinateAirfoil.from_points("naca0015", x, y)
    assert af.rthick == pytest.approx(0.15, rel=2e-3)
    # dense analytic points against the PCHIP sides
    u = np.linspace(0.0, 1.0, 2001)
    exact = np.concatenate([foil.surface_u(u, "upper")[::-1], foil.surface_u(u, "lower")[1:]])
    t = np.linspace(0.0, 1.0, 4001)
    curve = np.concatenate([af.suction(t), af.pressure(t)[1:]])
    assert point_curve_distance(exact[::10], curve).max() < 2e-4


def test_blend_is_linear_in_relative_thickness():
    a = CoordinateAirfoil.from_points("t12", *_naca_points(0.12)[:2])
    b = CoordinateAirfoil.from_points("t24", *_naca_points(0.24)[:2])
    blend = AirfoilBlend([b, a, b], rthick=lambda s: 0.12 + 0.12 * s)  # duplicate dropped
    assert [f.name for f in blend.airfoils] == ["t12", "t24"]
    assert blend.weights(0.18) == (0, 1, pytest.approx(0.5, abs=2e-3))  # measured rthick
    # a symmetric NACA family is linear in t at equal x; the blend at equal side-arc parameter is within
    # 0.2 % of the chord of NACA 0018 (the arc parameters of the two airfoils differ near the LE)
    ref = CoordinateAirfoil.from_points("t18", *_naca_points(0.18)[:2])
    cv = blend.curve(0.5)
    assert cv.rthick == pytest.approx(0.18, rel=3e-3)
    pts = cv.points(np.linspace(0, 1, 3001))
    t = np.linspace(0, 1, 2001)
    assert point_curve_distance(pts[::7], np.concatenate([ref.suction(t), ref.pressure(t)[1:]])).max() < 3e-3
    assert blend.weights(0.5) == (1, 1, 0.0) and blend.weights(0.01) == (0, 0, 0.0)


def test_sections_follow_the_file_airfoils(mesh15, iea15):
    dev = section_deviation(mesh15, iea15)
    for d in dev:
        log.info("%s at s = %.3f: max %.4f, rms %.5f chords (TE cut %.4f nd)", d["airfoil"], d["s"], d["max"],
                 d["rms"], d["te_cut_nd"])
    assert len(dev) == len(iea15.airfoils)
    for d in dev:  # rthick(s) is (nearly) the airfoil's own there: the blend is that airfoil
        a, b, w = d["blend"]
        assert (a if w < 0.5 else b) == d["airfoil"] or d["airfoil"] == "circular"
        assert min(w, 1 - w) < 0.05
    assert max(d["rms"] for d in dev) < 5e-3
    # the max is where the TE panel cuts a sharp trailing edge (te_min_width): about the cut length
    assert max(d["max"] for d in dev) < 2.5e-2
    assert max(d["max"] for d in dev if d["te_cut_nd"] == 0.0) < 5e-3


def test_planform_read_back(mesh15, iea15):
    """Chord and twist from the section's TE (the middle of the TE panel) and LE (the point farthest from
    it), the pitch axis on the reference
    axis, every section in its z plane: against the file's values (np.interp on the file's grids)."""
    bd = iea15
    for s in (0.3, 0.5, 0.7, 0.9):
        poly = section_polyline(mesh15, s)
        ref = np.array([np.interp(s, bd.span_grid, bd.reference_axis[:, k]) for k in range(3)])
        assert np.abs(poly[:, 2] - ref[2]).max() < 1e-6 * bd.length
        te = 0.5 * (poly[-1] + poly[-2])  # the polyline ends with the two TE panel corners
        d = np.linalg.norm(poly[:, :2] - te[:2], axis=1)
        le = poly[np.argmax(d)]
        chord, twist = bd.chord(s), bd.twist(s)
        assert d.max() == pytest.approx(chord, rel=0.02)  # the TE cut shortens it a little
        # positive twist turns the TE towards the suction side (+x), the LE upwind
        assert np.degrees(np.arctan2(te[0] - le[0], te[1] - le[1])) == pytest.approx(twist, abs=0.5)
        pitch = le[:2] + (te[:2] - le[:2]) / np.linalg.norm(te[:2] - le[:2]) * bd.section_offset_y(s)
        assert np.linalg.norm(pitch - ref[:2]) < 0.03 * chord  # reference axis incl. prebend and sweep


def test_every_element_lies_in_one_region(mesh15, iea15):
    """No edge of a layer with thickness lies inside an element, except by the distance the mesh spread
    nearly coincident or crossing edges at that span position (an inner skin ending next to a TE
    reinforcement, crossing it along the span); that distance stays below 0.02 nd (4 % of the chord)
    where the spread edges carry thickness."""
    m, kp = mesh15, mesh15.info["keypoints"]
    edges = []
    for ly in iea15.layers:
        if ly.web is None:
            edges += [(ly, ly.start_nd_arc), (ly, ly.end_nd_arc)]
    n_inside = 0
    for e in np.nonzero(m.info["part"] == 0)[0]:
        s = float(m.info["element_s"][e])
        j = np.searchsorted(m.info["stations"], s) - 1
        i = int(np.nonzero(m.info["skin_elements"][j] == e)[0][0])
        c = kp.columns(s)
        lo, hi = sorted((c[i], c[i + 1]))
        tol = kp.shift(s) + 1e-9
        for ly, arc in edges:
            if arc is None or ly.thickness(s) <= 0:
                continue
            v = float(np.interp(s, arc.grid, arc.values))
            assert not lo + tol < v < hi - tol, (e, ly.name, lo, v, hi)
            if lo + 1e-6 < v < hi - 1e-6:
                n_inside += 1
                assert min(v - lo, hi - v) < 0.02
    log.info("%d layer edges lie within min_gap / 2 inside an element", n_inside)


def test_webs_and_panel_are_tied_and_bonded(mesh15):
    m = mesh15
    assert set(m.info["webs"]) == {"web0", "web1"}
    for t in m.ties:
        assert np.array_equal(m.nodes[t.node, list(t.components)], m.nodes[t.master, list(t.components)])
    from ancf_taichi.element.junction import junction_geometry

    g = junction_geometry(m, m.junctions)
    part = m.info["part"]
    web = part[m.junctions[:, 0]] >= 2
    ang = np.abs(g["angle_deg"]).mean(axis=1)
    assert np.all((ang[web] > 45) & (ang[web] < 135))  # webs stand across the section
    assert np.all(ang[~web] < 120)  # TE corners: flatback corners or (cut sharp TE, root) nearly smooth
    assert m.clamped.size == m.info["skin_grid"].shape[1] + 2


def test_mass_against_the_file(mesh15, iea15):
    """Total and quarter-span masses against the file's mass per length (trapezoid)."""
    m, bd = mesh15, iea15
    ep = bd.elastic
    file_mass = float(np.trapezoid(ep.mass, ep.inertia_grid * bd.length))
    area = element_areas(m)
    lams = element_laminates(m, bd)  # default: span-mean thickness
    curved = curved_section_arrays(lams, element_curvatures(m))["areal_density"] * area
    flat = np.array([lam.areal_density for lam in lams]) * area
    centre = np.array([lam.areal_density for lam in element_laminates(m, bd, "centre")]) * area
    log.info("mass: file %.0f kg, curved %.0f, flat (OML area) %.0f, flat with centre thickness %.0f",
             file_mass, curved.sum(), flat.sum(), centre.sum())
    assert curved.sum() == pytest.approx(file_mass, rel=0.02)
    assert flat.sum() > curved.sum()  # plies inside a convex OML are shorter around
    assert centre.sum() == pytest.approx(flat.sum(), rel=0.01)  # centre vs span-mean thickness
    s = m.info["element_s"]
    sf = np.linspace(0, 1, 4001)
    mf = np.interp(sf, ep.inertia_grid, ep.mass)
    for a, b in ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)):
        sel = (sf >= a) & (sf <= b)
        ref = np.trapezoid(mf[sel], sf[sel] * bd.length)
        assert curved[(s >= a) & (s < b)].sum() == pytest.approx(ref, rel=0.08)


def test_le_edge_carries_a_uniform_line_load(mesh15, iea15):
    """``loads.edge`` with edge = "le": the skin column nearest the LE from root to tip; its generalised
    force sums to the total force on the position coordinates (a rigid translation does the work F . d)."""
    from ancf_taichi.loads.concentrated import edge_force, edge_length

    m = mesh15
    L = edge_length(m, "le")
    assert len(m.info["edges"]["le"]) == m.info["skin_elements"].shape[0]
    assert L == pytest.approx(iea15.length, rel=0.03)  # the LE runs nearly along the reference axis
    F = np.array([-1.0e3 * L, 2.0e2, 0.0])
    Q = edge_force(m, "le", F).reshape(-1, 9)
    assert Q[:, :3].sum(axis=0) == pytest.approx(F, rel=1e-9, abs=1e-6)


def _gauss_normals_against_mean(mesh, n=4):
    """(n_elem,) min over the n x n Gauss points (the stiffness rule at n = 4) of (r_x x r_y) . n_mean /
    |r_x x r_y|, n_mean the element's mean unit normal: computed element by element from the shape
    functions (independent of Mesh.normal_alignment)."""
    from ancf_taichi.element.quadrature import gauss_2d
    from ancf_taichi.element.shape import evaluate

    xi, eta, _ = gauss_2d(n)
    out = np.zeros(mesh.n_elements)
    for e, ec in enumerate(mesh.element_coordinates()):
        a, b = mesh.size[e]
        nrm = np.cross(evaluate(ec, xi * a, eta * b, a, b, 1, 0), evaluate(ec, xi * a, eta * b, a, b, 0, 1))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        mean = nrm.mean(axis=0)
        out[e] = (nrm @ (mean / np.linalg.norm(mean))).min()
    return out


@pytest.mark.parametrize("grid", [(10, 20), (20, 32), (30, 24)])
def test_reference_surface_does_not_fold(iea15, mesh15, grid):
    """(r_x x r_y) . n > 0 at every Gauss point of every element (n the element's mean normal), on the 8 x 8
    grid of Mesh.normal_alignment too. Before the span-wise slopes of the section were limited
    (windio_mesh.limited_slopes) the surface folded next to the TE where region boundaries kink their
    node columns (s = 0.82-0.87, nd = 0.94 / 0.06: elements 218, 239 at 10 x 20; 578, 608 at 20 x 32;
    746, 771 at 30 x 24), the Hermite edge overshooting the next column (docs/windio.md, "Span-wise
    slopes")."""
    m = mesh15 if grid == (20, 32) else windio_mesh(iea15, WindioMeshOptions(sections=grid[0],
                                                                               elements_around=grid[1]))
    direct = _gauss_normals_against_mean(m)
    fine = m.normal_alignment(8)
    log.info("%d x %d: smallest cos(normal, element mean normal) %.3f at the Gauss points, %.3f on 8 x 8",
             *grid, direct.min(), fine.min())
    assert np.all(direct > 0.0), np.nonzero(direct <= 0.0)[0]
    assert np.all(fine > 0.0), np.nonzero(fine <= 0.0)[0]


def test_normal_alignment_sees_a_fold():
    """A flat square plate is aligned everywhere (cos 1); tilting one node's r_y against the element's x
    (its y-edge bulging across the opposite edge) folds it, and Mesh.normal_alignment says so."""
    nodes = np.array([[x, y, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] for x, y in ((0, 0), (1, 0), (1, 1), (0, 1))])
    flat = Mesh(nodes=nodes, elements=np.array([[0, 1, 2, 3]]), size=np.array([[1.0, 1.0]]))
    assert flat.normal_alignment()[0] == pytest.approx(1.0)
    assert _gauss_normals_against_mean(flat)[0] == pytest.approx(1.0)
    bent = nodes.copy()
    bent[1, 6:9] = [-12.0, 1.0, 0.0]  # the x = a edge leaves node 1 heading far to -x: crosses x = 0
    folded = Mesh(nodes=bent, elements=flat.elements, size=flat.size)
    assert folded.normal_alignment()[0] < 0.0
    assert _gauss_normals_against_mean(folded)[0] < 0.0


def test_limited_slopes_keep_the_hermite_between_its_station_values():
    """Random station data with kinks, steps and plateaus and random 'exact' slopes: the cubic Hermite with
    the limited slopes stays between the two station values of every interval (Fritsch & Carlson's
    sufficient condition); on smooth monotone data resolved by the stations the exact slope is kept."""
    rng = np.random.default_rng(3)
    s = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, 18)]))
    v = np.cumsum(rng.normal(size=(s.size, 3)) * (rng.uniform(size=(s.size, 3)) < 0.6), axis=0)
    v[5:9, 0] = v[5, 0]  # a plateau
    exact = rng.normal(scale=30.0, size=v.shape)
    m = limited_slopes(s, v, exact)
    t = np.linspace(0.0, 1.0, 201)
    for j in range(s.size - 1):
        h = s[j + 1] - s[j]
        for c in range(3):
            p = hermite(np.array([v[j, c]]), np.array([m[j, c]]), np.array([v[j + 1, c]]),
                        np.array([m[j + 1, c]]), h, t * h)[:, 0]
            lo, hi = sorted((v[j, c], v[j + 1, c]))
            assert p.min() >= lo - 1e-12 and p.max() <= hi + 1e-12, (j, c)
    smooth = np.linspace(0.0, 1.0, 21)
    assert limited_slopes(smooth, np.sin(smooth), np.cos(smooth)) == pytest.approx(np.cos(smooth), rel=1e-14)
    assert np.count_nonzero(m != exact) > 0  # the random slopes are limited somewhere


def test_unknown_te_filler_is_refused_before_the_mesh_is_built(iea15):
    """geometry.te_filler names a material of the file: an unknown one is a one-line error from the mesh
    build itself (the geometry verb never builds laminates, so the layup's check came too late)."""
    from ancf_taichi.errors import InputError

    with pytest.raises(InputError, match=r"geometry.te_filler = 'unobtainium' is not 'none' or a material"):
        windio_mesh(iea15, WindioMeshOptions(sections=4, elements_around=12, te_filler="unobtainium"))


def test_bonded_layer_edges_split_the_skin_at_region_boundaries(iea15):
    """layer_edges = "bonded": at every interior keypoint column (layer edges, web attachments) the skin
    elements on its TE side get their own node column, at the same place with the same gradients, tied
    by r and r_y (the span-wise edge) to the shared one and bonded to the neighbour across it (a nearly
    flat junction: the skin is smooth there); the root copies are clamped too."""
    opt = dict(sections=10, elements_around=20)
    plain = windio_mesh(iea15, WindioMeshOptions(**opt))
    m = windio_mesh(iea15, WindioMeshOptions(**opt, layer_edges="bonded"))
    split, n_st = m.info["split_columns"], m.info["stations"].size
    n_cols = m.info["skin_grid"].shape[1]
    assert len(split) >= 8 and all(0 < c < n_cols - 1 for c in split)
    assert m.n_nodes == plain.n_nodes + len(split) * n_st and m.n_elements == plain.n_elements
    assert m.junctions.shape[0] == plain.junctions.shape[0] + len(split) * (n_st - 1)
    left, shared = m.info["skin_left_grid"], m.info["skin_grid"]
    ties = {(t.node, t.master): t.components for t in m.ties}
    for c in split:
        for j in range(n_st):
            assert ties[(left[j, c], shared[j, c])] == (0, 1, 2, 6, 7, 8)
            np.testing.assert_array_equal(m.nodes[left[j, c]], m.nodes[shared[j, c]])
    skin_el = m.info["skin_elements"]
    for c in split:  # the element starting at the column uses the copy, the one ending there the shared
        assert left[0, c] in m.elements[skin_el[0, c]] and shared[0, c] not in m.elements[skin_el[0, c]]
        assert shared[0, c] in m.elements[skin_el[0, c - 1]]
    from ancf_taichi.element.junction import junction_geometry

    part = m.info["part"]
    new = m.junctions[(part[m.junctions[:, 0]] == 0) & (part[m.junctions[:, 2]] == 0)]  # skin | skin
    assert new.shape[0] == len(split) * (n_st - 1)
    g = junction_geometry(m, new)
    assert np.all(np.abs(g["angle_deg"]) < 25.0)  # across a region boundary the skin turns little
    assert set(left[0, split]) <= set(m.clamped) and set(shared[0]) <= set(m.clamped)
    with pytest.raises(Exception, match="geometry.layer_edges"):
        WindioMeshOptions(**opt, layer_edges="glued")
