"""Elastic forces, strain energy and tangent of the ANCF thin-plate element (thin_plate.py, model.py;
paper Eqs 31-35 with the deviations of docs/theory.md).

Each reference is independent of the code under test: invariance under finite rigid motions (exact
zero), finite differences of the energy and of the force, closed-form energies of uniform stretch and
pure bending, and Euler-Bernoulli cantilever deflections.
"""
import numpy as np
import pytest
import scipy.sparse.linalg as spla

from ancf_taichi.config import LoadsConfig, MaterialConfig, PointLoad
from ancf_taichi.geometry.mesh import Tie
from ancf_taichi.geometry.plate import plate_mesh
from ancf_taichi.loads.concentrated import edge_force
from ancf_taichi.loads.gravity import gravity_force
from ancf_taichi.model import Model

pytestmark = pytest.mark.usefixtures("taichi_runtime")

MAT = MaterialConfig(E=2.0e9, nu=0.3, rho=1200.0, thickness=0.01)
RNG = np.random.default_rng(7)


@pytest.fixture(scope="module")
def models(geom):
    """Flat, cylindrical, spherical and saddle-shaped reference meshes (no constraints)."""
    return {
        "flat": Model(plate_mesh(1.0, 0.5, 8, 2, clamp="none"), MAT),
        "cylinder": Model(geom.cylinder(1.0, 1.0, 0.5, 8, 2), MAT),
        "sphere": Model(geom.sphere(2.0, 0.6, 0.3, 0.4, 3, 2), MAT, gauss=5),
        "saddle": Model(geom.saddle(0.8, 0.6, 2, 2), MAT),
    }


def typical_force(model):
    """|Q_k| under a uniform 0.1 % stretch of the reference (the scale the rigid-motion residual is
    compared with)."""
    q = model.q0_full.copy().reshape(-1, 3, 3)
    q *= 1.001
    return np.abs(model.elastic_force_full(q.reshape(-1))).max()


@pytest.mark.parametrize("name", ["flat", "cylinder", "sphere", "saddle"])
def test_zero_force_in_reference_and_under_finite_rigid_motion(models, geom, name):
    m = models[name]
    scale = typical_force(m)
    assert scale > 0
    assert np.abs(m.elastic_force_full(m.q0_full)).max() <= 1e-12 * scale
    U_typ = m.kernels.strain_energy((m.q0_full.reshape(-1, 3, 3) * 1.001).reshape(-1))
    assert abs(m.kernels.strain_energy(m.q0_full)) < 1e-20 * U_typ
    R = geom.rotation([0.3, -1.0, 0.7], 1.9)  # about 109 degrees
    q = geom.rigid_motion(m.q0_full, R, np.array([3.0, -2.0, 5.0]))
    assert np.abs(m.elastic_force_full(q)).max() < 1e-9 * scale
    assert abs(m.kernels.strain_energy(q)) < 1e-12 * U_typ


def deformed(model, amplitude=0.02):
    """A smooth large deformation plus noise: a bend about y, a twist and random nodal perturbations."""
    q = model.q0_full.reshape(-1, 3, 3).copy()
    x = q[:, 0, 0] - q[:, 0, 0].min()
    q[:, 0, 2] += 0.2 * x**2
    q[:, 1, 2] += 0.4 * x
    q += amplitude * RNG.standard_normal(q.shape)
    return q.reshape(-1)


@pytest.mark.parametrize("name", ["flat", "sphere"])
def test_force_is_minus_energy_gradient(models, name):
    m = models[name]
    q = deformed(m)
    Q = m.elastic_force_full(q)
    h = 1e-6
    for j in RNG.choice(m.n_dofs, 12, replace=False):
        qp, qm = q.copy(), q.copy()
        qp[j] += h
        qm[j] -= h
        dU = (m.kernels.strain_energy(qp) - m.kernels.strain_energy(qm)) / (2 * h)
        assert abs(-Q[j] - dU) < 1e-6 * np.abs(Q).max(), j


