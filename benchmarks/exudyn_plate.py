#!/usr/bin/env python
"""ancf_taichi against Exudyn's ObjectANCFThinPlate on one cantilever plate (issue 6): cost of a fixed
implicit time step per element, and the tip deflection of each code.

    python benchmarks/exudyn_plate.py                    # full: 8x1 .. 128x1 and 64x2, 1 s; long run, static
    python benchmarks/exudyn_plate.py --quick            # 8, 16, 32 elements, 0.2 s, no long run (1-2 min)
    python benchmarks/exudyn_plate.py --sizes 8x1 64x2   # meshes nx x ny (a bare number N means N x 1)
    python benchmarks/exudyn_plate.py --out FILE.json    # default benchmarks/results/exudyn_latest.json
    python benchmarks/exudyn_plate.py --profile 128x1    # also cProfile the ancf_taichi run of that mesh

Needs ``pip install exudyn`` (benchmark-only dependency; written against exudyn 1.13.6).

Case. Flat plate 10 m (x, span) by 1 m (y), t = 0.05 m, steel E = 210 GPa, nu = 0.3, rho = 7850 kg/m^3,
clamped at x = 0 (all 9 coordinates of every root node fixed), gravity 9.81 m/s^2 in -z (transverse),
applied suddenly at t = 0 from rest, 1 s with a fixed step h = 1e-3 s (1000 steps). Meshes nx x ny of
equal elements, the same nodal coordinates in both codes (unit nodal gradients r_x = e_x, r_y = e_y).
The 36-coordinate elements are the same: Exudyn's blended shape functions (``exudyn.shells``
``_ThinPlateShapeFunctionDerivatives``) span the same 12 monomials as the Dufva-Shabana / ACM incomplete
bicubic of ``ancf_taichi.element.shape`` and meet the same 12 nodal conditions, so they are the same
functions. Gauss rule for the elastic forces: 5 x 5 in both (Exudyn ``useReducedOrderIntegration = 0``;
ancf_taichi ``Model(gauss=5)``, ``--gauss`` to change the ancf_taichi side only).

Integrators. ancf_taichi: ``HHTAlpha(fixed_step=True, h_initial=h)`` (fixed step, no error control),
alpha = -1/19 so that its spectral radius at infinity is 0.9, Exudyn's default; its own modified Newton
(defaults: max_newton 8, newton_kappa 0.01 against atol = rtol = 1e-6). Exudyn: ``SolveDynamic`` with
its default implicit generalized-alpha (spectralRadius 0.9), ``numberOfSteps = T / h``,
``adaptiveStep = False``, its default modified Newton (``useModifiedNewton = True``, absoluteTolerance
1e-10, maxIterations 25, Jacobian from the element as Exudyn computes it), the sparse linear solver
(``LinearSolverType.EigenSparse``; the dense default is meant for small multibody systems) and
``newton.relativeTolerance = 1e-6`` instead of the default 1e-8: with 1e-8 the dynamic solver fails
from 32 elements on (the residual stalls at 2e-8 of the initial one, a round-off floor of the stiff
membrane forces), see the JSON ``exudyn_default_tolerance_probe``. The root clamp in Exudyn is one
``CoordinateConstraint`` per fixed coordinate (``exudyn.shells.AddClampToGround``, Lagrange multipliers,
index 3), in ancf_taichi the fixed coordinates are eliminated.

Timed per size, each code in its own fresh subprocess, one after the other: set-up (model build; for
ancf_taichi the Taichi init and kernel compilation, forced by one call of each kernel before the run,
separately), the integration (the integrator call alone, all steps, with the tip recorded every step),
ms per step and us per step per element, Newton iterations and tangent / Jacobian updates. Tip
deflection: z-displacement of the mid-point of the edge x = 10 m. References: the static tip deflection
of Euler-Bernoulli (rho g t b L^4 / (8 E I), I = b t^3 / 12), the same with plate bending stiffness
(x (1 - nu^2), the wide-plate limit), the inextensible elastica under the same dead load (solve_bvp),
and the linear Euler-Bernoulli response to the suddenly applied load (modal sum). A separate static
solve in both codes gives each one's static deflection; a longer run (``--long-mesh``, ``--long-t``,
default 16x1 for 3 s) gives the first peak and the period of each code.

Threads: Taichi ``cpu_max_num_threads = --threads`` (default 2), Exudyn ``parallel.numberOfThreads =
--threads``; OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = --blas-threads (default 2) in
every subprocess. Times are wall-clock and one run per size; the machine is shared, so compare the two
codes of one run (the ratio) rather than across runs.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
for _p in (str(ROOT), str(HERE)):
    if _p not in sys.path:
        sys.path.insert(0, _p)

DEFAULT_OUT = HERE / "results" / "exudyn_latest.json"

# the plate case
LENGTH, WIDTH, THICK = 10.0, 1.0, 0.05
E_MOD, NU, RHO, GRAV = 210.0e9, 0.3, 7850.0, 9.81
H_STEP = 1e-3
RHO_INF = 0.9  # spectral radius at infinity of both integrators
HHT_ALPHA = (RHO_INF - 1.0) / (RHO_INF + 1.0)  # -1/19
EXUDYN_RELTOL = 1e-6

FULL_SIZES = ["8x1", "16x1", "32x1", "64x1", "128x1", "64x2"]
QUICK_SIZES = ["8x1", "16x1", "32x1"]


# ------------------------------------------------------------------------------------------------------
# references (no code of either package)
# ------------------------------------------------------------------------------------------------------
def beam_props():
    I = WIDTH * THICK**3 / 12.0
    EI = E_MOD * I
    mu = RHO * THICK * WIDTH  # kg/m
    q = mu * GRAV  # N/m
    return EI, mu, q


def analytic_static() -> dict:
    EI, mu, q = beam_props()
    w = q * LENGTH**4 / (8.0 * EI)
    return {"euler_bernoulli": -w, "plate_bending_1_minus_nu2": -w * (1.0 - NU**2),
            "elastica_inextensible": -elastica_uniform_load()[0],
            "load_parameter_qL3_over_EI": q * LENGTH**3 / EI, "EI": EI, "q_N_per_m": q}


def elastica_uniform_load(n: int = 400):
    """Tip deflection (w, u) of the inextensible elastica under a dead uniform load q (-z), clamped at
    s = 0: theta' = M / EI, M' = -q (L - s) cos(theta), w' = sin(theta), x' = cos(theta)."""
    from scipy.integrate import solve_bvp

    EI, _, q = beam_props()
    L = LENGTH

    def f(s, y):
        th, M, w, x = y
        return np.vstack([M / EI, -q * (L - s) * np.cos(th), np.sin(th), np.cos(th)])

    def bc(ya, yb):
        return np.array([ya[0], yb[1], ya[2], ya[3]])

    s = np.linspace(0.0, L, n)
    th_lin = q / (6 * EI) * (L**3 - (L - s) ** 3)
    y0 = np.vstack([th_lin, q * (L - s) ** 2 / 2, np.zeros_like(s), s])
    sol = solve_bvp(f, bc, s, y0, tol=1e-10, max_nodes=100000)
    if not sol.success:
        raise RuntimeError(f"elastica: {sol.message}")
    return float(sol.y[2, -1]), float(L - sol.y[3, -1])


def analytic_linear_history(t: np.ndarray, n_modes: int = 12) -> np.ndarray:
    """Tip z of the linear Euler-Bernoulli cantilever under the uniform load applied suddenly at t = 0
    from rest: w(L, t) = sum_n F_n / (m_n w_n^2) (1 - cos w_n t) phi_n(L), with the clamped-free modes
    phi = cosh bx - cos bx - s (sinh bx - sin bx), s = (cosh bL + cos bL) / (sinh bL + sin bL), for which
    int phi^2 = L and int phi = 2 s / b (m_n = mu L, F_n = q 2 s / b); phi(L) in a cancellation-free form."""
    from scipy.optimize import brentq

    EI, mu, q = beam_props()
    L = LENGTH
    w_tip = np.zeros_like(np.asarray(t, dtype=float))
    for n in range(1, n_modes + 1):
        lo, hi = (n - 0.5) * math.pi - 0.5, (n - 0.5) * math.pi + 0.5
        bl = brentq(lambda x: math.cos(x) * math.cosh(x) + 1.0, max(lo, 0.5), hi, xtol=1e-14)
        b = bl / L
        sig = (math.cosh(bl) + math.cos(bl)) / (math.sinh(bl) + math.sin(bl))
        one_minus_sig = (math.sin(bl) - math.cos(bl) - math.exp(-bl)) / (math.sinh(bl) + math.sin(bl))
        phi_L = 0.5 * (one_minus_sig * math.exp(bl) + (1.0 + sig) * math.exp(-bl)) - math.cos(bl) + sig * math.sin(bl)
        m_n = mu * L
        F_n = q * 2.0 * sig / b
        om = b * b * math.sqrt(EI / mu)
        w_tip += F_n / (m_n * om * om) * (1.0 - np.cos(om * np.asarray(t, dtype=float))) * phi_L
    return -w_tip


def first_frequency_hz() -> float:
    EI, mu, _ = beam_props()
    return 1.8751040687**2 / (2 * math.pi) * math.sqrt(EI / (mu * LENGTH**4))


# ------------------------------------------------------------------------------------------------------
# workers (one code, one mesh, fresh process)
# ------------------------------------------------------------------------------------------------------
def parse_mesh(s) -> tuple[int, int]:
    s = str(s).lower()
    if "x" in s:
        a, b = s.split("x")
        return int(a), int(b)
    return int(s), 1


def mesh_label(nx, ny) -> str:
    return f"{nx}x{ny}"


def history_summary(t, z, every: int) -> dict:
    t, z = np.asarray(t), np.asarray(z)
    return {"t": t[::every].tolist(), "z": z[::every].tolist(), "z_end": float(z[-1]), "t_end": float(t[-1]),
            "z_min": float(z.min()), "n_samples": int(t.size)}


def ancf_worker(job: dict) -> dict:
    t_wall0 = time.perf_counter()
    nx, ny = job["nx"], job["ny"]
    T, h = job["t_end"], job["h"]
    out = {"code": "ancf_taichi", "nx": nx, "ny": ny, "n_elements": nx * ny}
    t0 = time.perf_counter()
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64", cpu_max_num_threads=job["threads"])
    import taichi as ti

    out["taichi_init_s"] = time.perf_counter() - t0
    from ancf_taichi.config import LoadsConfig, MaterialConfig
    from ancf_taichi.geometry.plate import plate_mesh
    from ancf_taichi.loads.concentrated import point_shape
    from ancf_taichi.model import Model
    from ancf_taichi.solvers.hht import HHTAlpha

    t0 = time.perf_counter()
    mesh = plate_mesh(LENGTH, WIDTH, nx, ny, clamp="x_min")
    model = Model(mesh, MaterialConfig(E=E_MOD, nu=NU, rho=RHO, thickness=THICK),
                  LoadsConfig(gravity=(0.0, 0.0, -GRAV)), gauss=job["gauss"])
    out["model_build_s"] = time.perf_counter() - t0
    out["n_free"] = int(model.n)
    out["n_dofs"] = int(model.n_dofs)
    out["mass_kg"] = model.total_mass
    # compile every kernel the run uses (force with energy, energy, tangent) before timing
    t0 = time.perf_counter()
    model.elastic_force(model.q0)
    model.strain_energy(model.q0 + 1e-9)
    model.stiffness(model.q0)
    out["compile_s"] = time.perf_counter() - t0
    out["compile_times_s"] = {k: float(v) for k, v in model.compile_times.items()}
    for k in ("n_force", "t_force", "n_tangent", "t_tangent", "n_energy", "t_energy"):
        model.stats[k] = 0 if k.startswith("n_") else 0.0

    N, dofs = point_shape(mesh, "tip_mid")
    z_ref = float((N @ model.q0_full[dofs].reshape(12, 3))[2])
    hist_t, hist_z = [], []

    def observer(t, q, v, a):
        qf = model.expand(q)
        hist_t.append(t)
        hist_z.append(float((N @ qf[dofs].reshape(12, 3))[2]) - z_ref)

    n_steps = int(round(T / h))
    times = h * np.arange(n_steps + 1)
    integ = HHTAlpha(alpha=HHT_ALPHA, fixed_step=True, h_initial=h, h_max=max(h, 1e-2))
    prof = None
    if job.get("profile"):
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
    t0 = time.perf_counter()
    st = integ.integrate(model, None, None, T, output_times=times, observer=observer)
    ti.sync()
    out["integrate_s"] = time.perf_counter() - t0
    if prof is not None:
        prof.disable()
        out["profile"] = profile_breakdown(prof, out["integrate_s"], st)
    out["hht"] = {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in st.items()
                  if isinstance(v, (int, float, str, np.integer, np.floating))}
    out["steps"] = int(st["steps"])
    out["newton_iterations"] = int(st["newton_iterations"])
    out["tangent_evaluations"] = int(st["tangent_evaluations"])
    out["factorisations"] = int(st["factorisations"])
    out["force_evaluations"] = int(st["force_evaluations"])
    out["model_stats"] = {k: float(v) for k, v in model.stats.items()}
    out["history"] = history_summary(hist_t, hist_z, job["every"])
    out["history_full_z"] = hist_z if job.get("full_history") else None
    if job.get("static"):
        from ancf_taichi.solvers.static import solve_static

        # relative residual 1e-6 (the case-file default); on the finest strips the residual can stall above
        # it (round-off of the stiff membrane forces), then 1e-4 is used and recorded
        for tol in (1e-6, 1e-4):
            t0 = time.perf_counter()
            try:
                r = solve_static(model, load_steps=10, tolerance=tol)
            except Exception as exc:  # noqa: BLE001
                out.setdefault("static_failures", []).append({"tolerance": tol, "error": f"{type(exc).__name__}: {exc}",
                                                              "wall_s": time.perf_counter() - t0})
                continue
            out["static"] = {"tip_z": float(model.displacement("tip_mid", r.q)[2]), "tolerance": tol,
                             "wall_s": time.perf_counter() - t0, "iterations": int(r.iterations)}
            break
    out["maxrss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out["process_cpu_s"] = time.process_time()
    out["worker_wall_s"] = time.perf_counter() - t_wall0
    return out


def profile_breakdown(prof, total_s: float, st: dict) -> dict:
    """Seconds inside the pieces of an HHT run (cumulative times of the functions, cProfile)."""
    import pstats

    s = pstats.Stats(prof)
    want = {
        "force (ThinPlateKernels.gradient: q in, kernel, force out)": ("thin_plate.py", "gradient"),
        "elastic_force (B^T, expand, + gradient)": ("model.py", "elastic_force"),
        "strain_energy (reused sum or kernel)": ("model.py", "strain_energy"),
        "tangent (element_tangents: FD kernel, Ke out)": ("thin_plate.py", "element_tangents"),
        "stiffness (tangents + assembly)": ("model.py", "stiffness"),
        "assembly (TangentAssembler.assemble)": ("assembly.py", "assemble"),
        "J factor (SPDFactor.__init__)": ("linalg.py", "__init__"),
        "J / M solves (SPDFactor.solve)": ("linalg.py", "solve"),
        "HHT factor_J (M + cK and factor)": ("hht.py", "factor_J"),
        "HHT newton (per step: iterations)": ("hht.py", "newton"),
        "HHT accept (end-of-step force, energy)": ("hht.py", "accept"),
        "HHT forces (elastic + external)": ("hht.py", "forces"),
        "outputs (emit_outputs + observer)": ("hht.py", "emit_outputs"),
        "taichi: ndarray/field copies (from_numpy)": ("", "from_numpy"),
        "taichi: to_numpy": ("", "to_numpy"),
    }
    found = {}
    for (fname, line, func), (cc, nc, tt, ct, callers) in s.stats.items():
        for label, (file_part, fn) in want.items():
            if func == fn and (file_part == "" or fname.endswith(file_part)):
                d = found.setdefault(label, {"calls": 0, "cum_s": 0.0, "self_s": 0.0})
                d["calls"] += nc
                d["cum_s"] += ct
                d["self_s"] += tt
    steps = max(int(st.get("steps", 1)), 1)
    for d in found.values():
        d["ms_per_step"] = 1e3 * d["cum_s"] / steps
        d["fraction"] = d["cum_s"] / total_s if total_s > 0 else float("nan")
    top = sorted(s.stats.items(), key=lambda kv: -kv[1][2])[:15]
    return {"total_s_profiled": total_s, "pieces": found,
            "top_self": [{"func": f"{Path(k[0]).name}:{k[1]}:{k[2]}", "calls": v[1], "self_s": v[2],
                          "cum_s": v[3]} for k, v in top]}


def exudyn_build(nx, ny, threads):
    import exudyn as exu
    import exudyn.shells as shells
    from exudyn.utilities import LoadMassProportional, MarkerBodyMass, SensorBody, SensorNode

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    mesh = shells.ShellMesh(vertices=[[0, 0, 0], [LENGTH, 0, 0], [LENGTH, WIDTH, 0], [0, WIDTH, 0]],
                            numberOfElementsX=nx, numberOfElementsY=ny, youngsModulus=E_MOD,
                            poissonsRatio=NU, density=RHO, thickness=THICK)
    mesh.CreateANCFThinPlateElements(mbs, useReducedOrderIntegration=0)
    for n in mesh.boundaryNodeNumbers["left"]:
        shells.AddClampToGround(mbs, n)  # all 9 coordinates
    for e in mesh.elementNumbers:
        m = mbs.AddMarker(MarkerBodyMass(bodyNumber=e))
        mbs.AddLoad(LoadMassProportional(markerNumber=m, loadVector=[0.0, 0.0, -GRAV]))
    if ny % 2 == 1:  # mid-point of the tip edge inside the middle element: xi = 1, eta = 0
        e = mesh.elementNumbers[(ny // 2) * nx + nx - 1]
        sens = mbs.AddSensor(SensorBody(bodyNumber=e, localPosition=[1.0, 0.0, 0.0], storeInternal=True,
                                        writeToFile=False, outputVariableType=exu.OutputVariableType.Displacement))
    else:  # a node
        n = mesh.nodeNumbers[(ny // 2) * (nx + 1) + nx]
        sens = mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, writeToFile=False,
                                        outputVariableType=exu.OutputVariableType.Displacement))
    mbs.Assemble()
    return exu, mbs, mesh, sens


def exudyn_settings(exu, T, h, threads, reltol, verbose=0):
    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps = int(round(T / h))
    s.timeIntegration.endTime = T
    s.timeIntegration.adaptiveStep = False
    s.timeIntegration.verboseMode = verbose
    s.timeIntegration.newton.relativeTolerance = reltol
    s.timeIntegration.generalizedAlpha.spectralRadius = RHO_INF
    s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    s.solution.file.write = False
    s.solution.sensors.writePeriod = h
    s.parallel.numberOfThreads = threads
    s.show.computationTime = True  # fills solver.timer
    return s


def exudyn_worker(job: dict) -> dict:
    t_wall0 = time.perf_counter()
    nx, ny = job["nx"], job["ny"]
    T, h = job["t_end"], job["h"]
    out = {"code": "exudyn", "nx": nx, "ny": ny, "n_elements": nx * ny}
    t0 = time.perf_counter()
    import exudyn as exu

    out["import_s"] = time.perf_counter() - t0
    out["version"] = exu.__version__
    t0 = time.perf_counter()
    exu_, mbs, mesh, sens = exudyn_build(nx, ny, job["threads"])
    out["n_nodes"], out["n_objects"] = mbs.systemData.NumberOfNodes(), mbs.systemData.NumberOfObjects()
    out["build_assemble_s"] = time.perf_counter() - t0
    s = exudyn_settings(exu, T, h, job["threads"], job["reltol"])
    out["settings"] = {"solver": "GeneralizedAlpha (SolveDynamic default)",
                       "spectralRadius": s.timeIntegration.generalizedAlpha.spectralRadius,
                       "useNewmark": bool(s.timeIntegration.generalizedAlpha.useNewmark),
                       "numberOfSteps": s.timeIntegration.numberOfSteps,
                       "adaptiveStep": bool(s.timeIntegration.adaptiveStep),
                       "useModifiedNewton": bool(s.timeIntegration.newton.useModifiedNewton),
                       "relativeTolerance": s.timeIntegration.newton.relativeTolerance,
                       "absoluteTolerance": s.timeIntegration.newton.absoluteTolerance,
                       "maxIterations": s.timeIntegration.newton.maxIterations,
                       "numericalDifferentiation.forODE2": bool(s.timeIntegration.newton.numericalDifferentiation.forODE2),
                       "linearSolver": str(s.linearSolver.solverType), "numberOfThreads": s.parallel.numberOfThreads,
                       "useReducedOrderIntegration": 0}
    t0 = time.perf_counter()
    try:
        ok = mbs.SolveDynamic(s)
    except Exception as exc:  # noqa: BLE001
        ok = False
        out["error"] = f"{type(exc).__name__}: {exc}"
    out["integrate_s"] = time.perf_counter() - t0
    out["ok"] = bool(ok)
    solver = mbs.sys.get("dynamicSolver")
    if solver is not None:
        it = solver.it
        out["steps"] = int(it.currentStepIndex) - 1 if ok else int(it.currentStepIndex)
        out["newton_iterations"] = int(it.newtonStepsCount)
        out["jacobian_updates"] = int(it.newtonJacobiCount)
        out["t_reached"] = float(it.currentTime)
        tm = solver.timer
        out["timer_s"] = {k: float(getattr(tm, k)) for k in (
            "total", "ODE2RHS", "jacobianODE2", "totalJacobian", "factorization", "newtonIncrement", "massMatrix",
            "AERHS", "jacobianAE", "integrationFormula", "postNewton", "writeSolution", "overhead", "python")
            if hasattr(tm, k)}
    d = np.asarray(mbs.GetSensorStoredData(sens))
    if d.size:
        out["history"] = history_summary(d[:, 0], d[:, 3], job["every"])
        out["history_full_z"] = d[:, 3].tolist() if job.get("full_history") else None
    out["n_ode2"] = int(mbs.systemData.NumberOfCoordinates()[0]) if hasattr(mbs.systemData, "NumberOfCoordinates") \
        else None
    try:
        out["n_ode2"] = int(len(mbs.systemData.GetODE2Coordinates()))
        out["n_ae"] = int(len(mbs.systemData.GetAECoordinates()))
    except Exception:  # noqa: BLE001
        pass
    if job.get("static"):
        exu_, mbs2, mesh2, sens2 = exudyn_build(nx, ny, job["threads"])
        ss = exu.SimulationSettings()
        ss.staticSolver.numberOfLoadSteps = 10
        ss.staticSolver.newton.relativeTolerance = job["reltol"]
        ss.staticSolver.verboseMode = 0
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        ss.solution.file.write = False
        ss.parallel.numberOfThreads = job["threads"]
        t0 = time.perf_counter()
        try:
            ok_s = mbs2.SolveStatic(ss)
            z = float(np.asarray(mbs2.GetSensorValues(sens2))[2])
            it = mbs2.sys["staticSolver"].it
            out["static"] = {"tip_z": z, "wall_s": time.perf_counter() - t0, "ok": bool(ok_s),
                             "iterations": int(it.newtonStepsCount), "jacobians": int(it.newtonJacobiCount)}
        except Exception as exc:  # noqa: BLE001
            out["static"] = {"error": f"{type(exc).__name__}: {exc}", "wall_s": time.perf_counter() - t0}
    out["maxrss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    out["process_cpu_s"] = time.process_time()
    out["worker_wall_s"] = time.perf_counter() - t_wall0
    return out


def exudyn_tolerance_probe(job: dict) -> dict:
    """Exudyn's default relativeTolerance = 1e-8 on a short run: does the dynamic solver get through?"""
    import exudyn as exu

    exu_, mbs, mesh, sens = exudyn_build(job["nx"], job["ny"], job["threads"])
    s = exudyn_settings(exu, job["t_end"], job["h"], job["threads"], 1e-8)
    t0 = time.perf_counter()
    try:
        ok = bool(mbs.SolveDynamic(s))
        err = None
    except Exception as exc:  # noqa: BLE001
        ok, err = False, f"{type(exc).__name__}: {exc}"
    it = mbs.sys["dynamicSolver"].it
    return {"code": "exudyn", "mesh": mesh_label(job["nx"], job["ny"]), "relativeTolerance": 1e-8,
            "t_end": job["t_end"], "ok": ok, "error": err, "t_reached": float(it.currentTime),
            "newton_iterations": int(it.newtonStepsCount), "wall_s": time.perf_counter() - t0}


