"""``[geometry] kind = "windio"`` cases: input checks, the isotropic fallback, and the modes of a modest
IEA 15-MW model against the cross-check beam of the file's own 6x6 properties."""
import copy
import logging

import numpy as np
import pytest

pytest.importorskip("windIO")

from ancf_taichi.config import Case, GeometryConfig
from ancf_taichi.errors import InputError
from ancf_taichi.geometry.windio_blade import blade_description, load_turbine

log = logging.getLogger(__name__)

BASE = {"kind": "windio", "file": "IEA-15-240-RWT", "sections": 6, "elements_around": 20}


@pytest.mark.parametrize("change, words", [
    ({"file": None}, "needs geometry.file"),
    ({"file": "no_such_turbine.yaml"}, "does not exist"),
    ({"sections": 1}, "geometry.sections"),
    ({"elements_around": 2}, "geometry.elements_around"),
    ({"thickness_at": "edge"}, "geometry.thickness_at"),
    ({"te_panel_layers": "both"}, "geometry.te_panel_layers"),
    ({"te_min_width": 0.5}, "geometry.te_min_width"),
    ({"webs": "yes"}, "geometry.webs"),
    ({"layup": "x"}, "do not apply to kind = 'windio'"),
    ({"layer_edges": "glued"}, "geometry.layer_edges"),
])
def test_bad_windio_geometry_is_one_line(change, words):
    with pytest.raises(InputError) as err:
        GeometryConfig(**{**BASE, **change})
    msg = str(err.value)
    assert words in msg and "\n" not in msg


def test_layer_edges_is_a_windio_key():
    """layer_edges on another geometry kind is refused in one line (it would do nothing there)."""
    for kw, words in (({"kind": "blade", "layer_edges": "bonded"}, "applies to kind = 'windio' only"),
                      ({"kind": "blade", "layer_edges": "glued"}, "geometry.layer_edges")):
        with pytest.raises(InputError) as err:
            GeometryConfig(**kw)
        assert words in str(err.value) and "\n" not in str(err.value)


def test_no_internal_structure_needs_the_fallback():
    from ancf_taichi.geometry.windio_mesh import WindioMeshOptions, windio_mesh

    turbine = copy.deepcopy(load_turbine("IEA-15-240-RWT"))
    del turbine["components"]["blade"]["structure"]["layers"]
    with pytest.raises(InputError, match="no internal structure.*isotropic_fallback"):
        blade_description(turbine, "stripped")
    bd = blade_description(turbine, "stripped", require_structure=False)
    m = windio_mesh(bd, WindioMeshOptions(sections=4, elements_around=12))
    assert m.info["webs"] == {}  # web layers went with the structure
    assert m.info["keypoints"].per_interval.sum() == 12  # no region boundaries: one interval


def test_unknown_material_is_named():
    turbine = copy.deepcopy(load_turbine("IEA-15-240-RWT"))
    turbine["components"]["blade"]["structure"]["layers"][2]["material"] = "unobtainium"
    with pytest.raises(InputError, match="unobtainium"):
        blade_description(turbine, "edited")


def test_flapwise_weight_deflection_of_a_uniform_beam():
    """The beam's static check against q L^4 / (8 EI) of a uniform untwisted cantilever."""
    from types import SimpleNamespace

    from ancf_taichi.analyses.beam_reference import flapwise_weight_deflection

    K = np.diag([1e9, 1e9, 1e10, 3e8, 2e8, 1e8])  # K44 edgewise, K55 flapwise (the files' frame)
    L, m = 40.0, 100.0
    ep = SimpleNamespace(stiffness=np.stack([K, K]), stiffness_grid=np.array([0.0, 1.0]),
                         inertia_grid=np.array([0.0, 1.0]), mass=np.array([m, m]))
    blade = SimpleNamespace(elastic=ep, length=L, twist=lambda x: np.zeros_like(x), source="", turbine="u")
    u, v = flapwise_weight_deflection(blade, g=9.81)
    assert u == pytest.approx(9.81 * m * L**4 / (8 * 2e8), rel=1e-5)
    assert abs(v) < 1e-9 * u