@pytest.mark.parametrize("scheme, tol", [("central", 1e-7), ("forward", 1e-5)])
def test_element_fd_tangent_matches_global_fd_of_force(models, scheme, tol):
    m = models["sphere"]
    q = deformed(m, 0.01)
    Ke = m.kernels.element_tangents(q, scheme)
    from ancf_taichi.element.assembly import TangentAssembler

    K = TangentAssembler(m.mesh.element_dofs(), m.n_dofs).assemble(Ke).toarray()
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())
    h = 1e-6
    for j in RNG.choice(m.n_dofs, 10, replace=False):
        qp, qm = q.copy(), q.copy()
        qp[j] += h
        qm[j] -= h
        col = -(m.elastic_force_full(qp) - m.elastic_force_full(qm)) / (2 * h)
        assert np.abs(K[:, j] - col).max() < tol * np.abs(col).max(), (j, np.abs(K[:, j] - col).max())


def test_reduced_stiffness_is_BT_K_B_with_ties():
    """The direct free-coordinate assembly equals B^T K B for a B with clamps, ties and a factor -1 (the
    ties are arbitrary, not geometric: only the algebra of B is under test)."""
    mesh = plate_mesh(0.6, 0.3, 3, 2, clamp="x_min")
    import dataclasses

    mesh = dataclasses.replace(mesh, ties=(Tie(node=11, master=8, components=(0, 1, 2), factor=1.0),
                                           Tie(node=10, master=7, components=(5,), factor=-1.0)))
    m = Model(mesh, MAT)
    q = m.q0 + 1e-3 * RNG.standard_normal(m.n)
    B = m.constraints.B
    Kr = m.stiffness(q).toarray()
    Kf = m.stiffness_full(m.expand(q))
    np.testing.assert_allclose(Kr, (B.T @ Kf @ B).toarray(), rtol=0, atol=1e-9 * np.abs(Kr).max())
    np.testing.assert_allclose(m.elastic_force(q), B.T @ m.elastic_force_full(m.expand(q)), atol=1e-9)


def test_uniform_stretch_energy_flat_and_cylinder(models):
    """Green-Lagrange stretch lambda along one direction, the other held: U = t/2 E/(1-nu^2) e^2 A,
    e = (lambda^2 - 1)/2, for any lambda (exact on the flat plate; within the Hermite geometric error on
    the cylinder, stretched along its axis)."""
    lam, t, Ebar = 1.3, MAT.thickness, MAT.E / (1 - MAT.nu**2)
    e = 0.5 * (lam**2 - 1)
    U = 0.5 * t * Ebar * e**2 * 0.5  # area 1 x 0.5
    m = models["flat"]
    q = m.q0_full.reshape(-1, 3, 3).copy()
    q[:, 0, 0] *= lam
    q[:, 1, 0] *= lam
    assert m.kernels.strain_energy(q.reshape(-1)) == pytest.approx(U, rel=1e-12)
    m = models["cylinder"]
    q = m.q0_full.reshape(-1, 3, 3).copy()
    q[:, 0, 1] *= lam  # axial position
    q[:, 2, 1] *= lam  # axial gradient r_y
    assert m.kernels.strain_energy(q.reshape(-1)) == pytest.approx(U, rel=1e-4)


def test_pure_bending_energy_flat_to_cylinder_and_back(models):
    """Inextensional bending between a flat strip and a cylinder of radius rho = 1:
    U = D/2 (1/rho)^2 A, D = E t^3 / (12 (1 - nu^2)), in both directions (curvature change +-1/rho)."""
    D = MAT.E * MAT.thickness**3 / (12 * (1 - MAT.nu**2))
    U = 0.5 * D * 1.0 * 0.5
    flat, cyl = models["flat"], models["cylinder"]
    # the same plate nodes: flat reference -> cylinder configuration, and cylinder reference -> flat
    assert flat.kernels.strain_energy(cyl.q0_full) == pytest.approx(U, rel=2e-3)
    assert cyl.kernels.strain_energy(flat.q0_full) == pytest.approx(U, rel=2e-3)


