"""CalculiX cross-check (project issue 5): deck writer, ccx result readers, and two independent checks.

Tiers:

* pure numpy (always run): the shell mesh of the ANCF reference surface is conforming, joins the
  skins, keeps open skins apart, has the ANCF area; the loads on it have the ANCF resultants; the decks
  hold the steps and the clamp the module docstring promises; the ``.dat``/``.frd`` readers parse ccx's
  fixed formats; the CLI without ccx writes the decks and says how to install it;
* with ``ccx`` (skipped with the reason where it is missing; ``apt-get install -y calculix-ccx``):
  a flat cantilever strip meshed by the deck writer reproduces P L^3 / (3 E I) and the Euler-Bernoulli
  frequencies (theory, independent of ANCF), and the paper's Example 1 blade, refined ANCF (fit,
  12 elements per skin, 16 sections) against CalculiX S8R shells of its surface, agrees on the first
  two frequencies and the linear tip deflection under gravity within the margins measured here
  (docs/validation.md).
"""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

from ancf_taichi.config import (AeroLoad, Case, EdgeLoad, GeometryConfig, LoadsConfig, MaterialConfig,
                                OutputConfig, SolverConfig)
from ancf_taichi.geometry import build_mesh
from ancf_taichi.io import calculix as cx

HAVE_CCX = cx.find_ccx() is not None
needs_ccx = pytest.mark.skipif(not HAVE_CCX, reason="CalculiX (ccx) is not installed: "
                               "apt-get install -y calculix-ccx")
THREADS = int(os.environ.get("OMP_NUM_THREADS", "2"))

EXAMPLE1 = dict(kind="blade", naca="4412", chord=2.0, span=10.0, taper_deg=0.0, twist_deg=25.0,
                skins="joined")
MAT1 = MaterialConfig(E=1.0e9, nu=0.4, rho=1200.0, thickness=0.015)


def blade_case(tmp_path=None, **geometry):
    g = GeometryConfig(**{**EXAMPLE1, **geometry})
    out = OutputConfig(dir=str(tmp_path or "results"), vtk=False, plots=False)
    return Case(name="example1", geometry=g, material=MAT1, loads=LoadsConfig(gravity=(0.0, 0.0, -9.81)),
                solver=SolverConfig(kind="static"), output=out)


def strip_case(tmp_path, nu=0.0, nx=8):
    """Cantilever strip L = 1 m, b = 0.1 m, t = 10 mm, steel, a tip force P = 1 N along z."""
    return Case(name="strip",
                geometry=GeometryConfig(kind="plate", length=1.0, width=0.1, nx=nx, ny=1, clamp="x_min"),
                material=MaterialConfig(E=2.0e11, nu=nu, rho=7800.0, thickness=0.01),
                loads=LoadsConfig(edge=(EdgeLoad(edge="x_max", force=(0.0, 0.0, 1.0)),)),
                solver=SolverConfig(kind="static"), output=OutputConfig(dir=str(tmp_path), vtk=False, plots=False))


def corner_edges(sm):
    """Map sorted corner-node pair -> number of shell elements using that edge."""
    count = {}
    for el in sm.elements:
        c = el[:4]
        for k in range(4):
            e = tuple(sorted((int(c[k]), int(c[(k + 1) % 4]))))
            count[e] = count.get(e, 0) + 1
    return count


