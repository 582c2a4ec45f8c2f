"""The laminate section against the isotropic one: elastic force and tangent cost side by side.

Since the section refactor (element/constitutive.py) every plate element reads its stiffness as
S_cov = blockdiag(T, T)^T [[A, -B], [-B, D]] blockdiag(T, T) per Gauss point, so an isotropic shell
and a laminate run the *same* kernel on different numbers; this benchmark checks that they cost the
same (us per element per force evaluation, and per element tangent) on the composite Example 1 mesh
(examples/cases/composite_example1.toml: fit 12 per skin x ``--sections``) and its isotropic twin
([material], E = 1 GPa, t = 15 mm).

    python benchmarks/laminate_force.py [--sections 8] [--repeat 100] [--rounds 5]   # table and JSON

The two models alternate in ``--rounds`` rounds and each keeps its fastest round (the machine is
shared; single timings moved by 5x between neighbouring calls here).
"""
from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sections", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--out", default="benchmarks/results/laminate_force.json")
    args = ap.parse_args(argv)

    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    from ancf_taichi.config import Case, root_clamp_of
    from ancf_taichi.geometry import build_mesh
    from ancf_taichi.materials.skin import LaminatedSkin
    from ancf_taichi.model import Model

    case = Case.load(Path(__file__).resolve().parents[1] / "examples" / "cases" / "composite_example1.toml")
    g = dataclasses.replace(case.geometry, sections=args.sections)
    mesh = build_mesh(g)
    skin = LaminatedSkin(mesh, LaminatedSkin.from_case(case.replace(geometry=g), mesh).laminates)
    clamp = root_clamp_of(case)
    models = {"isotropic [material]": Model(mesh, case.material, root_clamp=clamp),
              "laminate (layups)": Model(mesh, case.material, root_clamp=clamp,
                                         section=skin.shell_section())}
    rng = np.random.default_rng(0)
    qs = {name: m.q0 + 1e-4 * rng.standard_normal(m.n) for name, m in models.items()}
    for name, m in models.items():  # compile and warm up
        m.elastic_force(qs[name])
        m.stiffness(qs[name])
    # the machine is shared: alternate the two models in rounds and keep each one's fastest round
    best = {name: [np.inf, np.inf] for name in models}
    n_f, n_t = max(1, args.repeat // args.rounds), max(1, args.repeat // (10 * args.rounds))
    for _ in range(args.rounds):
        for name, m in models.items():
            t0 = time.perf_counter()
            for _ in range(n_f):
                m.elastic_force(qs[name])
            best[name][0] = min(best[name][0], (time.perf_counter() - t0) / n_f)
            t0 = time.perf_counter()
            for _ in range(n_t):
                m.stiffness(qs[name])
            best[name][1] = min(best[name][1], (time.perf_counter() - t0) / n_t)
    rows = []
    for name, (tf, tk) in best.items():
        rows.append({"model": name, "n_elements": mesh.n_elements, "force_us_per_element": 1e6 * tf / mesh.n_elements,
                     "tangent_us_per_element": 1e6 * tk / mesh.n_elements, "tangent_over_force": tk / tf})
    print(f"{'model':24s} {'elements':>8s} {'force us/el':>12s} {'tangent us/el':>14s} {'tangent/force':>14s}")
    for r in rows:
        print(f"{r['model']:24s} {r['n_elements']:8d} {r['force_us_per_element']:12.3f} "
              f"{r['tangent_us_per_element']:14.2f} {r['tangent_over_force']:14.1f}")
    from ancf_taichi.io.results import write_json

    out = Path(args.out)
    write_json(out, {"rows": rows, "repeat": args.repeat, "rounds": args.rounds, "sections": args.sections})
    print(out)


if __name__ == "__main__":
    main()
