"""The time integrators on the element model (issue #4, "What must be shown"; docs/time_integration.md,
"Verification on the element model"). tests/test_hht.py and tests/test_explicit.py check the same
properties on analytic toy systems; here the system is the ANCF thin-plate Model itself:

* a cantilever strip (plate 1 m x 0.1 m x 10 mm, E = 1 GPa, nu = 0.3, rho = 1200 kg/m^3, 3 elements,
  54 free coordinates; first bending mode 1.502 Hz) vibrating with a 0.1-10 um tip amplitude, so that
  the response is linear: the energy balance of the trapezoidal rule over 100 periods (fixed steps;
  8 periods with error-controlled steps), the free-vibration period against the modal analysis, and
  the decay of the first mode under stiffness-proportional Rayleigh damping against b omega / 2;
* the paper's Example 1 blade (one section, paper6, joined skins; 57 free coordinates) under gravity
  applied suddenly, 0.5 s (tip sag 1.2 m, far from linear): central differences against HHT-alpha, and
  the global error of HHT against the tolerance.
"""
import numpy as np
import pytest

from ancf_taichi.analyses.modes import compute_modes
from ancf_taichi.config import LoadsConfig, MaterialConfig, PointLoad, default_case
from ancf_taichi.geometry.plate import plate_mesh
from ancf_taichi.solvers import HHTAlpha, output_grid
from ancf_taichi.solvers.explicit import CentralDifference

pytestmark = pytest.mark.usefixtures("taichi_runtime")

STRIP = dict(length=1.0, width=0.1, nx=3, ny=1)  # 54 free coordinates: the dense factorisations
STRIP_MAT = MaterialConfig(E=1.0e9, nu=0.3, rho=1200.0, thickness=0.01)
AMPLITUDE = 1e-6         # m, tip amplitude of the free vibrations of the energy tests
STEP_SAG = 1e-7          # m, static tip sag under the suddenly applied tip force
PERIOD_AMPLITUDE = 1e-5  # m, tip amplitude of the period test
TIP = "tip_mid"


def strip_model(loads=None):
    from ancf_taichi.model import Model

    return Model(plate_mesh(STRIP["length"], STRIP["width"], STRIP["nx"], STRIP["ny"]), STRIP_MAT, loads)


@pytest.fixture(scope="module")
def strip():
    """The strip model, its first mode (M-normalised) and its period from the modal analysis."""
    model = strip_model()
    f, phi = compute_modes(model, 2)  # what ``ancf-blade modes`` computes
    mode = phi[:, 0]
    tip = model.displacement(TIP, model.q0 + mode)
    assert abs(tip[2]) > 0.99 * np.linalg.norm(tip)  # a bending mode out of the plate's plane
    return dict(model=model, f=f, mode=mode / abs(tip[2]), period=1.0 / f[0], omega=2 * np.pi * f[0])


def tip_uz(model, q):
    return model.displacement(TIP, q)[2]


def energy_balance_history(integrator, model, q0, v0, t_end, **kw):
    """Run and return (stats, E) with E[k] = T + U - W - (T0 + U0) at every checkpoint, from the
    energies the integrator itself keeps (the E_* entries of its state)."""
    E = []

    def checkpoint(st):
        E.append(float(st["E_T"] + st["E_U"] - st["E_W"] - st["E_T0"] - st["E_U0"]))

    stats = integrator.integrate(model, q0, v0, t_end, checkpoint=checkpoint, **kw)
    return stats, np.array(E)


