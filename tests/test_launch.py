"""Bound kernel launches (ancf_taichi/launch.py) give the same bits as ordinary kernel calls."""
import numpy as np
import pytest

from ancf_taichi.config import default_case
from ancf_taichi.geometry.blade import blade_mesh


@pytest.fixture(scope="module")
def model(taichi_runtime):
    from ancf_taichi.model import Model

    case = default_case()
    return Model(blade_mesh(case.geometry), case.material, case.loads, case.solver.gauss)


def _perturbed(model, seed):
    rng = np.random.default_rng(seed)
    return model.q0_full + 1e-3 * rng.standard_normal(model.n_dofs)


def test_force_and_tangent_bound_equal_ordinary_calls(model):
    from ancf_taichi.launch import bound_launch_available

    from ancf_taichi.element.thin_plate import ThinPlateKernels

    k = model.kernels
    k_tangent = ThinPlateKernels(model.mesh, model.section, model.gauss, tangent="kernel")
    assert bound_launch_available()  # CPU, Taichi 1.7: the fast path is the one the suite exercises
    for seed in (1, 2, 3):  # several q through the same bound buffers
        q = _perturbed(model, seed)
        f = k.gradient(q)
        assert k._force_launch.bound
        f_ref, We = np.zeros(model.n_dofs), np.zeros(k.n_elem)
        k.launch_force(q, f_ref, We)  # ordinary call, the caller's arrays
        np.testing.assert_array_equal(f, f_ref)
        assert k.strain_energy(q) == float(np.sum(We))
        for scheme in ("forward", "central"):
            Ke = k_tangent.element_tangents(q, scheme)
            Ke_ref = np.zeros_like(Ke)
            rel = k.eps_machine ** (1.0 / 3.0 if scheme == "central" else 0.5)
            k_tangent.launch_tangent(q, Ke_ref, rel, int(scheme == "central"))
            np.testing.assert_array_equal(Ke, Ke_ref)


def test_outputs_are_copies_and_set_material_reaches_bound_launch(model):
    from ancf_taichi.config import MaterialConfig

    k = model.kernels
    q = _perturbed(model, 4)
    f1 = k.gradient(q)
    f2 = k.gradient(_perturbed(model, 5))
    assert not np.array_equal(f1, f2)  # f1 was not overwritten by the second launch
    np.testing.assert_array_equal(f1, k.gradient(q))
    mat = model.material
    stiffer = MaterialConfig(E=2.0 * mat.E, nu=mat.nu, rho=mat.rho, thickness=mat.thickness)
    try:
        k.set_material(stiffer)
        np.testing.assert_allclose(k.gradient(q), 2.0 * f1, rtol=1e-12, atol=1e-12 * np.abs(f1).max())
    finally:
        k.set_material(mat)
    np.testing.assert_array_equal(k.gradient(q), f1)


def test_switched_off_bound_launch_is_an_ordinary_call(model, monkeypatch):
    from ancf_taichi.element.thin_plate import ThinPlateKernels
    from ancf_taichi.launch import ENV_SWITCH

    q = _perturbed(model, 6)
    monkeypatch.setenv(ENV_SWITCH, "0")
    k_off = ThinPlateKernels(model.mesh, model.material, model.gauss)
    assert not k_off.host_arrays
    f_off = k_off.gradient(q)
    assert not k_off._force_launch.bound
    np.testing.assert_array_equal(f_off, model.kernels.gradient(q))


def test_compact_and_unrolled_kernels_agree(model):
    """The two kernel variants (run-time or unrolled loops over the nodal vectors) are the same sums."""
    from ancf_taichi.element.thin_plate import ThinPlateKernels

    q = _perturbed(model, 7)
    compact = ThinPlateKernels(model.mesh, model.section, model.gauss, unroll=False, tangent="kernel")
    unrolled = ThinPlateKernels(model.mesh, model.section, model.gauss, unroll=True, tangent="kernel")
    assert model.kernels.unroll is False  # 6 elements: below UNROLL_MIN_ELEMENTS
    f_c, f_u = compact.gradient(q), unrolled.gradient(q)
    np.testing.assert_allclose(f_c, f_u, rtol=0, atol=1e-12 * np.abs(f_u).max())
    assert compact.strain_energy(q) == pytest.approx(unrolled.strain_energy(q), rel=1e-13)
    for scheme in ("forward", "central"):
        K_c, K_u = compact.element_tangents(q, scheme), unrolled.element_tangents(q, scheme)
        np.testing.assert_allclose(K_c, K_u, rtol=0, atol=1e-9 * np.abs(K_u).max())


