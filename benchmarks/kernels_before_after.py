#!/usr/bin/env python
"""Element kernels before and after the compile-once refactor, side by side in one process.

``previous``: the kernels of commit d7fa408 (benchmarks/baselines/thin_plate_d7fa408.py: per-instance
Taichi fields, isotropic constants as 0-d fields); ``current``: ancf_taichi/element/thin_plate.py
(module-level kernels, every array an ndarray argument, the section as a packed covariant stiffness).
For each blade size: the force kernel alone and the tangent kernel alone (best of repeats, wall and CPU
time per element), the tangent in force evaluations, and the largest difference of the two versions'
forces and element tangents (they compute the same energy).

Usage::

    python benchmarks/kernels_before_after.py [--sections 16 64 128] [--out FILE.json]
"""
import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE / "baselines"))
DEFAULT_OUT = HERE / "results" / "kernels_before_after_latest.json"


def best(fn, target=0.3, repeats=7):
    w = c = float("inf")
    for _ in range(repeats):
        n, t0, c0 = 0, time.perf_counter(), time.process_time()
        while True:
            fn()
            n += 1
            if time.perf_counter() - t0 > target / repeats:
                break
        w = min(w, (time.perf_counter() - t0) / n)
        c = min(c, (time.process_time() - c0) / n)
    return {"best": w, "cpu_best": c}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sections", type=int, nargs="+", default=[16, 64, 128])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)

    import numpy as np

    from ancf_taichi.runtime import init_taichi

    ti = init_taichi("cpu", "f64", cpu_max_num_threads=args.threads)
    from thin_plate_d7fa408 import ThinPlateKernels as Previous

    from ancf_taichi.config import default_case
    from ancf_taichi.element.thin_plate import ThinPlateKernels as Current
    from ancf_taichi.geometry.blade import blade_mesh

    case = default_case()
    rows, out = [], {"threads": args.threads, "sizes": []}
    for n_sec in args.sections:
        g = case.geometry.__class__(**{**case.geometry.__dict__, "sections": n_sec})
        mesh = blade_mesh(g)
        ne = mesh.n_elements
        rng = np.random.default_rng(1)
        q = mesh.nodes.reshape(-1) + 1e-3 * rng.standard_normal(mesh.n_dofs)
        res = {"sections": n_sec, "n_elements": ne}
        grads, tans = {}, {}
        for name, cls in (("previous", Previous), ("current", Current)):
            k = cls(mesh, case.material, 4)
            grads[name] = k.gradient(q)
            tans[name] = k.element_tangents(q)
            qv, fv, wv = np.ascontiguousarray(q), np.zeros(mesh.n_dofs), np.empty(ne)
            if name == "previous":
                force = lambda: (k._force_kernel_gather(qv, fv, wv), ti.sync())  # noqa: E731
                k.set_q(q)
                rel = k.eps_machine ** 0.5
                tangent = lambda: (k._tangent_kernel(rel, 0), ti.sync())  # noqa: E731
            else:
                Ke = np.empty((ne, 36, 36))
                force = lambda: (k.launch_force(qv, fv, wv), ti.sync())  # noqa: E731
                tangent = lambda: (k.launch_tangent(qv, Ke, k.eps_machine ** 0.5, 0), ti.sync())  # noqa: E731
            res[name] = {"force": best(force), "tangent": best(tangent, target=1.0, repeats=3)}
            del k
        scale = np.abs(grads["previous"]).max()
        res["force_max_rel_diff"] = float(np.abs(grads["current"] - grads["previous"]).max() / scale)
        res["tangent_max_rel_diff"] = float(np.abs(tans["current"] - tans["previous"]).max()
                                            / np.abs(tans["previous"]).max())
        out["sizes"].append(res)
        for name in ("previous", "current"):
            r = res[name]
            rows.append((n_sec, ne, name, r["force"]["best"] / ne * 1e6, r["force"]["cpu_best"] / ne * 1e6,
                         r["tangent"]["best"] / ne * 1e6, r["tangent"]["best"] / r["force"]["best"]))
        print(f"  {n_sec} sections: force diff {res['force_max_rel_diff']:.1e}, tangent diff "
              f"{res['tangent_max_rel_diff']:.1e}", flush=True)
    head = ("sections", "elements", "kernels", "force us/el", "force cpu us/el", "tangent us/el",
            "tangent/force")
    print(" | ".join(f"{h:>15}" for h in head))
    for r in rows:
        print(" | ".join([f"{r[0]:>15}", f"{r[1]:>15}", f"{r[2]:>15}"] + [f"{x:15.2f}" for x in r[3:]]))
    for s in out["sizes"]:
        p, c = s["previous"], s["current"]
        print(f"  {s['sections']} sections: current/previous force {c['force']['best'] / p['force']['best']:.2f}, "
              f"tangent {c['tangent']['best'] / p['tangent']['best']:.2f} (wall; <1 is faster)")
    print(f"load average {os.getloadavg()}")
    from ancf_taichi.io.results import write_json

    write_json(args.out, out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