def test_modes_and_gravity_sag_of_a_modest_iea15_model_against_the_beam(tmp_path):
    """First flap and edge frequencies of a modest (30 x 24) model within 5 % of the Euler-Bernoulli beam
    of the file's 6x6 properties (beam_reference.py, not the shell model); the mass within 2 % of the
    file's; the linear tip deflection under flapwise self-weight within 3 % of the beam's (its edgewise
    coupling through the twist within 10 %). Labels from the tip motion."""
    from ancf_taichi.analyses.beam_reference import flapwise_weight_deflection
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.modes import run_modes
    from ancf_taichi.analyses.static import run_static
    from ancf_taichi.config import SolverConfig
    from ancf_taichi.geometry.windio_blade import load_blade

    case = Case.from_dict({"geometry": {**BASE, "sections": 30, "elements_around": 24},
                           "loads": {"gravity": [-9.81, 0.0, 0.0]},
                           "solver": {"kind": "modes", "n_modes": 4},
                           "output": {"dir": str(tmp_path), "plots": False, "vtk": False}})
    model, _ = build_model(case)
    s = run_modes(case, model)
    cmp = s["beam_comparison"]
    log.info("modes %s Hz, labels %s, beam %s", np.round(s["frequencies_hz"], 4),
             [lab["label"] for lab in s["mode_labels"]], cmp["beam"])
    assert [lab["label"] for lab in s["mode_labels"][:2]] == ["flap", "edge"]
    assert all(lab["local_ratio"] < 1.5 and lab["peak_s"] > 0.95 for lab in s["mode_labels"])  # tip modes
    from ancf_taichi.analyses.windio_checks import LOCAL_RATIO, mode_labels

    bump = np.zeros(model.mesh.n_dofs)  # a skin node at mid-span moving 10 x more than the tip section
    mid = int(model.mesh.info["skin_grid"][15][3])
    bump[9 * mid] = 1.0
    bump[9 * model.mesh.info["skin_grid"][-1] + 1] = 0.1
    (lab,) = mode_labels(model.mesh, bump[None])
    assert lab["label"] == "local" and lab["local_ratio"] == pytest.approx(10.0) and LOCAL_RATIO < 10.0
    assert abs(lab["peak_s"] - model.mesh.info["station"][mid] / model.mesh.info["span"]) < 1e-12
    sizes = model.mesh.size[np.any(model.mesh.elements == mid, axis=1)]
    assert lab["peak_aspect"] == pytest.approx(max(sizes.max() / sizes.min(axis=1).min(), 1.0), rel=0.5)
    assert abs(cmp["relative"]["flap"]) < 0.05 and abs(cmp["relative"]["edge"]) < 0.05
    bd = load_blade("IEA-15-240-RWT")
    file_mass = float(np.trapezoid(bd.elastic.mass, bd.elastic.inertia_grid * bd.length))
    assert s["mass"] == pytest.approx(file_mass, rel=0.02)
    st = run_static(case.replace(solver=SolverConfig(kind="static", linear=True)), model)
    u = np.array(st["tip_displacements"]["tip_te"])
    ub, vb = flapwise_weight_deflection(bd)
    log.info("tip under flapwise weight: ANCF %s m, beam (%.4f, %.4f) m", np.round(u, 4), -ub, -vb)
    assert -u[0] == pytest.approx(ub, rel=0.03)
    assert -u[1] == pytest.approx(vb, rel=0.10)


def test_geometry_verb_reports_mass_sections_and_layup_fields(tmp_path):
    from ancf_taichi.analyses.geometry import run_geometry

    case = Case.from_dict({"geometry": {**BASE, "sections": 8, "elements_around": 20},
                           "output": {"dir": str(tmp_path), "plots": False, "vtk": True}})
    s = run_geometry(case)
    assert s["model"]["kind"] == "windio"
    assert abs(s["mass_check"]["relative"]) < 0.05  # coarse; 2 % is checked at 20 x 32 in test_windio_mesh
    assert len(s["section_deviation"]) == 10 and set(s["webs"]) == {"web0", "web1"}
    vtu = (tmp_path / "reference.vtu").read_text()
    for field in ("layup_id", "thickness", "areal_density", "n_plies", "skin"):
        assert f'Name="{field}"' in vtu