def test_energy_does_not_depend_on_the_parametrisation_speed():
    """The same strip, its element x running at speed |R_x| = 1/2 (x = 2 s, s the arc length): stretch
    and bending energies are those of the physical surface. This fails for a Cartesian elasticity matrix
    (A^ab ignored) and for Eq. 35's n . r_ab / |n|^3 (bending energy off by |n|^-4 = 16)."""
    import dataclasses

    rho, W, S = 1.0, 0.5, 1.0  # bending radius, width, arc length
    base = plate_mesh(2 * S, W, 8, 2, clamp="none")  # x in [0, 2 S]
    X, Y = base.nodes[:, 0], base.nodes[:, 1]
    s, z0 = X / 2, np.zeros_like(X)
    flat = np.stack([s, Y, z0, z0 + 0.5, z0, z0, z0, z0 + 1, z0], axis=1)
    p = s / rho
    bent = np.stack([rho * np.sin(p), Y, rho * (1 - np.cos(p)), 0.5 * np.cos(p), z0, 0.5 * np.sin(p),
                     z0, z0 + 1, z0], axis=1)
    m = Model(dataclasses.replace(base, nodes=flat), MAT)
    D = MAT.E * MAT.thickness**3 / (12 * (1 - MAT.nu**2))
    assert m.kernels.strain_energy(bent.reshape(-1)) == pytest.approx(0.5 * D / rho**2 * S * W, rel=2e-3)
    lam, Ebar = 1.2, MAT.E / (1 - MAT.nu**2)
    stretched = flat.copy()
    stretched[:, [0, 3]] *= lam
    U = 0.5 * MAT.thickness * Ebar * (0.5 * (lam**2 - 1)) ** 2 * S * W
    assert m.kernels.strain_energy(stretched.reshape(-1)) == pytest.approx(U, rel=1e-12)


def test_kernels_compile_once_for_every_mesh_and_material(models):
    """One compiled instance of each element kernel serves every mesh size and material.

    The kernels take all per-mesh data as ndarray arguments; Taichi keeps one compiled kernel per
    distinct argument signature (``compiled_kernels``), so a second, larger mesh with another material
    must reuse the instance the first one compiled. The Gauss rule is the one compile-time parameter
    (the point loop's trip count, which LLVM must know to keep the loop scalar and fast: with a run-time
    trip count it vectorised the loop and the force ran 2.7x slower). (The compile *times* are measured in
    benchmarks/compile_once.py, not here.)
    """
    from ancf_taichi.element import thin_plate

    kernels = (thin_plate.force_gather, thin_plate.tangent_columns)

    def counts():
        return [len(k._primal.compiled_kernels) for k in kernels]

    def tangent_kernel(model, q_full):  # small models take the perturbed copies: the kernel, forced
        k = thin_plate.ThinPlateKernels(model.mesh, model.section, model.gauss, tangent="kernel")
        k.element_tangents(q_full)

    m = models["flat"]
    m.stiffness_full(deformed(m))
    m.elastic_force_full(deformed(m))
    tangent_kernel(m, deformed(m))
    before = counts()
    assert min(before) >= 1
    steel = MaterialConfig(E=7e10, nu=0.3, rho=2700.0, thickness=0.01)
    other = Model(plate_mesh(2.0, 0.7, 5, 3, clamp="x_min"), steel, gauss=m.gauss)
    other.stiffness(other.q0 + 1e-3)
    other.elastic_force(other.q0 + 1e-3)
    tangent_kernel(other, other.q0_full + 1e-3)
    assert other.kernels.unroll == m.kernels.unroll  # both below UNROLL_MIN_ELEMENTS: the same variant
    assert counts() == before



# -- linear cantilever strip against Euler-Bernoulli ---------------------------------------------------
L, WIDTH, T, E = 1.0, 0.1, 0.01, 1.0e9
EI = E * WIDTH * T**3 / 12


