"""element/perturbed_copies.py on a field with a closed-form Jacobian (numpy, no kernel): the batch's
coordinates and the difference quotients of its gradients."""
import numpy as np
import pytest

from ancf_taichi.element.perturbed_copies import PerturbedCopies

RNG = np.random.default_rng(5)


def field(m):
    """g(x) = B x + c x^3 with B not symmetric (a transposed quotient would show): Jacobian
    dg_i/dx_j = B_ij + delta_ij 3 c_i x_i^2 (for B symmetric, g is the gradient of a quartic energy)."""
    B = RNG.standard_normal((m, m))
    c = RNG.uniform(0.5, 2.0, m)
    return (lambda x: B @ x + c * x**3), (lambda x: B + np.diag(3.0 * c * x**2))


@pytest.mark.parametrize("scheme, rel, tol", [("forward", 1e-7, 1e-6), ("central", 1e-5, 1e-8)])
def test_jacobians_of_a_cubic_field(scheme, rel, tol):
    n_elem, m, n_full = 3, 5, 12
    index = np.stack([RNG.choice(n_full, m, replace=False) for _ in range(n_elem)])
    scale = RNG.uniform(0.5, 2.0, (n_elem, m))
    grad, hess = field(m)
    q = 10.0 + RNG.standard_normal(n_full)  # |q| ~ 10: the rounding of q + h matters for the step taken
    copies = PerturbedCopies(index, scale, scheme)
    qb = copies.coordinates(q, rel)
    assert qb.shape == (n_elem, copies.n_copies, m) and copies.n_batch == n_elem * copies.n_copies
    moved = (qb != q[index][:, None, :]).sum(axis=2)
    assert moved.max() == 1 and moved.sum() == n_elem * (2 * m if scheme == "central" else m)
    K = copies.hessians(np.apply_along_axis(grad, 2, qb).reshape(copies.n_batch, m))
    for e in range(n_elem):
        H = hess(q[index[e]])
        np.testing.assert_allclose(K[e], H, rtol=0, atol=tol * np.abs(H).max())


def test_repeat_and_bad_arguments():
    copies = PerturbedCopies(np.arange(6).reshape(2, 3), np.ones((2, 3)), "forward")
    np.testing.assert_array_equal(copies.repeat(np.array([1.0, 2.0]))[[0, 3, 4, 7]], [1.0, 1.0, 2.0, 2.0])
    with pytest.raises(ValueError, match="scheme"):
        PerturbedCopies(np.zeros((1, 2), int), np.ones((1, 2)), "backward")
    with pytest.raises(ValueError, match="vanishes"):
        copies.coordinates(np.full(6, 1e20), 1e-8)
