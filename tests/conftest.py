"""Test session set-up: Taichi is initialised once (CPU, f64) by the session fixture ``taichi_runtime``.

Tests that build models use it (``pytestmark = pytest.mark.usefixtures("taichi_runtime")``); pure numpy
tests do not, so they never pay for Taichi. ``ti_init()`` does the same for module-level helpers.
"""
import os

import pytest

# keep the suite within two cores' budget and reproducible
os.environ.setdefault("OMP_NUM_THREADS", "2")


def ti_init():
    from ancf_taichi.runtime import init_taichi

    return init_taichi("cpu", "f64", cpu_max_num_threads=2)


@pytest.fixture(scope="session")
def taichi_runtime():
    return ti_init()


# -- curved reference meshes mapped from plate nodes (analytic surfaces, exact nodal gradients) ------------
def _mapped(mesh, fun):
    """A copy of a plate mesh (built in its own frame, no rotation) with every node mapped through
    fun(X, Y) -> (r, r_X, r_Y), X, Y the plate coordinates (the elements' x, y)."""
    import dataclasses

    import numpy as np

    X, Y = mesh.nodes[:, 0], mesh.nodes[:, 1]
    r, rx, ry = fun(X, Y)
    nodes = np.concatenate([np.stack(r, -1), np.stack(rx, -1), np.stack(ry, -1)], axis=1)
    return dataclasses.replace(mesh, nodes=nodes)


def cylinder_mesh(radius, length, width, nx, ny, clamp="none"):
    """Cylindrical patch: arc length X along the circumference (angle length / radius), Y along the axis.
    Area = length * width exactly (radius * theta * axial length)."""
    import numpy as np

    from ancf_taichi.geometry.plate import plate_mesh

    def fun(X, Y):
        p = X / radius
        z0 = np.zeros_like(X)
        return ((radius * np.sin(p), Y, radius * (1 - np.cos(p))), (np.cos(p), z0, np.sin(p)),
                (z0, z0 + 1.0, z0))

    return _mapped(plate_mesh(length, width, nx, ny, clamp=clamp), fun)


def sphere_mesh(radius, dphi, lat0, dlat, nx, ny):
    """Spherical patch, longitude phi = X / radius in [0, dphi], latitude lat0 + Y / radius: doubly curved
    with a non-unit metric (|r_x| = cos(lat)). Area = radius^2 dphi (sin(lat0 + dlat) - sin(lat0))."""
    import numpy as np

    from ancf_taichi.geometry.plate import plate_mesh

    def fun(X, Y):
        p, t = X / radius, lat0 + Y / radius
        ct, st, cp, sp = np.cos(t), np.sin(t), np.cos(p), np.sin(p)
        return ((radius * ct * cp, radius * ct * sp, radius * st), (-ct * sp, ct * cp, 0 * p),
                (-st * cp, -st * sp, ct))

    return _mapped(plate_mesh(radius * dphi, radius * dlat, nx, ny, clamp="none"), fun)


def saddle_mesh(length, width, nx, ny, c=(0.3, -0.2, 0.25)):
    """Doubly curved, twisted graph surface z = c0 X^2 + c1 Y^2 + c2 X Y (B_xy != 0)."""
    import numpy as np

    from ancf_taichi.geometry.plate import plate_mesh

    def fun(X, Y):
        z0 = np.zeros_like(X)
        z = c[0] * X**2 + c[1] * Y**2 + c[2] * X * Y
        return ((X, Y, z), (z0 + 1, z0, 2 * c[0] * X + c[2] * Y), (z0, z0 + 1, 2 * c[1] * Y + c[2] * X))

    return _mapped(plate_mesh(length, width, nx, ny, clamp="none"), fun)


def rigid_motion(q_full, rotation, translation):
    """Full coordinates after a finite rigid motion: positions R r + c, gradients R r_x, R r_y."""
    import numpy as np

    v = np.asarray(q_full).reshape(-1, 3, 3) @ rotation.T
    v[:, 0, :] += translation
    return v.reshape(-1)


def rotation(axis, angle):
    import numpy as np

    k = np.asarray(axis, float) / np.linalg.norm(axis)
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * Kx + (1 - np.cos(angle)) * Kx @ Kx


@pytest.fixture(scope="session")
def geom():
    """Builders of the curved test meshes and rigid motions (see the functions above)."""
    import types

    return types.SimpleNamespace(cylinder=cylinder_mesh, sphere=sphere_mesh, saddle=saddle_mesh,
                                 rigid_motion=rigid_motion, rotation=rotation)


def uniform_blade(EI_flap, EI_edge, GA_flap=1e12, GA_edge=1e12, m=2.0, L=20.0, twist_deg=0.0):
    """A fake windIO blade description carrying only what the cross-check beams read: the 6x6 diagonal
    (K11, K22 shear, K44 edgewise, K55 flapwise bending), the mass per length and the twist."""
    from types import SimpleNamespace

    import numpy as np

    from ancf_taichi.geometry.windio_blade import Distribution, ElasticProperties

    K = np.zeros((2, 6, 6))
    for i, v in enumerate([GA_flap, GA_edge, 1e12, EI_edge, EI_flap, 1e12]):
        K[:, i, i] = v
    g = np.array([0.0, 1.0])
    z = np.zeros(2)
    ep = ElasticProperties(g, K, g, np.full(2, m), z, z, z, z, z, z)
    return SimpleNamespace(elastic=ep, length=L, twist=Distribution(g, np.full(2, twist_deg)),
                           turbine="uniform", source="")