def worker_main(arg: str) -> int:
    job = json.loads(arg)
    kind = job.pop("kind")
    fn = {"ancf": ancf_worker, "exudyn": exudyn_worker, "exudyn_probe": exudyn_tolerance_probe}[kind]
    try:
        res = fn(job)
    except Exception as exc:  # noqa: BLE001
        import traceback

        res = {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()[-3000:]}
    sys.stdout.write("\n@@RESULT@@" + json.dumps(res, default=float) + "\n")
    sys.stdout.flush()
    return 0


BLAS_THREADS = "2"


def run_job(job: dict, timeout: float = 3000) -> dict:
    env = dict(os.environ)
    for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[k] = str(job.get("blas_threads", BLAS_THREADS))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(HERE), env.get("PYTHONPATH", "")])
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(job)],
                           capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"error": f"timeout after {timeout} s", "subprocess_wall_s": time.perf_counter() - t0}
    wall = time.perf_counter() - t0
    marker = p.stdout.rfind("@@RESULT@@")
    if marker < 0:
        return {"error": f"worker rc {p.returncode}: {(p.stderr or p.stdout)[-2000:]}", "subprocess_wall_s": wall}
    res = json.loads(p.stdout[marker + len("@@RESULT@@"):].strip().splitlines()[0])
    res["subprocess_wall_s"] = wall
    return res