# -- shell mesh -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("element,s", [("S8R", 2), ("S4", 3)])
def test_plate_shell_mesh_is_conforming_with_a_collar(element, s):
    mesh = build_mesh(GeometryConfig(kind="plate", length=1.0, width=0.5, nx=3, ny=2))
    sm = cx.shell_mesh(mesh, s, element)
    nx, ny = 3 * s, 2 * s
    per = 2 if element == "S8R" else 1
    assert sm.n_elements == nx * ny
    # structured grid: corners (nx+1)(ny+1), S8R adds the mid-sides
    n_corner = (nx + 1) * (ny + 1)
    n_mid = nx * (ny + 1) + ny * (nx + 1) if per == 2 else 0
    assert len(np.unique(sm.elements)) == n_corner + n_mid
    edges = corner_edges(sm)
    assert max(edges.values()) == 2 and sum(v == 1 for v in edges.values()) == 2 * (nx + ny)
    assert sm.area() == pytest.approx(0.5, rel=1e-12)
    # root on x = 0, collar strip beyond it (x < 0), every collar node held, nothing else
    assert np.allclose(sm.nodes[sm.root, 0], 0.0) and len(sm.root) == per * ny + 1
    assert len(sm.collar_elements) == ny
    assert np.all(sm.nodes[sm.held, 0] <= 1e-12)
    assert set(sm.root) <= set(sm.held)
    assert sm.points["tip_mid"] in sm.elements and sm.point_offset["tip_mid"] < 1e-12
    assert np.allclose(sm.nodes[sm.points["tip_corner_1"]], [1.0, 0.5, 0.0])


def test_blade_shell_mesh_joins_the_skins_and_keeps_the_ancf_surface():
    from ancf_taichi.analyses.geometry import surface_area

    case = blade_case(section_model="fit", elements_per_skin=6, sections=3)
    mesh = build_mesh(case.geometry)
    sm = cx.shell_mesh(mesh, 2, "S8R", junction="merge")
    # closed section: the only free edges are at the root (y = 0) and the tip (y = Ls)
    edges = corner_edges(sm)
    free = [e for e, n in edges.items() if n == 1]
    assert max(edges.values()) == 2
    y = sm.nodes[np.array(free)][:, :, 1]
    assert np.all(np.isclose(y, 0.0) | np.isclose(y, 10.0))
    assert len(free) == 2 * 2 * 6 * 2  # root and tip, two skins, 6 elements, s = 2
    assert sm.area() == pytest.approx(surface_area(mesh, 32), rel=2e-5)
    assert len(sm.hinges) == 0
    # hinge junction: the trailing edge has pairs of coincident nodes instead (root nodes held: left out)
    sh = cx.shell_mesh(mesh, 2, "S8R", junction="hinge")
    assert len(sh.hinges) == 3 * 4  # sections x 2 s trailing-edge points above the root
    assert sh.n_nodes == sm.n_nodes + len(sh.hinges) + 1  # and the held root pair, without an equation
    d = np.linalg.norm(sh.nodes[sh.hinges[:, 0]] - sh.nodes[sh.hinges[:, 1]], axis=1)
    assert d.max() < 1e-9
    te = sh.nodes[sh.points["tip_te"]]
    assert np.isclose(te[1], 10.0)


def test_open_skins_stay_apart():
    case = blade_case(section_model="fit", elements_per_skin=4, sections=2, skins="open", trailing_edge="open")
    sm = cx.shell_mesh(build_mesh(case.geometry), 1, "S4")
    assert sm.info["coincident_unmerged_pairs"] > 0  # the LE points of the two skins
    edges = corner_edges(sm)
    free = [e for e, n in edges.items() if n == 1]
    assert len(free) == 2 * (2 * 4 + 2 * 2)  # two open skins: 4 + 4 elements around, 2 along


