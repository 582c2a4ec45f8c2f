"""Curved shells: the cylindrical panel with shear-diaphragm edges (docs/verification.md Sec. 1.4).

References nobody here wrote: the Donnell-Mushtari closed form of the panel's natural frequencies with
the in-plane inertia kept (``reference_solutions.donnell_panel``; Leissa 1973, *Vibration of Shells*,
NASA SP-288, Sec. 2.3), and CalculiX's
S8R composite shells on the same panel (``io/calculix_panel.py``: its own mesh on the exact cylinder).
"""

import numpy as np
import pytest

from ancf_taichi.config import MaterialConfig
from ancf_taichi.geometry.panel import cylindrical_panel_mesh, shear_diaphragm_basis, shear_diaphragm_conditions
from ancf_taichi.io import calculix as cx
from ancf_taichi.materials.laminate import Laminate, PlySpec
from ancf_taichi.materials.ply import Ply
from ancf_taichi.materials.skin import LaminatedSkin
from ancf_taichi.model import Model
from ancf_taichi.solvers.modal import natural_modes
from reference_solutions import donnell_panel

needs_ccx = pytest.mark.skipif(cx.find_ccx() is None, reason="CalculiX (ccx) is not installed")

# a blade-skin-like panel: 1 m along the axis, 0.6 m of arc on R = 2 m (17.2 degrees)
L, R, ANGLE = 1.0, 2.0, 0.3


def _ancf_frequencies(nx, ny, material=None, section=None, count=6):
    mesh = cylindrical_panel_mesh(L, R, ANGLE, nx, ny)
    if section is not None:
        section = section(mesh)
    model = Model(mesh, material or MaterialConfig(), gauss=5, section=section)
    Z = shear_diaphragm_basis(mesh)
    K = (Z.T @ model.stiffness(model.q0) @ Z).toarray()
    M = (Z.T @ model.mass() @ Z).toarray()
    return natural_modes(0.5 * (K + K.T), 0.5 * (M + M.T), count)[0]


def test_shear_diaphragm_basis_meets_the_edge_conditions():
    """Z spans exactly the displacements the conditions allow: C Z = 0, Z orthonormal, n_dofs - rank C
    columns, and an axial displacement of one curved-edge node (free on a shear diaphragm) lies in it."""
    mesh = cylindrical_panel_mesh(L, R, ANGLE, 3, 2)
    C, Z = shear_diaphragm_conditions(mesh), shear_diaphragm_basis(mesh).toarray()
    np.testing.assert_allclose(C @ Z, 0.0, atol=1e-12)
    np.testing.assert_allclose(Z.T @ Z, np.eye(Z.shape[1]), atol=1e-12)
    assert Z.shape[1] == mesh.n_dofs - np.linalg.matrix_rank(C)
    d = np.zeros(mesh.n_dofs)
    d[9 * mesh.info["edge_nodes"]["x_min"][1]] = 1.0
    assert np.linalg.norm(Z @ (Z.T @ d) - d) < 1e-12


def test_cylindrical_panel_against_donnell_from_below():
    """Isotropic aluminium panel, h = 4 mm (R / h = 500), where the curvature's membrane stiffness is most
    of the fundamental's (about 8 times the bending term of the (1, 1) mode): the first six frequencies
    lie below Donnell's, the first three approach it from 4 x 4 to 8 x 8 (modes 4-6 lie within 7 % of each
    other and trade ranks on the coarse mesh), f1 within 0.5 % and all within 3 % at 8 x 8 (16 x 16: 0.05-0.8 %). (A
    curved element that locked in membrane would come out above it; CalculiX's S8R converges to
    0.1-0.3 % below Donnell's shallow-shell values, docs/verification.md Sec. 1.4.)"""
    h, E, nu, rho = 0.004, 70e9, 0.3, 2700.0
    ref = np.array([f for f, _, _ in donnell_panel(L, R, ANGLE, h, E, nu, rho, 6)])
    mat = MaterialConfig(E=E, nu=nu, rho=rho, thickness=h)
    err = np.array([_ancf_frequencies(n, n, mat) / ref - 1 for n in (4, 8)])
    assert np.all(err < 0.0), err
    assert np.all(np.abs(err[1, :3]) < np.abs(err[0, :3])), err  # modes 4-6 lie within 2 % of each other
    assert abs(err[1, 0]) < 5e-3 and np.all(np.abs(err[1]) < 3e-2), err


