"""Thin-walled laminate section integrals (analyses/thin_walled_section.py) against closed-form sections:
a circular tube of one orthotropic ply (exact annulus, off-axis modulus), a two-cell box of two materials,
and the laminate condensation of a cross-ply against classical laminate theory."""
import numpy as np
import pytest

from ancf_taichi.analyses.thin_walled_section import Wall, axial_moduli, section_properties
from ancf_taichi.errors import InputError
from ancf_taichi.materials.ply import Ply

GLASS = Ply(name="glass_uni", E1=44.6e9, E2=17.0e9, G12=3.27e9, nu12=0.262, rho=1940.0)
CARBON = Ply(name="carbon", E1=114.5e9, E2=8.39e9, G12=5.99e9, nu12=0.27, rho=1220.0)


def off_axis_modulus(p: Ply, theta_deg: float) -> float:
    c, s = np.cos(np.radians(theta_deg)), np.sin(np.radians(theta_deg))
    return 1.0 / (c ** 4 / p.E1 + (1.0 / p.G12 - 2.0 * p.nu12 / p.E1) * s * s * c * c + s ** 4 / p.E2)


def circle(R, n, centre=(0.0, 0.0)):
    th = np.linspace(0.0, 2 * np.pi, n + 1)
    return np.column_stack([centre[0] + R * np.cos(th), centre[1] + R * np.sin(th)])


@pytest.mark.parametrize("theta", [0.0, 30.0])
def test_tube_of_one_ply_laid_inward(theta):
    """Outer radius R, one ply of thickness t inside it: EA = E_x pi (R^2 - r^2), EI = E_x pi (R^4 - r^4) / 4
    (r = R - t) with E_x the ply's off-axis modulus; the elastic centre at the tube's centre; the
    flat-ply integral misses the (1 - kappa d) factor by O(t / R)."""
    R, t = 2.6, 0.15
    w = Wall(circle(R, 4000, (0.3, -0.2)), ((GLASS, t, theta),), side="left")  # counter-clockwise: inside left
    sp = section_properties([w])
    E = off_axis_modulus(GLASS, theta)
    r = R - t
    assert sp.EA == pytest.approx(E * np.pi * (R ** 2 - r ** 2), rel=1e-6)
    EI = E * np.pi * (R ** 4 - r ** 4) / 4.0
    assert np.diag(sp.EI) == pytest.approx([EI, EI], rel=1e-6)
    assert abs(sp.EI[0, 1]) < 1e-9 * EI
    assert np.allclose(sp.centre, [0.3, -0.2], atol=1e-9)
    assert sp.mass == pytest.approx(GLASS.rho * np.pi * (R ** 2 - r ** 2), rel=1e-6)
    # laid outward instead (the same line walked clockwise, inside on the right): the annulus R..R+t
    w2 = Wall(circle(R, 4000)[::-1], ((GLASS, t, theta),), side="left")
    assert section_properties([w2]).EI[0, 0] == pytest.approx(E * np.pi * ((R + t) ** 4 - R ** 4) / 4, rel=1e-6)
    flat = section_properties([w], curvature=False)
    assert flat.EA / sp.EA - 1.0 == pytest.approx(t / (2 * R - t), rel=1e-3)
    # the thin-walled limit E pi r_m^3 t
    thin = Wall(circle(R, 4000), ((GLASS, 1e-3, theta),), side="centre")
    assert section_properties([thin]).EI[1, 1] == pytest.approx(E * np.pi * R ** 3 * 1e-3, rel=1e-6)


