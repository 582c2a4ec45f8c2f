"""HHT-alpha against exact solutions: oscillators, a modal solution, spectral radius, energy, order,
restart, failures and bad input."""
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.special import ellipj, ellipk

from ancf_taichi.errors import InputError, SolverError
from ancf_taichi.solvers import DuffingChain, HHTAlpha, LinearSystem, chain_matrices, output_grid

W = 2.0 * np.pi  # 1 Hz


def sdof(omega=W, m=1.0, f=0.0):
    return LinearSystem(np.array([[m]]), np.array([[m * omega * omega]]), np.array([f]))


def run(integrator, system, q0, v0, t_end, times, **kw):
    out = []
    stats = integrator.integrate(
        system, q0, v0, t_end, times, lambda t, q, v, a: out.append((t, q.copy(), v.copy(), a.copy())), **kw
    )
    t = np.array([o[0] for o in out])
    return t, np.array([o[1] for o in out]), np.array([o[2] for o in out]), stats


def test_undamped_oscillator():
    times = output_grid(0.0, 2.0, 0.01)
    ticks = []
    t, q, v, st = run(HHTAlpha(-0.05, rtol=1e-6, atol=1e-6), sdof(), [1.0], [0.0], 2.0, times,
                      progress=lambda t, h: ticks.append((t, h)))
    assert len(ticks) == st["steps"] and ticks[-1][0] == 2.0
    assert np.all(np.diff([tk[0] for tk in ticks]) > 0)
    np.testing.assert_array_equal(t, times)
    assert np.abs(q[:, 0] - np.cos(W * t)).max() < 2e-3
    assert np.abs(v[:, 0] + W * np.sin(W * t)).max() < 2e-3 * W
    assert st["steps"] > 100 and st["outputs"] == times.size
    # the steps were not forced onto the output grid
    assert st["steps"] != times.size - 1