# ---------------------------------------------------------------------------------------------------
# 1. alpha = 0, no damping: the energy of a linear vibration is conserved over 100 periods
# ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("excitation", ["free_mode1", "step_load"])
def test_energy_conserved_over_100_periods_fixed_step(strip, excitation):
    """Trapezoidal rule (alpha = 0), 12 steps per period, 1200 steps: T + U - W stays at its initial
    value to 1e-3 of the energy in the strip at every checkpoint (every 25 steps). It tests the element
    as much as the integrator: the rule conserves the energy only if Q_k is the exact gradient of the
    strain energy U that the model reports. rtol = atol = 1e-10 only sets the Newton stopping test
    here (fixed steps); at the default 1e-6, i.e. 1 um in the coordinates, the Newton error dominates.

    What "linear" means here: the rule is exactly conservative for a linear system only, and a thin
    strip (span / thickness = 100) couples bending to its stiff membrane modes quadratically (von
    Karman) already at tiny amplitudes; with unresolved modes (omega h >> 2) that coupling shows as an
    energy drift that grows with the amplitude squared.

    free_mode1: released with the first mode's velocity, 1 um tip amplitude; measured drift 3.9e-7
    (3.9e-5 at 10 um; 1.6e-5 at 1 um with the Newton test at the default rtol = atol = 1e-6).
    step_load: a tip force applied suddenly from rest, static sag 0.1 um: every bending mode is
    excited, the higher ones unresolved; measured drift 1.8e-6 (1.9e-4 at a 1 um sag; at 10 um 1.8e-2
    over 20 periods, and 1.0e-5 with 48 steps per period instead of 12)."""
    T1 = strip["period"]
    if excitation == "free_mode1":
        model = strip["model"]
        v0 = AMPLITUDE * strip["omega"] * strip["mode"]  # the first mode
    else:
        # W = P u_tip(t) oscillates between 0 and about 4 times the static strain energy P sag / 2
        EI = STRIP_MAT.E / (1 - STRIP_MAT.nu**2) * STRIP["width"] * STRIP_MAT.thickness**3 / 12
        P = 3.0 * EI * STEP_SAG / STRIP["length"] ** 3
        model = strip_model(LoadsConfig(point=(PointLoad(TIP, (0.0, 0.0, -P)),)))
        v0 = np.zeros(model.n)
    integ = HHTAlpha(0.0, fixed_step=True, h_initial=T1 / 12, rtol=1e-10, atol=1e-10, checkpoint_every=25)
    stats, E = energy_balance_history(integ, model, model.q0, v0, 100 * T1)
    assert stats["steps"] == 1200 and E.size == 48
    if excitation == "free_mode1":
        scale = stats["initial_energy"]
        assert scale == pytest.approx(0.5 * v0 @ (model.mass() @ v0), rel=1e-12)
        assert stats["external_work"] == 0.0
    else:
        assert stats["initial_energy"] == 0.0
        scale = 0.5 * P * STEP_SAG  # the static strain energy (beam theory)
        assert 0.0 < stats["external_work"] < 4.5 * scale
    drift = np.abs(E).max() / scale
    assert drift < 1e-3, drift
    assert abs(stats["numerical_dissipation"]) / scale < 1e-3


def test_energy_conserved_with_adaptive_steps_and_no_step_collapse(strip):
    """alpha = 0 with error-controlled steps, 8 periods (a 100-period run costs ~2 min here): the energy
    is conserved for any step sequence up to the Newton stopping test (measured drift 2.4e-6 at a 1 um
    amplitude, 43-44 steps in every period). rtol = atol = 1e-10 is 1e-4 of the amplitude: the weights
    atol + rtol |q| see the absolute coordinates (~1 m).

    A regression test of the step-size control as well: before its estimate was filtered by J^-1 M, the
    steps per period grew 44, 44, 53, 59, 53, 65, 76, 73 over these 8 periods, then 90, 131, 411, 4902
    (the unresolved membrane modes, omega h ~ 1e3 and never damped at alpha = 0, took over the
    estimate a1 - a0)."""
    model, T1 = strip["model"], strip["period"]
    n_periods = 8
    v0 = AMPLITUDE * strip["omega"] * strip["mode"]
    steps = []

    def progress(t, h):
        steps.append(t)
        if len(steps) > 1500:  # a collapsing step size: fail fast instead of running for hours
            raise AssertionError(f"more than 1500 steps by t = {t:.4g} s = {t / T1:.2f} periods")

    integ = HHTAlpha(0.0, rtol=1e-10, atol=1e-10, h_max=1.0, h_initial=T1 / 50, checkpoint_every=20)
    stats, E = energy_balance_history(integ, model, model.q0, v0, n_periods * T1, progress=progress)
    drift = np.abs(E).max() / stats["initial_energy"]
    assert drift < 1e-3, drift
    per_period = np.bincount(np.minimum((np.array(steps) / T1).astype(int), n_periods - 1))
    assert 20 < per_period[0] < 100, per_period
    assert per_period.max() < 1.3 * per_period[0], per_period


