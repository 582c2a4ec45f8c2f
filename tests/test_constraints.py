"""Constraint elimination q = B q_free + q_fixed (constraints.py) on blade and plate meshes.

For joined and open skins, with and without the reduced-order option (paper Sec. 7): B has full
column rank, the reference configuration is reproduced, every tie and held coordinate holds for any
q_free, and the number of free coordinates is the count made here from the mesh description.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from ancf_taichi.config import GeometryConfig
from ancf_taichi.geometry import blade_mesh, build_constraints, plate_mesh
from ancf_taichi.geometry.constraints import REDUCED_ORDER_COMPONENTS

BLADES = {
    f"{model}_{skins}": dict(naca="4412", chord=2.0, span=10.0, taper_deg=3.0, twist_deg=25.0, sections=2,
                             section_model=model, elements_per_skin=4, skins=skins,
                             trailing_edge="closed" if skins == "joined" else "open")
    for model, skins in itertools.product(("paper2", "paper6", "fit"), ("joined", "open"))
}


def meshes():
    for name, kw in BLADES.items():
        yield name, blade_mesh(GeometryConfig(**kw))
    yield "plate", plate_mesh(1.0, 0.3, 3, 2)


MESHES = dict(meshes())


def expected_free(mesh, reduced: bool) -> int:
    """Count coordinates that are neither held (clamp, reduced order) nor tied to a master."""
    held = np.zeros((mesh.n_nodes, 9), bool)
    held[np.asarray(mesh.clamped, int)] = True
    if reduced:
        held[:, list(REDUCED_ORDER_COMPONENTS)] = True
    tied = np.zeros_like(held)
    for t in mesh.ties:
        tied[t.node, list(t.components)] = True
    return int((~held & ~tied).sum())


@pytest.mark.parametrize("reduced", [False, True])
@pytest.mark.parametrize("name", list(MESHES))
def test_elimination(name, reduced):
    mesh = MESHES[name]
    c = build_constraints(mesh, reduced_order=reduced)
    e0 = mesh.nodes.reshape(-1)
    assert c.B.shape == (mesh.n_dofs, c.n_free) and c.n_free == expected_free(mesh, reduced)
    assert np.linalg.matrix_rank(c.B.toarray()) == c.n_free  # full column rank
    # the reference configuration, exactly
    np.testing.assert_array_equal(c.expand(c.restrict(e0)), e0)
    # any free vector: ties and held coordinates hold
    rng = np.random.default_rng(3)
    q = c.expand(rng.normal(size=c.n_free)).reshape(mesh.n_nodes, 9)
    for t in mesh.ties:
        comp = list(t.components)
        free_comp = [k for k in comp if not (reduced and k in REDUCED_ORDER_COMPONENTS)]
        np.testing.assert_array_equal(q[t.node, free_comp], t.factor * q[t.master, free_comp])
    ref = mesh.nodes
    np.testing.assert_array_equal(q[mesh.clamped], ref[mesh.clamped])
    if reduced:
        cols = list(REDUCED_ORDER_COMPONENTS)
        np.testing.assert_array_equal(q[:, cols], ref[:, cols])
    # rates do not move the held part
    v = c.expand_rate(np.ones(c.n_free)).reshape(mesh.n_nodes, 9)
    np.testing.assert_array_equal(v[mesh.clamped], 0.0)


def test_joined_removes_the_junction_coordinates():
    """Per non-root station, joining removes 9 (LE: r, r_x, r_y) + 6 (TE: r, r_y) coordinates."""
    for model in ("paper2", "paper6", "fit"):
        joined = build_constraints(MESHES[f"{model}_joined"])
        open_ = build_constraints(MESHES[f"{model}_open"])
        sections = BLADES[f"{model}_joined"]["sections"]
        assert open_.n_free - joined.n_free == 15 * sections
        assert open_.n_free == 9 * (MESHES[f"{model}_open"].n_nodes - len(MESHES[f"{model}_open"].clamped))


def test_joined_section_moves_as_one_curve():
    """A free vector moved at the upper LE node drags the lower LE node: the junction is kept."""
    mesh = MESHES["fit_joined"]
    c = build_constraints(mesh)
    up, lo = mesh.info["node_grid"]["upper"], mesh.info["node_grid"]["lower"]
    q_free = c.restrict(mesh.nodes.reshape(-1)).copy()
    col = np.nonzero(c.free_dofs == 9 * up[-1, 0] + 2)[0]  # z of the tip LE (upper) node
    assert col.size == 1
    q_free[col] += 0.1
    q = c.expand(q_free).reshape(mesh.n_nodes, 9)
    assert q[lo[-1, -1], 2] == pytest.approx(mesh.nodes[lo[-1, -1], 2] + 0.1)
    assert q[up[-1, -1], 2] == mesh.nodes[up[-1, -1], 2]  # TE untouched


# -- the rotation clamp (root_clamp = "rotation", docs/span_convergence.md) -----------------------------
@pytest.mark.parametrize("name", list(MESHES))
def test_rotation_clamp_holds_position_along_gradient_and_normal_slope(name):
    """For any q_free: the clamped nodes keep r and the along-edge gradient at the reference, the
    cross-edge gradient moves only in the surface's tangent plane there (n . r_c = 0), every tie still
    holds; B has full column rank, the reference is reproduced, and restrict inverts expand. Each clamped
    node frees two directions (one where two skins meet at a sharp trailing edge)."""
    from ancf_taichi.geometry.constraints import cross_edge_gradients

    mesh = MESHES[name]
    full = build_constraints(mesh)
    c = build_constraints(mesh, root_clamp="rotation")
    cross = cross_edge_gradients(mesh)
    assert set(cross) == set(int(n) for n in mesh.clamped)
    rng = np.random.default_rng(3)
    qf = rng.standard_normal(c.n_free)
    q = c.expand(qf).reshape(-1, 9)
    X = mesh.nodes
    for nd, off in cross.items():
        along = 3 if off == 6 else 6
        held = [0, 1, 2, along, along + 1, along + 2]
        np.testing.assert_allclose(q[nd, held], X[nd, held], atol=1e-12)
        n = np.cross(X[nd, 3:6], X[nd, 6:9])
        assert abs(q[nd, off:off + 3] @ n) < 1e-10 * np.linalg.norm(n) * np.linalg.norm(q[nd, off:off + 3])
    for tie in mesh.ties:
        for comp in tie.components:
            assert q[tie.node, comp] == pytest.approx(tie.factor * q[tie.master, comp], abs=1e-12)
    assert np.linalg.matrix_rank(c.B.toarray()) == c.n_free
    np.testing.assert_allclose(c.restrict(c.expand(qf)), qf, atol=1e-10)
    np.testing.assert_allclose(c.expand(c.restrict(X.reshape(-1))), X.reshape(-1), atol=1e-12)
    assert full.n_free < c.n_free <= full.n_free + 2 * len(cross)


def test_rotation_clamp_removes_the_root_stiffening_against_calculix():
    """Example 1 (fit 12 x 8 sections), linear tip deflection under gravity against CalculiX's converged
    shell model (C2, 3456 S8R: tip_mid u_z = -1.958 m, docs/validation.md): the paper's full clamp is
    5 % stiff at this mesh (the held r_y forces the span-wise membrane strain to zero at the root);
    the rotation clamp is within 1.5 %. Hinged trailing edge on both sides (that C2 deck's --junction
    hinge); the bonded one against merged decks: tests/test_junction.py."""
    import dataclasses

    from ancf_taichi.config import default_case
    from ancf_taichi.geometry import build_mesh
    from ancf_taichi.model import Model
    from ancf_taichi.solvers.linalg import SPDFactor

    case = default_case()
    mesh = build_mesh(dataclasses.replace(case.geometry, sections=8, section_model="fit", elements_per_skin=12))
    tip = {}
    for clamp in ("full", "rotation"):
        m = Model(mesh, case.material, case.loads, root_clamp=clamp, junction="hinged")
        dq = SPDFactor(m.stiffness(m.q0)).solve(m.external_force(m.q0))
        tip[clamp] = float(m.displacement("tip_mid", m.q0 + dq)[2])
    calculix_c2 = -1.958
    assert tip["full"] / calculix_c2 - 1.0 == pytest.approx(-0.052, abs=0.01)
    assert abs(tip["rotation"] / calculix_c2 - 1.0) < 0.015


def test_blade_cases_default_to_the_rotation_clamp():
    """A blade case that leaves geometry.root_clamp out gets the Kirchhoff clamp (config.root_clamp_of):
    Example 1, fit 12 x 4 sections, bonded trailing edge (the default), linear tip_mid u_z under gravity
    against CalculiX C2 with merged trailing-edge nodes (-1.8774 m, docs/validation.md) within 2.5 %
    (measured -1.7 %; the full clamp is 11.6 % stiff at this mesh). Plates, the paper's reduced-order
    model and rotor cases keep the full clamp, a named clamp wins, and the default case is the paper's
    model with the paper's full clamp."""
    import dataclasses

    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.config import RotorConfig, default_case, root_clamp_of
    from ancf_taichi.solvers.linalg import SPDFactor

    paper = default_case()
    assert paper.geometry.root_clamp == "full" and root_clamp_of(paper) == "full"
    case = paper.replace(geometry=GeometryConfig(section_model="fit", elements_per_skin=12, sections=4))
    assert case.geometry.root_clamp is None and root_clamp_of(case) == "rotation"
    g = case.geometry
    assert root_clamp_of(case.replace(geometry=dataclasses.replace(g, root_clamp="full"))) == "full"
    assert root_clamp_of(case.replace(geometry=dataclasses.replace(g, reduced_order=True))) == "full"
    assert root_clamp_of(case.replace(rotor=RotorConfig(rpm=10.0))) == "full"
    assert root_clamp_of(case.replace(geometry=GeometryConfig(kind="plate"))) == "full"
    m, _ = build_model(case)
    assert m.junction == "bonded"
    dq = SPDFactor(m.stiffness(m.q0)).solve(m.external_force(m.q0))
    calculix_c2_merged = -1.8774
    assert abs(float(m.displacement("tip_mid", m.q0 + dq)[2]) / calculix_c2_merged - 1.0) < 0.025


def test_root_clamp_is_checked():
    from ancf_taichi.errors import InputError

    with pytest.raises(InputError, match="geometry.root_clamp"):
        GeometryConfig(root_clamp="pinned")