def test_two_cell_box_of_two_materials():
    """A b x h box, carbon flanges of different thickness laid inward of the outer rectangle, glass side
    walls between them and a glass mid web centred on x = 0: EA, the elastic centre (shifted towards the
    thicker flange) and both bending stiffnesses in closed form (sums of rectangles)."""
    b, h, tt, tb, tw = 1.2, 0.8, 0.06, 0.03, 0.02
    E_c, E_g = CARBON.E1, GLASS.E1
    walls = [
        Wall(np.array([[b / 2, h / 2], [-b / 2, h / 2]]), ((CARBON, tt, 0.0),), "left", name="top"),
        Wall(np.array([[-b / 2, -h / 2], [b / 2, -h / 2]]), ((CARBON, tb, 0.0),), "left", name="bottom"),
        Wall(np.array([[-b / 2, h / 2 - tt], [-b / 2, -h / 2 + tb]]), ((GLASS, tw, 0.0),), "left", name="wall"),
        Wall(np.array([[b / 2, -h / 2 + tb], [b / 2, h / 2 - tt]]), ((GLASS, tw, 0.0),), "left", name="wall"),
        Wall(np.array([[0.0, -h / 2 + tb], [0.0, h / 2 - tt]]), ((GLASS, tw, 0.0),), "centre", name="web"),
    ]
    sp = section_properties(walls)
    # rectangles: (E, width along x, height along y, centre x, centre y)
    hw = h - tt - tb
    yw = 0.5 * ((h / 2 - tt) + (-h / 2 + tb))
    rects = [(E_c, b, tt, 0.0, h / 2 - tt / 2), (E_c, b, tb, 0.0, -h / 2 + tb / 2),
             (E_g, tw, hw, -b / 2 + tw / 2, yw), (E_g, tw, hw, b / 2 - tw / 2, yw), (E_g, tw, hw, 0.0, yw)]
    EA = sum(E * w * hh for E, w, hh, _, _ in rects)
    cx = sum(E * w * hh * x for E, w, hh, x, _ in rects) / EA
    cy = sum(E * w * hh * y for E, w, hh, _, y in rects) / EA
    Iyy = sum(E * (w * hh ** 3 / 12 + w * hh * (y - cy) ** 2) for E, w, hh, _, y in rects)
    Ixx = sum(E * (hh * w ** 3 / 12 + w * hh * (x - cx) ** 2) for E, w, hh, x, _ in rects)
    assert sp.EA == pytest.approx(EA, rel=1e-12)
    assert np.allclose(sp.centre, [cx, cy], atol=1e-12)
    assert cy > 0.05  # the thick top flange pulls the centre up
    assert sp.EI[1, 1] == pytest.approx(Iyy, rel=1e-12)
    assert sp.EI[0, 0] == pytest.approx(Ixx, rel=1e-12)
    assert abs(sp.EI[0, 1]) < 1e-9 * Iyy
    assert sp.principal == pytest.approx(sorted([Ixx, Iyy]), rel=1e-12)
    assert set(sp.parts) == {"top", "bottom", "wall", "web"}
    assert sum(np.asarray(p["EI"])[1, 1] for p in sp.parts.values()) == pytest.approx(Iyy, rel=1e-12)


def test_laminate_condensation_against_classical_laminate_theory():
    """A [0/90/+45] stack: the plies' axial moduli with N_s = N_xs = 0 sum to 1 / (A^-1)_11 (CLT), lie
    between the free off-axis ('ply') and the fully restrained ('restrained') values where Poisson
    mismatch makes them, and one ply alone gives its off-axis modulus by all free rules."""
    plies = ((GLASS, 2e-3, 0.0), (CARBON, 3e-3, 90.0), (GLASS, 1e-3, 45.0))
    E = axial_moduli(plies, "laminate")
    A = sum(t * p.Qbar(a) for p, t, a in plies)
    assert np.dot(E, [t for _, t, _ in plies]) == pytest.approx(1.0 / np.linalg.inv(A)[0, 0], rel=1e-12)
    assert not np.allclose(E, axial_moduli(plies, "ply"), rtol=1e-3)
    assert np.all(axial_moduli(plies, "restrained") >= axial_moduli(plies, "ply") * (1 - 1e-12))
    one = ((CARBON, 1e-3, 20.0),)
    for rule in ("laminate", "ply"):
        assert axial_moduli(one, rule)[0] == pytest.approx(off_axis_modulus(CARBON, 20.0), rel=1e-12)
    with pytest.raises(InputError, match="modulus"):
        axial_moduli(one, "hoop")
    with pytest.raises(InputError, match="side"):
        Wall(np.zeros((2, 2)), one, side="up")


def test_solid_polygon_with_a_wall_hole():
    """A solid b x h rectangle: EA = E b h, EI = E b h^3 / 12 (both axes), and with a wall of thickness t
    laid inward along its boundary as a hole the solid fills only the inner (b - 2t) x (h - 2t)
    rectangle (the wall's corners overlap by t^2 each, which the wall integral counts twice: the
    closed form below does the same)."""
    from ancf_taichi.analyses.thin_walled_section import Solid, polygon_moments

    b, h, t = 0.6, 0.2, 0.01
    rect = np.array([[b / 2, h / 2], [-b / 2, h / 2], [-b / 2, -h / 2], [b / 2, -h / 2]])
    assert polygon_moments(rect[::-1]) == pytest.approx(polygon_moments(rect), rel=1e-14)
    sp = section_properties([Solid(rect + [0.1, 0.0], GLASS, name="fill")])
    assert sp.EA == pytest.approx(GLASS.E1 * b * h, rel=1e-12)
    assert sp.centre == pytest.approx([0.1, 0.0], abs=1e-12)
    assert sp.EI[1, 1] == pytest.approx(GLASS.E1 * b * h ** 3 / 12, rel=1e-12)
    assert sp.EI[0, 0] == pytest.approx(GLASS.E1 * h * b ** 3 / 12, rel=1e-12)
    ring = Wall(np.vstack([rect, rect[:1]]), ((CARBON, t, 0.0),), side="left", curvature=np.zeros(4))
    filled = section_properties([Solid(rect, GLASS, holes=(ring,))])
    bi, hi = b - 2 * t, h - 2 * t
    corners = 4 * t * t  # counted twice by the four straight walls
    assert filled.EA == pytest.approx(GLASS.E1 * (bi * hi - corners), rel=1e-9)
    I_corners = 4 * t * t * ((h - t) / 2) ** 2 + 4 * t ** 4 / 12
    assert filled.EI[1, 1] == pytest.approx(GLASS.E1 * (bi * hi ** 3 / 12 - I_corners), rel=1e-9)