# ------------------------------------------------------------------------------------------------------
# comparison, tables
# ------------------------------------------------------------------------------------------------------
def per_step(r: dict) -> dict:
    if "error" in r and "integrate_s" not in r:
        return {}
    steps = max(int(r.get("steps") or 0), 1)
    ms = 1e3 * r["integrate_s"] / steps
    return {"ms_per_step": ms, "us_per_step_per_element": 1e3 * ms / r["n_elements"],
            "newton_per_step": r.get("newton_iterations", 0) / steps}


def peak_period(t, z) -> dict:
    """First peak (most negative z) and the time it returns to its first minimum of |z| after it: for a
    start from rest that is one period; also the mean (peak + return) / 2."""
    t, z = np.asarray(t), np.asarray(z)
    i = 1
    while i < z.size - 1 and not (z[i] <= z[i - 1] and z[i] <= z[i + 1]):
        i += 1
    if i >= z.size - 1:
        return {"peak_found": False, "z_min": float(z.min()), "t_at_min": float(t[int(np.argmin(z))])}
    # parabolic refinement
    def refine(k):
        if 0 < k < z.size - 1:
            y0, y1, y2 = z[k - 1], z[k], z[k + 1]
            den = y0 - 2 * y1 + y2
            d = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            return float(t[k] + d * (t[1] - t[0])), float(y1 - 0.25 * (y0 - y2) * d)
        return float(t[k]), float(z[k])

    tp, zp = refine(i)
    j = i + 1
    while j < z.size - 1 and not (z[j] >= z[j - 1] and z[j] >= z[j + 1]):
        j += 1
    out = {"peak_found": True, "t_peak": tp, "z_peak": zp}
    if j < z.size - 1:
        tr, zr = refine(j)
        out.update({"t_return": tr, "z_return": zr, "period": tr, "mean": 0.5 * (zp + zr)})
    return out


