"""Static solver: linear exact, a hardening spring, and the snap-through of the von Mises truss."""
import numpy as np
import pytest

from ancf_taichi.errors import InputError, SolverError
from ancf_taichi.solvers import DuffingChain, LinearSystem, VonMisesTruss, chain_matrices, solve_static


def test_linear_solve_is_exact():
    M, K = chain_matrices(120, k=3.0e3)
    f = np.linspace(-1.0, 2.0, 120)
    s = LinearSystem(M, K, f)
    exact = np.linalg.solve(K.toarray(), 1.5 * f)
    r = solve_static(s, linear=True, max_load_factor=1.5)
    np.testing.assert_allclose(r.q, exact, rtol=1e-10, atol=1e-12 * np.abs(exact).max())
    assert r.converged and r.tangent_evaluations == 1 and r.load_factor == 1.5
    # Newton with load steps on a linear system: the tangent predictor is already the answer
    r = solve_static(s, load_steps=4, max_load_factor=1.5)
    np.testing.assert_allclose(r.q, exact, rtol=1e-10, atol=1e-12 * np.abs(exact).max())
    np.testing.assert_allclose(r.load_factors, [0.0, 0.375, 0.75, 1.125, 1.5])
    assert r.iterations <= 4


def test_hardening_spring_matches_analytic_equilibrium():
    k1, k3, F = 2.0, 50.0, 30.0
    s = DuffingChain(1, k1=k1, k3=k3, f=F)
    steps = []
    r = solve_static(s, load_steps=5, tolerance=1e-10, on_step=lambda lam, q, info: steps.append(info))
    assert r.converged and r.limit_point is None
    assert len(steps) == r.steps == len(r.path) - 1 >= 5
    for lam, q in r.path:
        roots = np.roots([k3, 0.0, k1, -lam * F])
        u = roots[np.abs(roots.imag) < 1e-9].real.max()
        assert q[0] == pytest.approx(u, rel=1e-9, abs=1e-14)
    assert r.stiffness_parameter[-1] > 10.0  # hardening: S_p grows


def test_chain_with_finite_difference_tangent():
    s = DuffingChain(6, k1=1.0, k3=20.0, f=np.linspace(0.5, 2.0, 6), tangent="fd")
    r = solve_static(s, load_steps=3, tolerance=1e-10)
    assert r.converged
    res = s.elastic_force(r.q) + s.external_force(r.q, 0.0)
    assert np.linalg.norm(res) < 1e-9 * np.linalg.norm(s.external_force(r.q, 0.0))


@pytest.fixture
def truss():
    t = VonMisesTruss(EA=5.0e6, L=1.0, H=0.1)
    t.P = t.limit_load / 0.77  # the limit point sits at lam = 0.77
    return t


def test_newton_detects_the_limit_point(truss):
    r = solve_static(truss, load_steps=10, max_load_factor=1.0)
    assert not r.converged
    assert r.limit_point == pytest.approx(0.77, rel=0.02)
    assert "limit point" in r.reason
    w = r.states()[:, 1]
    assert np.all(w <= truss.limit_deflection * 1.001)  # stayed on the stable branch
    np.testing.assert_allclose(r.load_factors * truss.P, truss.load(w), rtol=1e-7, atol=1e-12 * truss.P)


def test_arc_length_follows_the_snap_through(truss):
    r = solve_static(truss, load_steps=10, max_load_factor=1.0, arc_length=True)
    assert r.converged
    assert r.limit_point == pytest.approx(0.77, rel=0.01)
    lam, Q = r.load_factors, r.states()
    u, w = Q[:, 0], Q[:, 1]
    np.testing.assert_allclose(u, 0.0, atol=1e-12)
    # every converged point lies on the analytic curve P(w), unstable branch included
    np.testing.assert_allclose(lam * truss.P, truss.load(w), rtol=0, atol=1e-7 * truss.limit_load)
    H = truss.H
    assert np.any((w > H) & (w < 2 * H) & (lam < 0))  # the descending branch, past the flat position
    assert not all(r.stable)
    # the end: lam = 1 on the inverted stable branch, the largest root of P(w) = P
    roots = np.roots([1.0, -3 * H, 2 * H * H, -truss.P * truss.L0**3 / truss.EA])
    w_far = roots[np.abs(roots.imag) < 1e-12].real.max()
    assert lam[-1] == pytest.approx(1.0, abs=1e-12)
    assert w[-1] == pytest.approx(w_far, rel=1e-8)
    assert w_far > 2 * H