def test_shear_stiffness_of_a_thin_tube_and_a_box():
    """A thin circular tube of one isotropic ply: GA = G pi R t (the shear flow q = V sin(theta) / (pi R)),
    shear centre at the centre; a thin rectangular box b x h of one ply: the closed-form flows give
    GA_y = 1 / (integral q^2 ds / (G t)) for V along y (h the height), checked here against the formula
    for a box of equal wall thickness, and a mid web (two cells) stiffens it."""
    from ancf_taichi.analyses.thin_walled_section import shear_stiffness

    iso = Ply.isotropic(70e9, 0.3, 2700.0, name="al")
    G = 70e9 / 2.6
    R, t = 1.0, 1e-3
    sp_ = shear_stiffness([Wall(circle(R, 2000), ((iso, t, 0.0),), side="left")])
    # the ply laid inward changes the radius by t/2: compare with the mean radius
    Rm = R - t / 2
    assert np.diag(sp_["S"]) == pytest.approx([G * np.pi * Rm * t] * 2, rel=2e-3)
    assert sp_["shear_centre"] == pytest.approx([0.0, 0.0], abs=1e-6)
    assert np.abs(sp_["resultant"]) == pytest.approx(np.eye(2), abs=2e-3)  # the flows carry the unit loads
    # the same tube moved to (0.3, -0.2): the shear centre moves with it (a sign error mirrors it)
    moved = shear_stiffness([Wall(circle(R, 2000) + np.array([0.3, -0.2]), ((iso, t, 0.0),), side="left")])
    assert moved["shear_centre"] == pytest.approx([0.3, -0.2], abs=1e-4)
    assert np.diag(moved["S"]) == pytest.approx(np.diag(sp_["S"]), rel=1e-9)
    # box: flanges b (along x) at y = +-h/2, webs h; thin walls of the same t; V along y
    b, h = 1.0, 0.5
    box = np.array([[b / 2, h / 2], [-b / 2, h / 2], [-b / 2, -h / 2], [b / 2, -h / 2], [b / 2, h / 2]])
    n = 400
    poly = np.vstack([box[i] + np.linspace(0, 1, n, endpoint=False)[:, None] * (box[i + 1] - box[i]) for i in range(4)]
                     + [box[-1:]])
    one = shear_stiffness([Wall(poly, ((iso, t, 0.0),), side="left", curvature=np.zeros(len(poly) - 1))])
    # closed form (thin walls, t << b, h): I = t h^2 (3 b + h) / 6 ... flows by symmetry, q = 0 at the
    # flanges' middles: flange q(s) = V t (h/2) s / I, web q(y) = V t [h b / 4 + (h^2/4 - y^2) / 2] / I
    I = t * h ** 2 * (3 * b + h) / 6.0
    s = np.linspace(0.0, b / 2, 20001)
    qf = t * (h / 2) * s / I
    y = np.linspace(-h / 2, h / 2, 20001)
    qw = t * (h * b / 4 + (h * h / 4 - y * y) / 2) / I
    U2 = (4 * np.trapezoid(qf ** 2, s) + 2 * np.trapezoid(qw ** 2, y)) / (G * t)
    assert one["S"][1, 1] == pytest.approx(1.0 / U2, rel=1e-2)
    web = Wall(np.array([[0.0, -h / 2], [0.0, h / 2]]), ((iso, t, 0.0),), side="centre")
    two = shear_stiffness([Wall(poly, ((iso, t, 0.0),), side="left", curvature=np.zeros(len(poly) - 1)), web])
    assert two["S"][1, 1] > 1.2 * one["S"][1, 1]