def compare(a: dict, e: dict, lin) -> dict:
    out = {}
    ha, he = a.get("history"), e.get("history")
    if ha and he and len(ha["z"]) == len(he["z"]):
        za, ze = np.asarray(ha["z"]), np.asarray(he["z"])
        scale = max(np.abs(za).max(), 1e-300)
        out["z_end_ancf"] = ha["z_end"]
        out["z_end_exudyn"] = he["z_end"]
        out["z_end_rel_diff"] = (ha["z_end"] - he["z_end"]) / abs(he["z_end"])
        out["history_max_abs_diff_over_max"] = float(np.abs(za - ze).max() / scale)
        if lin is not None:
            zl = lin(np.asarray(ha["t"]))
            out["z_end_linear_eb"] = float(zl[-1])
            out["ancf_vs_linear_max_diff_over_max"] = float(np.abs(za - zl).max() / max(np.abs(zl).max(), 1e-300))
            out["exudyn_vs_linear_max_diff_over_max"] = float(np.abs(ze - zl).max() / max(np.abs(zl).max(), 1e-300))
    pa, pe = per_step(a), per_step(e)
    if pa and pe:
        out["ratio_exudyn_over_ancf_per_step"] = pe["ms_per_step"] / pa["ms_per_step"]
    sa, se = a.get("static", {}), e.get("static", {})
    if "tip_z" in sa and "tip_z" in se:
        out["static_rel_diff"] = (sa["tip_z"] - se["tip_z"]) / abs(se["tip_z"])
    return out


