"""Kane, Ryan and Banerjee's (1987) spin-up beam: a cantilever (L = 8 m, E = 6.895e10 Pa,
rho = 2766.67 kg/m^3, A = 7.2968e-5 m^2, I = 8.2189e-9 m^4) on a hub spun up from rest to
Omega_s = 6 rad/s in T_s = 15 s by Omega(t) = Omega_s / T_s (t - T_s / (2 pi) sin(2 pi t / T_s)), bending in
the plane of rotation. The ANCF strip against an independent floating-frame model with geometric
stiffening (the rotating Euler-Bernoulli beam, Rayleigh-Ritz in the hub's frame:
rho A (w'' - Omega^2 w) + EI w'''' - (T w')' = -rho A Omega' x, T = rho A Omega^2 (L^2 - x^2) / 2) and the
same model without the stiffening term T (the linear floating-frame model that Kane et al. showed to
diverge). The ANCF strip is a plate standing in the plane of rotation (normal in that plane), t = 10 mm,
w = 0.2 m, nu = 0, with the equivalent material E_p = 12 E I / (t^3 w), rho_p = rho A / (t w): its plate
bending stiffness is E I and its mass per length rho A, as Kane's beam; its axial stiffness E_p t w is
13 times Kane's E A, which the transverse response does not feel (the stiffening tension is
centrifugal). A strip with Kane's own section (36.8 mm x 1.98 mm) bending about its strong axis buckles
sideways (lateral-torsional) under the spin-up moment: the ANCF model of it does, near t = 3 s.

    python examples/kane_spin_up.py [--nx 8] [--t-end 20] [--out docs/figures]

Writes docs/figures/kane_spin_up.png and prints the tip deflections in the hub's frame.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

L, E, RHO, AREA, INERTIA = 8.0, 6.895e10, 2766.67, 7.2968e-5, 8.2189e-9
OMEGA_S, T_S = 6.0, 15.0


#: the ANCF strip: plate bending in the plane of rotation with these plate dimensions and equivalent
#: material, E_p t^3 w / 12 = E I and rho_p t w = rho A (module docstring)
STRIP_T, STRIP_W = 0.01, 0.2


def kane_case(nx: int, t_end: float, out: str, rtol: float = 1e-5, *, omega_s=OMEGA_S, t_s=T_S,
              fixed_step: float | None = None, alpha: float = 0.0):
    from ancf_taichi.config import Case

    E_p = 12.0 * E * INERTIA / (STRIP_T**3 * STRIP_W)
    rho_p = RHO * AREA / (STRIP_T * STRIP_W)
    solver = {"kind": "transient", "t_end": t_end, "dt_output": 0.1, "rtol": rtol, "atol": rtol,
              "alpha": alpha, "h_max": 0.05}
    if fixed_step:
        solver.update(fixed_step=True, h_initial=fixed_step, dt_output=fixed_step)
    return Case.from_dict({
        "name": "kane_spin_up",
        # the strip stands in the x-z plane (normal along y, in the plane of rotation): it bends in x-y
        "geometry": {"kind": "plate", "length": L, "width": STRIP_W, "nx": nx, "ny": 1,
                     "rotation_deg": [90.0, 0.0, 0.0]},
        "material": {"E": E_p, "nu": 0.0, "rho": rho_p, "thickness": STRIP_T},
        "rotor": {"axis": [0.0, 0.0, 1.0], "omega": omega_s, "spin_up": t_s},
        "solver": solver,
        "output": {"dir": out, "vtk": False, "plots": False},
    })


def floating_frame(times, *, stiffening: bool = True, n_basis: int = 8, omega_s=OMEGA_S, t_s=T_S,
                   length=L):
    """Tip deflection (m) in the hub's frame of the rotating Euler-Bernoulli cantilever, Rayleigh-Ritz with
    integrated Legendre polynomials (w(0) = w'(0) = 0), integrated by scipy's Radau."""
    from numpy.polynomial import Legendre
    from scipy.integrate import solve_ivp

    from ancf_taichi.rotor import SpeedLaw

    law = SpeedLaw(omega_s, t_s)
    x, wq = np.polynomial.legendre.leggauss(40)
    x, wq = 0.5 * (x + 1.0), 0.5 * wq
    P, D1, D2, tip = [], [], [], []
    for k in range(n_basis):
        p2 = Legendre.basis(k, domain=[0, 1])
        P.append(p2.integ(2, lbnd=0)(x))
        D1.append(p2.integ(1, lbnd=0)(x))
        D2.append(p2(x))
        tip.append(p2.integ(2, lbnd=0)(1.0))
    P, D1, D2, tip = (np.array(a).T for a in (P, D1, D2, tip))
    m = P.T @ (wq[:, None] * P)
    k = D2.T @ (wq[:, None] * D2)
    g = D1.T @ ((wq * 0.5 * (1.0 - x * x))[:, None] * D1) if stiffening else np.zeros_like(m)
    f = P.T @ (wq * x)
    M = RHO * AREA * length * m
    Kb = E * INERTIA / length**3 * k
    minv = np.linalg.inv(M)

    def rhs(t, y):
        n = n_basis
        c, cd = y[:n], y[n:]
        W, Wd = law.speed(t), law.acceleration(t)
        K = Kb + RHO * AREA * length * W * W * (g - m)
        F = -RHO * AREA * length * Wd * f  # -rho A Omega' int x w dx / L^2
        return np.concatenate([cd, minv @ (F - K @ c)])

    sol = solve_ivp(rhs, (times[0], times[-1]), np.zeros(2 * n_basis), method="Radau", t_eval=times,
                    rtol=1e-9, atol=1e-12)
    return length * (sol.y[:n_basis].T @ tip)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--nx", type=int, default=8)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--results", default="results/kane_spin_up")
    ap.add_argument("--reuse", action="store_true", help="plot the ANCF run already in --results")
    ap.add_argument("--alpha", type=float, default=-0.05,
                    help="HHT alpha (-0.05: 53 493 adaptive steps; 0, no dissipation of the unresolved "
                         "membrane modes: 99 532)")
    args = ap.parse_args(argv)
    from ancf_taichi.analyses.transient import run_transient
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    case = kane_case(args.nx, args.t_end, args.results, alpha=args.alpha)
    if args.reuse:
        summary = json.loads((Path(args.results) / "summary.json").read_text())
    else:
        summary = run_transient(case, progress=False)
    data = np.loadtxt(Path(args.results) / "tip_history.csv", delimiter=",", skiprows=1)
    t, uy = data[:, 0], data[:, 8]  # tip_mid u_y (columns: t, then tip_corner_0, tip_corner_1, tip_mid)
    ref = floating_frame(t)
    lin = floating_frame(t[t <= 9.0], stiffening=False)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    ax.plot(t, uy, "k-", lw=2, label=f"ANCF thin-plate strip ({args.nx} elements, inertial coordinates)")
    ax.plot(t, ref, "r--", lw=1.5, label="floating frame with geometric stiffening (Rayleigh-Ritz)")
    ax.plot(t[t <= 9.0], lin, "b:", lw=1.5, label="floating frame, linear (no stiffening)")
    ax.set_ylim(min(uy.min(), ref.min()) * 1.6, 0.3)
    ax.axvline(T_S, color="0.6", lw=0.8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("tip deflection in the hub's frame (m)")
    ax.set_title("Kane's spin-up beam: 0 to 6 rad/s in 15 s")
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(args.out) / "kane_spin_up.png", dpi=120)
    i = int(np.argmin(uy))
    j = int(np.argmin(ref))
    res = {"ancf_min_m": float(uy[i]), "ancf_t_min_s": float(t[i]), "ref_min_m": float(ref[j]),
           "ref_t_min_s": float(t[j]), "ancf_end_m": float(uy[-1]), "ref_end_m": float(ref[-1]),
           "max_abs_difference_m": float(np.max(np.abs(uy - ref))), "linear_at_9s_m": float(lin[-1]),
           "steps": summary["solver_stats"].get("steps")}
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