#: IEA-15-240-RWT.yaml (the windio package's copy, materials "Gelcoat" and "glass_triax")
GELCOAT = Ply(name="Gelcoat", E1=3.44e9, E2=3.44e9, G12=3.44e9 / 2.6, nu12=0.3, rho=1235.0, isotropic_=True)
TRIAX = Ply(name="glass_triax", E1=28.7e9, E2=16.6e9, G12=8.4e9, nu12=0.5, rho=1940.0, E3=16.7e9, G13=3.49e9,
            G23=3.49e9, nu13=0.0, nu23=0.17)


@needs_ccx
def test_cylindrical_panel_skin_laminate_against_calculix(tmp_path):
    """The IEA-15 blade's outboard skin (1 mm gelcoat and two 1.3 mm triax plies, fibres along the axis,
    the outer surface meshed and the plies inward) on the panel: ANCF 8 x 8 against CalculiX's composite
    S8R 16 x 16 (OFFSET = 0.5, the blade decks' composite section), the first five frequencies within
    2 % (0.2-1.9 % measured; 16 x 16 ANCF within 1 %). Checks the laminate path of both models (ply
    order, reference surface, fibre frame) on a curved shell, away from the blade's junctions."""
    lam = Laminate(plies=(PlySpec(GELCOAT, 0.001, 0.0), PlySpec(TRIAX, 0.0013, 0.0), PlySpec(TRIAX, 0.0013, 0.0)),
                   reference="outer", ref_dir=(1.0, 0.0, 0.0))
    f_ancf = _ancf_frequencies(8, 8, section=lambda mesh: LaminatedSkin(mesh, [lam] * mesh.n_elements).shell_section())
    from ancf_taichi.io.calculix_panel import panel_deck

    deck = tmp_path / "panel.inp"
    deck.write_text(panel_deck(L, R, ANGLE, 16, 16, lam, n_modes=8))
    cx.run_ccx(deck, threads=1, timeout=120)
    f_ccx = cx.read_dat(deck.with_suffix(".dat")).frequencies_hz[:6]
    np.testing.assert_allclose(f_ancf[:5], f_ccx[:5], rtol=2e-2)
    # the comparison sees the fibre frame: the same plies with their fibres around the panel are more
    # than 5 % off CalculiX's (fibres along the axis) in some of the first five modes
    around = Laminate(plies=lam.plies, reference="outer", ref_dir=(0.0, 1.0, 0.0))
    f_around = _ancf_frequencies(
        8, 8, section=lambda mesh: LaminatedSkin(mesh, [around] * mesh.n_elements).shell_section())
    assert np.max(np.abs(f_around[:5] / f_ccx[:5] - 1)) > 0.05


UNI = Ply(name="glass_uni", E1=44.6e9, E2=17.0e9, G12=3.27e9, nu12=0.262, rho=1940.0, E3=16.7e9, G13=3.48e9,
          G23=3.5e9, nu13=0.35, nu23=0.264)  # IEA-15-240-RWT.yaml, "glass_uni"