@pytest.fixture(scope="module")
def strip():
    mat = MaterialConfig(E=E, nu=0.0, rho=1000.0, thickness=T)
    loads = LoadsConfig(point=(PointLoad("tip_mid", (0.0, 0.0, 1e-2)),))
    return Model(plate_mesh(L, WIDTH, 4, 2), mat, loads)


def _solve(m, Q_full):
    return m.q0 + spla.spsolve(m.stiffness(m.q0).tocsc(), m.constraints.reduce_vector(Q_full))


def test_cantilever_tip_point_load(strip):
    P = 1e-2
    q = _solve(strip, strip.external_force_full(strip.q0_full))
    w = strip.displacement("tip_mid", q)[2]
    assert w == pytest.approx(P * L**3 / (3 * EI), rel=1e-2)
    K0 = strip.stiffness(strip.q0).toarray()
    assert np.all(np.linalg.eigvalsh(K0) > 0)  # clamped: no rigid-body modes left
    # a few Newton steps to the nonlinear equilibrium; there the support carries the load exactly,
    # reaction = -P e_z (the linear solution is not in equilibrium: its second-order stretch loads the
    # stiff membrane)
    # (the residual floor, about eps |q| E t / a = 2e-9 N here, is the resolution of absolute coordinates)
    Qe = strip.external_force(q, 0.0)
    for _ in range(4):
        q = q + spla.spsolve(strip.stiffness(q).tocsc(), strip.elastic_force(q) + Qe)
    assert np.abs(strip.elastic_force(q) + Qe).max() < 1e-6 * P
    np.testing.assert_allclose(strip.root_reaction(q), [0, 0, -P], rtol=0, atol=1e-6 * P)
    assert strip.displacement("tip_mid", q)[2] == pytest.approx(w, rel=1e-3)  # nearly linear


def test_cantilever_tip_edge_load(strip):
    P = 1e-2
    q = _solve(strip, edge_force(strip.mesh, "x_max", (0.0, 0.0, P)))
    w = strip.displacement("tip_mid", q)[2]
    assert w == pytest.approx(P * L**3 / (3 * EI), rel=1e-2)


def test_cantilever_self_weight(strip):
    g = -9.81
    Q = gravity_force(strip.mesh, 1000.0 * T, (0.0, 0.0, g))
    q = _solve(strip, Q)
    w = strip.displacement("tip_mid", q)[2]
    load = 1000.0 * T * WIDTH * g  # N/m
    assert w == pytest.approx(load * L**4 / (8 * EI), rel=1e-2)


def test_large_deflection_cantilever_elastica():
    """Geometrically nonlinear tip-loaded cantilever, P L^2 / (E I) = 2 (a dead vertical load): the
    elastica gives tip deflections v / L = 0.49346 and u / L = 0.16064 (Bisshopp and Drucker 1945;
    Mattiasson 1981, Table 1). Load stepping with a plain Newton iteration on the model's tangent."""
    mat = MaterialConfig(E=E, nu=0.0, rho=1000.0, thickness=T)
    P = 2.0 * EI / L**2
    m = Model(plate_mesh(L, WIDTH, 8, 1), mat, LoadsConfig(point=(PointLoad("tip_mid", (0.0, 0.0, P)),)))
    q, Qe = m.q0.copy(), m.external_force(m.q0)
    for lam in np.linspace(0.25, 1.0, 4):
        for _ in range(25):
            r = m.elastic_force(q) + lam * Qe
            dq = spla.spsolve(m.stiffness(q).tocsc(), r)
            q = q + dq
            if np.abs(dq).max() < 1e-10:
                break
        else:
            pytest.fail(f"Newton did not converge at load factor {lam}")
    u = m.displacement("tip_mid", q)
    assert u[2] / L == pytest.approx(0.49346, rel=3e-3)
    assert -u[0] / L == pytest.approx(0.16064, rel=3e-3)