def test_loads_have_the_ancf_resultants():
    from ancf_taichi.loads.aero import aerodynamic_force
    from ancf_taichi.loads.concentrated import edge_force

    # a tapered blade with constant coefficients: f(y) is linear in y and both quadratures are exact
    aero = AeroLoad(wind=(3.0, 0.0, 0.0), cl=1.35, cd=0.03)
    case = blade_case(section_model="fit", elements_per_skin=6, sections=3, taper_deg=3.0, chord=3.0)
    case = case.replace(loads=LoadsConfig(gravity=(0.0, 0.0, -9.81), aero=aero))
    mesh = build_mesh(case.geometry)
    sm = cx.shell_mesh(mesh, 2, "S8R")
    ld = cx.shell_loads(case, mesh, sm)
    # span-wise coefficients with a kink inside an element: the two Gauss rules differ slightly
    kinked = AeroLoad(wind=(3.0, 0.0, 0.0), cl=[1.2, 1.35, 0.9], cd=[0.02, 0.03, 0.05], stations=[0.0, 0.5, 1.0])
    lk = cx.shell_loads(case.replace(loads=LoadsConfig(aero=kinked)), mesh, sm)
    Qk, _ = aerodynamic_force(mesh, kinked, gauss=4)
    assert lk.resultants["aero"] == pytest.approx(Qk.reshape(-1, 9)[:, :3].sum(0), rel=2e-3)
    # the built-in polar by name (the deck writer once read it as a file name and failed)
    polar = AeroLoad(wind=(3.0, 0.0, 0.0), polar="naca4412")
    lp = cx.shell_loads(case.replace(loads=LoadsConfig(aero=polar)), mesh, sm)
    Qp, _ = aerodynamic_force(mesh, polar, gauss=4)
    assert lp.resultants["aero"] == pytest.approx(Qp.reshape(-1, 9)[:, :3].sum(0), rel=2e-2)
    Q, _ = aerodynamic_force(mesh, aero, gauss=4)
    Qr = Q.reshape(-1, 9)[:, :3]
    assert ld.resultants["aero"] == pytest.approx(Qr.sum(0), rel=1e-10)
    F = np.array([ld.nodal[n] for n in sorted(ld.nodal)])
    X = sm.nodes[sorted(ld.nodal)]
    assert F.sum(0) == pytest.approx(Qr.sum(0), rel=1e-10)
    # moment about the root LE: the nodal forces sit on the load line like the ANCF ones
    # (the moment of a generalised force: sum of r x Q_r + r_x x Q_rx + r_y x Q_ry, a rigid rotation's work)
    e, Qn = mesh.nodes.reshape(-1, 3, 3), Q.reshape(-1, 3, 3)
    M_ancf = np.cross(e, Qn).sum((0, 1))
    M_ccx = np.cross(X, F).sum(0)
    assert M_ccx == pytest.approx(M_ancf, rel=2e-3, abs=1e-3 * np.abs(M_ancf).max())
    assert ld.resultants["gravity"][2] == pytest.approx(-9.81 * 1200 * 0.015 * sm.area())
    # plate edge load
    pc = strip_case("unused")
    pm = build_mesh(pc.geometry)
    ps = cx.shell_mesh(pm, 2, "S8R")
    pl = cx.shell_loads(pc, pm, ps)
    assert sum(pl.nodal.values()) == pytest.approx([0.0, 0.0, 1.0])
    Qe = edge_force(pm, "x_max", (0.0, 0.0, 1.0)).reshape(-1, 9)[:, :3]
    assert np.isclose(Qe.sum(0)[2], 1.0)


def test_deck_holds_the_steps_and_a_translational_clamp():
    case = strip_case("unused")
    mesh = build_mesh(case.geometry)
    sm = cx.shell_mesh(mesh, 2, "S8R")
    ld = cx.shell_loads(case, mesh, sm)
    text = cx.deck_text(sm, case.material, ld, [
        cx.Step("static"), cx.Step("static", nlgeom=True, levels=(0.1, 0.2)), cx.Step("frequency", n_modes=8),
        cx.Step("dynamic", t_end=0.5, dt=0.01, level=0.5)])
    lines = text.splitlines()
    assert "*ELEMENT, TYPE=S8R, ELSET=BLADE" in lines and "*ELEMENT, TYPE=S8R, ELSET=COLLAR" in lines
    assert lines[lines.index("*BOUNDARY") + 1] == "HELD, 1, 3"  # translations only, no rotations
    assert lines[lines.index("*ELASTIC") + 1] == "200000000000, 0"
    assert text.count("*STEP, NLGEOM, INC=1000") == 2 and text.count("*STEP\n*STATIC") == 1
    assert "*FREQUENCY\n8" in text and "*DYNAMIC, ALPHA=-0.05" in text and "*AMPLITUDE, NAME=SUDDEN" in text
    assert text.count("*CLOAD, OP=NEW") == 4
    # the two nonlinear levels and the dynamic level scale the loads
    node = sm.points["tip_mid"] + 1
    for lam in (1.0, 0.1, 0.2, 0.5):
        assert f"{node}, 3, {cx._fmt(lam * ld.nodal[node - 1][2])}" in lines
    assert len(lines) > sm.n_nodes + sm.n_elements