@needs_ccx
def test_laminate_jump_converges_from_above_at_first_order(tmp_path):
    """Half the arc the thin skin, half a 34 mm UD laminate (a spar cap's edge), both with the outer
    surface meshed: the reference surface is continuous, the laminate's offset and stiffness jump.
    CalculiX's C0 shells take the jump as it is; the ANCF element carries the position gradients
    across element edges, so the membrane strain cannot jump there, and near the jump the element is
    too stiff: f1 comes out above CalculiX's and converges at first order (measured +4.6, +1.8, +0.7 %
    at 8, 16, 32 elements a side against CalculiX S8R 16 x 16; docs/verification.md Sec. 1.4)."""
    thin = Laminate(plies=(PlySpec(GELCOAT, 0.001, 0.0), PlySpec(TRIAX, 0.0013, 0.0), PlySpec(TRIAX, 0.0013, 0.0)),
                    reference="outer", ref_dir=(1.0, 0.0, 0.0))
    cap = Laminate(plies=(PlySpec(GELCOAT, 0.001, 0.0), PlySpec(TRIAX, 0.0013, 0.0), PlySpec(UNI, 0.03, 0.0),
                          PlySpec(TRIAX, 0.0013, 0.0)), reference="outer", ref_dir=(1.0, 0.0, 0.0))

    def layup(n):
        return [thin if j < n // 2 else cap for i in range(n) for j in range(n)]

    from ancf_taichi.io.calculix_panel import panel_deck

    deck = tmp_path / "jump.inp"
    deck.write_text(panel_deck(L, R, ANGLE, 16, 16, layup(16), n_modes=8))
    cx.run_ccx(deck, threads=1, timeout=120)
    f_ccx = cx.read_dat(deck.with_suffix(".dat")).frequencies_hz[0]
    err = [_ancf_frequencies(n, n, section=lambda mesh, n=n: LaminatedSkin(mesh, layup(n)).shell_section())[0]
           / f_ccx - 1 for n in (8, 16)]
    assert err[0] > 0.03 and 0.0 < err[1] < 0.6 * err[0] and err[1] < 0.025, err


@needs_ccx
def test_laminate_jump_split_and_bonded_converges_from_below(tmp_path):
    """The same jump with the panel split along it (``split_at``: r and r_x tied, r_y free on each
    side, the angle kept by a bonded junction; what ``layer_edges = "bonded"`` does on windIO skins):
    the stiffening is gone. At 8 x 8, f1, f3 and f6 lie below CalculiX's S8R 16 x 16 and within 2 %
    (measured -1.0, -0.3, -1.2 %), where the continuous mesh's f1 is 4.6 % above; the junction's
    stiffness does not matter (beta = 1 and 100 within 1e-4). f2 carries the thick laminate's
    transverse shear, which the Kirchhoff-Love element leaves out, and is not compared."""
    import scipy.linalg as sla

    from ancf_taichi.geometry.panel import shear_diaphragm_basis_free
    from ancf_taichi.io.calculix_panel import panel_deck

    thin = Laminate(plies=(PlySpec(GELCOAT, 0.001, 0.0), PlySpec(TRIAX, 0.0013, 0.0), PlySpec(TRIAX, 0.0013, 0.0)),
                    reference="outer", ref_dir=(1.0, 0.0, 0.0))
    cap = Laminate(plies=(PlySpec(GELCOAT, 0.001, 0.0), PlySpec(TRIAX, 0.0013, 0.0), PlySpec(UNI, 0.03, 0.0),
                          PlySpec(TRIAX, 0.0013, 0.0)), reference="outer", ref_dir=(1.0, 0.0, 0.0))
    deck = tmp_path / "jump.inp"
    deck.write_text(panel_deck(L, R, ANGLE, 16, 16, [thin if j < 8 else cap for i in range(16) for j in range(16)],
                               n_modes=8))
    cx.run_ccx(deck, threads=1, timeout=120)
    f_ccx = cx.read_dat(deck.with_suffix(".dat")).frequencies_hz[:6]

    def split_frequencies(beta):
        mesh = cylindrical_panel_mesh(L, R, ANGLE, 8, 8, split_at=(4,))
        lams = [thin if e % 8 < 4 else cap for e in range(mesh.n_elements)]
        model = Model(mesh, MaterialConfig(), gauss=5, section=LaminatedSkin(mesh, lams).shell_section(),
                      junction="bonded", junction_beta=beta)
        Z = shear_diaphragm_basis_free(mesh, model.B)
        K = Z.T @ model.stiffness(model.q0).toarray() @ Z
        M = Z.T @ model.mass().toarray() @ Z
        lam = sla.eigh(0.5 * (K + K.T), 0.5 * (M + M.T), eigvals_only=True, subset_by_index=[0, 5])
        return np.sqrt(lam) / (2 * np.pi)

    f = split_frequencies(100.0)
    err = f / f_ccx - 1
    for k in (0, 2, 5):
        assert -0.02 < err[k] < 0.0, err
    np.testing.assert_allclose(split_frequencies(1.0), f, rtol=1e-4)
