"""Rotating blades (ancf_taichi/rotor.py, analyses/rotating.py; docs/rotation.md).

References, none from this package: the centrifugal extension of a rotating bar
u(x) = rho Omega^2 (x L^2 - x^3 / 3) / (2 E); the rotating Euler-Bernoulli cantilever's flap frequencies
(Rayleigh-Ritz in tests/reference_solutions.py, which reproduces the published table of Wright et al.
1982 / Hodges and Rutkowski 1981) and its lag frequencies omega_lag^2 = omega_flap^2 - Omega^2; the
energy balance of a prescribed spin-up.
"""
import math

import numpy as np
import pytest

from ancf_taichi.config import Case, RotorConfig
from ancf_taichi.errors import InputError
from ancf_taichi.rotor import SpeedLaw, rotation

from reference_solutions import rotating_cantilever

E, RHO, L, B, T = 2.0e11, 7850.0, 1.0, 0.05, 0.005  # steel strip, nu = 0: plate bending = E I


def strip_case(nx=6, axis=(0.0, 0.0, 1.0), omega=0.0, clamp="rotation", **solver):
    return Case.from_dict({
        "geometry": {"kind": "plate", "length": L, "width": B, "nx": nx, "ny": 1, "root_clamp": clamp},
        "material": {"E": E, "nu": 0.0, "rho": RHO, "thickness": T},
        "rotor": {"axis": list(axis), "omega": omega},
        "solver": solver, "output": {"vtk": False, "plots": False},
    })


def strip_system(nx=6, axis=(0.0, 0.0, 1.0), omega=0.0):
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.rotating import CorotatingSystem
    from ancf_taichi.rotor import Rotor

    case = strip_case(nx, axis, omega)
    model, _ = build_model(case)
    return model, CorotatingSystem(model, Rotor(case.rotor), omega)


# -- input -------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kw, words", [
    ({"axis": [0.0, 0.0, 0.0], "rpm": 10.0}, "rotor.axis"),
    ({"hub_radius": -1.0, "rpm": 10.0}, "rotor.hub_radius"),
    ({"rpm": 10.0, "omega": 1.0}, "not both"),
    ({"rpm": -5.0}, "rotor.rpm"),
    ({"omega": 1.0, "spin_up": 0.0}, "rotor.spin_up"),
])
def test_bad_rotor_input_is_one_line(kw, words):
    with pytest.raises(InputError) as exc:
        RotorConfig(**kw)
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_rotor_section_round_trips_and_rejects_unknown_keys():
    from ancf_taichi.io.case_toml import case_to_toml
    import tomllib

    case = Case.from_dict({"rotor": {"rpm": 60.0, "hub_radius": 1.5}})
    assert math.isclose(case.rotor.omega_rad_s, 2.0 * math.pi)
    again = Case.from_dict(tomllib.loads(case_to_toml(case)))
    assert again.rotor == case.rotor
    assert "rotor" not in case_to_toml(Case())
    with pytest.raises(InputError, match="rotor.hub"):
        Case.from_dict({"rotor": {"hub": 1.0}})


def test_spin_up_law_is_consistent():
    """Kane's ramp: angle, speed and acceleration are each other's derivatives, Omega(T_s) = Omega_s."""
    law = SpeedLaw(6.0, 15.0)
    h = 1e-5
    for t in (0.3, 7.0, 14.9, 15.0 + 1e-3, 20.0):
        assert math.isclose((law.angle(t + h) - law.angle(t - h)) / (2 * h), law.speed(t), rel_tol=1e-7,
                            abs_tol=1e-9)
        assert math.isclose((law.speed(t + h) - law.speed(t - h)) / (2 * h), law.acceleration(t),
                            rel_tol=1e-6, abs_tol=1e-7)
    assert math.isclose(law.speed(15.0), 6.0) and law.acceleration(15.0) == 0.0
    R = rotation([0.0, 0.0, 1.0], 0.5)
    assert np.allclose(R @ [1.0, 0.0, 0.0], [math.cos(0.5), math.sin(0.5), 0.0])


