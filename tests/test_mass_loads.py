"""Constant mass matrix and external loads (model.mass_matrix, loads/; paper Eqs 28-30, 36, 37).

References: exact areas and moments of inertia of rectangles, cylinder and sphere patches, the total
weight, the resultant and moment of point and uniformly distributed edge forces, all in closed form.
"""
import numpy as np
import pytest

from ancf_taichi.config import EdgeLoad, LoadsConfig, MaterialConfig, PointLoad
from ancf_taichi.geometry.plate import plate_mesh
from ancf_taichi.loads.concentrated import edge_force, edge_length, point_force
from ancf_taichi.loads.gravity import Gravity, gravity_force
from ancf_taichi.model import Model, mass_matrix

RHO, T = 1200.0, 0.015
RNG = np.random.default_rng(3)


def translation(mesh, v):
    """Full-coordinate velocity of a rigid translation v: positions v, gradients 0."""
    out = np.zeros((mesh.n_nodes, 3, 3))
    out[:, 0, :] = v
    return out.reshape(-1)


def rotation_rate(mesh, w):
    """Full-coordinate velocity of a rigid rotation rate w about the origin: w x r, w x r_x, w x r_y."""
    return np.cross(w, mesh.nodes.reshape(-1, 3, 3)).reshape(-1)


def test_flat_plate_mass_and_inertia_exact():
    L, W = 1.3, 0.4
    mesh = plate_mesh(L, W, 3, 2, clamp="none")
    M = mass_matrix(mesh, RHO * T)
    m = RHO * T * L * W
    for v in np.eye(3):
        u = translation(mesh, v)
        assert u @ M @ u == pytest.approx(m, rel=1e-13)
    # rotation about z through the corner: I_zz = m (L^2 + W^2) / 3
    u = rotation_rate(mesh, [0, 0, 1.0])
    assert u @ M @ u == pytest.approx(m * (L**2 + W**2) / 3, rel=1e-13)
    # about x: I_xx = m W^2 / 3 (plate in z = 0)
    u = rotation_rate(mesh, [1.0, 0, 0])
    assert u @ M @ u == pytest.approx(m * W**2 / 3, rel=1e-13)
    # a rotated, shifted plate: the same mass
    mesh2 = plate_mesh(L, W, 3, 2, origin=(1, 2, 3), rotation_deg=(30, -40, 70), clamp="none")
    u = translation(mesh2, [0.3, -0.4, 0.5])
    assert u @ mass_matrix(mesh2, RHO * T) @ u == pytest.approx(m * 0.5, rel=1e-12)


def test_mass_symmetric_positive_definite(geom):
    mesh = geom.sphere(2.0, 0.6, 0.3, 0.4, 3, 2)
    M = mass_matrix(mesh, RHO * T).toarray()
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-15 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0
    np.linalg.cholesky(M)


def test_cylinder_patch_mass_converges_to_exact_area(geom):
    R, L, W = 1.0, 0.5 * np.pi, 0.3  # a quarter cylinder: area R * theta * W
    errors = []
    for nx in (2, 4):
        mesh = geom.cylinder(R, L, W, nx, 1)
        u = translation(mesh, [1.0, 0, 0])
        mass = u @ mass_matrix(mesh, RHO * T) @ u
        errors.append(abs(mass / (RHO * T * R * L * W) - 1))
    assert errors[1] < 1e-4
    assert errors[0] / errors[1] > 10  # the Hermite geometry error falls like h^4


def test_sphere_patch_area(geom):
    R, dphi, lat0, dlat = 2.0, 0.6, 0.3, 0.4
    mesh = geom.sphere(R, dphi, lat0, dlat, 6, 4)
    u = translation(mesh, [0, 0, 1.0])
    area = R**2 * dphi * (np.sin(lat0 + dlat) - np.sin(lat0))
    assert u @ mass_matrix(mesh, RHO * T) @ u == pytest.approx(RHO * T * area, rel=1e-5)


@pytest.mark.parametrize("surface", ["flat", "sphere"])
def test_gravity_is_the_weight_and_mass_consistent(geom, surface):
    mesh = (plate_mesh(1.0, 0.5, 2, 2, rotation_deg=(10, 20, 30), clamp="none") if surface == "flat"
            else geom.sphere(2.0, 0.6, 0.3, 0.4, 3, 2))
    g = np.array([1.0, -2.0, -9.81])
    Q = gravity_force(mesh, RHO * T, g)
    M = mass_matrix(mesh, RHO * T)
    mass = translation(mesh, [1.0, 0, 0]) @ M @ translation(mesh, [1.0, 0, 0])
    if surface == "flat":
        assert mass == pytest.approx(RHO * T * 0.5, rel=1e-13)
    # the resultant of the position coordinates is the weight
    np.testing.assert_allclose(Q.reshape(-1, 3, 3)[:, 0, :].sum(axis=0), mass * g, rtol=1e-12)
    # and Q_g = M a_g for the uniform acceleration field (same rule, partition of unity)
    np.testing.assert_allclose(Q, M @ translation(mesh, g), rtol=0, atol=1e-12 * np.abs(Q).max())