# ---------------------------------------------------------------------------------------------------
# 2. free-vibration period (HHT) = modal period
# ---------------------------------------------------------------------------------------------------
def zero_crossings(t, u):
    """Times of the sign changes of u, linearly interpolated between the samples."""
    s = np.sign(u)
    k = np.nonzero(s[:-1] * s[1:] < 0)[0]
    return t[k] - u[k] * (t[k + 1] - t[k]) / (u[k + 1] - u[k])


def test_free_vibration_period_equals_the_modal_period(strip):
    """Released from rest in the first mode (tip 10 um), HHT alpha = -0.05 at rtol = atol = 1e-9: the mean
    period between the first and the last of 20 zero crossings of the tip displacement equals the modal
    period to 0.5 %. Measured +0.19 %, 48 steps per period: the algorithmic period elongation,
    (omega h)^2 / 12 = 0.14 % for the mean step of the trapezoidal rule (the steps vary, and the mean
    of h^2 exceeds the square of the mean h); amplitude after 10 periods 0.998."""
    model, T1 = strip["model"], strip["period"]
    q0 = model.q0 + PERIOD_AMPLITUDE * strip["mode"]
    times = output_grid(0.0, 10.25 * T1, T1 / 40)
    u = []
    integ = HHTAlpha(-0.05, rtol=1e-9, atol=1e-9, h_max=1.0, h_initial=T1 / 50)
    stats = integ.integrate(model, q0, np.zeros(model.n), times[-1], times,
                            lambda t, q, v, a: u.append(tip_uz(model, q)))
    u = np.array(u)
    assert abs(abs(u[0]) - PERIOD_AMPLITUDE) < 1e-12
    tz = zero_crossings(times, u)
    assert tz.size == 20, tz.size
    period = 2.0 * (tz[-1] - tz[0]) / (tz.size - 1)
    assert period == pytest.approx(T1, rel=5e-3)
    # HHT's numerical damping of the resolved first mode is slight: the amplitude stays within 1 %
    assert np.abs(u[-41:]).max() == pytest.approx(PERIOD_AMPLITUDE, rel=1e-2)
    assert 20 * 10 < stats["steps"] < 100 * 10


def test_stiffness_proportional_damping_decays_the_first_mode_at_b_omega_over_2(strip):
    """C = b K(q0) (``rayleigh = (0, b)``, the blade benchmark's structural damping): released from rest
    in the first mode, the free decay of a damped oscillator with zeta = b omega_1 / 2 (the modes of
    K(q0) diagonalise C), here zeta = 2 %. The peak tip amplitude after 5 periods over the first equals
    exp(-zeta omega_1 5 T_d) to 1 %, and the damper's dissipation closes the energy balance to 1 % of
    it; b applied to M instead, or C = 2 b K, misses the decay by 40 % or more.

    The tip amplitude is 1 mm (still linear: 1e-3 of the length), not the 10 um of the period test: C = b K
    weighs the velocities of the stiff membrane modes by omega^2, and there the Newton increments at
    rtol = 1e-9 of a 10 um vibration are dissipated as 3 times the vibration's energy (numerical
    dissipation -3.2 E0; at rtol = 1e-11, or at 1 mm, -0.015 and -0.002 E0)."""
    model, T1, w1 = strip["model"], strip["period"], strip["omega"]
    zeta = 0.02
    b = 2.0 * zeta / w1
    q0 = model.q0 + 1e-3 * strip["mode"]
    times = output_grid(0.0, 5.25 * T1, T1 / 200)
    u = []
    integ = HHTAlpha(-0.05, rtol=1e-9, atol=1e-9, h_max=1.0, h_initial=T1 / 50, rayleigh=(0.0, b))
    stats = integ.integrate(model, q0, np.zeros(model.n), times[-1], times,
                            lambda t, q, v, a: u.append(tip_uz(model, q)))
    u = np.array(u)
    Td = T1 / np.sqrt(1.0 - zeta**2)
    late = np.abs(times - 5.0 * Td) < 0.25 * T1
    ratio = np.abs(u[late]).max() / abs(u[0])
    assert ratio == pytest.approx(np.exp(-zeta * w1 * 5.0 * Td), rel=1e-2), ratio
    # the damper took the rest of the initial energy: T + U + D = E0 to 1 % of D
    assert stats["damping_dissipation"] > 0.7 * stats["initial_energy"]
    assert abs(stats["numerical_dissipation"]) < 1e-2 * stats["damping_dissipation"]


