"""CalculiX crosscheck of a windIO blade (issue 15): the shell mesh of the windIO surface and ccx against ANCF.

Tiers:

* pure numpy (always run): the convex-curvature estimate of an 8-node shell on a circular arc is 1/R and
  the fitted offset moves a laminate out only where it cannot lie inward of the surface; the windIO
  shell mesh keeps every ANCF skin node, is conforming (each inner edge shared by two shells, three along
  the web attachments), clamps the root section and has the ANCF laminates' mass; unsupported crosscheck
  options on windIO blades give one-line errors;
* ``ancf-blade crosscheck`` on the IEA 15-MW case at 10 x 20: the linear and frequency decks always;
  with ``ccx`` (the rest skipped with the reason where it is missing) ANCF against CalculiX S8R
  composite shells agrees on f1 to f5 and the linear flapwise tip deflection under gravity within the
  margins measured here (docs/windio.md, "CalculiX composite shells").
"""
from __future__ import annotations

import logging
import os

import numpy as np
import pytest

from ancf_taichi.errors import InputError
from ancf_taichi.io import calculix as cx

log = logging.getLogger(__name__)

HAVE_CCX = cx.find_ccx() is not None
needs_ccx = pytest.mark.skipif(not HAVE_CCX, reason="CalculiX (ccx) is not installed: "
                               "apt-get install -y calculix-ccx")
THREADS = int(os.environ.get("OMP_NUM_THREADS", "2"))
CASE = "examples/cases/iea15_blade.toml"


def iea15(sections=10, around=20, out=None, gravity=True):
    from ancf_taichi.cli import load_case

    sets = [f"geometry.sections={sections}", f"geometry.elements_around={around}", "output.plots=false",
            "output.vtk=false"]
    if gravity:
        sets.append("loads.gravity=[-9.81,0.0,0.0]")  # flapwise: x points to the suction side
    return load_case(CASE, sets, out=out)


def _arc_element(R, width, length, thickness_dir=1.0):
    """One S8R on a cylinder of radius R (axis z): width along the arc, length along z; normal outward
    (thickness_dir = 1) or inward (-1: a concave surface for that normal)."""
    phi = width / R
    t = np.array([-0.5, 0.5, 0.5, -0.5, 0.0, 0.5, 0.0, -0.5]) * phi * thickness_dir
    z = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.5, 1.0, 0.5]) * length
    nodes = np.stack([R * np.cos(t), R * np.sin(t), z], axis=1)
    return cx.ShellModel(nodes=nodes, elements=np.arange(8)[None], element_type="S8R",
                         source_element=np.zeros(1, int), collar_elements=np.zeros((0, 8), int),
                         root=np.zeros(0, int), held=np.zeros(0, int), points={}, point_offset={},
                         subdivisions=1, grid=None)


def test_convex_curvature_and_fitted_offsets():
    from ancf_taichi.materials.laminate import Laminate, PlySpec
    from ancf_taichi.materials.ply import Ply

    R = 0.2
    sm = _arc_element(R, width=0.05, length=1.0)
    # normal r_x x r_y: x along +phi, y along +z -> outward: convex
    # 8 sag / chord^2 = 2 / (R (1 + cos(phi / 2))) = (1 + phi^2 / 16 + ...) / R: +0.4 % at phi = 0.25
    assert cx.convex_curvature(sm)[0] == pytest.approx(1.0 / R, rel=6e-3)
    assert cx.convex_curvature(_arc_element(R, 0.05, 1.0, thickness_dir=-1.0))[0] == 0.0  # concave
    glass = Ply(name="glass", E1=40e9, E2=10e9, nu12=0.3, G12=4e9, rho=1900.0)
    for h, expect_changed in ((0.05, False), (0.15, True)):
        lam = Laminate((PlySpec(glass, h, 0.0),), reference="outer")  # laid inward of the surface
        off, changed = cx.fitted_offsets(sm, [lam])
        assert bool(changed[0]) is expect_changed
        if expect_changed:  # the inner face ends at MAX_INWARD_DEPTH of the radius, no deeper
            assert (0.5 + off[0]) * h == pytest.approx(cx.MAX_INWARD_DEPTH * R, rel=6e-3)
        else:
            assert off[0] == pytest.approx(0.5)


