#!/usr/bin/env python
"""Sparse factorisations of the mass matrix M and the HHT iteration matrix J = M + c K, side by side.

The kernel experiment "sparse or banded Cholesky choices" of issue 6 (docs/performance.md): for the
paper's Example 1 blade (``paper6``, 6 elements per section) at several numbers of sections and the
128-section ``fit`` blade (24 elements per section), each matrix is factorised and solved by

* ``banded``   - the package's own ``SPDFactor``: reverse Cuthill-McKee, then LAPACK's banded Cholesky
  (``scipy.linalg.cholesky_banded``); what the solvers use;
* ``splu``     - SciPy's SuperLU with a symmetric ordering (MMD on A^T + A) and diagonal pivoting: a
  general sparse LU, the fallback of ``SPDFactor`` for indefinite tangents;
* ``taichi``   - Taichi's ``ti.linalg.SparseSolver`` (Eigen's simplicial LL^T, AMD ordering);
* ``cholmod``  - CHOLMOD (supernodal, AMD/METIS) through scikit-sparse, when it is installed (it needs
  SuiteSparse's headers; it is skipped with the reason otherwise).

For each: factorisation time (best of repeats), one solve, the relative residual |A x - b| / |b|, and the
factor's stored entries. J is formed with K = K(q0) and c = (1 + alpha) beta h^2 for alpha = -0.05,
h = 1e-3 s (the first step of an HHT run). One process; BLAS on one thread (as in the solvers).

Usage::

    python benchmarks/linear_solvers.py                     # sections 16 64 256 512 + 128 fit24
    python benchmarks/linear_solvers.py --sections 16 64 --no-fit --out FILE.json
"""
# no "from __future__ import annotations": Taichi reads the kernel argument annotations as types

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
for _p in (str(ROOT), str(HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

DEFAULT_OUT = HERE / "results" / "linear_solvers_latest.json"


def best_of(fn, repeats: int, budget: float = 20.0):
    """(best seconds, last result) of fn() over up to ``repeats`` calls within ``budget`` seconds."""
    times, out = [], None
    t_all = time.perf_counter()
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if time.perf_counter() - t_all > budget:
            break
    return min(times), out


def taichi_solver(ti):
    """A factor-and-solve pair on Taichi's sparse solver, the matrix built from COO triplets in a kernel."""
    import numpy as np

    @ti.kernel
    def fill(builder: ti.types.sparse_matrix_builder(), r: ti.types.ndarray(), c: ti.types.ndarray(),
             v: ti.types.ndarray()):
        for i in range(r.shape[0]):
            builder[r[i], c[i]] += v[i]

    def factor(A):
        coo = A.tocoo()
        n = A.shape[0]
        builder = ti.linalg.SparseMatrixBuilder(n, n, max_num_triplets=coo.nnz, dtype=ti.f64)
        fill(builder, coo.row.astype(np.int32), coo.col.astype(np.int32), coo.data.astype(np.float64))
        mat = builder.build()
        solver = ti.linalg.SparseSolver(dtype=ti.f64, solver_type="LLT", ordering="AMD")
        solver.analyze_pattern(mat)
        solver.factorize(mat)
        return solver

    def solve(solver, b):
        return np.asarray(solver.solve(b), dtype=np.float64)

    return factor, solve


def methods(ti):
    import numpy as np
    import scipy.sparse.linalg as spla

    from ancf_taichi.solvers.linalg import SPDFactor

    out = {}

    def banded_factor(A):
        return SPDFactor(A)

    out["banded"] = (banded_factor, lambda f, b: f.solve(b),
                     lambda f: int((f.bandwidth + 1) * f.n) if getattr(f, "bandwidth", None) is not None else None)

    def splu_factor(A):
        return spla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                         options={"SymmetricMode": True})

    out["splu"] = (splu_factor, lambda f, b: f.solve(b), lambda f: int(f.L.nnz + f.U.nnz))
    tf, ts = taichi_solver(ti)
    out["taichi"] = (tf, ts, lambda f: None)
    try:
        from sksparse.cholmod import cholesky

        out["cholmod"] = (lambda A: cholesky(A.tocsc()), lambda f, b: f(b), lambda f: int(f.L().nnz))
    except ImportError as exc:
        out["cholmod"] = f"skipped: scikit-sparse not importable ({exc})"
    del np
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sections", type=int, nargs="*", default=[16, 64, 256, 512])
    ap.add_argument("--no-fit", action="store_true", help="skip the 128-section fit blade (24 elements/section)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    args = ap.parse_args(argv)

    import numpy as np
    import scipy.sparse as sp

    from ancf_taichi.runtime import init_taichi

    ti = init_taichi("cpu", "f64")
    from ancf_taichi.solvers.linalg import limit_blas_threads
    from ancf_taichi.io.results import write_json
    from run import blade_model, machine_info

    limit_blas_threads()
    specs = [{"sections": s} for s in args.sections]
    if not args.no_fit:
        specs.append({"sections": 128, "section_model": "fit", "elements_per_skin": 12})
    meth = methods(ti)
    results = {"machine": machine_info(), "command": " ".join(["benchmarks/linear_solvers.py"] + (argv or sys.argv[1:])),
               "blas_threads": os.environ.get("ANCF_BLAS_THREADS", "1"), "sizes": []}
    alpha, h = -0.05, 1e-3
    c = (1.0 + alpha) * (1.0 - alpha) ** 2 / 4.0 * h * h
    rng = np.random.default_rng(0)
    for spec in specs:
        case, mesh, model = blade_model(spec)
        M = sp.csr_matrix(model.mass())
        J = sp.csr_matrix(M + c * model.stiffness(model.q0))
        b = rng.standard_normal(model.n)
        entry = {"spec": spec, "n": int(model.n), "n_elements": int(mesh.n_elements),
                 "nnz_M": int(M.nnz), "nnz_J": int(J.nnz), "matrices": {}}
        for mname, A in (("M", M), ("J", J)):
            rows = {}
            for name, m in meth.items():
                if isinstance(m, str):
                    rows[name] = {"skipped": m}
                    continue
                factor, solve, fill = m
                try:
                    t_f, f = best_of(lambda: factor(A), args.repeats)
                    t_s, x = best_of(lambda: solve(f, b), max(args.repeats, 5))
                    res = float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))
                    rows[name] = {"factor_s": t_f, "solve_s": t_s, "residual": res, "factor_entries": fill(f)}
                except Exception as exc:  # a method that fails is a result, not a crash of the benchmark
                    rows[name] = {"error": f"{type(exc).__name__}: {exc}"[:300]}
            entry["matrices"][mname] = rows
        results["sizes"].append(entry)
        label = spec["sections"] if "section_model" not in spec else f"{spec['sections']} fit24"
        print(f"{label} sections, n = {model.n}: done", flush=True)

    lines = ["", "Factorisation and one solve (ms; best of repeats; residual |Ax - b|/|b|; entries of the "
             "factor, banded: (bw + 1) n)"]
    names = list(meth)
    h = f"{'sections':>10} {'n':>6} {'A':>2} | " + " | ".join(f"{n:>8} fac {'sol':>6} {'resid':>7} {'entries':>9}"
                                                              for n in names)
    lines.append(h)
    lines.append("-" * len(h))
    for e in results["sizes"]:
        spec = e["spec"]
        label = str(spec["sections"]) if "section_model" not in spec else f"{spec['sections']} fit24"
        for mname, rows in e["matrices"].items():
            cells = []
            for n in names:
                r = rows[n]
                if "factor_s" in r:
                    ent = r["factor_entries"]
                    cells.append(f"{1e3 * r['factor_s']:12.2f} {1e3 * r['solve_s']:6.2f} {r['residual']:7.1e} "
                                 f"{ent if ent is not None else '-':>9}")
                else:
                    cells.append(f"{(r.get('skipped') or r.get('error'))[:37]:>37}")
            lines.append(f"{label:>10} {e['n']:6d} {mname:>2} | " + " | ".join(cells))
    results["table"] = "\n".join(lines)
    print(results["table"])
    write_json(args.out, results)  # atomic; makes the folder
    print(f"results written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