# -- readers ----------------------------------------------------------------------------------------------
DAT = """
 displacements (vx,vy,vz) for set TIP and time  0.1000000E+01

       241  1.120096E-16  1.658320E-15  2.000348E-04
       265  2.688006E-18  1.658460E-15  2.000348E-04

 total force (fx,fy,fz) for set HELD and time  0.1000000E+01

       -6.617217E-10 -1.318283E-09 -1.000000E+00

 total mass for set BLADE and time  0.1000000E+01

        7.800000E+00

 center of gravity for set BLADE and time  0.1000000E+01

        5.000000E-01  5.000000E-02  5.811949E-19

 displacements (vx,vy,vz) for set TIP and time  0.2000000E+01

       241  1.0E-16  1.0E-15  4.0E-04
       265  2.0E-18  1.0E-15  4.0E-04

     E I G E N V A L U E   O U T P U T

 MODE NO    EIGENVALUE                       FREQUENCY
                                     REAL PART            IMAGINARY PART
                           (RAD/TIME)      (CYCLES/TIME     (RAD/TIME)

      1   0.2640824E+04   0.5138895E+02   0.8178751E+01   0.0000000E+00
      2   0.1036438E+06   0.3219376E+03   0.5123800E+02   0.0000000E+00

     P A R T I C I P A T I O N   F A C T O R S
"""

FRD = """    1C
    2C                             2                                     1
 -1         1 0.00000E+00 0.00000E+00-5.00000E-03
 -1         2 2.50000E-02 0.00000E+00 5.00000E-03
 -3
    1PSTEP                         1           1           1
  100CL  101 1.000000000           2                     0    1           1
 -4  DISP        4    1
 -5  D1          1    2    1    0
 -5  D2          1    2    2    0
 -5  D3          1    2    3    0
 -5  ALL         1    2    0    0    1ALL
 -1         1 1.26875E-10-6.70402E-22 9.48849E-25
 -1         2-7.41894E-08 2.75233E-19 1.86041E-07
 -3
 9999
"""


def test_dat_reader(tmp_path):
    p = tmp_path / "job.dat"
    p.write_text(DAT)
    r = cx.read_dat(p)
    tip = r.select("displacements", "TIP")
    assert [b.time for b in tip] == [1.0, 2.0]
    assert tip[0].rows[265] == pytest.approx((2.688006e-18, 1.658460e-15, 2.000348e-04))
    assert r.select("total force", "held")[0].rows["total"] == pytest.approx((-6.617217e-10, -1.318283e-09, -1.0))
    assert r.select("total mass", "BLADE")[0].rows["total"] == (7.8,)
    assert r.frequencies_hz == pytest.approx([8.178751, 51.238])
    t, u = r.history(241)
    assert t.tolist() == [1.0, 2.0] and u[:, 2] == pytest.approx([2.000348e-04, 4.0e-04])


def test_frd_reader(tmp_path):
    p = tmp_path / "job.frd"
    p.write_text(FRD)
    r = cx.read_frd(p)
    assert r.nodes[2] == pytest.approx([0.025, 0.0, 0.005])
    (b,) = r.select("DISP")
    assert b["step"] == 1 and b["time"] == 1.0 and b["components"][:3] == ["D1", "D2", "D3"]
    assert b["values"][2] == pytest.approx([-7.41894e-08, 2.75233e-19, 1.86041e-07])


