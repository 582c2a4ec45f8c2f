#!/usr/bin/env python
"""How often the HHT Newton matrix needs refreshing: the same transient with the tangent refreshed after
every step, after steps that needed 2, 3, 4 (the default), 6 or 8 iterations, side by side.

The kernel experiment "how often the Newton matrix needs refreshing" of issue 6 (docs/performance.md).
Case: the paper's Example 1 blade (``paper6``) at ``--sections`` (default 16), gravity applied suddenly,
HHT-alpha (alpha = -0.05) with error control rtol = atol = 1e-6 up to ``--t-end`` (default 1 s, through
the softening of the first swing). For each policy (``refresh_iterations``; the integrator also refreshes
after a slowly contracting step and after a Newton failure): steps, rejected steps, Newton iterations,
tangent evaluations, factorisations, force evaluations, wall and CPU time, and the tip deflection at the
end against the run that refreshes after every step. One process, policies in turn, each twice (best
wall time kept), after a warm-up that compiles the kernels.

Usage::

    python benchmarks/newton_refresh.py                          # 16 sections, 1 s
    python benchmarks/newton_refresh.py --sections 8 --t-end 0.5 --out FILE.json
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
for _p in (str(ROOT), str(HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

DEFAULT_OUT = HERE / "results" / "newton_refresh_latest.json"
POLICIES = (1, 2, 3, 4, 6, 8)
COUNTERS = ("steps", "rejected_error", "rejected_newton", "newton_iterations", "tangent_evaluations",
            "factorisations", "force_evaluations")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sections", type=int, default=16)
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--policies", type=int, nargs="*", default=list(POLICIES))
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    args = ap.parse_args(argv)

    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    from ancf_taichi.solvers.hht import HHTAlpha
    from ancf_taichi.io.results import write_json
    from run import blade_model, machine_info

    case, mesh, model = blade_model({"sections": args.sections})
    HHTAlpha.from_config(case.solver).integrate(model, None, None, 0.01)  # warm-up: compile the kernels

    results = {"machine": machine_info(), "command": " ".join(["benchmarks/newton_refresh.py"] + (argv or sys.argv[1:])),
               "sections": args.sections, "n_free": int(model.n), "t_end": args.t_end, "runs": []}
    q_end = {}
    for pol in args.policies:
        best = None
        for _ in range(args.repeats):
            final = {}

            def observer(t, q, v, a):
                final["q"] = q.copy()

            integ = HHTAlpha.from_config(case.solver, refresh_iterations=pol)
            c0, t0 = time.process_time(), time.perf_counter()
            st = integ.integrate(model, None, None, args.t_end, output_times=[args.t_end], observer=observer)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if best is None or wall < best["wall_s"]:
                best = {"refresh_iterations": pol, "wall_s": wall, "cpu_s": cpu,
                        **{k: int(st[k]) for k in COUNTERS}}
                q_end[pol] = final["q"]
        best["tip_mid_uz"] = float(model.displacement("tip_mid", q_end[pol])[2])
        results["runs"].append(best)
        print(f"refresh_iterations = {pol}: {best['steps']} steps, {best['wall_s']:.1f} s", flush=True)

    ref = next((r for r in results["runs"] if r["refresh_iterations"] == 1), results["runs"][0])
    lines = ["", f"Example 1 (paper6), {args.sections} sections, n = {model.n}, gravity, HHT rtol = atol = 1e-6, "
             f"0 to {args.t_end:g} s; refresh K after a step with >= N iterations (1 = every step)",
             f"{'N':>3} | {'steps':>6} {'rej e/N':>8} {'Newton':>7} {'/step':>5} | {'tangents':>8} {'factor':>6} "
             f"{'forces':>7} | {'wall s':>7} {'cpu s':>7} {'x':>5} | {'tip u_z':>10} {'vs N=1':>8}"]
    lines.append("-" * len(lines[-1]))
    for r in results["runs"]:
        lines.append(
            f"{r['refresh_iterations']:3d} | {r['steps']:6d} {r['rejected_error']:>4d}/{r['rejected_newton']:<3d} "
            f"{r['newton_iterations']:7d} {r['newton_iterations'] / max(r['steps'], 1):5.2f} | "
            f"{r['tangent_evaluations']:8d} {r['factorisations']:6d} {r['force_evaluations']:7d} | "
            f"{r['wall_s']:7.2f} {r['cpu_s']:7.2f} {ref['wall_s'] / r['wall_s']:5.2f} | {r['tip_mid_uz']:10.6f} "
            f"{r['tip_mid_uz'] - ref['tip_mid_uz']:8.1e}")
    results["table"] = "\n".join(lines)
    print(results["table"])
    write_json(args.out, results)  # atomic; makes the folder
    print(f"results written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