def test_damped_oscillator():
    zeta = 0.05
    wd = W * np.sqrt(1.0 - zeta**2)
    I = HHTAlpha(-0.1, rtol=1e-6, atol=1e-6, rayleigh=(2.0 * zeta * W, 0.0))
    t, q, _, st = run(I, sdof(), [1.0], [0.0], 3.0, output_grid(0.0, 3.0, 0.02))
    exact = np.exp(-zeta * W * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    assert np.abs(q[:, 0] - exact).max() < 2e-3
    # energy: dissipated by the damper, balance closes
    e0 = 0.5 * W * W
    assert st["damping_dissipation"] > 0.5 * e0
    total = st["kinetic_energy"] + st["strain_energy"] + st["damping_dissipation"]
    assert abs(total + st["numerical_dissipation"] - e0) < 1e-9 * e0


def test_linear_multi_dof_against_modal_solution():
    n = 5
    _, K = chain_matrices(n, k=400.0)
    M = sp.diags(np.linspace(1.0, 2.0, n)).tocsr()
    f = np.array([0.0, 0.0, 0.0, 0.0, 30.0])
    s = LinearSystem(M, K, f)
    q0 = np.zeros(n)
    v0 = np.array([0.0, 1.0, 0.0, -1.0, 0.0])
    lam, phi = sla.eigh(K.toarray(), M.toarray())
    w = np.sqrt(lam)
    qs = np.linalg.solve(K.toarray(), f)
    Mphi = M.toarray() @ phi

    def exact(t):
        c = Mphi.T @ (q0 - qs)
        d = (Mphi.T @ v0) / w
        return qs + phi @ (c * np.cos(w * t) + d * np.sin(w * t))

    t, q, _, st = run(HHTAlpha(-0.05, rtol=1e-7, atol=1e-7), s, q0, v0, 1.0, output_grid(0, 1.0, 0.01))
    ex = np.array([exact(ti) for ti in t])
    assert np.abs(q - ex).max() < 2e-3 * np.abs(ex).max()
    assert st["tangent_evaluations"] == 1  # linear: the tangent is never refreshed


@pytest.mark.parametrize("alpha", [0.0, -0.05, -0.1, -0.2, -0.3])
def test_high_frequency_spectral_radius(alpha):
    """omega h = 1e4: the amplification matrix has a double eigenvalue near -rho_inf, so the amplitude
    goes like n rho^n; rho is measured from the amplitudes at steps 20 and 60."""
    I = HHTAlpha(alpha, fixed_step=True, h_initial=1.0, h_max=1.0)
    w = 1.0e4
    t, q, v, st = run(I, sdof(omega=w), [1.0], [0.0], 60.0, np.arange(61.0))
    amp = np.hypot(q[:, 0], v[:, 0] / w)
    n1, n2 = 20, 60
    if alpha == 0.0:
        rho = (amp[n2] / amp[n1]) ** (1.0 / (n2 - n1))
    else:
        rho = ((amp[n2] / n2) / (amp[n1] / n1)) ** (1.0 / (n2 - n1))
    assert rho == pytest.approx((1 + alpha) / (1 - alpha), rel=1e-3)
    assert st["steps"] == 60


def duffing_exact(t, A, k1, k3):
    """u'' + k1 u + k3 u^3 = 0, u(0) = A, u'(0) = 0: u = A cn(omega t | m)."""
    omega = np.sqrt(k1 + k3 * A * A)
    m = k3 * A * A / (2.0 * omega * omega)
    return A * ellipj(omega * t, m)[1], 4.0 * ellipk(m) / omega


def test_energy_conserved_with_alpha_zero_linear_adaptive():
    """The trapezoidal rule conserves T + U of a linear system exactly, whatever the step sequence."""
    st = HHTAlpha(0.0, rtol=1e-4, atol=1e-4, h_max=1.0).integrate(sdof(), [1.0], [0.0], 100.0)
    e0 = st["initial_energy"]
    assert st["steps"] > 3000 and st["factorisations"] > 10  # many step-size changes
    assert abs(st["kinetic_energy"] + st["strain_energy"] - e0) < 1e-3 * e0
    assert abs(st["numerical_dissipation"]) < 1e-3 * e0
    assert st["t"] == 100.0


def test_energy_conserved_with_alpha_zero_nonlinear_fixed_step():
    """Duffing oscillator, 100 periods at a fixed step: the energy error stays bounded (no drift).

    (With error-controlled steps the state-dependent step sequence breaks the symmetry of the rule and
    the energy of a nonlinear system drifts by about N * tol; see docs/time_integration.md.)
    """
    A, k1, k3 = 1.0, 1.0, 10.0
    period = duffing_exact(0.0, A, k1, k3)[1]
    I = HHTAlpha(0.0, fixed_step=True, h_initial=period / 100, h_max=1.0)
    st = I.integrate(DuffingChain(1, k1=k1, k3=k3), [A], [0.0], 100 * period)
    e0 = st["initial_energy"]
    assert e0 == pytest.approx(0.5 * k1 * A**2 + 0.25 * k3 * A**4)
    assert st["steps"] == 10000
    assert abs(st["kinetic_energy"] + st["strain_energy"] - e0) < 1e-3 * e0
    assert abs(st["numerical_dissipation"]) < 1e-3 * e0
    # alpha < 0 dissipates (10 periods: 0.15 % for alpha = -0.3)
    st = HHTAlpha(-0.3, fixed_step=True, h_initial=period / 100, h_max=1.0).integrate(
        DuffingChain(1, k1=k1, k3=k3), [A], [0.0], 10 * period
    )
    assert st["numerical_dissipation"] > 1e-3 * e0


def test_alpha_dissipates_high_frequencies():
    # a soft and a stiff spring, the stiff one under-resolved: alpha < 0 removes its energy
    M = sp.identity(2).tocsr()
    K = sp.diags([1.0, 1.0e8]).tocsr()
    s = LinearSystem(M, K)
    kw = dict(rtol=1e-3, atol=1e-3, h_initial=1e-2, h_min=1e-2, h_max=1e-2, fixed_step=True)
    st0 = HHTAlpha(0.0, **kw).integrate(s, [1.0, 1e-4], [0.0, 0.0], 2.0)
    st1 = HHTAlpha(-0.2, **kw).integrate(s, [1.0, 1e-4], [0.0, 0.0], 2.0)
    e_stiff = 0.5 * 1e8 * 1e-8
    assert abs(st0["numerical_dissipation"]) < 1e-6 * e_stiff
    assert st1["numerical_dissipation"] == pytest.approx(e_stiff, rel=1e-3)


def test_tolerance_proportionality():
    """Error-per-step control of a 2nd-order method: global error ~ tol^(2/3), ratio 4.64 per decade."""
    times = output_grid(0.0, 5.0, 0.01)
    errs = []
    for tol in (1e-5, 1e-6, 1e-7):
        t, q, _, _ = run(HHTAlpha(-0.05, rtol=tol, atol=tol, h_max=0.1), sdof(), [1.0], [0.0], 5.0, times)
        errs.append(np.abs(q[:, 0] - np.cos(W * t)).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 3.2) & (ratios < 6.5)), ratios