def machine_info() -> dict:
    info = {"date": _dt.datetime.now().isoformat(timespec="seconds"), "platform": platform.platform(),
            "python": platform.python_version(), "cpu_count": os.cpu_count(), "loadavg_start": os.getloadavg()}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    vers = {}
    for mod in ("numpy", "scipy", "taichi", "exudyn"):
        try:
            vers[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001
            vers[mod] = None
    info["versions"] = vers
    try:
        info["git"] = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                                     text=True).stdout.strip()
        info["git_dirty"] = bool(subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain"],
                                                capture_output=True, text=True).stdout.strip())
    except OSError:
        pass
    return info


def print_tables(res: dict) -> str:
    L = []
    st = res["analytic"]["static"]
    L.append(f"Plate {LENGTH:g} m x {WIDTH:g} m x {THICK:g} m, E = {E_MOD:.3g} Pa, nu = {NU}, rho = {RHO:g}, "
             f"gravity -z, clamped x = 0, {res['opts']['t_end']:g} s at h = {res['opts']['h']:g} s; "
             f"ancf_taichi HHT alpha = {HHT_ALPHA:.4f} fixed step, gauss {res['opts']['gauss']}; Exudyn "
             f"generalized-alpha rho_inf = {RHO_INF}, EigenSparse, relTol {res['opts']['exudyn_reltol']:g}; "
             f"threads: Taichi {res['opts']['threads']}, Exudyn {res['opts']['exudyn_threads']}, "
             f"BLAS {res['opts']['blas_threads']}")
    L.append(f"Static tip z (m): Euler-Bernoulli {st['euler_bernoulli']:.4f}, x (1-nu^2) {st['plate_bending_1_minus_nu2']:.4f},"
             f" elastica {st['elastica_inextensible']:.4f} (q L^3/EI = {st['load_parameter_qL3_over_EI']:.3f}); "
             f"f1 (E-B) = {res['analytic']['f1_hz']:.4f} Hz, period {1 / res['analytic']['f1_hz']:.3f} s")
    L.append("")
    h = (f"{'mesh':>6} {'elem':>4} | {'ancf ms/st':>10} {'us/st/el':>8} {'NI':>4} {'K':>3} {'set-up':>6} {'compile':>7} | "
         f"{'exu ms/st':>9} {'us/st/el':>8} {'NI':>4} {'Jac':>4} {'set-up':>6} | {'exu/ancf':>8} | "
         f"{'z(T) ancf':>9} {'z(T) exu':>9} {'z(T) linEB':>10} {'maxdiff':>7} | {'static ancf':>11} {'static exu':>10}")
    L.append("Per size (times: integration only, wall; NI = Newton iterations per step; K / Jac = tangent or "
             "Jacobian updates in the run; maxdiff = max |z_ancf - z_exu| / max |z|)")
    L.append(h)
    L.append("-" * len(h))
    for row in res["sizes"]:
        a, e, c = row["ancf"], row["exudyn"], row["compare"]
        pa, pe = per_step(a), per_step(e)
        nan = float("nan")
        def g(d, k, default=nan):
            v = d.get(k, default)
            return default if v is None else v
        sa = a.get("static", {}).get("tip_z", nan)
        se = e.get("static", {}).get("tip_z", nan)
        L.append(
            f"{row['mesh']:>6} {row['n_elements']:>4} | {g(pa, 'ms_per_step'):10.2f} {g(pa, 'us_per_step_per_element'):8.1f} "
            f"{g(pa, 'newton_per_step'):4.2f} {a.get('tangent_evaluations', -1):3d} {g(a, 'model_build_s'):6.2f} "
            f"{g(a, 'compile_s'):7.2f} | {g(pe, 'ms_per_step'):9.2f} {g(pe, 'us_per_step_per_element'):8.1f} "
            f"{g(pe, 'newton_per_step'):4.2f} {e.get('jacobian_updates', -1):4d} {g(e, 'build_assemble_s'):6.2f} | "
            f"{g(c, 'ratio_exudyn_over_ancf_per_step'):8.1f} | {g(c, 'z_end_ancf'):9.4f} {g(c, 'z_end_exudyn'):9.4f} "
            f"{g(c, 'z_end_linear_eb'):10.4f} {g(c, 'history_max_abs_diff_over_max'):7.1e} | {sa:11.4f} {se:10.4f}")
        if "ancf_1thread" in row:
            p1 = per_step(row["ancf_1thread"])
            if p1:
                L.append(f"{'':>6} {'':>4} | {p1['ms_per_step']:10.2f} {p1['us_per_step_per_element']:8.1f} "
                         f"{p1['newton_per_step']:4.2f}   (ancf_taichi on 1 Taichi thread, 1 BLAS thread, next run) "
                         f"exu/ancf {row.get('ratio_exudyn_over_ancf_1thread', float('nan')):.1f}")
        for code, r in (("ancf", a), ("exudyn", e), ("ancf_1thread", row.get("ancf_1thread", {}))):
            if "error" in r:
                L.append(f"       {code}: ERROR {r['error'][:300]}")
    lg = res.get("long")
    if lg:
        L.append("")
        L.append(f"Long run {lg['mesh']} for {lg['t_end']:g} s (first peak, return time = period from rest, mean of the two)")
        for code in ("ancf", "exudyn", "linear_eb"):
            p = lg.get(f"peak_{code}")
            if p:
                L.append(f"  {code:>9}: " + ", ".join(f"{k} {v:.4f}" for k, v in p.items() if isinstance(v, float)))
        if "run_ancf" in lg:
            pa, pe = per_step(lg["run_ancf"]), per_step(lg["run_exudyn"])
            if pa and pe:
                L.append(f"  cost: ancf {pa['ms_per_step']:.2f} ms/step, exudyn {pe['ms_per_step']:.2f} ms/step "
                         f"(x{pe['ms_per_step'] / pa['ms_per_step']:.1f})")
    pr = res.get("profile")
    if pr and "profile" in pr:
        L.append("")
        p = pr["profile"]
        L.append(f"cProfile of the ancf_taichi run {pr['mesh']} ({p['total_s_profiled']:.2f} s integration under the "
                 f"profiler, {pr.get('steps')} steps): cumulative s, ms per step, share")
        for k, d in sorted(p["pieces"].items(), key=lambda kv: -kv[1]["cum_s"]):
            L.append(f"  {k:58s} {d['calls']:7d} calls {d['cum_s']:7.3f} s {d['ms_per_step']:7.3f} ms/st "
                     f"{100 * d['fraction']:5.1f} %")
        L.append("  top self time:")
        for d in p["top_self"][:10]:
            L.append(f"    {d['func'][:70]:70s} {d['calls']:7d} {d['self_s']:7.3f} s")
    L.append("")
    for t in res.get("targets", []):
        L.append(f"[{'met' if t['met'] else 'NOT met'}] {t['name']}: {t['value']}")
    text = "\n".join(L)
    print(text)
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="8x1, 16x1, 32x1 for 0.2 s, no long run")
    ap.add_argument("--sizes", nargs="*", help="meshes nx x ny (e.g. 8x1 64x2; N means N x 1)")
    ap.add_argument("--out", default=str(DEFAULT_OUT), help="JSON results (default %(default)s)")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s (default 1, quick 0.2)")
    ap.add_argument("--h", type=float, default=H_STEP, help="fixed step, s (default %(default)s)")
    ap.add_argument("--gauss", type=int, default=5, help="ancf_taichi Gauss points per direction (Exudyn: 5)")
    ap.add_argument("--threads", type=int, default=2, help="Taichi CPU threads (default: 2, the cores)")
    ap.add_argument("--exudyn-threads", type=int, default=1,
                    help="Exudyn parallel.numberOfThreads (default 1: its default, and faster than 2 here)")
    ap.add_argument("--one-thread-from", type=int, default=128,
                    help="also run ancf_taichi on 1 thread (Taichi and BLAS) from this many elements (0: never)")
    ap.add_argument("--blas-threads", type=int, default=2, help="OPENBLAS/OMP/MKL_NUM_THREADS of the subprocesses")
    ap.add_argument("--exudyn-reltol", type=float, default=EXUDYN_RELTOL, help="Exudyn newton.relativeTolerance")
    ap.add_argument("--no-static", action="store_true", help="skip the static solves")
    ap.add_argument("--long-mesh", default="16x1", help="mesh of the long run (peak, period); 'none' to skip")
    ap.add_argument("--long-t", type=float, default=3.0, help="simulated time of the long run, s")
    ap.add_argument("--profile", default=None, help="mesh whose ancf_taichi run is repeated under cProfile")
    ap.add_argument("--no-probe", action="store_true", help="skip the Exudyn default-tolerance probe")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker_main(args.worker)
    global BLAS_THREADS
    BLAS_THREADS = str(args.blas_threads)
    t_start = time.perf_counter()
    sizes = args.sizes or (QUICK_SIZES if args.quick else FULL_SIZES)
    T = args.t_end if args.t_end is not None else (0.2 if args.quick else 1.0)
    long_mesh = None if (args.quick or str(args.long_mesh).lower() == "none") else args.long_mesh
    opts = {"t_end": T, "h": args.h, "gauss": args.gauss, "threads": args.threads, "blas_threads": args.blas_threads,
            "exudyn_threads": args.exudyn_threads,
            "exudyn_reltol": args.exudyn_reltol, "hht_alpha": HHT_ALPHA, "rho_inf": RHO_INF,
            "static": not args.no_static, "sizes": sizes}
    res = {"command": " ".join([Path(sys.executable).name, "benchmarks/exudyn_plate.py"] + (argv or sys.argv[1:])),
           "quick": args.quick, "opts": opts, "machine": machine_info(),
           "case": {"length": LENGTH, "width": WIDTH, "thickness": THICK, "E": E_MOD, "nu": NU, "rho": RHO,
                    "gravity": [0.0, 0.0, -GRAV], "clamp": "x = 0, all 9 coordinates of the root nodes"}}
    lin = lambda t: analytic_linear_history(np.asarray(t))  # noqa: E731
    res["analytic"] = {"static": analytic_static(), "f1_hz": first_frequency_hz()}
    print(f"exudyn_plate: {len(sizes)} meshes, {T:g} s at h = {args.h:g} s, load average {os.getloadavg()}",
          flush=True)
    every = max(1, int(round(0.01 / args.h)))
    res["sizes"] = []
    for m in sizes:
        nx, ny = parse_mesh(m)
        base = {"nx": nx, "ny": ny, "t_end": T, "h": args.h, "threads": args.threads, "gauss": args.gauss,
                "reltol": args.exudyn_reltol, "static": not args.no_static, "every": every}
        row = {"mesh": mesh_label(nx, ny), "n_elements": nx * ny}
        t0 = time.perf_counter()
        row["ancf"] = run_job(dict(base, kind="ancf"))
        row["exudyn"] = run_job(dict(base, kind="exudyn", threads=args.exudyn_threads))
        if args.one_thread_from and nx * ny >= args.one_thread_from:
            row["ancf_1thread"] = run_job(dict(base, kind="ancf", threads=1, blas_threads=1, static=False))
            p1 = per_step(row["ancf_1thread"])
            if p1 and per_step(row["exudyn"]):
                row["ratio_exudyn_over_ancf_1thread"] = per_step(row["exudyn"])["ms_per_step"] / p1["ms_per_step"]
        row["loadavg_after"] = os.getloadavg()
        row["compare"] = compare(row["ancf"], row["exudyn"], lin)
        pa, pe = per_step(row["ancf"]), per_step(row["exudyn"])
        print(f"  {row['mesh']:>6}: ancf {pa.get('ms_per_step', float('nan')):.2f} ms/step, exudyn "
              f"{pe.get('ms_per_step', float('nan')):.2f} ms/step, ratio "
              f"{row['compare'].get('ratio_exudyn_over_ancf_per_step', float('nan')):.1f}; z(T) "
              f"{row['compare'].get('z_end_ancf', float('nan')):.4f} / {row['compare'].get('z_end_exudyn', float('nan')):.4f}"
              f" [{time.perf_counter() - t0:.0f} s, load {os.getloadavg()[0]:.1f}]", flush=True)
        for code in ("ancf", "exudyn"):
            if "error" in row[code]:
                print(f"    {code} ERROR: {row[code]['error'][:500]}", flush=True)
        res["sizes"].append(row)
    if not args.no_probe and not args.quick:
        probe = []
        for m in ("16x1", "32x1"):
            nx, ny = parse_mesh(m)
            probe.append(run_job({"kind": "exudyn_probe", "nx": nx, "ny": ny, "t_end": 0.02, "h": args.h,
                                  "threads": args.exudyn_threads}))
        res["exudyn_default_tolerance_probe"] = probe
        print("  Exudyn relTol 1e-8 probe: " + "; ".join(
            f"{p.get('mesh')}: ok {p.get('ok')} (t reached {p.get('t_reached', float('nan')):.3f} s)" for p in probe),
            flush=True)
    if long_mesh:
        nx, ny = parse_mesh(long_mesh)
        base = {"nx": nx, "ny": ny, "t_end": args.long_t, "h": args.h, "threads": args.threads, "gauss": args.gauss,
                "reltol": args.exudyn_reltol, "static": False, "every": 1}
        lg = {"mesh": mesh_label(nx, ny), "t_end": args.long_t}
        a = run_job(dict(base, kind="ancf"))
        e = run_job(dict(base, kind="exudyn", threads=args.exudyn_threads))
        for code, r in (("ancf", a), ("exudyn", e)):
            if "history" in r:
                lg[f"peak_{code}"] = peak_period(r["history"]["t"], r["history"]["z"])
                r["history"] = history_summary(r["history"]["t"], r["history"]["z"], every)
            lg[f"run_{code}"] = r
        tl = np.arange(int(round(args.long_t / args.h)) + 1) * args.h
        lg["peak_linear_eb"] = peak_period(tl, lin(tl))
        res["long"] = lg
        print(f"  long run {lg['mesh']} {args.long_t:g} s: ancf {lg.get('peak_ancf')}, exudyn {lg.get('peak_exudyn')}",
              flush=True)
    if args.profile:
        nx, ny = parse_mesh(args.profile)
        r = run_job({"kind": "ancf", "nx": nx, "ny": ny, "t_end": T, "h": args.h, "threads": args.threads,
                     "gauss": args.gauss, "static": False, "every": every, "profile": True})
        res["profile"] = {"mesh": mesh_label(nx, ny), "steps": r.get("steps"), "integrate_s": r.get("integrate_s"),
                          "profile": r.get("profile"), "model_stats": r.get("model_stats"),
                          "error": r.get("error")}
    # targets
    tg = []
    big = [r for r in res["sizes"] if r["n_elements"] >= 128 and "ratio_exudyn_over_ancf_per_step" in r["compare"]]
    for r in big:
        v = r["compare"]["ratio_exudyn_over_ancf_per_step"]
        tg.append({"name": f"time step >= 10x cheaper per element than Exudyn at {r['mesh']}", "met": v >= 10.0,
                   "value": f"{v:.1f}x"})
        d = r["compare"].get("history_max_abs_diff_over_max")
        if d is not None:
            tg.append({"name": f"tip histories agree at {r['mesh']} (max difference / max |z| <= 1 %)",
                       "met": d <= 0.01, "value": f"{100 * d:.2f} %"})
    res["targets"] = tg
    res["machine"]["loadavg_end"] = os.getloadavg()
    res["total_wall_s"] = time.perf_counter() - t_start
    print()
    res["table"] = print_tables(res)
    print(f"\ntotal {res['total_wall_s']:.0f} s; load average start {res['machine']['loadavg_start']}, "
          f"end {res['machine']['loadavg_end']}")
    from ancf_taichi.io.results import write_json

    out = Path(args.out)
    write_json(out, res)  # atomic: an interrupted write leaves the previous file (NaN becomes null)
    print(f"results written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
