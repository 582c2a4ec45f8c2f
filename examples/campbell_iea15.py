"""Campbell diagram of the IEA 15-MW blade (windIO shell, examples/cases/iea15_rotor.toml: 16 span sections x
20 elements around, webs tied and bonded, root clamped at the hub
radius 3.97 m) turning about x (the windIO blade's flapwise direction) from 0 to 8 rpm (rated 7.56 rpm):
the steady rotating state and the modes with the Coriolis matrix at each speed, tracked by MAC, against
the 1P, 3P and 6P lines and the beam estimate f^2 = f0^2 + k (Omega / 2 pi)^2 of the file's beam
(analyses/beam_reference.py), k the Rayleigh (Southwell) coefficient of its non-rotating mode
(beam_reference.southwell_coefficient):

    k = int T(s) |phi'|^2 ds / int m |phi|^2 ds  -  int m phi_v^2 ds / int m |phi|^2 ds,
    T(s) = int_s^L m(r) (r0 + r) dr     (centrifugal tension per unit Omega^2; phi_v: in the rotor plane)

Gravity is left out (it turns once per revolution in the hub's frame).

    python examples/campbell_iea15.py [--rpm 0:8:9] [--sections 16] [--around 20] [--out docs/figures]

Writes OUT/campbell_iea15.png, RESULTS/campbell.csv and prints the table (Hz) with the beam estimate.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rpm", default="0:8:9")
    ap.add_argument("--sections", type=int, default=None, help="span sections (default: the case's)")
    ap.add_argument("--around", type=int, default=None, help="elements around (default: the case's)")
    ap.add_argument("--modes", type=int, default=6)
    ap.add_argument("--case", default=str(ROOT / "examples" / "cases" / "iea15_rotor.toml"))
    ap.add_argument("--out", default="docs/figures")
    ap.add_argument("--results", default="results/campbell_iea15")
    args = ap.parse_args(argv)
    import dataclasses

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ancf_taichi.analyses.beam_reference import blade_beam, southwell_coefficient
    from ancf_taichi.analyses.rotating import parse_speeds, run_campbell
    from ancf_taichi.config import Case, OutputConfig, SolverConfig
    from ancf_taichi.geometry.windio_blade import load_blade

    case = Case.load(args.case)
    geo = {k: v for k, v in (("sections", args.sections), ("elements_around", args.around)) if v is not None}
    case = case.replace(geometry=dataclasses.replace(case.geometry, **geo),
                        solver=SolverConfig(kind="modes", n_modes=args.modes),
                        output=OutputConfig(dir=args.results, vtk=False, plots=False))
    rpm = parse_speeds(args.rpm)
    s = run_campbell(case, rpm)
    F = np.asarray(s["campbell_hz"])

    beam = blade_beam(load_blade(case.geometry.file), n_modes=4)
    r0 = case.rotor.hub_radius
    rows = []
    for j, (f0, lab) in enumerate(zip(beam.frequencies, beam.labels)):
        k = southwell_coefficient(beam, j, r0)
        i = int(np.argmin(np.abs(F[0] - f0)))  # the shell mode nearest at rest
        est = np.sqrt(f0 ** 2 + k * (rpm / 60.0) ** 2) * F[0, i] / f0  # the beam's trend from the shell's f0
        rows.append((lab, j, k, f0, i, est))

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    for i in range(F.shape[1]):
        ax.plot(rpm, F[:, i], "o-", ms=4, lw=1.2, label=f"shell mode {i + 1}")
    for lab, j, k, f0, i, est in rows:
        ax.plot(rpm, est, "k--", lw=0.9, label="beam trend, k (Southwell)" if j == 0 else None)
        ax.annotate(f"{lab} {sum(r[0] == lab for r in rows[:j + 1])}: k = {k:.2f}", (rpm[-1], est[-1]),
                    xytext=(3, 0), textcoords="offset points", fontsize=7, va="center")
    fmax = 1.1 * float(F.max())
    for h in (1, 3, 6):
        ax.plot(rpm, h * rpm / 60.0, ":", color="grey", lw=1)
        r_end = min(rpm[-1], fmax * 60.0 / h)
        ax.annotate(f"{h}P", (r_end, h * r_end / 60.0), fontsize=8, color="grey")
    ax.axvline(7.56, color="r", lw=0.8, alpha=0.6)
    ax.annotate("rated 7.56 rpm", (7.56, 0.02 * fmax), rotation=90, fontsize=7, color="r", ha="right")
    ax.set_xlim(rpm[0], rpm[-1] * 1.12)
    ax.set_ylim(0, fmax)
    ax.set_xlabel("rotor speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    g = case.geometry
    ax.set_title(f"IEA 15-MW blade (windIO shell, {g.sections} x {g.elements_around}): Campbell diagram",
                 fontsize=10)
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / "campbell_iea15.png", dpi=130)
    plt.close(fig)

    print("rpm   " + "  ".join(f"mode{i + 1:d} Hz" for i in range(F.shape[1])))
    for r, f in zip(rpm, F):
        print(f"{r:5.2f} " + "  ".join(f"{x:9.5f}" for x in f))
    print(f"lowest MAC between neighbouring speeds: {s['min_mac']:.4f}")
    print("beam (file's 6x6, condensed, twisted), hub radius %.2f m:" % r0)
    for lab, j, k, f0, i, est in rows:
        print(f"  {lab:4s} f0 = {f0:.4f} Hz, k = {k:.3f}; shell mode {i + 1}: {F[0, i]:.4f} -> {F[-1, i]:.4f} Hz "
              f"({100 * (F[-1, i] / F[0, i] - 1):+.2f} %), beam trend {100 * (est[-1] / est[0] - 1):+.2f} %")
    return s, rows


if __name__ == "__main__":
    main()