def test_junction_kernels_one_thread_and_parallel_agree(model):
    """The bonded-junction kernels give the same element forces and tangents on one thread (few
    junction elements) and in parallel (many)."""
    from ancf_taichi.element.junction import BondedJunctions

    q = _perturbed(model, 8)
    term = BondedJunctions(model.mesh, stiffness=model.junction_term.k, tangent="kernel")
    parallel = BondedJunctions(model.mesh, stiffness=term.k, tangent="kernel")
    parallel.serial = False  # rebind the launches as a large model would make them
    from ancf_taichi.element.junction import junction_force_kernel
    from ancf_taichi.launch import BoundLaunch

    p = parallel
    p._force_launch = BoundLaunch(junction_force_kernel, p._q, p.dofs, p.tab, p.tsel, p.ref, p.k, p._fe,
                                  p._We, False)
    assert term.serial
    np.testing.assert_array_equal(parallel.gradient(q), term.gradient(q))
    p._tangent_launch = None
    Ks = term.element_tangents(q)
    p.element_tangents(q)  # makes its tangent launch with serial = False
    np.testing.assert_array_equal(p.element_tangents(q), Ks)


@pytest.mark.parametrize("scheme", ["forward", "central"])
def test_tangent_from_perturbed_copies_agrees_with_the_tangent_kernel(model, scheme):
    """element/perturbed_copies.py: the plate's element tangents by the force kernel on perturbed copies
    (the small models' default) against the tangent kernel, the same differences of the same element
    force (to their round-off: the copies recompute the interpolation of q + h, the kernel perturbs the
    interpolants); a new section reaches the copies' repeated stiffness."""
    from ancf_taichi.config import MaterialConfig
    from ancf_taichi.element.thin_plate import ThinPlateKernels

    q = _perturbed(model, 9)
    copies = ThinPlateKernels(model.mesh, model.section, model.gauss, tangent="copies")
    kernel = ThinPlateKernels(model.mesh, model.section, model.gauss, tangent="kernel")
    assert model.kernels.tangent == "copies"  # 6 elements: the default below COPIES_TANGENT_BELOW
    K_c, K_k = copies.element_tangents(q, scheme), kernel.element_tangents(q, scheme)
    tol = 1e-8 if scheme == "forward" else 1e-11
    np.testing.assert_allclose(K_c, K_k, rtol=0, atol=tol * np.abs(K_k).max())
    mat = model.material
    stiffer = MaterialConfig(E=2.0 * mat.E, nu=mat.nu, rho=mat.rho, thickness=mat.thickness)
    copies.set_material(stiffer)
    np.testing.assert_allclose(copies.element_tangents(q, scheme), 2.0 * K_k, rtol=0,
                               atol=2.0 * tol * np.abs(K_k).max())


def test_junction_tangent_from_perturbed_copies_agrees_with_its_kernel(model):
    from ancf_taichi.element.junction import BondedJunctions

    q = _perturbed(model, 10)
    k = model.junction_term.k
    copies = BondedJunctions(model.mesh, stiffness=k, tangent="copies")
    kernel = BondedJunctions(model.mesh, stiffness=k, tangent="kernel")
    assert model.junction_term.tangent == "copies"
    K_k = kernel.element_tangents(q)
    np.testing.assert_allclose(copies.element_tangents(q), K_k, rtol=0, atol=1e-10 * np.abs(K_k).max())
    copies.set_stiffness(3.0 * k)  # reaches the copies' repeated k
    np.testing.assert_allclose(copies.element_tangents(q), 3.0 * K_k, rtol=0, atol=3e-10 * np.abs(K_k).max())
