"""The paper's Example 1 blade turning at rated speed (7.56 rpm) under gravity for a few revolutions:
the once-per-revolution gravity cycle seen from the hub.

The blade (NACA 4412, c = 2 m, Ls = 10 m along +y, twist 25 deg, t = 15 mm, E = 1 GPa, nu = 0.4,
rho = 1200 kg/m^3, one section of six elements, full clamp) turns about the z axis through its root (the
flapwise direction, as examples/campbell_example1.py); gravity g = (0, -9.81, 0) stays in the inertial
frame, in the plane of rotation, so in the hub's frame it turns once per revolution: at the azimuth
psi = 0 the blade points up (+y) and gravity compresses it along the span, at 90 deg (span along -x) and
270 deg (+x) it bends the blade edgewise (x in the hub's frame), at 180 deg it pulls along the span.

Transient: ``PrescribedRotation`` (the root follows the hub, inertial absolute coordinates), adaptive HHT,
started from the quasi-static state at azimuth 0 with its velocity (the rigid rotation plus Omega times
the quasi-static d x / d psi), so that the start-up hardly rings the undamped flap mode. Independent estimate: the steady state in the hub's
frame (``CorotatingSystem``, centrifugal load and spin softening, Newton) with gravity frozen at the
azimuth psi, R(psi)^T g, every 15 deg: the quasi-static answer, which the transient should
follow because 1P (0.126 Hz) lies far below the blade's first edgewise frequency (3.84 Hz; the flap mode
at 0.74 Hz is excited only through the twist coupling). Both: same ANCF blade and clamp; the estimate
has no inertia of the gravity cycle, the transient has all of it.

    python examples/rotating_gravity.py [--revolutions 2] [--out docs/figures]

Writes OUT/rotating_gravity.png and prints the tip deflections (m) in the hub's frame.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

RPM = 7.56
G = (0.0, -9.81, 0.0)


def example1_rotor_case(rtol: float):
    from ancf_taichi.config import Case, LoadsConfig, RotorConfig, SolverConfig, default_case

    base = default_case()
    return Case(name="example1_rotating_gravity", geometry=base.geometry, material=base.material,
                loads=LoadsConfig(gravity=G),
                solver=SolverConfig(kind="transient", t_end=1.0, rtol=rtol, atol=rtol, alpha=-0.1,
                                    h_max=0.02),
                rotor=RotorConfig(axis=(0.0, 0.0, 1.0), rpm=RPM))


def quasi_static(model, rotor, psi_deg):
    """Tip displacement (hub frame) of the steady state with gravity frozen at each azimuth psi (deg);
    also the steady states q (n_psi, n)."""
    from ancf_taichi.analyses.rotating import CorotatingSystem, steady_state
    from ancf_taichi.rotor import rotation

    system = CorotatingSystem(model, rotor, rotor.omega, gravity=True)
    Qg = model.Q_const.copy()  # gravity only in this case: rho t N^T g per node vector
    out, states = [], []
    for psi in psi_deg:
        Rt = rotation(rotor.axis, -math.radians(psi))  # R(psi)^T: the inertial g seen from the hub
        system.Q_grav = Qg - rotor.apply(Rt, Qg)  # external force = Q(R^T g) (rotating.CorotatingSystem)
        q, _ = steady_state(system, steps=2, check_divergence=False)
        states.append(q)
        out.append(model.displacement("tip_mid", model.expand(q)))
    return np.array(out), np.array(states)


def simulate(revolutions: float, rtol: float = 1e-5, psi_ref=np.arange(0.0, 360.0, 15.0)):
    """The transient (tip displacement in the hub's frame at 72 outputs per revolution) and the
    quasi-static estimate at the azimuths psi_ref (deg). Returns a dict of arrays and the HHT stats."""
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.rotor import PrescribedRotation, Rotor
    from ancf_taichi.solvers.hht import HHTAlpha, output_grid

    case = example1_rotor_case(rtol)
    model, _ = build_model(case)
    rotor = Rotor(case.rotor)
    period = 2.0 * math.pi / rotor.omega
    psi_ref = np.asarray(psi_ref, dtype=float)
    u_ref, states = quasi_static(model, rotor, psi_ref)
    _, near = quasi_static(model, rotor, [-1.0, 1.0])

    # transient from the quasi-static state at azimuth 0, moving with it: at t = 0 (R = I) the inertial
    # velocity is Omega a x (x - o) + Omega dx/dpsi
    system = PrescribedRotation(model, rotor)
    q_start = states[0]
    x0 = model.expand(q_start)
    dx_dpsi = model.B @ (near[1] - near[0]) / math.radians(2.0)
    v_full = rotor.omega * (rotor.apply(rotor.A, x0 - system.o_vec) + dx_dpsi)
    v0 = model.constraints.restrict(v_full + model.constraints.q_fixed)
    t_end = revolutions * period
    times = output_grid(0.0, t_end, period / 72.0)
    rec = []

    def observe(t, q, v, a):
        rec.append((t, *model.displacement("tip_mid", system.to_rotating(system.full(q, t), t))))

    stats = HHTAlpha.from_config(case.solver).integrate(system, q_start, v0, t_end, times, observe)
    t, ux, uy, uz = (np.array(c) for c in zip(*rec))
    return dict(t=t, psi=np.degrees(rotor.omega * t), u=np.stack([ux, uy, uz], axis=1), psi_ref=psi_ref,
                u_ref=u_ref, period=period), stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--revolutions", type=float, default=2.0)
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--out", default="docs/figures")
    args = ap.parse_args(argv)
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    r, stats = simulate(args.revolutions, args.rtol)
    t, psi, psi_ref, u_ref, period = r["t"], r["psi"], r["psi_ref"], r["u_ref"], r["period"]
    ux, uy, uz = r["u"].T

    # the quasi-static curve over the revolution: psi_ref wrapped onto the transient's azimuths
    def interp(col):
        p = np.concatenate([psi_ref, [360.0]])
        return np.interp(psi % 360.0, p, np.concatenate([u_ref[:, col], u_ref[:1, col]]))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    for col, u, c, name in ((0, ux, "C0", "edgewise (x_hub)"), (2, uz, "C3", "flapwise (z)")):
        ax.plot(psi, u, "-", color=c, lw=1.6, label=f"{name}: ANCF transient (HHT)")
        turns = np.arange(0.0, psi[-1] + 1e-9, 15.0)
        ax.plot(turns, u_ref[(turns / 15.0).round().astype(int) % psi_ref.size, col], "o", color=c,
                mfc="none", ms=5, label=f"{name}: hub-frame steady state, gravity frozen at psi")
    ax.set_xlabel("azimuth psi = Omega t (deg)")
    ax.set_ylabel("tip deflection in the hub's frame (m)")
    ax.set_xticks(np.arange(0.0, psi[-1] + 1.0, 90.0))
    ax.set_title(f"Example 1 blade at {RPM} rpm under gravity (in the rotor plane)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    fig.tight_layout()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(args.out) / "rotating_gravity.png", dpi=120, bbox_inches="tight")

    last = t >= t[-1] - period  # the last revolution
    base = 360.0 * max(0.0, math.ceil(psi[-1] / 360.0 - 1e-9) - 1.0)  # its start (deg)
    res = {"period_s": period, "steps": stats["steps"], "tangents": stats["tangent_evaluations"],
           "quasi_static_tip_m": {f"{p:.0f}": u_ref[i].round(5).tolist() for i, p in enumerate(psi_ref)
                                  if p % 90.0 == 0.0},
           "transient_tip_m": {f"{p:.0f}": [round(float(np.interp(p + base, psi, u)), 5) for u in (ux, uy, uz)]
                               for p in (0.0, 90.0, 180.0, 270.0)},
           "transient_edge_range_m": [float(ux[last].min()), float(ux[last].max())],
           "quasi_static_edge_range_m": [float(u_ref[:, 0].min()), float(u_ref[:, 0].max())],
           "transient_flap_range_m": [float(uz[last].min()), float(uz[last].max())],
           "quasi_static_flap_range_m": [float(u_ref[:, 2].min()), float(u_ref[:, 2].max())],
           "max_edge_difference_m": float(np.max(np.abs(ux - interp(0)))),
           "max_flap_difference_m": float(np.max(np.abs(uz - interp(2))))}
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