@pytest.fixture(scope="module")
def small_blade():
    from ancf_taichi.geometry import build_mesh
    from ancf_taichi.io.calculix_windio import windio_shell_mesh

    case = iea15()
    mesh = build_mesh(case.geometry)
    return case, mesh, windio_shell_mesh(mesh, around=2, span=2)


def test_windio_shell_mesh_keeps_the_ancf_nodes_and_is_conforming(small_blade):
    from scipy.spatial import cKDTree

    case, mesh, sm = small_blade
    skin_nodes = np.asarray(mesh.info["skin_grid"]).reshape(-1)
    dist, _ = cKDTree(sm.nodes).query(mesh.nodes[skin_nodes, :3])
    assert dist.max() < 1e-9  # every ANCF skin node is a shell node
    count = {}
    for el in sm.elements:
        c = el[:4]
        for k in range(4):
            e = tuple(sorted((int(c[k]), int(c[(k + 1) % 4]))))
            count[e] = count.get(e, 0) + 1
    hist = np.bincount(list(count.values()))
    assert hist[0] == 0 and len(hist) == 4
    # three shells (skin, skin, web) along each web attachment: 2 lines per web, 2 shells per row (span = 2);
    # the TE-panel corners join the skin's ends (two shells: the section is a closed loop)
    rows_webs = sum(len(r[0]) - 1 for r in mesh.info["webs"].values())
    assert rows_webs > 0 and hist[3] == 2 * 2 * rows_webs
    # free edges only on the root and tip sections and at the webs' ends
    z_st = mesh.nodes[np.asarray(mesh.info["skin_grid"])[:, 0], 2]  # z of each station
    ends = {z_st[0], z_st[-1]} | {z_st[r[0][k]] for r in mesh.info["webs"].values() for k in (0, -1)}
    for (i, j), n in count.items():
        if n == 1:
            zi, zj = sm.nodes[i, 2], sm.nodes[j, 2]
            assert abs(zi - zj) < 1e-9 and min(abs(zi - e) for e in ends) < 1e-6, (zi, zj)
    # root: every node of the root section held (skin and TE panel), a collar beyond it
    z_root = sm.nodes[sm.root, 2]
    assert np.abs(z_root).max() < 1e-9 and len(sm.collar_elements) > 0
    assert np.all(sm.nodes[np.unique(sm.collar_elements)][:, 2] <= 1e-9)


def test_windio_shell_mass_matches_the_ancf_laminates(small_blade):
    from ancf_taichi.materials.skin import LaminatedSkin

    case, mesh, sm = small_blade
    skin = LaminatedSkin.from_case(case, mesh)
    rho_a = skin.data["areal_density"]
    sm.info["areal_density"] = rho_a[sm.source_element]
    m_shell = cx.shell_mass(sm, case.material)
    # ANCF: areal density times the element area of the reference surface (numpy, no Taichi)
    from ancf_taichi.io.vtk import sample_surface

    S = 8
    pts = sample_surface(mesh, None, S)[0].reshape(mesh.n_elements, S + 1, S + 1, 3)
    d1, d2 = np.diff(pts, axis=2)[:, :-1], np.diff(pts, axis=1)[:, :, :-1]
    area = 0.5 * (np.linalg.norm(np.cross(d1, d2), axis=-1).sum((1, 2))
                  + np.linalg.norm(np.cross(np.diff(pts, axis=2)[:, 1:], np.diff(pts, axis=1)[:, :, 1:]),
                                   axis=-1).sum((1, 2)))
    m_ancf = float((rho_a * area).sum())
    log.info("windIO shell mass %.1f kg, ANCF flat laminates %.1f kg", m_shell, m_ancf)
    # measured: ANCF -0.54 % (the 10 x 20 ANCF surface has less area than the windIO surface it
    # interpolates; -0.27 % before issue 15fold, when the folded elements at s = 0.87 counted 20 m^2 twice)
    assert m_shell == pytest.approx(m_ancf, rel=7e-3)
    off, changed = cx.fitted_offsets(sm, skin.laminates)
    areas = np.array([sm.area(sm.elements[k:k + 1]) for k in np.nonzero(changed)[0]])
    assert areas.sum() < 2e-3 * sm.area()  # the fitted offsets touch a few narrow TE strips only


@pytest.mark.parametrize("bad, word", [({"junction": "hinge"}, "hinge"),
                                       ({"analyses": ("modes", "dynamic")}, "dynamic"),
                                       ({"spacing": "arc"}, "spacing")])
