"""The default run's wall time and where its CPU goes: this process and its children (the figure worker).

Each run is a fresh process that calls ``ancf_taichi.cli.main(["run", "-q"])`` in a new folder, with one
checkout of this repository on PYTHONPATH; the checkouts alternate run by run, so that they see the
same machine. Usage::

    git worktree add --detach /tmp/old <commit>
    python benchmarks/default_run_split.py /tmp/old . [--runs 3] [--out results.json]

Prints a table and writes JSON (default benchmarks/results/default_run_split.json).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import os, resource, sys, time
t = time.perf_counter()
from ancf_taichi.cli import main
rc = main(["run", "-q"])
wall = time.perf_counter() - t
s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
print("SPLIT", rc, wall, s.ru_utime + s.ru_stime, c.ru_utime + c.ru_stime)
"""


def one_run(tree: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run([sys.executable, "-c", CHILD], cwd=d, env=env, capture_output=True, text=True)
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("SPLIT")]
    if out.returncode != 0 or not line:
        raise SystemExit(f"run in {tree} failed (exit {out.returncode}): {out.stderr[-500:]}")
    _, rc, wall, own, children = line[-1].split()
    return {"rc": int(rc), "wall_s": float(wall), "cpu_s": float(own), "children_cpu_s": float(children)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trees", nargs="+", type=Path, help="checkouts of this repository")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "default_run_split.json")
    args = ap.parse_args(argv)
    trees = [t.resolve() for t in args.trees]
    res = {"load_before": os.getloadavg(), "runs": {str(t): [] for t in trees}}
    for t in trees:  # warm-up: Taichi's offline cache, the page cache
        one_run(t)
    for _ in range(args.runs):
        for t in trees:
            res["runs"][str(t)].append(one_run(t))
    res["load_after"] = os.getloadavg()
    print(f"load average before {res['load_before'][0]:.2f}, after {res['load_after'][0]:.2f}")
    print("| tree | wall (s) | this process, CPU (s) | children, CPU (s) |")
    print("|---|---|---|---|")
    for t, rows in res["runs"].items():
        f = lambda k: ", ".join(f"{r[k]:.2f}" for r in rows)  # noqa: E731
        print(f"| {t} | {f('wall_s')} | {f('cpu_s')} | {f('children_cpu_s')} |")
    from ancf_taichi.io.results import write_json

    write_json(args.out, res)
    print(f"results written to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