# -- steady state and modes (Taichi) -------------------------------------------------------------------------
pytestmark_ti = pytest.mark.usefixtures("taichi_runtime")


@pytestmark_ti
def test_centrifugal_extension_of_a_rotating_bar():
    from ancf_taichi.analyses.rotating import steady_state

    omega = 300.0  # tip strain rho Omega^2 L^2 / (2 E) = 1.8e-3
    model, system = strip_system(nx=6, omega=omega)
    q, info = steady_state(system, check_divergence=False)
    assert info["positive_definite"]
    x = model.expand(q).reshape(-1, 9)
    X = model.q0_full.reshape(-1, 9)[:, 0]
    u = x[:, 0] - X
    u_ref = RHO * omega**2 * (X * L**2 - X**3 / 3.0) / (2.0 * E)
    tip = np.argmax(X)
    assert abs(u[tip] / u_ref[tip] - 1.0) < 2e-3  # measured 7e-4 (Green strain vs linear theory)
    assert np.max(np.abs(u - u_ref)) < 2e-3 * u_ref.max()


@pytestmark_ti
def test_flap_frequencies_against_the_rotating_beam_table():
    """Out of the plane of rotation (plate bending), zero hub radius, lam = Omega sqrt(rho A L^4 / EI)."""
    from ancf_taichi.analyses.rotating import rotating_modes, steady_state

    # the reference itself against the published table (Wright et al. 1982; Hodges and Rutkowski 1981)
    table = {0: 3.5160, 2: 4.1373, 4: 5.5850, 6: 7.3604, 8: 9.2568, 10: 11.2023}
    for lam, w1 in table.items():
        assert abs(rotating_cantilever(lam, 1)[0] - w1) < 1e-4
    w0 = math.sqrt(E * T**2 / (12.0 * RHO)) / L**2
    model, system = strip_system(nx=6)
    q = model.q0
    for lam in (0.0, 10.0):
        system.omega = lam * w0
        if lam:
            q, _ = steady_state(system, check_divergence=False, steps=2)
        f, zeta, _ = rotating_modes(system, q, 3)
        ref = rotating_cantilever(lam, 2)
        got = 2.0 * math.pi * f / w0
        flap = [g for g in got if g < 40.0][:2]  # the in-plane (lag) mode of the stiff direction lies above
        assert np.allclose(flap, ref, rtol=1e-3), (lam, flap, ref)
        assert np.all(np.abs(zeta) < 1e-8)  # gyroscopic, undamped: purely imaginary eigenvalues


@pytestmark_ti
def test_lag_frequencies_have_spin_softening():
    """Plate bending in the plane of rotation (axis along the strip's width): omega^2 = omega_flap^2 -
    Omega^2, the Coriolis coupling with the axial motion included in the ANCF model."""
    from ancf_taichi.analyses.rotating import rotating_modes, steady_state

    w0 = math.sqrt(E * T**2 / (12.0 * RHO)) / L**2
    model, system = strip_system(nx=6, axis=(0.0, 1.0, 0.0))
    for lam in (10.0,):
        system.omega = lam * w0
        q, _ = steady_state(system, check_divergence=False, steps=2)
        f, _, _ = rotating_modes(system, q, 1)
        ref = rotating_cantilever(lam, 1, lag=True)[0]
        assert abs(2.0 * math.pi * f[0] / w0 / ref - 1.0) < 1e-3, (lam, 2 * math.pi * f[0] / w0, ref)
        assert ref < rotating_cantilever(lam, 1)[0]


@pytestmark_ti
def _inward_strip_buckling(R0):
    """Omega^2 at which a cantilever (EI, rho A, length L, root at x = 0 clamped) buckles flapwise (along
    the rotor axis, no spin softening) under the centrifugal compression of a rotor whose axis is at
    x = R0 > L: N(x) = -rho A Omega^2 int_x^L (R0 - s) ds. Rayleigh-Ritz, w = sum c_k x^k, k = 2..9."""
    import scipy.linalg as sla

    x, w = np.polynomial.legendre.leggauss(40)
    x, w = 0.5 * L * (x + 1.0), 0.5 * L * w
    ks = np.arange(2, 10)
    d1 = ks[:, None] * x[None, :] ** (ks[:, None] - 1)
    d2 = (ks * (ks - 1))[:, None] * x[None, :] ** (ks[:, None] - 2)
    n = R0 * (L - x) - 0.5 * (L ** 2 - x ** 2)
    EI, rhoA = E * B * T ** 3 / 12.0, RHO * B * T
    Kb = EI * (d2 * w) @ d2.T
    Kg = rhoA * (d1 * (w * n)) @ d1.T
    return float(sla.eigh(Kb, Kg, eigvals_only=True)[0])