def test_spherical_arc_length_also_passes(truss):
    r = solve_static(truss, load_steps=10, arc_length=True, psi=1.0)
    assert r.converged and r.limit_point == pytest.approx(0.77, rel=0.01)


class _BrokenSpring(DuffingChain):
    """A linear spring whose force is not finite beyond u = 0.5: no equilibrium at lam = 1."""

    def elastic_force(self, q):
        f = super().elastic_force(q)
        return f if abs(q[0]) <= 0.5 else np.full_like(f, np.nan)


def test_non_convergence_names_the_load_and_residual():
    s = _BrokenSpring(1, k1=1.0, f=1.0)
    with pytest.raises(SolverError, match=r"lam = 0\.5.*residual") as exc:
        solve_static(s, load_steps=4)
    assert exc.value.result.load_factor == pytest.approx(0.5, abs=1e-3)


def test_no_load_and_bad_input():
    s = DuffingChain(2, k1=1.0)
    r = solve_static(s)
    assert r.converged and len(r.path) == 1
    with pytest.raises(InputError):
        solve_static(s, load_steps=0)
    with pytest.raises(InputError):
        solve_static(s, tolerance=-1.0)
    with pytest.raises(InputError):
        solve_static(s, linear=True, arc_length=True)
    with pytest.raises(InputError):
        solve_static(s, max_load_factor=0.0)


def test_config_keys_are_solver_config_fields():
    from ancf_taichi.config import SolverConfig
    from ancf_taichi.solvers.static import CONFIG_KEYS

    cfg = SolverConfig(kind="static", load_steps=3, tolerance=1e-9)
    s = DuffingChain(1, k1=1.0, k3=1.0, f=1.0)
    r = solve_static(s, **{k: getattr(cfg, k) for k in CONFIG_KEYS})
    assert r.converged and r.steps >= 3


def test_equilibrium_is_accepted_at_the_rounding_level_of_a_stiff_far_system():
    """Stiff springs (1e9 N/m) whose coordinates sit 1e4 m from the origin: one ulp of q (1.8e-12 m)
    changes the spring force by about 2e-3 N against a 1 N load, so the relative tolerance 1e-8 asks for
    less than double precision resolves. Newton must stop at the rounding level (solvers/system.py,
    force_rounding) with the analytic displacement K^-1 f, not fail at a small load factor."""
    from ancf_taichi.solvers.system import force_rounding

    M, K = chain_matrices(6, k=1.0e9)
    f = np.ones(6)
    s = LinearSystem(M, K, f, q0=np.full(6, 1.0e4))
    rho = force_rounding(s, s.q0)
    assert 1e-4 < rho < 1e-1  # K ulp(1e4) sqrt(n), the scale that breaks the relative test
    r = solve_static(s, load_steps=4, tolerance=1e-8)
    assert r.converged, r.reason
    u = r.path[-1][1] - s.q0
    u_exact = np.linalg.solve(K.toarray(), f)
    assert np.allclose(u, u_exact, rtol=1e-2, atol=0.0)
    assert r.rounding_level > 1e-8  # reported: the floor decided here


def test_rounding_level_of_an_ordinary_system_leaves_the_relative_test_alone():
    M, K = chain_matrices(6, k=3.0e3)
    s = LinearSystem(M, K, np.ones(6))
    r = solve_static(s, load_steps=2, tolerance=1e-10)
    assert r.converged and r.rounding_level < 1e-14