def test_transient_measures_and_mac():
    from ancf_taichi.analyses.crosscheck import mac_matrix, transient_measures

    w = 2 * np.pi / 0.8
    t = np.linspace(0.0, 2.0, 2001)
    u = -0.3 * (1 - np.cos(w * t)) + 0.002 * np.sin(9.3 * w * t)
    m = transient_measures(t, u)
    assert m["peak"] == pytest.approx(-0.6, rel=1e-2) and m["period"] == pytest.approx(0.8, rel=2e-2)
    one = transient_measures(t[:1001], u[:1001])  # one main peak: period = 2 t_peak
    assert one["period"] == pytest.approx(0.8, rel=2e-2)
    # the end of the first cycle (u back near 0): a second period estimate, None before it
    assert m["t_return"] == pytest.approx(0.8, rel=2e-2) and one["t_return"] == pytest.approx(0.8, rel=2e-2)
    assert transient_measures(t[:601], u[:601])["t_return"] is None
    A = np.random.default_rng(0).normal(size=(50, 3))
    assert np.diag(mac_matrix(A, -2 * A)) == pytest.approx(1.0)


def test_crosscheck_without_ccx_writes_the_decks(tmp_path, capsys):
    from ancf_taichi.cli import main

    case = tmp_path / "strip.toml"
    case.write_text('[geometry]\nkind = "plate"\nlength = 1.0\nwidth = 0.1\nnx = 4\n'
                    '[[loads.edge]]\nedge = "x_max"\nforce = [0.0, 0.0, 1.0]\n')
    rc = main(["crosscheck", str(case), "--out", str(tmp_path / "out"), "--ccx", str(tmp_path / "no-ccx"),
               "--analyses", "linear,modes"])
    out = capsys.readouterr().out
    assert rc == 0 and "decks_only" in out and "apt-get install -y calculix-ccx" in out
    assert (tmp_path / "out" / "calculix" / "linear.inp").is_file()
    assert (tmp_path / "out" / "calculix" / "frequency.inp").is_file()
    assert not (tmp_path / "out" / "calculix" / "dynamic.inp").exists()
    assert (tmp_path / "out" / "crosscheck.json").is_file()
    rc = main(["crosscheck", str(case), "--out", str(tmp_path / "o2"), "--levels", "0.2,0.1"])
    assert rc == 2 and "increasing" in capsys.readouterr().err


# -- with ccx ---------------------------------------------------------------------------------------------
@needs_ccx
@pytest.mark.parametrize("element,s", [("S8R", 2), ("S4", 4)])
def test_cantilever_strip_in_ccx_matches_beam_theory(tmp_path, element, s):
    """P L^3 / (3 E I) and the Euler-Bernoulli clamped-free frequencies (beta_n L = 1.8751, 4.6941,
    7.8548); nu = 0 so that the strip is a beam (with nu = 0.3 the restrained anticlastic bending near the
    clamp makes the strip 1.3 % stiffer, a plate effect)."""
    case = strip_case(tmp_path)
    mesh = build_mesh(case.geometry)
    sm = cx.shell_mesh(mesh, s, element)
    ld = cx.shell_loads(case, mesh, sm)
    lin = cx.write_deck(tmp_path / "lin.inp", sm, case.material, ld, [cx.Step("static")])
    fr = cx.write_deck(tmp_path / "freq.inp", sm, case.material, ld, [cx.Step("frequency", n_modes=6)])
    cx.run_ccx(lin, threads=THREADS)
    cx.run_ccx(fr, threads=THREADS)
    E, b, t, L, rho = 2.0e11, 0.1, 0.01, 1.0, 7800.0
    EI = E * b * t**3 / 12
    res = cx.read_dat(tmp_path / "lin.dat")
    (blk,) = res.select("displacements", "TIP")
    for name in ("tip_mid", "tip_corner_0", "tip_corner_1"):
        assert blk.rows[sm.points[name] + 1][2] == pytest.approx(L**3 / (3 * EI), rel=1e-2)
    assert res.select("total force", "HELD")[0].rows["total"][2] == pytest.approx(-1.0, rel=1e-6)
    assert res.select("total mass", "BLADE")[0].rows["total"][0] == pytest.approx(rho * b * t * L, rel=1e-6)
    f = cx.read_dat(tmp_path / "freq.dat").frequencies_hz
    c = math.sqrt(EI / (rho * b * t))
    bending = [bl**2 / (2 * math.pi * L**2) * c for bl in (1.8751040687, 4.6940911330, 7.8547574382)]
    # modes 1, 2, 4 are flapwise bending (3: edgewise, 5: torsion)
    assert [f[0], f[1], f[3]] == pytest.approx(bending, rel=1e-2)
    assert f[2] == pytest.approx(bending[0] * b / t, rel=1e-2)  # edgewise: I = t b^3 / 12