def test_static_beam_deflections_of_a_uniform_beam():
    """beam_reference.static_tip_deflection: q L^4 / (8 EI) in both planes for a uniform straight beam;
    the flapwise weight equals flapwise_weight_deflection (its (u, v) along -x, -y); an axial load bends
    only a curved (prebent) axis: M = q_z times the prebend offset."""
    from ancf_taichi.analyses.beam_reference import (flapwise_weight_deflection, gravity_tip_deflection,
                                                     static_tip_deflection)
    from types import SimpleNamespace

    K = np.diag([1e9, 1e9, 1e10, 3e8, 2e8, 1e8])  # K44 edgewise, K55 flapwise (the files' frame)
    L, m, q = 40.0, 100.0, 1.0e3
    ep = SimpleNamespace(stiffness=np.stack([K, K]), stiffness_grid=np.array([0.0, 1.0]),
                         inertia_grid=np.array([0.0, 1.0]), mass=np.array([m, m]))
    straight = SimpleNamespace(elastic=ep, length=L, twist=lambda x: np.zeros_like(x), source="", turbine="u",
                               span_grid=np.array([0.0, 1.0]), reference_axis=np.array([[0, 0, 0], [0, 0, L]], float))
    const = lambda f: (lambda x: np.tile(np.asarray(f, float), (x.size, 1)))
    assert static_tip_deflection(straight, const([-q, 0, 0])) == pytest.approx([-q * L**4 / (8 * 2e8), 0, 0],
                                                                               rel=1e-6, abs=1e-9)
    assert static_tip_deflection(straight, const([0, q, 0])) == pytest.approx([0, q * L**4 / (8 * 3e8), 0],
                                                                              rel=1e-6, abs=1e-9)
    assert np.abs(static_tip_deflection(straight, const([0, 0, q]))).max() < 1e-12
    # a constant 20 deg twist couples the planes; the flap weight agrees with the older routine
    twisted = SimpleNamespace(**{**straight.__dict__, "twist": lambda x: np.full_like(x, 20.0)})
    u = gravity_tip_deflection(twisted, (-9.81, 0, 0))
    uo, vo = flapwise_weight_deflection(twisted)
    assert (u[0], u[1]) == pytest.approx((-uo, -vo), rel=1e-9) and abs(u[1]) > 0.05 * abs(u[0])
    # a parabolic prebend x = -c z^2 under an axial load q_z: M_y(s) = int q (x(xi) - x(s)) dxi
    c = 5.0 / L**2
    grid = np.linspace(0, 1, 201)
    bent = SimpleNamespace(**{**straight.__dict__, "span_grid": grid,
                              "reference_axis": np.stack([-c * (grid * L) ** 2, 0 * grid, grid * L], 1)})
    s = np.linspace(0, L, 20001)
    My = q * c * (((L**3 - s**3) / 3) - s**2 * (L - s))  # int_s^L q (x(s) - x(xi)) dxi, x = -c z^2
    w = np.trapezoid(My / 2e8 * (L - s), s)  # curvature about y times the unit-load moment arm
    assert abs(static_tip_deflection(bent, const([0, 0, q]))[0]) == pytest.approx(abs(w), rel=1e-3)


def test_bonded_layer_edges_keep_rigid_motion_free_and_the_global_modes(tmp_path):
    """layer_edges = "bonded" on a coarse IEA-15 model (10 x 20): a finite rigid rotation and translation
    of the whole blade costs no elastic force (the new junction lines included), and the first four
    frequencies stay within 0.5 % of the continuous mesh's (measured: -0.15 to +0.1 % at 40 x 32; the
    split changes the local skin modes next to region boundaries, docs/windio.md)."""
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.solvers.modal import natural_modes

    freqs = {}
    for edges in ("continuous", "bonded"):
        case = Case.from_dict({"geometry": {**BASE, "sections": 10, "elements_around": 20, "layer_edges": edges},
                               "solver": {"kind": "modes", "n_modes": 4},
                               "output": {"dir": str(tmp_path / edges), "plots": False, "vtk": False}})
        model, _ = build_model(case)
        freqs[edges] = natural_modes(model.stiffness(model.q0), model.mass(), 4)[0]
    mesh = model.mesh
    assert mesh.junctions.shape[0] > 2 * (mesh.info["stations"].size - 1)  # more than the TE corners
    c, s_ = np.cos(0.4), np.sin(0.4)
    Rm = (np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
          @ np.array([[1.0, 0.0, 0.0], [0.0, c, -s_], [0.0, s_, c]]))
    X = mesh.nodes.reshape(-1, 3, 3)  # r, r_x, r_y per node
    moved = np.einsum("ij,nkj->nki", Rm, X)
    moved[:, 0] += np.array([3.0, -2.0, 5.0])
    q = moved.reshape(-1)
    Q = model.elastic_force_full(q)
    scale = np.abs(model.elastic_force_full(mesh.nodes.reshape(-1) * (1.0 + 1e-4))).max()
    assert np.abs(Q).max() < 1e-6 * scale
    np.testing.assert_allclose(freqs["bonded"], freqs["continuous"], rtol=5e-3)
