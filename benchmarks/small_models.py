#!/usr/bin/env python
"""Small models are overhead-bound (issue 17): launch costs, the force call, the HHT step, start-up.

In one process (warm offline cache assumed; run it twice on a fresh machine), side by side:

* ``trivial_launch``      - a kernel with one ndarray argument that writes one number (the floor);
* ``force_call``          - ``ThinPlateKernels.gradient`` on the default 6-element blade (q in, force out),
                            its launch bound once (ancf_taichi/launch.py);
* ``force_call_ordinary`` - the same call with bound launches switched off (``ANCF_TAICHI_BOUND_LAUNCH=0``:
                            per-mesh data as Taichi ndarrays, an ordinary kernel call per launch, as
                            before issue 17);
* ``force_kernel``        - an ordinary launch of the force kernel alone (``launch_force``) on the
                            caller's numpy arrays;
* ``tangent_call``        - ``ThinPlateKernels.element_tangents`` (bound; below 32 elements the force
                            kernel on perturbed element copies), ``tangent_call_kernel`` the tangent
                            kernel on the same model, and ``tangent_call_ordinary``;
* ``hht_step``            - one HHT-alpha step with the Newton matrix reused, 8-element plate (the
                            10 m x 1 m x 0.05 m steel strip of benchmarks/exudyn_plate.py), from
                            ``ancf_taichi.solvers.hht`` internals as benchmarks/run.py measures it;
* ``ready_s``             - this process's start to a default model built with both kernels run once
                            (imports, ti.init, front end, cache load, model set-up).

Best of repeats, wall and CPU time (the machine is shared: CPU time is the steadier measure).
``--threads N`` sets Taichi's CPU thread count (default 2, as the CLI; 1 removes thread start-up).

Usage::

    python benchmarks/small_models.py [--threads 1] [--out benchmarks/results/small_models_latest.json]
"""
import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "small_models_latest.json"