def test_modified_newton_on_a_nonlinear_oscillator():
    k1, k3, A = 1.0, 10.0, 1.0
    s = DuffingChain(1, k1=k1, k3=k3, tangent="fd")
    period = duffing_exact(0.0, A, k1, k3)[1]
    times = output_grid(0.0, 5 * period, period / 50)
    t, q, _, st = run(HHTAlpha(-0.05, rtol=1e-6, atol=1e-6), s, [A], [0.0], times[-1], times)
    exact = duffing_exact(t, A, k1, k3)[0]
    assert np.abs(q[:, 0] - exact).max() < 5e-3
    assert st["tangent_evaluations"] < st["steps"] / 3
    assert st["factorisations"] < st["steps"]
    assert st["newton_iterations"] < 4 * st["steps"]


class _Stop(Exception):
    pass


@pytest.mark.parametrize("through_npz", [False, True])
def test_restart_gives_the_same_answer(tmp_path, through_npz):
    n = 70  # > the dense threshold: the banded Cholesky path
    s = DuffingChain(n, k1=400.0, k3=1.0e8, f=lambda t: 50.0 * np.sin(3.0 * t) * (np.arange(n) == n - 1),
                     tangent="fd")
    q0 = np.zeros(n)
    v0 = 5.0 * np.sin(np.linspace(0.0, np.pi, n))
    times = output_grid(0.0, 0.6, 0.01)

    def make():
        return HHTAlpha(-0.1, rtol=1e-5, atol=1e-5, rayleigh=(0.1, 1e-4), checkpoint_every=7)

    t_ref, q_ref, v_ref, st_ref = run(make(), s, q0, v0, 0.6, times)

    saved = {}

    def interrupt(state):
        saved.setdefault("n", 0)
        saved["n"] += 1
        if saved["n"] == 3:
            saved["state"] = state
            raise _Stop

    out = []
    with pytest.raises(_Stop):
        make().integrate(s, q0, v0, 0.6, times, lambda t, q, v, a: out.append((t, q, v)), checkpoint=interrupt)
    state = saved["state"]
    assert 0.0 < float(state["t"]) < 0.6
    if through_npz:
        np.savez(tmp_path / "ck.npz", **state)
        state = dict(np.load(tmp_path / "ck.npz"))
    t2, q2, v2, st2 = run(make(), s, None, None, 0.6, times, state=state)
    t_all = np.concatenate([[o[0] for o in out], t2])
    q_all = np.concatenate([np.array([o[1] for o in out]), q2])
    v_all = np.concatenate([np.array([o[2] for o in out]), v2])
    np.testing.assert_array_equal(t_all, t_ref)
    np.testing.assert_array_equal(q_all, q_ref)
    np.testing.assert_array_equal(v_all, v_ref)
    for key, value in st_ref.items():
        if key != "wall_time_s":
            assert st2[key] == value, key
    assert st_ref["tangent_evaluations"] > 1 and st_ref["rejected_error"] + st_ref["steps"] > 10


