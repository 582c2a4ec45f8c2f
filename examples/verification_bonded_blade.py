"""Example 1 with the bonded trailing edge: the ANCF runs behind docs/validation.md, "Example 1 with the
bonded trailing edge against merged-node decks" (issue 11). The CalculiX side is `ancf-blade crosscheck`
(and the hand-written *FREQUENCY perturbation decks named there).

Subcommands (all: fit section, 12 elements per skin, bonded trailing edge, gravity along -z; E = 1 GPa
unless ``--E``):

* ``linear``  -- linear tip deflections under 1 g and f1..f6 for several span divisions and clamps;
* ``static``  -- nonlinear static tips at load factors (each level from rest in 10 load steps, tolerance
  1e-6, as the crosscheck runs them);
* ``arc``     -- the arc-length path (Crisfield): load factor, tip u_z, stiffness parameter S_p and
  whether the tangent is positive definite at every step; where the tangent first loses positive
  definiteness with S_p still well above 0 it is a bifurcation, where S_p -> 0 a limit point;
* ``eigpath`` -- the six lowest eigenpairs of (K(q), M) on the load-control path at given load factors,
  each mode located by the share of |r|^2 in eighths of the span and its largest node (the prestressed
  frequencies to set beside CalculiX's *FREQUENCY perturbation steps).

Each writes ``OUT/<subcommand>_<sections>_<clamp>.json`` and logs one line per result.

    python examples/verification_bonded_blade.py linear --sections 1,2,4 --clamps full,rotation
    python examples/verification_bonded_blade.py static --sections 16 --clamps rotation --levels 0.1,0.2
    python examples/verification_bonded_blade.py arc --sections 8 --clamps full --load-steps 100 --budget 70
    python examples/verification_bonded_blade.py eigpath --sections 8 --clamps full --levels 0.1,0.2,0.22,0.2297
"""
from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np

log = logging.getLogger("verification_bonded_blade")
TIPS = ("tip_le", "tip_mid", "tip_te")


def model_of(sections: int, clamp: str, E: float, chord: float, taper_deg: float):
    from ancf_taichi.config import GeometryConfig, LoadsConfig, MaterialConfig
    from ancf_taichi.geometry.blade import blade_mesh
    from ancf_taichi.model import Model

    mesh = blade_mesh(GeometryConfig(section_model="fit", elements_per_skin=12, sections=sections,
                                     chord=chord, taper_deg=taper_deg))
    return Model(mesh, MaterialConfig(E=E), LoadsConfig(gravity=(0.0, 0.0, -9.81)), junction="bonded",
                 root_clamp=clamp)


def tips_uz(m, q) -> dict:
    return {n: float(m.displacement(n, q)[2]) for n in TIPS}


def lowest_modes(m, q, k: int = 6):
    """(frequencies in Hz, negative for a negative eigenvalue, eigenvectors) of (K(q), M)."""
    import scipy.sparse.linalg as spla

    w2, V = spla.eigsh(m.stiffness(q).tocsc(), k=k, M=m.mass().tocsc(), sigma=-1e-3, which="LM")
    o = np.argsort(w2)
    return np.sign(w2[o]) * np.sqrt(np.abs(w2[o])) / (2.0 * np.pi), V[:, o]


def run_linear(m, args) -> dict:
    from ancf_taichi.solvers.linalg import SPDFactor

    q = m.q0 + SPDFactor(m.stiffness(m.q0)).solve(m.external_force(m.q0))
    f, _ = lowest_modes(m, m.q0)
    return {"n_free": int(m.n), "f_hz": f.tolist(), "tips_uz": tips_uz(m, q)}


def run_static(m, args) -> dict:
    from ancf_taichi.solvers.static import solve_static

    out = {}
    for lam in args.levels:
        r = solve_static(m, load_steps=10, max_load_factor=lam, tolerance=1e-6)
        out[f"{lam:g}"] = {"reached": r.load_factor, "converged": r.converged, "reason": r.reason,
                           "tips_uz": tips_uz(m, r.q)}
        log.info("lam %g: %s", lam, out[f"{lam:g}"])
    return out