# ---------------------------------------------------------------------------------------------------
# 3., 4. the blade: explicit vs HHT, and the order of HHT's global error in the tolerance
# ---------------------------------------------------------------------------------------------------
BLADE_T_END = 0.5
BLADE_TOLS = (1e-5, 1e-6, 1e-7)


@pytest.fixture(scope="module")
def blade_runs():
    """Example 1 (default case), gravity applied suddenly, 0.5 s: central differences at 0.8 of the
    stable step of K(q0) (about 6600 steps of 76 us) and HHT-alpha (alpha = -0.05) at three tolerances.
    Tip histories (tip_le, tip_mid, tip_te) every 10 ms."""
    from ancf_taichi.analyses.common import build_model

    model, _ = build_model(default_case())
    times = output_grid(0.0, BLADE_T_END, 0.01)
    points = ("tip_le", "tip_mid", "tip_te")

    def run(integ):
        u = []
        stats = integ.integrate(model, model.q0, np.zeros(model.n), BLADE_T_END, times,
                                lambda t, q, v, a: u.append([model.displacement(p, q) for p in points]))
        return np.array(u), stats

    runs = {"explicit": run(CentralDifference())}
    for tol in BLADE_TOLS:
        runs[tol] = run(HHTAlpha(-0.05, rtol=tol, atol=tol))
    return runs


def test_explicit_and_hht_agree_on_the_blade(blade_runs):
    """The tip histories (three points, three components) of central differences and HHT at
    rtol = atol = 1e-7 agree to 1 % of the peak tip deflection (measured: 2.8e-5 of the 1.28 m peak);
    both close their energy balance (|E_num| / W: 5e-9 explicit, 6e-7 HHT)."""
    u_exp, st_exp = blade_runs["explicit"]
    u_hht, st_hht = blade_runs[1e-7]
    assert st_exp["steps"] > 5000 and st_exp["h"] < st_exp["h_stable"]
    peak = np.linalg.norm(u_hht, axis=2).max()
    assert 0.5 < peak < 3.0  # large deflection of the 10 m blade
    diff = np.abs(u_hht - u_exp).max()
    assert diff < 1e-2 * peak, diff / peak
    for st in (st_exp, st_hht):
        assert st["external_work"] > 0.0
        assert abs(st["numerical_dissipation"]) < 1e-3 * st["external_work"]


def test_tighter_tolerance_shrinks_the_error_as_the_order_predicts(blade_runs):
    """Global error of HHT (max over the tip histories) against the explicit run, which is ~20 times
    more accurate than HHT at 1e-7. A second-order method under error-per-step control has a global
    error ~ tol^(2/3): 4.6 per decade of tolerance; in terms of the steps taken, error ~ N^-2.
    Measured, 1e-5 -> 1e-6 -> 1e-7: errors 1.7e-3, 3.6e-4, 2.8e-5 of the peak, ratios 4.6 and 12.9,
    steps 65, 176, 613, observed orders in N 1.5 and 2.0 (at 1e-5, 8 ms steps, the asymptotic range is
    only just reached; at tight tolerances the step count grows faster than tol^(-1/3), so the error
    falls faster than tol^(2/3))."""
    u_ref, _ = blade_runs["explicit"]
    peak = np.linalg.norm(u_ref, axis=2).max()
    err = np.array([np.abs(blade_runs[tol][0] - u_ref).max() / peak for tol in BLADE_TOLS])
    steps = np.array([blade_runs[tol][1]["steps"] for tol in BLADE_TOLS], dtype=float)
    assert np.all(np.diff(steps) > 0)
    ratio = err[:-1] / err[1:]
    order = np.log(ratio) / np.log(steps[1:] / steps[:-1])
    assert np.all(ratio > 0.7 * 10 ** (2 / 3)), (err, ratio)
    assert np.all(ratio < 20), (err, ratio)
    assert np.all((order > 1.3) & (order < 2.7)), (err, steps, order)
    assert err[-1] < 1e-4