def test_newton_failure_at_h_min_raises_after_checkpoint():
    s = DuffingChain(1, k1=W * W, f=lambda t: np.array([0.0 if t < 0.3 else np.nan]))
    seen = []
    with pytest.raises(SolverError, match=r"t = 0\.2\d+ s.*h = .*residual") as exc:
        HHTAlpha(-0.05, h_min=1e-6).integrate(s, [1.0], [0.0], 1.0, checkpoint=seen.append)
    assert "Newton" in str(exc.value)
    assert len(seen) == 1 and 0.29 < float(seen[0]["t"]) < 0.3


def test_bad_input():
    s = sdof()
    with pytest.raises(InputError):
        HHTAlpha(0.1)
    with pytest.raises(InputError):
        HHTAlpha(-0.5)
    with pytest.raises(InputError):
        HHTAlpha(rtol=0.0)
    with pytest.raises(InputError):
        HHTAlpha(atol=-1e-6)
    with pytest.raises(InputError, match="h_min"):
        HHTAlpha(h_min=1e-2, h_max=1e-3)
    I = HHTAlpha()
    with pytest.raises(InputError):
        I.integrate(s, [1.0], [0.0], 0.0)
    with pytest.raises(InputError):
        I.integrate(s, [1.0], [0.0], 1.0, t0=2.0)
    with pytest.raises(InputError):
        output_grid(0.0, 1.0, 0.0)
    with pytest.raises(InputError):
        output_grid(0.0, -1.0, 0.1)
    with pytest.raises(InputError):
        I.integrate(s, [1.0], [0.0], 1.0, [0.5, 0.2])
    with pytest.raises(InputError):
        I.integrate(s, [1.0], [0.0], 1.0, [0.5, 1.5])
    with pytest.raises(InputError):
        I.integrate(s, [1.0, 2.0], [0.0], 1.0)
    with pytest.raises(InputError):
        I.integrate(s, None, None, 1.0, state={"integrator": "central_difference", "t": 0.0, "q": [0.0],
                                              "v": [0.0], "a": [0.0], "t0": 0.0})


def test_from_config():
    from ancf_taichi.config import SolverConfig

    I = HHTAlpha.from_config(SolverConfig(alpha=-0.2, rtol=1e-5, rayleigh=(0.1, 0.0)))
    assert I.alpha == -0.2 and I.rtol == 1e-5 and I.rayleigh == (0.1, 0.0)
    assert I.beta == pytest.approx(0.36) and I.gamma == pytest.approx(0.7)


def test_checkpoint_clock_by_steps_or_by_wall_time():
    """checkpoint_every given: every that many steps and at the end; not given: by wall time (here a
    period of 0 s: every step; of 1e9 s: only at the end)."""
    from ancf_taichi.solvers.integration import CheckpointClock

    by_steps = CheckpointClock(5)
    assert [k for k in range(1, 13) if by_steps.due(k, k == 12)] == [5, 10, 12]
    always = CheckpointClock(None, seconds=0.0)
    assert all(always.due(k, False) for k in range(1, 4))
    never = CheckpointClock(None, seconds=1e9)
    assert [k for k in range(1, 6) if never.due(k, k == 5)] == [5]
    s = sdof()
    seen = []
    HHTAlpha(-0.05, fixed_step=True, h_initial=0.01).integrate(s, [1.0], [0.0], 0.5, checkpoint=seen.append)
    assert len(seen) == 1 and float(seen[0]["t"]) == pytest.approx(0.5)  # a short run: at the end only
