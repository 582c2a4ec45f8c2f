#!/usr/bin/env python
"""Speed benchmarks of ancf_taichi: element kernels, assembly, factorisations, time steps, compile times.

One command (``make bench`` runs it)::

    python benchmarks/run.py                  # full run, about 5 minutes on 2 cores (budget 15)
    python benchmarks/run.py --quick          # fewer sizes and repeats, under 2 minutes
    python benchmarks/run.py --out FILE.json  # default benchmarks/results/latest.json
    python benchmarks/run.py --plot           # also draw docs/figures/performance_scaling.png

Case: the paper's Example 1 blade (NACA 4412, c = 2 m, Ls = 10 m, twist 25 deg, t = 15 mm, E = 1 GPa,
nu = 0.4, rho = 1200 kg/m^3; ``section_model = "paper6"``, 6 elements per section, joined skins, root
clamped, gravity) at 1, 2, 4, ..., 512 sections, and 128 sections of the ``fit`` model with 12 elements
per skin (24 per section). Every size runs in its own subprocess (fresh Taichi, its own peak RSS).

Per size: elastic force (full call ``ThinPlateKernels.gradient``: q in, kernel, force out; and the kernel
alone), its GFLOP/s from the hand count of docs/performance.md (FLOPS_* below), the NumPy yardstick
(benchmarks/numpy_force.py; checked against the kernel to 1e-10), strain energy, the element
finite-difference tangent (and its cost in force evaluations; nominal 37), CSR assembly, the mass
factorisation (SPDFactor: RCM + banded Cholesky) and one solve, the HHT iteration matrix M + c K
(c = (1 + alpha) beta h^2) and its factorisation, one fixed HHT step of h = 1e-3 s with the tangent
refreshed and reused, one explicit central-difference step. Elsewhere: cold and warm compile times of
each kernel (subprocesses with an empty Taichi offline cache, then the same cache again), the machine's
dense matmul rate (numpy 2000 x 2000, the arithmetic ceiling), the default case ``ancf-blade run``
(2 s of gravity) with a cold and a warm cache.

Side by side in the same processes (full run): the kernel experiments of docs/performance.md - race-free
gather assembly against atomic adds (time, reproducibility of the bits), Gauss 5 x 5 against 4 x 4 (time,
strain energy and linear tip deflection), the energy by its own kernel against the force kernel's sum -
and, in fresh processes, the force kernel with f32 (time, error) and on the GPU back ends (cuda, vulkan;
reported where Taichi finds a device, skipped with the reason otherwise). The factorisation choices and
the Newton-matrix refresh policy have their own scripts (benchmarks/linear_solvers.py,
benchmarks/newton_refresh.py), the Exudyn comparison too (benchmarks/exudyn_plate.py).

Times are the best of several repeats (the machine is shared: best-of is the least noisy estimate of
the cost); medians are in the JSON. Compare numbers of one run side by side, not across runs.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
for _p in (str(ROOT), str(HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

DEFAULT_OUT = HERE / "results" / "latest.json"
FIGURE = ROOT / "docs" / "figures" / "performance_scaling.png"

FULL_SIZES = [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]
QUICK_SIZES = [1, 4, 16, 64]
F32_SIZES = (16, 128)
FIT_CASE = {"sections": 128, "section_model": "fit", "elements_per_skin": 12}

# Floating-point operations counted by hand from ancf_taichi/element/thin_plate.py (docs/performance.md,
# "Operation count"): + - * / sqrt each count 1, integer index arithmetic and loads count 0.
FLOPS_GATHER = 108         # _gather: 36 x (scale, subtract, scale), once per element
FLOPS_INTERP = 380         # _interpolate: 12 x 30 multiply-adds with the tables, + 20 for the 1/a, 1/b factors
FLOPS_POINT = 307          # _point: strains, curvatures, stress resultants, force coefficients
FLOPS_SCATTER = 360        # _scatter_point: 12 x (27 for the 5-term sum, + 3 into the element vector)
FLOPS_FORCE_GP = FLOPS_INTERP + FLOPS_POINT + FLOPS_SCATTER + 1   # 1048: + W
FLOPS_ENERGY_GP = FLOPS_GATHER + FLOPS_INTERP + 203 + 1          # 692: the energy kernel gathers per point
FLOPS_TANGENT_COLUMN_GP = 18 + FLOPS_POINT + FLOPS_SCATTER        # 685: perturb 5 interpolants, point, scatter


def flops_per_element(gauss: int = 4) -> dict:
    ng = gauss * gauss
    return {
        # gather, the Gauss points, the s_k row factors (36), the 36 adds of the node-wise assembly
        "force": FLOPS_GATHER + ng * FLOPS_FORCE_GP + 36 + 36,
        "energy": ng * FLOPS_ENERGY_GP,
        # interpolants once per point; 37 columns of 16 points, + the sign-weighted sum into the column (36)
        # and the row factors (36); the difference quotients (2 per entry)
        "tangent": ng * (FLOPS_GATHER + FLOPS_INTERP) + 37 * (ng * FLOPS_TANGENT_COLUMN_GP + 72)
        + 36 * 36 * 2,
    }


# ------------------------------------------------------------------------------------------------------
# timing helpers
# ------------------------------------------------------------------------------------------------------


def timeit(fn, target: float, repeats: int, budget: float = 6.0) -> dict:
    """Best and median seconds per call of fn: one warm-up call, then ``repeats`` batches of n calls
    with n chosen so that a batch lasts about ``target`` seconds (fewer batches, at least 2, when one call
    is so slow that they would exceed ``budget`` seconds). ``cpu_best``: process CPU seconds per call in
    the batch with the best wall time (all threads; less sensitive to other programs on the machine)."""
    t0 = time.perf_counter()
    fn()
    first = time.perf_counter() - t0
    n = max(1, int(target / max(first, 1e-7)))
    if n > 1:  # calibrate on a short batch (the first call may include compilation)
        t0 = time.perf_counter()
        for _ in range(min(n, 10)):
            fn()
        per = (time.perf_counter() - t0) / min(n, 10)
        n = max(1, int(target / max(per, 1e-7)))
    else:
        repeats = max(2, min(repeats, int(budget / max(first, 1e-7))))
    samples = []
    for _ in range(repeats):
        c0 = time.process_time()
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        samples.append(((time.perf_counter() - t0) / n, (time.process_time() - c0) / n))
    samples.sort()
    cpu = sorted(c for _, c in samples)
    return {"best": samples[0][0], "median": samples[len(samples) // 2][0], "cpu_best": cpu[0],
            "calls": n, "repeats": repeats}


def maxrss_mb(who=resource.RUSAGE_SELF) -> float:
    return resource.getrusage(who).ru_maxrss / 1024.0  # kB on Linux


def current_rss_mb() -> float:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return float("nan")


# ------------------------------------------------------------------------------------------------------
# worker: one blade size in a fresh process
# ------------------------------------------------------------------------------------------------------


class ScipyBlasThreads:
    """Set the thread count of the OpenBLAS that SciPy's LAPACK calls use (cholesky_banded), via ctypes,
    so that one process can time a factorisation with the default and with one thread side by side.
    ``available`` is False when SciPy's OpenBLAS cannot be found (another BLAS): nothing is changed."""

    def __init__(self):
        import ctypes
        import glob

        import scipy

        self._set = self._get = None
        pattern = os.path.join(os.path.dirname(scipy.__file__), os.pardir, "scipy.libs", "libscipy_openblas*.so*")
        for lib in sorted(glob.glob(pattern)):
            try:
                handle = ctypes.CDLL(lib)
            except OSError:
                continue
            for setter, getter in (("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
                                   ("openblas_set_num_threads", "openblas_get_num_threads")):
                if hasattr(handle, setter) and hasattr(handle, getter):
                    self._set, self._get = getattr(handle, setter), getattr(handle, getter)
                    self._set.argtypes = [ctypes.c_int]
                    break
            if self._set is not None:
                break
        self.available = self._set is not None
        self.default = int(self._get()) if self.available else None

    def set(self, n: int) -> None:
        if self.available:
            self._set(int(n))


def blade_case(spec: dict):
    import dataclasses

    from ancf_taichi.config import default_case

    case = default_case()
    g = dataclasses.replace(case.geometry, sections=int(spec["sections"]),
                            section_model=spec.get("section_model", "paper6"),
                            elements_per_skin=int(spec.get("elements_per_skin", 3)))
    return case.replace(geometry=g)


def blade_model(spec: dict):
    """(case, mesh, model) of a benchmark blade (Taichi initialised by the caller)."""
    from ancf_taichi.geometry import build_mesh
    from ancf_taichi.model import Model

    case = blade_case(spec)
    mesh = build_mesh(case.geometry)
    return case, mesh, Model(mesh, case.material, case.loads, gauss=case.solver.gauss)


def deformed_state(model, seed: int = 0):
    """Free and full coordinates of a bent and perturbed blade: u_z = 0.5 m (y / Ls)^2 plus noise."""
    import numpy as np

    q = model.q0_full.reshape(-1, 3, 3).copy()
    L = float(model.mesh.info.get("span", q[:, 0, 1].max()))
    y = q[:, 0, 1]
    q[:, 0, 2] += 0.5 * (y / L) ** 2
    q[:, 2, 2] += 1.0 * y / L**2
    q_free = model.constraints.restrict(q.reshape(-1)).copy()
    q_free += 1e-4 * np.random.default_rng(seed).standard_normal(q_free.size)
    return q_free, model.expand(q_free)


def factor_breakdown(A) -> dict:
    """The steps of SPDFactor's sparse path, timed one by one (RCM, permutation, band, Cholesky)."""
    import numpy as np
    import scipy.linalg as sla
    import scipy.sparse as sp
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    from ancf_taichi.solvers.linalg import bandwidth

    A = sp.csr_matrix(A)
    t0 = time.perf_counter()
    perm = reverse_cuthill_mckee(A, symmetric_mode=True).astype(np.int64)
    t1 = time.perf_counter()
    Ap = A[perm][:, perm].tocsr()
    Ap.sort_indices()
    t2 = time.perf_counter()
    u = bandwidth(Ap)
    coo = sp.triu(Ap).tocoo()
    ab = np.zeros((u + 1, A.shape[0]))
    ab[u + coo.row - coo.col, coo.col] = coo.data
    t3 = time.perf_counter()
    sla.cholesky_banded(ab, lower=False, check_finite=False)
    t4 = time.perf_counter()
    n = A.shape[0]
    return {"rcm_s": t1 - t0, "permute_s": t2 - t1, "band_s": t3 - t2, "cholesky_s": t4 - t3,
            "bandwidth": int(u), "n": int(n), "nnz": int(A.nnz),
            "cholesky_gflops": n * u * (u + 3) / max(t4 - t3, 1e-9) / 1e9}


def kernel_variants(ti, mesh, case, model, q_full, g_ref, target, repeats) -> dict:
    """The kernel experiments of docs/performance.md, side by side with the default kernel in one process.

    * assembly: the default race-free gather against atomic adds (time; and whether two evaluations at the
      same q give the same bits);
    * Gauss rule: 5 x 5 against 4 x 4 (time; the strain energy at the deformed state and the linear
      static tip deflection under gravity, the 5 x 5 value taken as the reference);
    """
    import numpy as np

    from ancf_taichi.element.thin_plate import ThinPlateKernels

    def kernel_only(fn, *args):
        def call():
            fn(*args)
            ti.sync()
        return call

    qv = np.ascontiguousarray(q_full, dtype=np.float64)
    fv = np.zeros_like(qv)
    wv = np.empty(mesh.n_elements)

    k = model.kernels
    out = {}
    ka = ThinPlateKernels(mesh, case.material, case.solver.gauss, assembly="atomic")
    ga = ka.gradient(q_full)
    out["atomic_rel_diff"] = float(np.abs(ga - g_ref).max() / np.abs(g_ref).max())
    runs_a = [ka.gradient(q_full) for _ in range(5)]
    runs_g = [k.gradient(q_full) for _ in range(5)]
    out["atomic_bits_differ"] = int(sum(np.count_nonzero(r != runs_a[0]) for r in runs_a[1:]))
    out["gather_bits_differ"] = int(sum(np.count_nonzero(r != runs_g[0]) for r in runs_g[1:]))
    out["force_kernel_atomic"] = timeit(kernel_only(ka.launch_force, qv, fv, wv), target, repeats)
    out["force_kernel_gather"] = timeit(kernel_only(k.launch_force, qv, fv, wv), target, repeats)
    del ka

    k5 = ThinPlateKernels(mesh, case.material, 5)
    out["force_kernel_gauss5"] = timeit(kernel_only(k5.launch_force, qv, fv, wv), target, repeats)
    U4 = k.strain_energy(q_full)
    U5 = k5.strain_energy(q_full)
    out["energy_gauss4"], out["energy_gauss5"] = float(U4), float(U5)
    if model.n <= 8000:  # linear static tip deflection with each rule (one FD tangent and a solve each)
        from ancf_taichi.solvers.linalg import SPDFactor

        Q = model.external_force(model.q0)
        tips = {}
        for name, kk in (("gauss4", k), ("gauss5", k5)):
            Ke = kk.element_tangents(model.q0_full)
            K = model._assembler.assemble(Ke)
            dq = SPDFactor(K).solve(Q)
            tips[name] = float(model.displacement("tip_mid", model.q0 + dq)[2])
        out["tip_uz_linear"] = tips
    del k5
    return out


class NoEnergyReuse:
    """Within the block, ``strain_energy`` runs its own kernel even right after a force evaluation at
    the same q (the behaviour before the force kernel summed the energy): the side-by-side baseline."""

    def __init__(self, kernels):
        self.k = kernels

    def __enter__(self):
        orig = type(self.k).gradient
        k = self.k

        def gradient(q_full):
            out = orig(k, q_full)
            k._energy_q = None
            return out

        k.gradient = gradient
        return self

    def __exit__(self, *exc):
        del self.k.gradient
        self.k._energy_q = None


def hht_steps(model, h: float, n_reused: int, n_refreshed: int, budget: float = 5.0) -> dict:
    """Fixed HHT-alpha steps from rest under gravity, one ``march`` call per step (solver internals:
    the step's own cost, without the integrate() set-up)."""
    import numpy as np
    import scipy.sparse as sp

    from ancf_taichi.solvers.hht import HHTAlpha, _HHTRun
    from ancf_taichi.solvers.linalg import SPDFactor

    hht = HHTAlpha(alpha=-0.05, fixed_step=True, h_initial=h)
    M = sp.csr_matrix(model.mass(), dtype=float)
    Mf = SPDFactor(M)
    run = _HHTRun(hht, model, M, Mf, None, np.empty(0), None, None, None)
    run.start(0.0, model.q0.copy(), np.zeros(model.n))
    keys = ("newton_iterations", "force_evaluations", "tangent_evaluations", "factorisations",
            "rejected_newton")

    def step(refresh: bool):
        if refresh:
            run.need_tangent = True
        c0 = dict(run.count)
        p0 = time.process_time()
        t0 = time.perf_counter()
        run.march(run.t0 + (run.count["steps"] + 1) * h)
        dt = time.perf_counter() - t0
        return dt, {k: run.count[k] - c0[k] for k in keys}, time.process_time() - p0

    first, _, _ = step(True)  # warm-up: first tangent and factorisation
    out = {}
    for name, refresh, n in (("reused", False, n_reused), ("refreshed", True, n_refreshed)):
        if n <= 0:
            continue
        if refresh:  # keep a slow size's refreshed steps within a few seconds
            n = max(2, min(n, int(budget / max(first, 1e-6))))
        rows = [step(refresh) for _ in range(n)]
        times = sorted(r[0] for r in rows)
        counts = {k: sum(r[1][k] for r in rows) / n for k in keys}
        out[name] = {"best": times[0], "median": times[len(times) // 2], "cpu_best": min(r[2] for r in rows),
                     "steps": n, "per_step": counts}
    return out


def explicit_steps(model, h: float, n: int) -> dict:
    """Central-difference steps resumed from a hand-made state (skips the stable-step estimate)."""
    import numpy as np

    from ancf_taichi.solvers.explicit import CentralDifference
    from ancf_taichi.solvers.linalg import SPDFactor

    cd = CentralDifference(h=h)
    q0 = model.q0.copy()
    Qe = model.external_force(q0, 0.0)
    a = SPDFactor(model.mass()).solve(model.elastic_force(q0) + Qe)
    state = dict(integrator=cd.name, version=1, t0=0.0, t=0.0, q=q0, v=np.zeros(model.n), a=a, Qe=Qe, h=h,
                 h_stable=float("nan"), omega_max=float("nan"), next_output=0, n_outputs=0,
                 count_steps=0, count_force_evaluations=0, count_tangent_evaluations=0, count_outputs=0,
                 E_T0=0.0, E_U0=0.0, E_W=0.0, E_D=0.0, E_T=0.0, E_U=0.0)
    stamps, cpu = [time.perf_counter()], [time.process_time()]

    def progress(t, dt):
        stamps.append(time.perf_counter())
        cpu.append(time.process_time())

    cd.integrate(model, None, None, (n + 1) * h, state=state, progress=progress)
    steps = sorted(np.diff(stamps)[1:])  # the first interval holds integrate()'s set-up
    return {"best": float(steps[0]), "median": float(steps[len(steps) // 2]), "steps": len(steps),
            "cpu_best": float(np.min(np.diff(cpu)[1:]))}


def measure_size(spec: dict, opts: dict) -> dict:
    import numpy as np
    import scipy.sparse as sp

    res = {"spec": spec, "rss_start_mb": current_rss_mb()}
    target, repeats = opts["target"], opts["repeats"]
    t0 = time.perf_counter()
    from ancf_taichi.runtime import init_taichi

    ti = init_taichi("cpu", "f64", cpu_max_num_threads=opts["threads"])
    res["taichi_init_s"] = time.perf_counter() - t0
    res["rss_after_init_mb"] = current_rss_mb()

    from ancf_taichi.geometry import build_mesh
    from ancf_taichi.model import Model
    from ancf_taichi.solvers.linalg import SPDFactor
    from numpy_force import NumpyForce

    case = blade_case(spec)
    t0 = time.perf_counter()
    mesh = build_mesh(case.geometry)
    res["mesh_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    model = Model(mesh, case.material, case.loads, gauss=case.solver.gauss)
    res["model_build_s"] = time.perf_counter() - t0
    ne = mesh.n_elements
    res.update(n_elements=ne, n_dofs=mesh.n_dofs, n_free=model.n, gauss=case.solver.gauss)
    k = model.kernels
    q_free, q_full = deformed_state(model)

    # element kernels ------------------------------------------------------------------------------
    def kernel_only(fn, *args):
        def call():
            fn(*args)
            ti.sync()
        return call

    res["force_call"] = timeit(lambda: k.gradient(q_full), target, repeats)
    qv = np.ascontiguousarray(q_full, dtype=np.float64)  # the kernel reads q and writes the force in place
    res["force_kernel"] = timeit(kernel_only(k.launch_force, qv, np.zeros_like(qv), np.empty(ne)), target,
                                 repeats)

    def energy_call():
        k._energy_q = None  # not the energy the last force evaluation summed: run the force kernel again
        return k.strain_energy(q_full)

    res["energy_call"] = timeit(energy_call, target, repeats)
    res["tangent_call"] = timeit(lambda: k.element_tangents(q_full), target, max(2, repeats - 2))
    rel = k.eps_machine ** 0.5
    Ke_out = np.empty((ne, 36, 36))
    res["tangent_kernel"] = timeit(kernel_only(k.launch_tangent, qv, Ke_out, rel, 0), target,
                                   max(2, repeats - 2))
    Ke = k.element_tangents(q_full)
    res["assembly"] = timeit(lambda: model._assembler.assemble(Ke), target, repeats)
    res["compile_in_process_s"] = dict(k.compile_times)

    # NumPy yardstick ------------------------------------------------------------------------------
    import tracemalloc

    nf = NumpyForce(mesh, case.material, case.solver.gauss)
    g_np = nf.gradient(q_full)
    g_ti = k.gradient(q_full)
    res["numpy_rel_error"] = float(np.abs(g_np - g_ti).max() / np.abs(g_ti).max())
    res["numpy_force"] = timeit(lambda: nf.gradient(q_full), target, repeats)
    tracemalloc.start()
    nf.gradient(q_full)
    res["numpy_force_peak_mb"] = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    del nf

    if opts.get("variants"):
        res["variants"] = kernel_variants(ti, mesh, case, model, q_full, g_ti, target, repeats)

    # mass and Newton matrices ---------------------------------------------------------------------
    blas = ScipyBlasThreads()
    res["blas_threads_default"] = blas.default
    M = sp.csr_matrix(model.mass())
    res["mass_factor"] = timeit(lambda: SPDFactor(M), target, max(2, repeats - 2))
    Mf = SPDFactor(M)
    res["mass_factor_method"] = Mf.method
    b = np.random.default_rng(1).standard_normal(model.n)
    res["mass_solve"] = timeit(lambda: Mf.solve(b), target, repeats)
    res["mass_breakdown"] = factor_breakdown(M) if Mf.method == "banded-cholesky" else None
    t0 = time.perf_counter()
    K = model.stiffness(model.q0)  # the iteration matrix of the first HHT step (K of a deformed state
    res["stiffness_s"] = time.perf_counter() - t0  # need not be definite, nor M + c K)
    res["K_nnz"] = int(K.nnz)
    alpha, h = -0.05, opts["h_hht"]
    beta = (1.0 - alpha) ** 2 / 4.0
    c = (1.0 + alpha) * beta * h * h
    res["J_add"] = timeit(lambda: M + c * K, target, repeats)
    J = sp.csr_matrix(M + c * K)
    res["J_factor"] = timeit(lambda: SPDFactor(J), target, max(2, repeats - 2))
    Jf = SPDFactor(J)
    res["J_factor_method"] = Jf.method
    res["J_solve"] = timeit(lambda: Jf.solve(b), target, repeats)
    res["J_breakdown"] = factor_breakdown(J) if Jf.method == "banded-cholesky" else None
    if opts.get("blas_compare") and blas.available and blas.default != 1:  # the same with one BLAS thread
        blas.set(1)
        res["mass_factor_1thread"] = timeit(lambda: SPDFactor(M), target, max(2, repeats - 2))
        res["J_factor_1thread"] = timeit(lambda: SPDFactor(J), target, max(2, repeats - 2))
        blas.set(blas.default)
    del K, J, Jf

    # time steps -----------------------------------------------------------------------------------
    res["hht"] = hht_steps(model, h, opts["hht_reused"], opts["hht_refreshed"])
    res["hht"]["h"] = h
    if opts.get("blas_compare") and blas.available and blas.default != 1:
        blas.set(1)
        res["hht_1thread"] = hht_steps(model, h, 3, opts["hht_refreshed"], budget=3.0)
        blas.set(blas.default)
    if opts.get("variants"):
        with NoEnergyReuse(k):
            res["hht_no_energy_reuse"] = hht_steps(model, h, opts["hht_reused"], 0)
            res["explicit_no_energy_reuse"] = explicit_steps(model, opts["h_explicit"], opts["explicit_steps"])
    res["explicit"] = explicit_steps(model, opts["h_explicit"], opts["explicit_steps"])
    res["explicit"]["h"] = opts["h_explicit"]
    if opts.get("stable_step") and model.n <= opts["stable_step_max_n"]:
        from ancf_taichi.solvers.explicit import CentralDifference

        t0 = time.perf_counter()
        h_st, w = CentralDifference().stable_step(model)
        res["explicit"].update(h_stable=h_st, omega_max=w, stable_step_s=time.perf_counter() - t0)

    res["stats"] = {k2: v for k2, v in model.stats.items()}
    res["maxrss_mb"] = maxrss_mb()
    return res


def compile_probe(spec: dict, opts: dict) -> dict:
    """First-call times of each kernel in a fresh process (offline cache chosen by the caller's
    TI_OFFLINE_CACHE_FILE_PATH), minus a second call's time: the compile time."""
    t0 = time.perf_counter()
    from ancf_taichi.runtime import init_taichi

    ti = init_taichi("cpu", "f64", cpu_max_num_threads=opts["threads"])
    res = {"spec": spec, "taichi_init_s": time.perf_counter() - t0,
           "cache_dir": os.environ.get("TI_OFFLINE_CACHE_FILE_PATH")}
    from ancf_taichi.geometry import build_mesh
    from ancf_taichi.model import Model

    case = blade_case(spec)
    mesh = build_mesh(case.geometry)
    t0 = time.perf_counter()
    model = Model(mesh, case.material, case.loads, gauss=case.solver.gauss)
    res["model_build_s"] = time.perf_counter() - t0  # includes from_numpy helper kernels
    k = model.kernels
    _, q = deformed_state(model)
    def energy():
        k._energy_q = None  # run the energy kernel, not the force kernel's sum
        return k.strain_energy(q)

    calls = {"force": lambda: k.gradient(q), "energy": energy, "tangent": lambda: k.element_tangents(q)}
    first, second = {}, {}
    for name, fn in calls.items():
        t0 = time.perf_counter()
        fn()
        ti.sync()
        first[name] = time.perf_counter() - t0
        t0 = time.perf_counter()
        fn()
        ti.sync()
        second[name] = time.perf_counter() - t0
    res["first_call_s"] = first
    res["compile_s"] = {n: first[n] - second[n] for n in first}
    res["maxrss_mb"] = maxrss_mb()
    return res


def precision_probe(spec: dict, opts: dict) -> dict:
    """The force kernel with Taichi's default float f32 (a fresh process): its time next to the f64 kernel
    of the size's own job, its error against the f64 NumPy force at the same q, and the linear static tip
    deflection under gravity (f32 finite-difference tangent) against the f64 one."""
    import numpy as np

    from ancf_taichi.runtime import init_taichi

    ti = init_taichi("cpu", "f32", cpu_max_num_threads=opts["threads"])
    from ancf_taichi.solvers.linalg import SPDFactor
    from numpy_force import NumpyForce

    case, mesh, model = blade_model(spec)
    k = model.kernels
    _, q_full = deformed_state(model)
    g32 = k.gradient(q_full)
    g64 = NumpyForce(mesh, case.material, case.solver.gauss).gradient(q_full)
    res = {"spec": spec, "precision": "f32", "n_elements": mesh.n_elements,
           "force_rel_error": float(np.abs(g32 - g64).max() / np.abs(g64).max())}

    q32 = np.ascontiguousarray(q_full, dtype=np.float32)
    f32 = np.empty_like(q32)
    w32 = np.empty(mesh.n_elements, dtype=np.float32)

    def kern():
        k.launch_force(q32, f32, w32)
        ti.sync()

    res["force_kernel"] = timeit(kern, opts["target"], opts["repeats"])
    Q = model.external_force(model.q0)
    K = model._assembler.assemble(k.element_tangents(model.q0_full))
    try:
        dq = SPDFactor(K).solve(Q)
        res["tip_uz_linear"] = float(model.displacement("tip_mid", model.q0 + dq)[2])
    except Exception as exc:  # an indefinite f32 tangent is a result too
        res["tip_uz_linear_error"] = f"{type(exc).__name__}: {exc}"
    return res


GPU_ARCHES = (("cuda", "f64"), ("vulkan", "f32"))  # Vulkan devices rarely have f64
GPU_SIZES = (16, 128, 512)


def gpu_probe(spec: dict, opts: dict) -> dict:
    """The force kernel on a GPU back end (a fresh process): skipped, with the reason, where Taichi
    falls back to the CPU; otherwise its time at GPU_SIZES and its error against the f64 NumPy force."""
    import numpy as np

    arch, precision = opts["gpu_arch"], opts["gpu_precision"]
    from ancf_taichi.runtime import init_taichi

    try:
        ti = init_taichi(arch, precision)
    except Exception as exc:  # no driver, no device: a result, not a failure
        return {"arch": arch, "skipped": f"ti.init failed: {type(exc).__name__}: {exc}"[:300]}
    got = str(ti.lang.impl.current_cfg().arch)
    if "cpu" in got or "x64" in got or "arm64" in got:
        return {"arch": arch, "skipped": f"no {arch} device: Taichi fell back to {got}"}
    from numpy_force import NumpyForce

    out = {"arch": arch, "precision": precision, "device_arch": got, "sizes": []}
    for ns in GPU_SIZES:
        case, mesh, model = blade_model({"sections": ns})
        k = model.kernels
        _, q_full = deformed_state(model)
        g = k.gradient(q_full)
        g64 = NumpyForce(mesh, case.material, case.solver.gauss).gradient(q_full)

        def call():
            k.gradient(q_full)
            ti.sync()

        out["sizes"].append({"sections": ns, "n_elements": mesh.n_elements,
                             "rel_error": float(np.abs(g - g64).max() / np.abs(g64).max()),
                             "force_call": timeit(call, opts["target"], opts["repeats"]),
                             "tangent_call": timeit(lambda: k.element_tangents(q_full), opts["target"], 2)})
    return out


def worker_main(args) -> int:
    job = json.loads(Path(args.worker).read_text())
    if job["kind"] == "size":
        res = measure_size(job["spec"], job["opts"])
    elif job["kind"] == "precision":
        res = precision_probe(job["spec"], job["opts"])
    elif job["kind"] == "gpu":
        res = gpu_probe(job["spec"], job["opts"])
    else:
        res = compile_probe(job["spec"], job["opts"])
    Path(job["result"]).write_text(json.dumps(res))
    return 0


# ------------------------------------------------------------------------------------------------------
# driver
# ------------------------------------------------------------------------------------------------------


def run_subprocess(cmd, env=None, timeout=600.0, cwd=None) -> dict:
    """Run cmd, wait for it with os.wait4 (its own rusage: peak RSS, CPU times). Returns a dict."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err, env=env, cwd=cwd)
        timer = threading.Timer(timeout, p.kill)
        timer.start()
        try:
            _, status, ru = os.wait4(p.pid, 0)
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return {"rc": p.returncode, "wall_s": wall, "maxrss_mb": ru.ru_maxrss / 1024.0,
                "user_s": ru.ru_utime, "sys_s": ru.ru_stime,
                "stdout": out.read().decode(errors="replace"), "stderr": err.read().decode(errors="replace")}


BLAS_THREADS: str | None = None  # --blas-threads: OPENBLAS_NUM_THREADS of every subprocess


def child_env(cache_dir: str | None = None) -> dict:
    env = dict(os.environ)
    if BLAS_THREADS is not None:
        env["OPENBLAS_NUM_THREADS"] = BLAS_THREADS
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    if cache_dir is not None:
        env["TI_OFFLINE_CACHE_FILE_PATH"] = cache_dir
    return env


def run_job(kind: str, spec: dict, opts: dict, env=None, timeout=600.0) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        job = {"kind": kind, "spec": spec, "opts": opts, "result": str(Path(tmp) / "result.json")}
        jf = Path(tmp) / "job.json"
        jf.write_text(json.dumps(job))
        r = run_subprocess([sys.executable, str(Path(__file__).resolve()), "--worker", str(jf)],
                           env=env or child_env(), timeout=timeout)
        if r["rc"] != 0 or not Path(job["result"]).is_file():
            tail = (r["stderr"] or r["stdout"])[-2000:]
            return {"spec": spec, "error": f"worker exited with {r['rc']}: {tail}", "wall_s": r["wall_s"]}
        res = json.loads(Path(job["result"]).read_text())
        res["process"] = {k: r[k] for k in ("wall_s", "maxrss_mb", "user_s", "sys_s")}
        return res


def matmul_rate(n: int = 2000, repeats: int = 5) -> dict:
    import numpy as np

    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((n, n)), rng.standard_normal((n, n))
    a @ b
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        a @ b
        times.append(time.perf_counter() - t0)
    times.sort()
    return {"n": n, "best_s": times[0], "median_s": times[len(times) // 2],
            "gflops": 2.0 * n**3 / times[0] / 1e9, "gflops_median": 2.0 * n**3 / times[len(times) // 2] / 1e9}


def default_case_runs(modes, timeout=600.0) -> dict:
    """``ancf-blade run`` (the default case) with an empty offline cache, then with the cache it filled."""
    out = {}
    cache = tempfile.mkdtemp(prefix="ancf_bench_ticache_")
    try:
        for mode in modes:
            res_dir = tempfile.mkdtemp(prefix="ancf_bench_run_")
            try:
                r = run_subprocess([sys.executable, "-m", "ancf_taichi.cli", "run", "-q", "--out", res_dir],
                                   env=child_env(cache), timeout=timeout)
                entry = {"rc": r["rc"], "wall_s": r["wall_s"], "maxrss_mb": r["maxrss_mb"],
                         "cpu_s": r["user_s"] + r["sys_s"]}
                summ = Path(res_dir) / "summary.json"
                if summ.is_file():
                    s = json.loads(summ.read_text())
                    st = s.get("solver_stats", {})
                    ms = s.get("model_stats", {})
                    entry.update(status=s.get("status"), timings=st.get("timings"), steps=st.get("steps"),
                                 newton_iterations=st.get("newton_iterations"),
                                 force_evaluations=st.get("force_evaluations"),
                                 tangent_evaluations=st.get("tangent_evaluations"),
                                 factorisations=st.get("factorisations"),
                                 t_force_s=ms.get("t_force"), t_tangent_s=ms.get("t_tangent"),
                                 t_energy_s=ms.get("t_energy"), n_energy=ms.get("n_energy"))
                if r["rc"] != 0:
                    entry["stderr"] = r["stderr"][-2000:]
                out[mode] = entry
            finally:
                shutil.rmtree(res_dir, ignore_errors=True)
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    return out


def compile_runs(opts, other_shape: bool = True) -> dict:
    """Compile probes: cold (empty cache), warm (same cache, same mesh), warm cache with another mesh."""
    cache = tempfile.mkdtemp(prefix="ancf_bench_ticache_")
    try:
        one, two = {"sections": 1}, {"sections": 2}
        out = {"cold": run_job("compile", one, opts, env=child_env(cache)),
               "warm": run_job("compile", one, opts, env=child_env(cache))}
        if other_shape:
            out["warm_other_shape"] = run_job("compile", two, opts, env=child_env(cache))
        return out
    finally:
        shutil.rmtree(cache, ignore_errors=True)


def machine_info() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    info = {"date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "hostname": platform.node(), "platform": platform.platform(), "python": platform.python_version(),
            "cpu_count": os.cpu_count(), "loadavg_start": os.getloadavg()}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    info["cpu"] = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    for pkg in ("taichi", "numpy", "scipy"):
        try:
            info[pkg] = version(pkg)
        except PackageNotFoundError:
            info[pkg] = None
    try:
        info["git_commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                            text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        info["git_dirty"] = bool(dirty)
    except (OSError, subprocess.SubprocessError):
        pass
    return info


# ------------------------------------------------------------------------------------------------------
# report
# ------------------------------------------------------------------------------------------------------


def label(spec: dict) -> str:
    if spec.get("section_model", "paper6") == "paper6":
        return str(spec["sections"])
    return f"{spec['sections']} fit{2 * spec['elements_per_skin']}"


def derived(r: dict, matmul_gflops: float) -> dict:
    """Per-element figures and ratios of one size's result."""
    ne = r["n_elements"]
    fl = flops_per_element(r.get("gauss", 4))
    us = lambda key: r[key]["best"] / ne * 1e6  # noqa: E731
    d = {
        "force_call_us": us("force_call"), "force_kernel_us": us("force_kernel"),
        "energy_call_us": us("energy_call"),
        "tangent_call_us": us("tangent_call"), "tangent_kernel_us": us("tangent_kernel"),
        "numpy_us": us("numpy_force"),
        "force_gflops": fl["force"] * ne / r["force_kernel"]["best"] / 1e9,
        "force_call_gflops": fl["force"] * ne / r["force_call"]["best"] / 1e9,
        "tangent_gflops": fl["tangent"] * ne / r["tangent_kernel"]["best"] / 1e9,
        "tangent_in_forces": r["tangent_kernel"]["best"] / r["force_kernel"]["best"],
        "tangent_in_forces_cpu": r["tangent_kernel"]["cpu_best"] / r["force_kernel"]["cpu_best"],
        "tangent_call_in_forces": r["tangent_call"]["best"] / r["force_call"]["best"],
        "numpy_over_taichi_call": r["numpy_force"]["best"] / r["force_call"]["best"],
        "numpy_over_taichi_kernel": r["numpy_force"]["best"] / r["force_kernel"]["best"],
        "assembly_ms": r["assembly"]["best"] * 1e3,
        "mass_factor_ms": r["mass_factor"]["best"] * 1e3, "mass_solve_ms": r["mass_solve"]["best"] * 1e3,
        "J_factor_ms": r["J_factor"]["best"] * 1e3, "J_add_ms": r["J_add"]["best"] * 1e3,
        "J_solve_ms": r["J_solve"]["best"] * 1e3,
        "hht_reused_ms": r["hht"]["reused"]["best"] * 1e3,
        "hht_refreshed_ms": r["hht"]["refreshed"]["best"] * 1e3,
        "hht_reused_us_el": r["hht"]["reused"]["best"] / ne * 1e6,
        "hht_reused_cpu_us_el": r["hht"]["reused"]["cpu_best"] / ne * 1e6,
        "hht_refreshed_cpu_us_el": r["hht"]["refreshed"]["cpu_best"] / ne * 1e6,
        "hht_refreshed_us_el": r["hht"]["refreshed"]["best"] / ne * 1e6,
        "explicit_ms": r["explicit"]["best"] * 1e3,
        "explicit_us_el": r["explicit"]["best"] / ne * 1e6,
    }
    d["force_fraction_of_matmul"] = d["force_gflops"] / matmul_gflops
    if "J_factor_1thread" in r:
        d["J_factor_1thread_ms"] = r["J_factor_1thread"]["best"] * 1e3
        d["mass_factor_1thread_ms"] = r["mass_factor_1thread"]["best"] * 1e3
    if "explicit_no_energy_reuse" in r:
        d["explicit_no_reuse_us_el"] = r["explicit_no_energy_reuse"]["best"] / ne * 1e6
        d["hht_reused_no_reuse_us_el"] = r["hht_no_energy_reuse"]["reused"]["best"] / ne * 1e6
    if "hht_1thread" in r:
        for mode in ("reused", "refreshed"):
            d[f"hht_{mode}_1thread_ms"] = r["hht_1thread"][mode]["best"] * 1e3
            d[f"hht_{mode}_1thread_us_el"] = r["hht_1thread"][mode]["best"] / ne * 1e6
    v = r.get("variants")
    if v:
        ng_ratio = 25.0 / 16.0
        d["gather_us"] = v["force_kernel_gather"]["best"] / ne * 1e6
        d["atomic_us"] = v["force_kernel_atomic"]["best"] / ne * 1e6
        d["gauss5_us"] = v["force_kernel_gauss5"]["best"] / ne * 1e6
        d["gauss5_over_4"] = d["gauss5_us"] / d["gather_us"]
        d["gauss5_over_4_per_point"] = d["gauss5_over_4"] / ng_ratio
        d["energy_gauss4_rel"] = v["energy_gauss4"] / v["energy_gauss5"] - 1.0
        if "tip_uz_linear" in v:
            t = v["tip_uz_linear"]
            d["tip_gauss4_rel"] = t["gauss4"] / t["gauss5"] - 1.0
    return d


def print_tables(results: dict) -> str:
    lines = []
    mm = results["matmul"]["gflops"]
    sizes = [r for r in results["sizes"] if "error" not in r]
    lines.append(f"machine: {results['machine'].get('cpu')} x {results['machine']['cpu_count']} cores; "
                 f"numpy matmul {results['matmul']['n']}^2: {mm:.1f} GFLOP/s (best of 5)")
    lines.append("")
    lines.append("Element kernels (us per element, best of repeats; GFLOP/s from the hand count; kernel = "
                 "kernel alone, call = q in, kernel, result out)")
    h = (f"{'sections':>10} {'elem':>6} {'n_free':>7} | {'force':>7} {'kernel':>7} {'GF/s':>5} {'%mm':>5} | "
         f"{'numpy':>7} {'np/ti':>6} | {'energy':>7} | {'tangent':>8} {'/force':>6} {'cpu':>5}")
    lines.append(h)
    lines.append("-" * len(h))
    for r in sizes:
        d = r["derived"]
        lines.append(
            f"{label(r['spec']):>10} {r['n_elements']:6d} {r['n_free']:7d} | {d['force_call_us']:7.2f} "
            f"{d['force_kernel_us']:7.2f} {d['force_gflops']:5.2f} {100 * d['force_fraction_of_matmul']:4.1f}% | "
            f"{d['numpy_us']:7.2f} {d['numpy_over_taichi_call']:6.2f} | {d['energy_call_us']:7.2f} | "
            f"{d['tangent_call_us']:8.1f} {d['tangent_in_forces']:6.1f} {d['tangent_in_forces_cpu']:5.1f}")
    lines.append("")
    lines.append("Solver pieces (ms, best of repeats; HHT and explicit: ms per step and us per element per "
                 "step, best of the steps; 1t = SciPy's BLAS on one thread)")
    h = (f"{'sections':>10} | {'assem':>6} | {'M fac':>6} {'1t':>6} {'M sol':>6} {'bw':>4} | {'M+cK':>6} "
         f"{'J fac':>7} {'1t':>6} {'bw':>4} {'J sol':>6} | {'HHT reuse':>9} {'us/el':>6} {'cpu':>5} {'NI':>3} | "
         f"{'HHT fresh':>9} {'us/el':>6} {'1t us/el':>8} | {'explicit':>8} {'us/el':>6} | {'RSS MB':>6}")
    lines.append(h)
    lines.append("-" * len(h))
    nan = float("nan")
    for r in sizes:
        d = r["derived"]
        bw = (r.get("mass_breakdown") or {}).get("bandwidth", "-")
        bwj = (r.get("J_breakdown") or {}).get("bandwidth", "-")
        ni = r["hht"]["reused"]["per_step"]["newton_iterations"]
        lines.append(
            f"{label(r['spec']):>10} | {d['assembly_ms']:6.2f} | {d['mass_factor_ms']:6.2f} "
            f"{d.get('mass_factor_1thread_ms', nan):6.2f} {d['mass_solve_ms']:6.3f} {bw:>4} | {d['J_add_ms']:6.2f} "
            f"{d['J_factor_ms']:7.2f} {d.get('J_factor_1thread_ms', nan):6.2f} {bwj:>4} {d['J_solve_ms']:6.3f} | "
            f"{d['hht_reused_ms']:9.2f} {d['hht_reused_us_el']:6.1f} {d['hht_reused_cpu_us_el']:5.1f} {ni:3.1f} | "
            f"{d['hht_refreshed_ms']:9.1f} "
            f"{d['hht_refreshed_us_el']:6.1f} {d.get('hht_refreshed_1thread_us_el', nan):8.1f} | "
            f"{d['explicit_ms']:8.3f} {d['explicit_us_el']:6.1f} | {r['process']['maxrss_mb']:6.0f}")
    for r in results["sizes"]:
        if "error" in r:
            lines.append(f"{label(r['spec'])}: FAILED {r['error'][:300]}")
    side = [r for r in sizes if "gather_us" in r["derived"]]
    if side:
        lines.append("")
        lines.append("Kernel experiments side by side in one process (us per element; bits = entries that "
                     "differ over 5 repeated evaluations at one q; Gauss 4 vs 5: relative difference of U and "
                     "of the linear tip u_z, 5 x 5 taken as the reference; U pass = the energy by its own kernel)")
        h = (f"{'sections':>10} | {'gather':>7} {'atomic':>7} {'x':>5} {'bits g/a':>9} | {'gauss5':>7} {'x':>5} "
             f"{'/point':>6} {'dU 4v5':>8} {'dtip 4v5':>8} | {'explicit U pass':>15} {'U reused':>8} {'x':>5} | "
             f"{'HHT U pass':>10} {'U reused':>8} {'x':>5}")
        lines.append(h)
        lines.append("-" * len(h))
        for r in side:
            d = r["derived"]
            v = r["variants"]
            lines.append(
                f"{label(r['spec']):>10} | {d['gather_us']:7.3f} {d['atomic_us']:7.3f} "
                f"{d['atomic_us'] / d['gather_us']:5.2f} {v['gather_bits_differ']:>4d}/{v['atomic_bits_differ']:<4d} | "
                f"{d['gauss5_us']:7.3f} {d['gauss5_over_4']:5.2f} {d['gauss5_over_4_per_point']:6.2f} "
                f"{d['energy_gauss4_rel']:8.1e} {d.get('tip_gauss4_rel', nan):8.1e} | "
                f"{d['explicit_no_reuse_us_el']:15.2f} {d['explicit_us_el']:8.2f} "
                f"{d['explicit_no_reuse_us_el'] / d['explicit_us_el']:5.2f} | {d['hht_reused_no_reuse_us_el']:10.2f} "
                f"{d['hht_reused_us_el']:8.2f} {d['hht_reused_no_reuse_us_el'] / d['hht_reused_us_el']:5.2f}")
    f32 = [r for r in results.get("f32", []) if "error" not in r]
    if f32:
        lines.append("")
        lines.append("f32 against f64 (force kernel us per element; force error against the f64 NumPy force; "
                     "linear static tip u_z with the FD tangent of each precision)")
        h = f"{'sections':>10} | {'f64':>7} {'f32':>7} {'x':>5} | {'force err':>9} | {'tip f64':>9} {'tip f32':>9} {'rel':>8}"
        lines.append(h)
        lines.append("-" * len(h))
        by_label = {label(r["spec"]): r for r in sizes}
        for r in f32:
            r64 = by_label.get(label(r["spec"]))
            if r64 is None:
                continue
            t64 = r64["derived"].get("gather_us", r64["derived"]["force_kernel_us"])
            t32 = r["force_kernel"]["best"] / r["n_elements"] * 1e6
            tip64 = (r64.get("variants") or {}).get("tip_uz_linear", {}).get("gauss4", nan)
            tip32 = r.get("tip_uz_linear", nan)
            lines.append(f"{label(r['spec']):>10} | {t64:7.3f} {t32:7.3f} {t64 / t32:5.2f} | "
                         f"{r['force_rel_error']:9.1e} | {tip64:9.5f} {tip32:9.5f} {tip32 / tip64 - 1.0:8.1e}"
                         + (f"  ({r['tip_uz_linear_error'][:60]})" if "tip_uz_linear_error" in r else ""))
    gpu = results.get("gpu") or []
    if gpu:
        lines.append("")
        lines.append("GPU back ends (force call and FD tangent call, us per element)")
        for g in gpu:
            if "skipped" in g or "error" in g:
                lines.append(f"  {g.get('arch', g.get('spec'))}: skipped - {g.get('skipped') or g.get('error')[:200]}")
                continue
            for r in g["sizes"]:
                ne = r["n_elements"]
                lines.append(f"  {g['arch']} ({g['precision']}, {g['device_arch']}) {r['sections']:4d} sections: force "
                             f"{r['force_call']['best'] / ne * 1e6:8.3f}, tangent {r['tangent_call']['best'] / ne * 1e6:8.2f}, "
                             f"error {r['rel_error']:.1e}")
    comp = results.get("compile")
    if comp:
        lines.append("")
        lines.append("Compile time per kernel (first call minus second call, s; 1-section blade; fresh process)")
        lines.append(f"{'cache':>18} | {'ti.init':>7} {'model':>6} | {'force':>6} {'energy':>6} {'tangent':>7}")
        for mode, c in comp.items():
            if "error" in c:
                lines.append(f"{mode:>18} | FAILED {c['error'][:200]}")
                continue
            cs = c["compile_s"]
            lines.append(f"{mode:>18} | {c['taichi_init_s']:7.2f} {c['model_build_s']:6.2f} | {cs['force']:6.2f} "
                         f"{cs['energy']:6.2f} {cs['tangent']:7.2f}")
    dc = results.get("default_case")
    if dc:
        lines.append("")
        lines.append("Default case `ancf-blade run` (Example 1, 1 section, 2 s of gravity, HHT rtol = atol = 1e-6)")
        for mode, e in dc.items():
            tm = e.get("timings") or {}
            lines.append(
                f"  {mode:5s} cache: wall {e['wall_s']:6.2f} s (cpu {e['cpu_s']:5.2f} s), ti.init "
                f"{tm.get('taichi_init_s', float('nan')):.2f} s, model {tm.get('model_build_s', float('nan')):.2f} s, "
                f"integrate {tm.get('integrate_s', float('nan')):.2f} s; {e.get('steps')} steps, "
                f"{e.get('force_evaluations')} forces ({e.get('t_force_s') or float('nan'):.2f} s), "
                f"{e.get('tangent_evaluations')} tangents, RSS {e['maxrss_mb']:.0f} MB, rc {e['rc']}")
    lines.append("")
    lines.append("Targets")
    for t in results.get("targets", []):
        lines.append(f"  [{'met' if t['met'] else 'NOT met'}] {t['name']}: {t['value']}")
    text = "\n".join(lines)
    print(text)
    return text


def evaluate_targets(results: dict) -> list:
    sizes = [r for r in results["sizes"] if "error" not in r and r["spec"].get("section_model", "paper6") == "paper6"]
    out = []
    big = [r for r in sizes if r["spec"]["sections"] >= 64]
    if big:
        ratios = [r["derived"]["numpy_over_taichi_call"] for r in big]
        out.append({"name": "force >= 20x faster than NumPy at >= 64 sections (full call, worst size)",
                    "met": min(ratios) >= 20.0, "value": f"{min(ratios):.1f}x (best {max(ratios):.1f}x)"})
        frac = [r["derived"]["force_fraction_of_matmul"] for r in big]
        out.append({"name": "force kernel >= 15 % of the matmul rate at >= 64 sections",
                    "met": min(frac) >= 0.15, "value": f"{100 * min(frac):.1f} % .. {100 * max(frac):.1f} %"})
    tf = [r["derived"]["tangent_in_forces"] for r in sizes if r["spec"]["sections"] >= 16]
    tc = [r["derived"]["tangent_in_forces_cpu"] for r in sizes if r["spec"]["sections"] >= 16]
    if tf:
        out.append({"name": "one FD tangent <= 40 force evaluations (kernels, wall time, >= 16 sections)",
                    "met": max(tf) <= 40.0,
                    "value": f"{min(tf):.1f} .. {max(tf):.1f} (in CPU time {min(tc):.1f} .. {max(tc):.1f})"})
    hs = [r for r in sizes if r["spec"]["sections"] >= 16]
    if len(hs) >= 2:
        for mode in ("reused", "refreshed"):
            v = [r["derived"][f"hht_{mode}_us_el"] for r in hs]
            c = [r["derived"][f"hht_{mode}_cpu_us_el"] for r in hs]
            rng = max(v) / min(v)
            out.append({"name": f"HHT step ({mode} tangent) per element within 1.5x from 16 to "
                                f"{hs[-1]['spec']['sections']} sections (wall time)",
                        "met": rng <= 1.5, "value": f"max/min = {rng:.2f} ({min(v):.1f} .. {max(v):.1f} us/el; "
                                                    f"in CPU time {max(c) / min(c):.2f})"})
    comp = results.get("compile", {}).get("cold")
    if comp and "error" not in comp:
        worst = max(comp["compile_s"].values())
        out.append({"name": "no kernel compiles for more than 5 s cold", "met": worst <= 5.0,
                    "value": ", ".join(f"{k} {v:.2f} s" for k, v in comp["compile_s"].items())})
    return out


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = [r for r in results["sizes"] if "error" not in r and r["spec"].get("section_model", "paper6") == "paper6"]
    fit = [r for r in results["sizes"] if "error" not in r and r["spec"].get("section_model") == "fit"]
    x = [r["spec"]["sections"] for r in sizes]
    series = [
        ("force (call)", "force_call_us", "C0", "o-"), ("force (kernel)", "force_kernel_us", "C0", "o--"),
        ("NumPy force", "numpy_us", "C7", "s-"), ("FD tangent (call)", "tangent_call_us", "C1", "^-"),
        ("HHT step, tangent reused", "hht_reused_us_el", "C2", "D-"),
        ("HHT step, tangent refreshed", "hht_refreshed_us_el", "C3", "v-"),
        ("HHT step, tangent refreshed, 1 BLAS thread", "hht_refreshed_1thread_us_el", "C3", "v:"),
        ("explicit step", "explicit_us_el", "C4", "x-"),
    ]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for name, key, col, style in series:
        if not all(key in r["derived"] for r in sizes):
            continue
        ax.plot(x, [r["derived"][key] for r in sizes], style, color=col, label=name)
        for r in fit:
            ax.plot([r["spec"]["sections"]], [r["derived"][key]], "*", color=col, markersize=11)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xticks(x, [str(v) for v in x])
    ax.set_xlabel("sections along the span (6 elements each; stars: fit model, 24 elements each)")
    ax.set_ylabel("wall time per element (us)")
    m = results["machine"]
    ax.set_title(f"Example 1 blade, cost per element ({m['cpu_count']} cores, {m['date'][:10]})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="sizes 1, 4, 16, 64, fewer repeats, no side-by-side variants (about 1.5 min)")
    ap.add_argument("--out", default=str(DEFAULT_OUT), help="JSON results (default %(default)s)")
    ap.add_argument("--sections", type=int, nargs="*", help="override the list of sizes (paper6 blades)")
    ap.add_argument("--no-fit", action="store_true", help="skip the 128-section fit-model blade")
    ap.add_argument("--no-compile", action="store_true", help="skip the cold/warm compile probes")
    ap.add_argument("--no-gpu", action="store_true", help="skip the GPU back-end probes (cuda, vulkan)")
    ap.add_argument("--no-default-case", action="store_true", help="skip the ancf-blade run subprocesses")
    ap.add_argument("--threads", type=int, default=os.cpu_count(), help="Taichi CPU threads (default: all cores)")
    ap.add_argument("--blas-threads", type=int, default=None,
                    help="OPENBLAS_NUM_THREADS for the subprocesses (default: the library's own, all cores)")
    ap.add_argument("--plot", nargs="?", const=str(FIGURE), default=None,
                    help=f"draw the scaling figure (default path {FIGURE.relative_to(ROOT)})")
    ap.add_argument("--replot", metavar="JSON", help="only draw the figure (--plot path) from a results file")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker_main(args)
    if args.replot:
        plot(json.loads(Path(args.replot).read_text()), Path(args.plot or FIGURE))
        print(f"figure written to {args.plot or FIGURE}")
        return 0

    global BLAS_THREADS
    if args.blas_threads is not None:
        BLAS_THREADS = str(args.blas_threads)
    t_start = time.perf_counter()
    quick = args.quick
    sizes = args.sections if args.sections else (QUICK_SIZES if quick else FULL_SIZES)
    specs = [{"sections": s} for s in sizes]
    if not args.no_fit and not quick:
        specs.append(dict(FIT_CASE))
    opts = {"threads": args.threads, "target": 0.05 if quick else 0.15, "repeats": 3 if quick else 5,
            "h_hht": 1e-3, "hht_reused": 4 if quick else 10, "hht_refreshed": 3 if quick else 5,
            "h_explicit": 1e-7, "explicit_steps": 8 if quick else 20, "variants": not quick,
            "stable_step": not quick, "stable_step_max_n": 4000, "blas_threads_env": BLAS_THREADS,
            "blas_compare": not quick}
    results = {"command": " ".join([Path(sys.executable).name, "benchmarks/run.py"] + (argv or sys.argv[1:])),
               "quick": quick, "opts": opts, "machine": machine_info(),
               "flops": {"per_gauss_point": {"force": FLOPS_FORCE_GP, "energy": FLOPS_ENERGY_GP,
                                             "tangent_column": FLOPS_TANGENT_COLUMN_GP},
                         "per_element_gauss4": flops_per_element(4)}}
    print(f"ancf_taichi benchmarks ({'quick' if quick else 'full'}): {len(specs)} blade sizes, "
          f"{args.threads} Taichi threads", flush=True)
    results["matmul"] = matmul_rate()
    print(f"  numpy matmul 2000^2: {results['matmul']['gflops']:.1f} GFLOP/s", flush=True)
    results["sizes"] = []
    for spec in specs:
        t0 = time.perf_counter()
        r = run_job("size", spec, opts)
        if "error" not in r:
            r["derived"] = derived(r, results["matmul"]["gflops"])
            d = r["derived"]
            print(f"  {label(spec):>10} sections: {r['n_elements']} elements, force {d['force_call_us']:.2f} us/el, "
                  f"tangent {d['tangent_call_us']:.1f} us/el, HHT {d['hht_reused_ms']:.1f} ms/step "
                  f"[{time.perf_counter() - t0:.0f} s]", flush=True)
        else:
            print(f"  {label(spec):>10} sections: FAILED ({r['error'][:200]})", flush=True)
        results["sizes"].append(r)
    f32_sizes = [] if quick else [sp_ for sp_ in specs if sp_.get("sections") in F32_SIZES
                                  and sp_.get("section_model", "paper6") == "paper6"]
    if f32_sizes:
        print("  f32 probes ...", flush=True)
        results["f32"] = [run_job("precision", sp_, opts) for sp_ in f32_sizes]
    if not args.no_gpu:
        print("  GPU back ends (skipped where Taichi finds no device) ...", flush=True)
        results["gpu"] = [run_job("gpu", {"sections": 0}, dict(opts, gpu_arch=a, gpu_precision=p))
                          for a, p in GPU_ARCHES]
    if not args.no_compile:
        print("  compile probes (cold / warm offline cache) ...", flush=True)
        results["compile"] = compile_runs(opts, other_shape=not quick)
    if not args.no_default_case:
        print("  default case ancf-blade run (cold / warm cache) ...", flush=True)
        results["default_case"] = default_case_runs(("cold", "warm"))
    results["matmul_end"] = matmul_rate()
    results["machine"]["loadavg_end"] = os.getloadavg()
    results["targets"] = evaluate_targets(results)
    results["total_wall_s"] = time.perf_counter() - t_start
    print()
    results["table"] = print_tables(results)
    print(f"\ntotal {results['total_wall_s']:.0f} s; load average at start {results['machine']['loadavg_start']}, "
          f"end {results['machine']['loadavg_end']}")
    from ancf_taichi.io.results import write_json

    out = Path(args.out)
    write_json(out, results)  # atomic: an interrupted write leaves the previous file (NaN becomes null)
    print(f"results written to {out}")
    if args.plot:
        plot(results, Path(args.plot))
        print(f"figure written to {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