def best(fn, repeats=200, inner=5):
    """(best wall, best CPU) seconds per call over ``repeats`` batches of ``inner`` calls."""
    w, c = float("inf"), float("inf")
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(inner):
            fn()
        w = min(w, (time.perf_counter() - t0) / inner)
        c = min(c, (time.process_time() - c0) / inner)
    return {"best": w, "cpu_best": c}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args(argv)

    import numpy as np

    from ancf_taichi.runtime import init_taichi

    ti = init_taichi("cpu", "f64", cpu_max_num_threads=args.threads)
    from ancf_taichi.config import default_case
    from ancf_taichi.element import thin_plate
    from ancf_taichi.geometry.blade import blade_mesh
    from ancf_taichi.model import Model

    case = default_case()
    model = Model(blade_mesh(case.geometry), case.material, case.loads, case.solver.gauss)
    q_full = model.q0_full * 1.0001
    model.elastic_force_full(q_full)
    model.stiffness(model.q0)
    ready = time.perf_counter() - T_START
    k = model.kernels
    res = {"threads": args.threads, "ready_s": ready, "n_elements": model.mesh.n_elements}

    @ti.kernel
    def trivial(out: ti.types.ndarray(ndim=1)):
        for i in range(1):
            out[i] = 1.0

    one = ti.ndarray(float, shape=1)
    trivial(one)
    res["trivial_launch"] = best(lambda: (trivial(one), ti.sync()), args.repeats)
    res["force_call"] = best(lambda: k.gradient(q_full), args.repeats)
    qv = np.ascontiguousarray(q_full)
    fv, wv = np.zeros_like(qv), np.empty(k.n_elem)
    from ancf_taichi.launch import ENV_SWITCH
    res["force_kernel"] = best(lambda: (k.launch_force(qv, fv, wv), ti.sync()), args.repeats)
    res["tangent_call"] = best(lambda: k.element_tangents(q_full), max(args.repeats // 4, 5))
    k_tan = thin_plate.ThinPlateKernels(model.mesh, model.section, model.gauss, tangent="kernel")
    k_tan.element_tangents(q_full)
    res["tangent_call_kernel"] = best(lambda: k_tan.element_tangents(q_full), max(args.repeats // 4, 5))
    os.environ[ENV_SWITCH] = "0"  # the same kernels, every launch an ordinary call (the previous path)
    try:
        k_ord = thin_plate.ThinPlateKernels(model.mesh, model.section, model.gauss)
    finally:
        del os.environ[ENV_SWITCH]
    k_ord.gradient(q_full)
    k_ord.element_tangents(q_full)
    res["force_call_ordinary"] = best(lambda: k_ord.gradient(q_full), args.repeats)
    res["tangent_call_ordinary"] = best(lambda: k_ord.element_tangents(q_full), max(args.repeats // 4, 5))
    k_unr = thin_plate.ThinPlateKernels(model.mesh, model.section, model.gauss, unroll=not k.unroll)
    k_unr.gradient(q_full)
    k_unr.element_tangents(q_full)
    other = "unrolled" if k_unr.unroll else "compact"
    res[f"force_call_{other}"] = best(lambda: k_unr.gradient(q_full), args.repeats)
    res[f"tangent_call_{other}"] = best(lambda: k_unr.element_tangents(q_full), max(args.repeats // 4, 5))
    res["default_variant"] = "unrolled" if k.unroll else "compact"

    # the two variants per element, bound launches, on plate strips of growing size (where the
    # default switches: thin_plate.UNROLL_MIN_ELEMENTS)
    from ancf_taichi.geometry.plate import plate_mesh

    res["variants_per_size"] = []
    for nx in (8, 32, 128, 512):
        mesh = plate_mesh(10.0, 1.0, nx, 2, clamp="x_min")
        row = {"n_elements": mesh.n_elements}
        qs = mesh.nodes.reshape(-1) * 1.0001
        for unroll in (False, True):  # the tangent kernel's two variants, and the perturbed copies
            kv = thin_plate.ThinPlateKernels(mesh, case.material, 4, unroll=unroll, tangent="kernel")
            kv.gradient(qs)
            kv.element_tangents(qs)
            name = "unrolled" if unroll else "compact"
            row[f"force_{name}"] = best(lambda: kv.gradient(qs), max(5, args.repeats // 10), 3)["best"]
            row[f"tangent_{name}"] = best(lambda: kv.element_tangents(qs), max(3, args.repeats // 40), 1)["best"]
        if mesh.n_elements < thin_plate.COPIES_TANGENT_BELOW:
            kc = thin_plate.ThinPlateKernels(mesh, case.material, 4, unroll=False, tangent="copies")
            kc.element_tangents(qs)
            row["tangent_copies"] = best(lambda: kc.element_tangents(qs), max(3, args.repeats // 40), 1)["best"]
        res["variants_per_size"].append(row)

    # HHT step on the 8-element strip (the Exudyn comparison's plate), matrix reused
    from ancf_taichi.config import Case

    strip = Case.from_dict({"geometry": {"kind": "plate", "length": 10.0, "width": 1.0, "nx": 8, "ny": 1,
                                         "clamp": "x_min"},
                            "material": {"E": 2.0e11, "nu": 0.3, "rho": 7850.0, "thickness": 0.05},
                            "loads": {"gravity": [0.0, 0.0, -9.81]}})
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from run import hht_steps  # the step measurement of benchmarks/run.py

    from ancf_taichi.geometry.plate import plate_mesh

    g = strip.geometry
    pm = Model(plate_mesh(g.length, g.width, g.nx, g.ny, clamp=g.clamp), strip.material, strip.loads)
    res["hht_step"] = hht_steps(pm, 1e-3, 200, 0, budget=5.0)

    print(f"threads {args.threads}, {res['n_elements']} elements, ready in {ready:.2f} s")
    print(f"{'measure':>22} | {'wall (us)':>10} | {'cpu (us)':>10} | {'x trivial (wall)':>16}")
    floor = res["trivial_launch"]["best"]
    print(f"(force_call, tangent_call: the default {res['default_variant']} kernels, bound launches)")
    for name in ("trivial_launch", "force_call", "force_call_ordinary", f"force_call_{other}", "force_kernel",
                 "tangent_call", "tangent_call_kernel", "tangent_call_ordinary", f"tangent_call_{other}"):
        r = res[name]
        print(f"{name:>22} | {r['best'] * 1e6:10.1f} | {r['cpu_best'] * 1e6:10.1f} | {r['best'] / floor:16.2f}")
    hs = res["hht_step"].get("reused", {})
    if hs:
        print(f"{'hht_step (8x1 plate)':>22} | {hs['best'] * 1e6:10.1f} | {hs.get('cpu_best', float('nan')) * 1e6:10.1f} |")
    print(f"\n{'elements':>9} | {'force compact':>14} | {'force unrolled':>14} | {'tangent compact':>15} | "
          f"{'tangent unrolled':>16} | {'tangent copies':>14}   (us per call, bound launches)")
    for row in res["variants_per_size"]:
        copies = f"{row['tangent_copies'] * 1e6:14.1f}" if "tangent_copies" in row else f"{'-':>14}"
        print(f"{row['n_elements']:9d} | {row['force_compact'] * 1e6:14.1f} | {row['force_unrolled'] * 1e6:14.1f} | "
              f"{row['tangent_compact'] * 1e6:15.1f} | {row['tangent_unrolled'] * 1e6:16.1f} | {copies}")
    print(f"load average {os.getloadavg()}")
    from ancf_taichi.io.results import write_json

    write_json(args.out, res)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
