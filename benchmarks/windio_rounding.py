"""The conditioning of a windIO blade's ANCF model: the elastic force's rounding level, the stiffest
coordinates of K and where they sit, and the nonlinear static under flapwise gravity at a tight tolerance
(docs/windio.md, "Narrow strips and the residual floor").

    python benchmarks/windio_rounding.py --grid 10x20 [--min-width-thickness 1.0] [--out results.json]

Prints a table per grid and writes JSON (default benchmarks/results/windio_rounding.json).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

CASE = Path(__file__).resolve().parents[1] / "examples" / "cases" / "iea15_blade.toml"
DEFAULT_OUT = Path(__file__).with_name("results") / "windio_rounding.json"


def one(sections: int, around: int, min_width_thickness: float, tolerance: float) -> dict:
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.config import Case
    from ancf_taichi.solvers.static import solve_static
    from ancf_taichi.solvers.system import force_rounding

    base = Case.load(CASE)
    g = dict(base.geometry.__dict__, sections=sections, elements_around=around,
             min_width_thickness=min_width_thickness)
    case = Case.from_dict({"name": "rounding", "geometry": g, "solver": {"kind": "static"},
                           "loads": {"gravity": [-9.81, 0.0, 0.0]},
                           "output": {"dir": tempfile.mkdtemp(prefix="windio_rounding_"), "plots": False,
                                      "vtk": False}})
    model, _ = build_model(case)
    mesh = model.mesh
    qe = model.external_force(model.q0)
    rho = force_rounding(model, model.q0)
    d = model.stiffness_full(model.expand(model.q0)).diagonal()
    i = int(np.argmax(d))
    node = i // 9
    elems = np.nonzero((np.asarray(mesh.elements) == node).any(axis=1))[0]
    part_names = mesh.info["part_names"]
    t0 = time.perf_counter()
    r = solve_static(model, load_steps=4, tolerance=tolerance)
    wall = time.perf_counter() - t0
    tip = mesh.info["skin_grid"][-1]
    u = (model.expand(r.path[-1][1]) - model.expand(model.q0)).reshape(-1, 9)[tip, :3].mean(axis=0)
    return {"sections": sections, "around": around, "min_width_thickness": min_width_thickness,
            "n_elements": int(mesh.n_elements), "mass_kg": float(model.total_mass),
            "rounding_level": rho / float(np.linalg.norm(qe)),
            "k_diag_max": float(d[i]), "k_diag_max_part": part_names[int(mesh.info["part"][elems[0]])],
            "k_diag_max_s": [round(float(mesh.info["element_s"][e]), 3) for e in elems],
            "static": {"converged": bool(r.converged), "steps": r.steps, "rejected_steps": r.rejected_steps,
                       "iterations": r.iterations, "wall_s": wall, "reason": r.reason,
                       "tip_mean_m": u.tolist()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", default="10x20", help="sections x around, comma separated")
    ap.add_argument("--min-width-thickness", type=float, nargs="*", default=[0.0])
    ap.add_argument("--tolerance", type=float, default=1e-6)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)
    from ancf_taichi.io.results import write_json
    from ancf_taichi.runtime import init_taichi

    init_taichi()
    rows = []
    for g in args.grid.split(","):
        S, A = (int(x) for x in g.lower().split("x"))
        for mwt in args.min_width_thickness:
            rows.append(one(S, A, mwt, args.tolerance))
    print(f"{'grid':>7} | {'mwt':>4} | {'rounding / |Q_e|':>16} | {'max diag K':>10} | where | static")
    for r in rows:
        st = r["static"]
        print(f"{r['sections']:>3}x{r['around']:<3} | {r['min_width_thickness']:4.1f} | {r['rounding_level']:16.3g} | "
              f"{r['k_diag_max']:10.3g} | {r['k_diag_max_part']} s={r['k_diag_max_s']} | "
              f"{'ok' if st['converged'] else 'FAILED'} {st['steps']} steps, {st['iterations']} it, "
              f"{st['wall_s']:.1f} s, tip {np.round(st['tip_mean_m'], 4).tolist()}")
    write_json(args.out, {"tolerance": args.tolerance, "rows": rows})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