def test_point_force_resultant_and_moment():
    mesh = plate_mesh(1.0, 0.3, 3, 3, origin=(0.5, 0, 1), rotation_deg=(0, 25, 40))
    F = np.array([0.3, -1.2, 2.0])
    for name in ("tip_mid", "tip_corner_0", "tip_corner_1"):
        Q = point_force(mesh, name, F)
        np.testing.assert_allclose(Q.reshape(-1, 3, 3)[:, 0, :].sum(axis=0), F, rtol=1e-13)
        elem, x, y = mesh.points[name]
        rot = mesh.info["rotation"]
        # where the point is, in closed form: origin + rot (X, Y, 0)
        X = 2 * mesh.size[0, 0] + x
        Y = (elem % 3) * mesh.size[0, 1] + y
        r_p = mesh.info["origin"] + rot @ np.array([X, Y, 0.0])
        w = RNG.standard_normal(3)
        assert Q @ rotation_rate(mesh, w) == pytest.approx(F @ np.cross(w, r_p), rel=1e-12)
    with pytest.raises(Exception, match="tip_le"):
        point_force(mesh, "tip_le", F)


def test_edge_load_straight_and_curved(geom):
    F = np.array([0.0, 1.0, -3.0])
    # straight edge: the resultant acts at the edge's midpoint
    mesh = plate_mesh(1.0, 0.6, 2, 3, rotation_deg=(15, 0, -30))
    Q = edge_force(mesh, "x_max", F)
    np.testing.assert_allclose(Q.reshape(-1, 3, 3)[:, 0, :].sum(axis=0), F, rtol=1e-13)
    mid = mesh.info["rotation"] @ np.array([1.0, 0.3, 0.0])
    w = RNG.standard_normal(3)
    assert Q @ rotation_rate(mesh, w) == pytest.approx(F @ np.cross(w, mid), rel=1e-12)
    assert edge_length(mesh, "x_max") == pytest.approx(0.6, rel=1e-14)
    # curved edge: a circular arc of radius R, angle theta; uniform per arc length -> arc centroid
    R, theta, W = 1.0, 0.5 * np.pi, 0.3
    mesh = geom.cylinder(R, R * theta, W, 6, 1)
    Q = edge_force(mesh, "y_max", F)
    assert edge_length(mesh, "y_max") == pytest.approx(R * theta, rel=1e-5)
    c = np.array([R * (1 - np.cos(theta)) / theta, W, R * (1 - np.sin(theta) / theta)])
    assert Q @ rotation_rate(mesh, w) == pytest.approx(F @ np.cross(w, c), rel=1e-4)
    with pytest.raises(Exception, match="edge"):
        edge_force(mesh, "leading", F)


@pytest.mark.usefixtures("taichi_runtime")
def test_model_sums_loads_and_calls_the_hook():
    mesh = plate_mesh(1.0, 0.2, 2, 1)
    mat = MaterialConfig(E=1e9, nu=0.3, rho=RHO, thickness=T)
    loads = LoadsConfig(gravity=(0, 0, -9.81), point=(PointLoad("tip_mid", (0, 0, 5.0)),),
                        edge=(EdgeLoad("x_max", (1.0, 0, 0)),))
    m = Model(mesh, mat, loads)
    expect = (gravity_force(mesh, RHO * T, (0, 0, -9.81)) + point_force(mesh, "tip_mid", (0, 0, 5.0))
              + edge_force(mesh, "x_max", (1.0, 0, 0)))
    np.testing.assert_allclose(m.external_force(m.q0, 0.0), m.constraints.reduce_vector(expect), atol=1e-14)
    assert m.total_mass == pytest.approx(RHO * T * 0.2, rel=1e-13)
    assert m.mass().shape == (m.n, m.n)
    np.linalg.cholesky(m.mass().toarray())

    seen = []

    class Probe:
        def force(self, model, q, t):
            seen.append((q.shape, t))
            return np.full(model.n_dofs, t)

    m.add_load(Probe())
    out = m.external_force(m.q0, 2.0)
    assert seen == [((m.n_dofs,), 2.0)]  # full coordinates and the time
    np.testing.assert_allclose(out, m.constraints.reduce_vector(expect + 2.0), atol=1e-12)
    # time-dependent gravity as a load object: g(t) = t * (0, 0, -9.81)
    m.loads.clear()
    m.add_load(Gravity(lambda t: (0.0, 0.0, -9.81 * t)))
    np.testing.assert_allclose(m.external_force_full(m.q0_full, 1.0),
                               expect + gravity_force(mesh, RHO * T, (0, 0, -9.81)), atol=1e-12)


@pytest.mark.usefixtures("taichi_runtime")
def test_mass_factor_is_kept_while_the_mass_matrix_is():
    """Model.mass_factor: the same factor for every integration, solving M a = b as a dense solve does; a
    new section (another density) gives a new factor of the new M."""
    from ancf_taichi.element.constitutive import section_of_material
    from ancf_taichi.solvers.integration import mass_factor

    mesh = plate_mesh(1.0, 0.2, 6, 1)
    mat = MaterialConfig(E=1e9, nu=0.3, rho=RHO, thickness=T)
    m = Model(mesh, mat)
    F = m.mass_factor()
    assert mass_factor(m, m.mass()) is F is m.mass_factor()
    b = RNG.standard_normal(m.n)
    np.testing.assert_allclose(F.solve(b), np.linalg.solve(m.mass().toarray(), b), rtol=1e-9)
    m.set_section(section_of_material(mesh.n_elements, MaterialConfig(E=1e9, nu=0.3, rho=3 * RHO, thickness=T)))
    G = m.mass_factor()
    assert G is not F
    np.testing.assert_allclose(G.solve(b), F.solve(b) / 3.0, rtol=1e-9)
