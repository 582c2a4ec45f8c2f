#!/usr/bin/env python
"""A windIO reference blade end to end (issue 15): set-up, modes, linear and nonlinear static, a transient.

One process, one model (``[geometry] kind = "windio"``), every analysis on it in turn, each timed (wall
and process CPU) with the peak resident memory after it:

* ``model``       - Taichi init, the file read and validated by windio, the mesh, the laminates, Model;
* ``modes``       - the first ``--modes`` modes (shift-invert Lanczos about the reference);
* ``linear``      - linear static deflection under gravity (flapwise, the blade's own -z);
* ``nonlinear``   - nonlinear static under gravity in ``--load-steps`` load steps;
* ``transient``   - ``--t-end`` s of gravity applied suddenly from rest (HHT, adaptive), with the blade's
  structural damping as stiffness-proportional Rayleigh damping ``C = b K(q0)`` (``--rayleigh A B``;
  default ``b = BLADE_DAMPING_S``).

The damping: the IEA-15 OpenFAST model's BeamDyn blade file (IEAWindTask37/IEA-15-240-RWT,
``OpenFAST/IEA-15-240-RWT/IEA-15-240-RWT_BeamDyn_blade.dat``, ``damp_type = 1``) damps the blade
stiffness-proportionally with ``mu = 2.28e-3`` to ``2.97e-3`` s by strain component; ``b = 2.5e-3`` s lies
between them (damping ratio ``b omega / 2``: 0.40 % at f1 = 0.51 Hz, 2.8 % at f6 = 3.6 Hz). Without it the
modes that HHT resolves ring on, the local TE-strip motion among them, and the step collapses: the undamped
40 x 32 run (``--rayleigh 0 0``) took 36 736 steps and 2 h for 10 s, the damped one 1051 steps and
3 min (docs/windio.md, "10 s with the blade's structural damping").

The resolution (``--sections`` span sections, ``--around`` elements around the section) should be the
one the convergence table of docs/windio.md gives for f1-f6 within 1 %. Prints a table and writes JSON.

``--continue-from CHECKPOINT`` continues the transient from the ``checkpoint.npz`` of an earlier run of
this script (one stopped before ``--t-end``) instead of starting it from rest. The checkpoint's case must be
this run's case: only its output folder may differ, and solver keys added to the case file after the
checkpoint was written, if their values here are the ones the older code used without them
(``LATER_KEYS``). The JSON records where the transient was continued from.

SIGTERM and Ctrl-C stop the transient the way Ctrl-C stops ``ancf-blade run``: the results so far and the
checkpoint are written, and the JSON is still written.

Usage::

    python benchmarks/windio_blade.py [--turbine IEA-15-240-RWT] [--sections 30] [--around 32]
           [--layer-edges continuous] [--t-end 10] [--rayleigh 0 2.5e-3] [--skip transient]
           [--continue-from DIR/transient/checkpoint.npz]
           [--out benchmarks/results/windio_blade_latest.json]
"""
import argparse
import os
import resource
import signal
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ancf_taichi.geometry.windio_mesh import LAYER_EDGES  # noqa: E402

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "windio_blade_latest.json"
STAGES = ("modes", "linear", "nonlinear", "transient")
#: the transient's patient Newton (a tangent and a factorisation cost ~30 iterations on these blades)
TRANSIENT_SOLVER = {"max_newton": 20, "refresh_iterations": 12, "refresh_contraction": 0.9}
#: the blade's structural damping, stiffness-proportional (s): between the IEA-15 BeamDyn file's mu (module
#: docstring)
BLADE_DAMPING_S = 2.5e-3
#: keys that entered the case file after ee7a219, with the values ee7a219 used without them (its HHT
#: defaults, its continuous skin): a checkpoint written then continues with them
LATER_KEYS = {"solver": dict(TRANSIENT_SOLVER), "geometry": {"layer_edges": "continuous"}}


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def timed(fn):
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, {"wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0,
                 "peak_rss_mb": peak_rss_mb()}


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def continued_checkpoint(path: Path, case) -> dict:
    """Copy the checkpoint ``path`` into ``case``'s output folder with ``case``'s TOML, after checking that
    it was written for the same case (output folder and ``LATER_KEYS`` aside); what it held."""
    import numpy as np

    from ancf_taichi.analyses.transient import case_differences
    from ancf_taichi.io.case_toml import case_to_toml
    from ancf_taichi.io.results import read_npz, write_npz

    data = read_npz(path)
    diff = case_differences(str(data["case_toml"]), case, assumed=LATER_KEYS, ignore=("output.dir",))
    if diff:
        sys.exit(f"--continue-from {path}: the checkpoint belongs to another case (differs in {', '.join(diff)})")
    out = Path(case.output.dir)
    out.mkdir(parents=True, exist_ok=True)
    data["case_toml"] = np.array(case_to_toml(case))
    write_npz(out / "checkpoint.npz", **data)
    keep = ("t", "count_steps", "count_rejected_newton", "count_newton_iterations", "count_tangent_evaluations",
            "count_factorisations")
    return {"checkpoint": str(path), **{k: np.asarray(data[k]).item() for k in keep}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--turbine", default="IEA-15-240-RWT", help="windIO file or turbine shipped with windio")
    ap.add_argument("--sections", type=int, default=30)
    ap.add_argument("--around", type=int, default=32, help="elements around the section")
    ap.add_argument("--layer-edges", default="continuous", choices=LAYER_EDGES,
                    help="[geometry] layer_edges: the skin at its region boundaries (docs/windio.md)")
    ap.add_argument("--modes", type=int, default=6)
    ap.add_argument("--load-steps", type=int, default=5)
    ap.add_argument("--t-end", type=float, default=10.0)
    ap.add_argument("--rayleigh", type=float, nargs=2, default=(0.0, BLADE_DAMPING_S), metavar=("A", "B"),
                    help="the transient's Rayleigh damping C = A M + B K(q0) (default: 0 and the blade's "
                         f"structural damping, B = {BLADE_DAMPING_S:g} s)")
    ap.add_argument("--skip", nargs="*", default=(), choices=STAGES)
    ap.add_argument("--continue-from", type=Path, default=None, metavar="CHECKPOINT",
                    help="continue the transient from this checkpoint.npz of an earlier run")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)

    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.config import Case
    from ancf_taichi.io.results import write_json

    work = Path(tempfile.mkdtemp(prefix="windio_bench_"))
    geometry = {"kind": "windio", "file": args.turbine, "sections": args.sections,
                "elements_around": args.around, "layer_edges": args.layer_edges}

    def case(solver: dict, name: str):
        return Case.from_dict({"geometry": geometry, "loads": {"gravity": [0.0, 0.0, -9.81]},
                               "solver": solver, "output": {"dir": str(work / name), "vtk": False}})

    res = {"turbine": args.turbine, "sections": args.sections, "elements_around": args.around,
           "layer_edges": args.layer_edges, "rayleigh": list(args.rayleigh),
           "cpus": os.cpu_count(), "load_avg_start": os.getloadavg(), "stages": {}}
    (model, build_times), t = timed(lambda: build_model(case({"kind": "modes"}, "model")))
    t.update(build_times)
    res["stages"]["model"] = t
    res["n_elements"], res["n_free"] = int(model.mesh.n_elements), int(model.n)
    res["mass_kg"] = float(model.total_mass)
    summaries = {}
    if "modes" not in args.skip:
        from ancf_taichi.analyses.modes import run_modes

        summaries["modes"], res["stages"]["modes"] = timed(
            lambda: run_modes(case({"kind": "modes", "n_modes": args.modes}, "modes"), model=model))
    from ancf_taichi.analyses.static import run_static

    for name, linear in (("linear", True), ("nonlinear", False)):
        if name in args.skip:
            continue
        solver = {"kind": "static", "linear": linear, "load_steps": 1 if linear else args.load_steps,
                  "tolerance": 1e-6}
        summaries[name], res["stages"][name] = timed(lambda: run_static(case(solver, name), model=model))
    if "transient" not in args.skip:
        from ancf_taichi.analyses.transient import run_transient

        solver = {"kind": "transient", "t_end": args.t_end, "dt_output": min(0.05, args.t_end / 20),
                  "rayleigh": list(args.rayleigh), **TRANSIENT_SOLVER}
        tcase = case(solver, "transient")
        if args.continue_from is not None:
            res["continued_from"] = continued_checkpoint(args.continue_from, tcase)
        signal.signal(signal.SIGTERM, _raise_interrupt)  # stop as Ctrl-C does: results and checkpoint kept
        signal.signal(signal.SIGINT, signal.default_int_handler)  # also where the shell started it ignored
        summaries["transient"], res["stages"]["transient"] = timed(
            lambda: run_transient(tcase, resume=args.continue_from is not None, progress=False, model=model))
        res["transient_dir"] = str(Path(tcase.output.dir))
    res["load_avg_end"] = os.getloadavg()
    for name, s in summaries.items():  # the numbers each stage produced, for the table
        keep = {k: v for k, v in s.items() if k in ("frequencies_hz", "status", "tip_displacements", "load_factor",
                                                    "t_reached", "solver_stats")}
        res.setdefault("results", {})[name] = keep

    print(f"{args.turbine}: {res['sections']} sections x {res['elements_around']} around, "
          f"{res['n_elements']} elements, {res['n_free']} free coordinates, mass {res['mass_kg'] / 1e3:.2f} t")
    print(f"{'stage':>10} | {'wall (s)':>9} | {'cpu (s)':>9} | {'peak RSS (MB)':>13}")
    for name, t in res["stages"].items():
        print(f"{name:>10} | {t['wall_s']:9.2f} | {t['cpu_s']:9.2f} | {t['peak_rss_mb']:13.0f}")
    print(f"load average {res['load_avg_start']} -> {res['load_avg_end']}")
    write_json(args.out, res)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