def test_speed_above_divergence_is_a_one_line_error():
    """A strip pointing at the axis (root at 1.5 m from it, tip at 0.5 m) is compressed by its
    centrifugal load and buckles flapwise: the linearised divergence speed against a Rayleigh-Ritz
    buckling speed, and above it the steady state's tangent turns indefinite: a one-line error."""
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.rotating import CorotatingSystem, divergence_speed, steady_state
    from ancf_taichi.rotor import Rotor

    model, _ = build_model(strip_case(nx=4, clamp="full").replace(rotor=None))
    rotor = Rotor(RotorConfig(axis=(0.0, 0.0, 1.0), origin=(1.5, 0.0, 0.0), omega=1.0))
    system = CorotatingSystem(model, rotor, 1.0)
    w_div = divergence_speed(system)
    assert w_div == pytest.approx(math.sqrt(_inward_strip_buckling(1.5)), rel=5e-3)
    system.omega = 0.8 * w_div
    q, info = steady_state(system, steps=4)
    assert info["positive_definite"]
    system.omega = 1.2 * w_div
    with pytest.raises(InputError) as exc:
        steady_state(system, steps=4)
    assert "no stable steady state" in str(exc.value) and "\n" not in str(exc.value)


def _kane_strip(nx, t_end, omega_s, t_s, out, h=0.005):
    """Kane's beam as the equivalent plate strip of examples/kane_spin_up.py, fixed steps h."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    from kane_spin_up import kane_case

    return kane_case(nx, t_end, str(out), 1e-5, omega_s=omega_s, t_s=t_s, fixed_step=h)


def _energy_error(t, energy, power):
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])
    return np.max(np.abs(energy - work)) / energy[-1]


@pytest.mark.slow
@pytestmark_ti
def test_spin_up_energy_balance_and_floating_frame_reference(tmp_path):
    """A short spin-up (0 to 2 rad/s in 2 s, 4 elements, adaptive HHT alpha = 0, outputs every 10 ms):
    the tip's lag in the hub's frame against the rotating Euler-Bernoulli beam
    (Rayleigh-Ritz with stiffening, examples/kane_spin_up.py) and the work of the prescribed motion
    (the power q_p' . lambda at the outputs, trapezoidal sum) against the kinetic plus strain energy of
    the whole blade: measured 0.31 % (3697 steps)."""
    import sys
    from pathlib import Path

    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.rotor import PrescribedRotation, Rotor
    from ancf_taichi.solvers.hht import HHTAlpha, output_grid

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    from kane_spin_up import floating_frame

    t_end = 2.0
    case = _kane_strip(4, t_end, 2.0, t_end, tmp_path, h=None)
    model, _ = build_model(case)
    system = PrescribedRotation(model, Rotor(case.rotor))
    times = output_grid(0.0, t_end, 0.01)
    rec = []

    def observe(t, q, v, a):
        e = system.energies(t, q, v, a)
        xr = system.to_rotating(system.full(q, t), t)
        rec.append((t, e["kinetic"] + e["strain"], e["power_prescribed"],
                    model.displacement("tip_mid", xr)[1]))

    HHTAlpha.from_config(case.solver).integrate(system, model.q0, system.v0, t_end, times, observe)
    t, energy, power, tip = (np.array(c) for c in zip(*rec))
    assert energy[-1] > 1.0  # J: the blade turns at 2 rad/s
    assert _energy_error(t, energy, power) < 0.02
    ref = floating_frame(t, omega_s=2.0, t_s=t_end)
    assert tip.min() < -1e-3  # the tip lags
    # the reference is linear in w: compare where the tip deflection is below a tenth of the span
    # (measured: within 1.5 % there; -3.29 m against -3.52 m at the largest lag, 0.4 L, where the
    # reference no longer holds)
    small = (np.abs(ref) < 0.8) & (t < t[np.argmin(ref)])  # the rise, before the phases part
    assert np.max(np.abs(tip - ref)[small]) < 0.03 * 0.8, (tip.min(), ref.min())
    assert 0.85 < tip.min() / ref.min() < 1.0


@pytestmark_ti
def test_fixed_step_spin_up_runs_through(tmp_path):
    """Fixed-step HHT (h = 5 ms, alpha = -0.05) over Kane's ramp 0 to 2 rad/s in 2 s, 4 elements: before
    the two-step Newton rate and the tangent at the predicted state (docs/time_integration.md) it stopped
    at t = 0.34 s with "Newton too slow". The tip's lag in the hub's frame against the floating-frame
    Rayleigh-Ritz beam with stiffening (examples/kane_spin_up.py), while below a tenth of the span."""
    import sys
    from pathlib import Path

    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.rotor import PrescribedRotation, Rotor
    from ancf_taichi.solvers.hht import HHTAlpha, output_grid

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    from kane_spin_up import floating_frame

    t_end = 2.0
    case = _kane_strip(4, t_end, 2.0, t_end, tmp_path, h=0.005)
    model, _ = build_model(case)
    system = PrescribedRotation(model, Rotor(case.rotor))
    times = output_grid(0.0, t_end, 0.02)
    tip = []

    def observe(t, q, v, a):
        tip.append(model.displacement("tip_mid", system.to_rotating(system.full(q, t), t))[1])

    hht = HHTAlpha.from_config(case.solver, alpha=-0.05)
    st = hht.integrate(system, model.q0, system.v0, t_end, times, observe)
    assert st["t"] == t_end and st["steps"] == 400
    tip, ref = np.array(tip), floating_frame(times, omega_s=2.0, t_s=t_end)
    small = (np.abs(ref) < 0.8) & (times < times[np.argmin(ref)])
    assert small.sum() > 20
    assert np.max(np.abs(tip - ref)[small]) < 0.03 * 0.8
    assert 0.85 < tip.min() / ref.min() < 1.0  # measured -3.29 m against -3.52 m (adaptive: the same)


@pytestmark_ti
def test_rotor_transient_summary_closes_the_energy_balance(tmp_path):
    """run_transient with a [rotor] spin-up (Kane's strip, 0 to 1 rad/s in 1 s, fixed h = 5 ms, alpha =
    -0.05) under a gravity in the plane of rotation: summary.json's energies are the whole blade's,
    T + U + V (V the gravity potential) against the work of the prescribed motion (trapezoidal over the
    10 ms outputs); measured imbalance 4.5e-5. (It replaces the integrator's free-coordinate balance,
    which does not close: the strain energy of the free coordinates moves with the root.)"""
    import json

    import tomllib

    from ancf_taichi.analyses.transient import run_transient
    from ancf_taichi.io.case_toml import case_to_toml

    d = tomllib.loads(case_to_toml(_kane_strip(4, 1.0, 1.0, 1.0, tmp_path, h=0.005)))
    d["solver"].update(dt_output=0.01, alpha=-0.05)
    d["loads"] = {"gravity": [0.0, -2.0, 0.0]}
    summary = run_transient(Case.from_dict(d), progress=False)
    e = json.loads((tmp_path / "summary.json").read_text())["energies"]
    assert e == pytest.approx(summary["energies"])
    total = e["kinetic_energy"] + e["strain_energy"] + e["potential_energy"]
    assert e["prescribed_motion_work"] > 10.0 and e["potential_energy"] > 0.5  # J; the blade swings up
    assert abs(total - e["initial_energy"] - e["prescribed_motion_work"] - e["external_work"]) < 2e-3 * total
    assert e["relative_imbalance"] < 2e-3


@pytest.mark.parametrize("geometry, words", [
    ({"root_clamp": "rotation"}, "root_clamp = 'rotation'"),
    ({"reduced_order": True}, "reduced_order = true"),
])
def test_transient_with_other_clamps_is_refused(geometry, words):
    from ancf_taichi.analyses.transient import run_transient
    from ancf_taichi.runtime import init_taichi

    case = strip_case(nx=2, omega=1.0, clamp=geometry.get("root_clamp", "full"), t_end=0.01)
    if "reduced_order" in geometry:
        import dataclasses

        case = dataclasses.replace(case, geometry=dataclasses.replace(case.geometry, reduced_order=True))
    init_taichi("cpu", "f64", cpu_max_num_threads=2)
    with pytest.raises(InputError) as exc:
        run_transient(case, progress=False)
    assert words in str(exc.value) and "\n" not in str(exc.value)


def test_transient_with_rayleigh_damping_is_refused():
    from ancf_taichi.analyses.transient import run_transient

    case = strip_case(nx=2, omega=1.0, clamp="full", t_end=0.01, rayleigh=[0.1, 0.0])
    with pytest.raises(InputError, match="solver.rayleigh") as exc:
        run_transient(case, progress=False)
    assert "\n" not in str(exc.value)


@pytestmark_ti
def test_example1_gravity_cycle_follows_the_quasi_static_state():
    """examples/rotating_gravity.py for a quarter revolution (7.56 rpm, gravity in the rotor plane):
    at psi = 90 deg (the blade horizontal, gravity edgewise) the transient's tip against the hub-frame
    steady state with gravity frozen there, times the 1-DOF amplification 1 / (1 - (1P / f)^2) of each
    direction's first mode (flap 0.752 Hz, edge 3.84 Hz; docs/rotation.md section 7)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    from rotating_gravity import RPM, simulate

    r, stats = simulate(0.25, psi_ref=[0.0, 90.0])
    u90 = r["u"][-1]  # the last output: psi = 90 deg
    assert abs(r["psi"][-1] - 90.0) < 1e-9
    ref = r["u_ref"][1]
    assert abs(ref[0]) > 0.02  # m: edgewise gravity bends the tip by centimetres
    f1p = RPM / 60.0
    for col, f in ((0, 3.84), (2, 0.752)):
        amp = 1.0 / (1.0 - (f1p / f) ** 2)
        # measured 1.4 % (edgewise) and 1.8 % (flapwise) off, the start-up ringing
        assert abs(u90[col] - amp * ref[col]) < 0.04 * abs(ref[col]), (col, u90[col], amp * ref[col])
    assert abs(r["u_ref"][0][0] - ref[0]) > 0.02  # the cycle: at psi = 0 gravity runs along the span


def test_divergence_of_a_strip_parallel_to_the_axis_is_its_flap_frequency():
    """A cantilever strip parallel to the rotation axis at 0.5 m from it: the centrifugal load bends it
    flapwise (towards +z, away from the axis) and puts no tension in it to first order, and every
    transverse motion is spin-softened by the full Omega^2, so the linearised steady state turns singular
    at the first flap frequency, Omega_div = 1.8751^2 sqrt(E I / (rho A L^4)) (Euler-Bernoulli; the
    bending moment's own geometric stiffness lowers it by 0.1 % here, 0.9 % at 5 m, where the
    linear surface strain at Omega_div is already 8 %). The plain derivative of the tangent along the
    bent shape (the initial-displacement matrix included) gave 1.24 rad/s at 0.5 m, 5 % of it."""
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.rotating import CorotatingSystem, divergence_speed
    from ancf_taichi.rotor import Rotor

    model, _ = build_model(strip_case(nx=6, clamp="full").replace(rotor=None))
    w1 = 1.875104 ** 2 * math.sqrt(E * T ** 2 / (12.0 * RHO)) / L ** 2
    for R, tol in ((0.0, 5e-4), (0.5, 2e-3)):
        rotor = Rotor(RotorConfig(axis=(1.0, 0.0, 0.0), origin=(0.0, 0.0, -R), omega=1.0))
        assert divergence_speed(CorotatingSystem(model, rotor, 1.0)) == pytest.approx(w1, rel=tol)