def test_unsupported_windio_crosscheck_options(bad, word):
    from ancf_taichi.analyses.crosscheck import CrosscheckOptions, check_supported

    with pytest.raises(InputError, match=word):
        check_supported(iea15(), CrosscheckOptions(**{"analyses": ("modes",), **bad}))


@pytest.mark.slow  # about 25 s of CPU (ANCF model, modes, linear static, two ccx runs)
def test_iea15_ancf_against_calculix_composite_shells(tmp_path, capsys, taichi_runtime):
    """``ancf-blade crosscheck`` on the IEA 15-MW case at 10 x 20, flapwise gravity, no --analyses (a
    windIO case gets linear and modes, the two it supports). Without ccx: the two decks are written and
    the rest is skipped. With ccx: ANCF (318 elements, skins, TE panel and webs bonded, every root node
    fully clamped, laminates inward of the OML) against 1112 S8R composite shells of the windIO surface
    (nodes merged at the junctions: rigid knots; root and collar translations held; OFFSET from the
    laminate, fitted at 6 narrow TE strips). Measured (docs/windio.md) on the unfolded ANCF surface
    (limited span-wise slopes, issue 15fold): f1 -0.25 %, f2 +0.83 %, f3 -2.45 %, f4 -1.56 %, f5 -1.62 %,
    tip flapwise -0.89 %, mass -0.44 %; on the folded surface before (two elements at s = 0.87 folded,
    20 m^2 of their row counted twice): f1 -1.7 %, f2 -0.1 %, f3 -2.9 %, f4 +1.9 %, f5 -0.5 %, tip +1.0 %,
    mass -0.2 %. Margins: the measured gaps plus about 0.7 %."""
    import json

    from ancf_taichi.cli import main

    out = tmp_path / "x"
    rc = main(["crosscheck", CASE, "--out", str(out), "-q", "--threads", str(THREADS),
               "--set", "geometry.sections=10", "--set", "geometry.elements_around=20",
               "--set", "loads.gravity=[-9.81,0.0,0.0]", "--set", "output.plots=false",
               "--set", "output.vtk=false"])
    printed = capsys.readouterr().out
    assert rc == 0, printed
    decks = sorted(p.name for p in (out / "calculix").glob("*.inp"))
    assert decks == ["frequency.inp", "linear.inp"]
    text = (out / "calculix" / "frequency.inp").read_text()
    assert "COMPOSITE, OFFSET=0.5" in text and "offset moved outward" in text
    if not HAVE_CCX:
        assert "decks_only" in printed
        pytest.skip("CalculiX (ccx) is not installed: apt-get install -y calculix-ccx (decks checked)")
    summary = json.loads((out / "crosscheck.json").read_text())
    assert summary["status"] == "ok" and not summary.get("message"), summary.get("message")
    t = summary["tables"]
    assert t["mass"]["calculix_emas"] == pytest.approx(t["mass"]["ancf"], rel=6e-3)
    f = t["frequencies"]
    log.info("ANCF / CalculiX frequencies: %s", [(r["ancf_hz"], r["calculix_hz"], r["mac"]) for r in f])
    margins = [1.0, 1.5, 3.2, 2.3, 2.3]
    for r, m in zip(f[:5], margins):
        assert r["mac"] > 0.95 and r["mac_best_calculix_mode"] == r["mode"], r
        assert abs(r["diff_pct"]) < m, r
    rows = {r["point"]: r for r in t["static_linear"]["rows"]}
    ua, uc = rows["tip_te"]["ancf"], rows["tip_te"]["calculix"]
    log.info("tip_te ANCF %s, CalculiX %s", ua, uc)
    assert rows["tip_te"]["main_component"] == "x" and uc[0] < -1.0  # flapwise sag of metres
    assert abs(rows["tip_te"]["diff_main_pct"]) < 1.6


def test_unsupported_analysis_on_a_windio_case_is_a_one_line_error(tmp_path, capsys):
    from ancf_taichi.cli import main

    rc = main(["crosscheck", CASE, "--out", str(tmp_path), "--decks-only", "-q", "--analyses", "modes,dynamic"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0 and len(err) == 1 and "dynamic" in err[0] and "not supported" in err[0]
    assert not (tmp_path / "calculix").exists()  # refused before anything is built
