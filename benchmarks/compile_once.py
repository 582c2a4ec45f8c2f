#!/usr/bin/env python
"""Compile and start-up times of the element kernels: cold, warm, and another mesh size, before and after.

Issue 10 ("compile once, run any mesh"): every probe runs in a fresh Python process with its own Taichi
offline cache folder (TI_OFFLINE_CACHE_FILE_PATH), so "cold" is a machine that never compiled the
kernels, "warm" a later process with the cache the cold one left, and "other shape" a later process
(warm cache) that builds a blade of another size, material and Gauss rule. In each process:

* ``ready_s``   - interpreter start to a model built and its force and tangent evaluated once (what a
                  CLI call or a sweep case pays before it integrates), measured from inside the process
                  (imports included);
* ``force_first_s`` / ``tangent_first_s`` - the first call of each kernel (compile or cache load, plus
                  one run), minus a second call's time: the compile (or load) time;
* ``second_model_s`` - the first force + tangent calls of a second model (another mesh size and
                  material, the same Gauss rule) in the same process (nothing may compile);
* ``gauss5_model_s`` - the same for a third model with the 5 x 5 rule: the point count is the kernels'
                  one compile-time parameter, so this compiles (cold) or loads (warm) one instance more.

``--kernels previous`` runs the kernels of commit d7fa408 (benchmarks/baselines/thin_plate_d7fa408.py,
per-instance Taichi fields) for the side-by-side baseline; ``unrolled`` and ``compact`` the current
kernels' two variants (issue 17: loops over the nodal vectors unrolled, or run-time loops, forced for
every model of the probe); ``current`` the variant each mesh gets by default; ``both`` (default) runs
previous and current, ``all`` previous, unrolled and compact, in one invocation. ``--cli`` also times the default case end to end (``ancf-blade run``) cold and warm.

Usage::

    python benchmarks/compile_once.py                  # both kernel versions, prints a table, writes JSON
    python benchmarks/compile_once.py --cli --out benchmarks/results/compile_once_latest.json
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "compile_once_latest.json"

PROBE = r'''
import json, sys, time
t_start = time.perf_counter()
sys.path.insert(0, {root!r}); sys.path.insert(0, {baselines!r})
import numpy as np
from ancf_taichi.runtime import init_taichi
init_taichi("cpu", "f64")
from ancf_taichi.config import default_case, MaterialConfig
from ancf_taichi.geometry.blade import blade_mesh
if {previous!r}:
    from thin_plate_d7fa408 import ThinPlateKernels
else:
    from ancf_taichi.element.thin_plate import ThinPlateKernels
case = default_case()
g = case.geometry.__class__(**{{**case.geometry.__dict__, "sections": {sections}}})
mesh = blade_mesh(g)
q = mesh.nodes.reshape(-1) * 1.0001
out = {{}}
kw = {{}} if {variant!r} in ("previous", "current") else {{"unroll": {variant!r} == "unrolled"}}
k = ThinPlateKernels(mesh, case.material, 4, **kw)
t0 = time.perf_counter(); k.gradient(q); t1 = time.perf_counter(); k.gradient(q); t2 = time.perf_counter()
out["force_first_s"] = (t1 - t0) - (t2 - t1)
t0 = time.perf_counter(); k.element_tangents(q); t1 = time.perf_counter(); k.element_tangents(q)
t2 = time.perf_counter()
out["tangent_first_s"] = (t1 - t0) - (t2 - t1)
out["ready_s"] = time.perf_counter() - t_start
g2 = case.geometry.__class__(**{{**case.geometry.__dict__, "sections": {sections} + 3}})
mesh2 = blade_mesh(g2)
k2 = ThinPlateKernels(mesh2, MaterialConfig(E=2e10, nu=0.3, rho=1900.0, thickness=0.02), 4, **kw)
t0 = time.perf_counter(); k2.gradient(mesh2.nodes.reshape(-1)); k2.element_tangents(mesh2.nodes.reshape(-1))
out["second_model_s"] = time.perf_counter() - t0
k3 = ThinPlateKernels(mesh2, case.material, 5, **kw)
t0 = time.perf_counter(); k3.gradient(mesh2.nodes.reshape(-1)); k3.element_tangents(mesh2.nodes.reshape(-1))
out["gauss5_model_s"] = time.perf_counter() - t0
print("RESULT " + json.dumps(out))
'''


def probe(cache: str, sections: int, variant: str) -> dict:
    code = PROBE.format(root=str(ROOT), baselines=str(HERE / "baselines"), previous=variant == "previous",
                        sections=sections, variant=variant)
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT)
    wall = time.perf_counter() - t0
    line = [x for x in proc.stdout.splitlines() if x.startswith("RESULT ")]
    if proc.returncode != 0 or not line:
        raise RuntimeError(f"probe failed ({proc.returncode}): {proc.stderr[-2000:]}")
    res = json.loads(line[0][7:])
    res["process_wall_s"] = wall
    return res


def cli_run(cache: str, out_dir: str) -> float:
    env = dict(os.environ, TI_OFFLINE_CACHE_FILE_PATH=cache)
    cmd = [sys.executable, "-m", "ancf_taichi.cli", "run", "--out", out_dir, "-q"]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=ROOT)
    if proc.returncode != 0:
        raise RuntimeError(f"ancf-blade run failed: {proc.stderr[-2000:]}")
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kernels", choices=("both", "all", "current", "previous", "unrolled", "compact"),
                    default="both")
    ap.add_argument("--sections", type=int, default=4, help="blade sections of the first model (default 4)")
    ap.add_argument("--cli", action="store_true", help="also time `ancf-blade run` cold and warm")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    versions = {"both": ("previous", "current"), "all": ("previous", "unrolled", "compact")}.get(
        args.kernels, (args.kernels,))
    results = {"machine": {"cpus": os.cpu_count(), "load_avg": os.getloadavg()}, "runs": {}}
    rows = []
    for version in versions:
        with tempfile.TemporaryDirectory(prefix="ticache_") as cache:
            r = {"cold": probe(cache, args.sections, version),
                 "warm": probe(cache, args.sections, version),
                 "warm_other_shape": probe(cache, args.sections + 7, version)}
        results["runs"][version] = r
        for name, v in r.items():
            rows.append((version, name, v["force_first_s"], v["tangent_first_s"], v["second_model_s"],
                         v["gauss5_model_s"], v["ready_s"], v["process_wall_s"]))
    if args.cli:
        with tempfile.TemporaryDirectory(prefix="ticache_") as cache, tempfile.TemporaryDirectory() as out:
            results["cli_default_run_s"] = {"cold": cli_run(cache, out + "/a"), "warm": cli_run(cache, out + "/b")}
    head = ("kernels", "process", "force 1st (s)", "tangent 1st (s)", "2nd model (s)", "gauss 5 (s)", "ready (s)",
            "wall (s)")
    print(" | ".join(f"{h:>15}" for h in head))
    for r in rows:
        print(" | ".join([f"{r[0]:>15}", f"{r[1]:>15}"] + [f"{x:15.2f}" for x in r[2:]]))
    if "cli_default_run_s" in results:
        c = results["cli_default_run_s"]
        print(f"ancf-blade run (default case): cold {c['cold']:.2f} s, warm {c['warm']:.2f} s")
    print(f"load average during the run: {os.getloadavg()}")
    sys.path.insert(0, str(ROOT))
    from ancf_taichi.io.results import write_json

    write_json(args.out, results)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