@needs_ccx
def test_example1_blade_ancf_against_calculix(tmp_path, taichi_runtime):
    """Example 1 (NACA 4412, c = 2 m, Ls = 10 m, twist 25 deg, t = 15 mm, E = 1 GPa, nu = 0.4): ANCF fit
    12 elements per skin, 16 sections, bonded trailing edge and rotation clamp (the blade defaults) against
    768 S8R of the same mid-surface (8 sections, s = 2, trailing-edge nodes merged: the deck's default
    counterpart; root and collar translations held). Measured (docs/validation.md): f1 -0.1 %, f2 -1.9 %,
    tip deflection -0.3 % (LE) to +0.5 % (TE); with the full clamp f1 +1.0 %, tips -1.7 to -2.6 %. The
    margins below are the measured gaps plus about 0.5 %."""
    from ancf_taichi.analyses.crosscheck import CrosscheckOptions, run_crosscheck

    case = blade_case(tmp_path, section_model="fit", elements_per_skin=12, sections=16)
    opts = CrosscheckOptions(subdivisions=2, shell_sections=8, analyses=("linear", "modes"), threads=THREADS)
    summary = run_crosscheck(case, opts)
    assert summary["status"] == "ok", summary.get("message")
    t = summary["tables"]
    assert t["mass"]["calculix_emas"] == pytest.approx(t["mass"]["ancf"], rel=1e-5)
    f = {r["mode"]: r for r in t["frequencies"]}
    assert f[1]["mac"] > 0.99 and f[2]["mac"] > 0.98
    assert summary["options"]["junction"] == "merge"
    assert summary["ancf_model"]["n_free"] > 3504  # the rotation clamp frees the root's r_y (full: 3504)
    assert abs(f[1]["diff_pct"]) < 0.6 and abs(f[2]["diff_pct"]) < 2.4
    rows = {r["point"]: r for r in t["static_linear"]["rows"]}
    for name in ("tip_le", "tip_mid", "tip_te"):
        assert abs(rows[name]["diff_uz_pct"]) < 1.0, (name, rows[name])
    assert (tmp_path / "crosscheck.md").read_text().count("|") > 40


@needs_ccx
def test_rigid_trailing_edge_knot_stiffens_the_torsion_mode(tmp_path):
    """The trap of the sharp trailing edge: merged there, ccx makes the nodes knots (rigid joints) and
    the second (torsion) mode of Example 1 rises by about 20 % against the hinge of the ANCF tie."""
    case = blade_case(section_model="fit", elements_per_skin=12, sections=8)
    mesh = build_mesh(case.geometry)
    freqs = {}
    for junction in ("hinge", "merge"):
        sm = cx.shell_mesh(mesh, 1, "S8R", junction=junction)
        deck = cx.write_deck(tmp_path / junction / "f.inp", sm, case.material, cx.shell_loads(case, mesh, sm),
                             [cx.Step("frequency", n_modes=2)])
        cx.run_ccx(deck, threads=THREADS)
        freqs[junction] = cx.read_dat(deck.with_suffix(".dat")).frequencies_hz
    assert freqs["merge"][0] == pytest.approx(freqs["hinge"][0], rel=0.05)
    assert freqs["merge"][1] > 1.1 * freqs["hinge"][1]