def run_arc(m, args) -> dict:
    from ancf_taichi.solvers.static import solve_static

    rows = []

    def on_step(lam, q, info):
        rows.append({"lam": float(lam), **tips_uz(m, q), "S_p": info.get("stiffness_parameter"),
                     "positive_definite": bool(info.get("positive_definite"))})
        log.info("%s", rows[-1])

    r = solve_static(m, load_steps=args.load_steps, max_load_factor=args.max_load, tolerance=1e-6,
                     arc_length=True, on_step=on_step, max_steps=args.budget)
    first_loss = next((x for x in rows if not x["positive_definite"]), None)
    return {"rows": rows, "limit_point": r.limit_point, "reason": r.reason,
            "first_not_positive_definite": first_loss}


def run_eigpath(m, args) -> dict:
    from ancf_taichi.solvers.static import solve_static

    states = {}
    r = solve_static(m, load_steps=40, max_load_factor=max(args.levels), tolerance=1e-6,
                     on_step=lambda lam, q, info: states.__setitem__(float(lam), q.copy()))
    X = m.mesh.nodes[:, :3]
    eighth = np.clip((X[:, 1] / X[:, 1].max() * 8).astype(int), 0, 7)
    out = {"path_end": r.load_factor, "reason": r.reason, "states": []}
    for target in args.levels:
        lam = min(states, key=lambda x: abs(x - target))
        f, V = lowest_modes(m, states[lam])
        modes = []
        for k in range(len(f)):
            a = ((m.B @ V[:, k]).reshape(-1, 9)[:, :3] ** 2).sum(axis=1)
            modes.append({"f_hz": float(f[k]), "span_eighth_share": np.round(
                [a[eighth == j].sum() / a.sum() for j in range(8)], 3).tolist(),
                "largest_node_xyz": np.round(X[int(np.argmax(a))], 2).tolist()})
        out["states"].append({"lam": lam, "tips_uz": tips_uz(m, states[lam]), "modes": modes})
        log.info("lam %.5g: f = %s", lam, np.round(f, 4).tolist())
    return out


RUNS = {"linear": run_linear, "static": run_static, "arc": run_arc, "eigpath": run_eigpath}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", choices=sorted(RUNS))
    ap.add_argument("--sections", default="8", help="span sections, comma-separated")
    ap.add_argument("--clamps", default="full", help="root clamps, comma-separated (full, rotation)")
    ap.add_argument("--levels", default="0.1,0.2", help="load factors (static, eigpath)")
    ap.add_argument("--load-steps", type=int, default=20, help="arc: nominal steps (sets the first arc)")
    ap.add_argument("--max-load", type=float, default=0.6, help="arc: target load factor")
    ap.add_argument("--budget", type=int, default=60, help="arc: step budget")
    ap.add_argument("--E", type=float, default=1.0e9, help="Young's modulus, Pa")
    ap.add_argument("--chord", type=float, default=2.0, help="root chord, m (Example 2: 3.0)")
    ap.add_argument("--taper-deg", type=float, default=0.0, help="taper, deg (Example 2: 3.0)")
    ap.add_argument("--out", default="results/verification_bonded_blade")
    args = ap.parse_args(argv)
    args.levels = [float(x) for x in args.levels.split(",")]
    logging.basicConfig(level=logging.INFO, format="%(name)s: %(message)s")
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for sections in (int(x) for x in args.sections.split(",")):
        for clamp in args.clamps.split(","):
            t0 = time.perf_counter()
            m = model_of(sections, clamp, args.E, args.chord, args.taper_deg)
            res = {"run": args.run, "sections": sections, "clamp": clamp, "junction": m.junction,
                   "E": args.E, "chord": args.chord, "taper_deg": args.taper_deg, **RUNS[args.run](m, args)}
            res["wall_s"] = time.perf_counter() - t0
            path = out / f"{args.run}_{sections}_{clamp}.json"
            path.write_text(json.dumps(res, indent=1))
            log.info("%s %d sections, %s clamp: %s (%.0f s)", args.run, sections, clamp, path, res["wall_s"])


if __name__ == "__main__":
    main()
