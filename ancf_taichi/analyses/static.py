"""``ancf-blade static``: static equilibrium Q_k(q) + lam Q_e = 0 along the load path.

Writes ``summary.json``, ``load_path.csv`` (load factor and the displacement of every named point),
``states.npz`` (the nodal coordinates of every converged state), ``load_deflection.png`` and the final
deformed surface ``deformed.vtu``. A limit point or a failed step stops the analysis cleanly with every
converged state written; Ctrl-C likewise.
"""
from __future__ import annotations

import logging
import time

import numpy as np

from ..errors import SolverError
from ..io.results import write_csv, write_json, write_npz
from .common import build_model, model_summary, output_dir, ply_outputs

log = logging.getLogger(__name__)


def static_reaction(model, q_free, load_factor: float, linear: bool = False) -> np.ndarray:
    """(3,) force (N) the clamp exerts on the structure at load factor lam: -sum_clamped (Q_k + lam Q_e).

    ``linear``: q_free is the solution of the linear problem K(q0) dq = lam Q_e(q0); its elastic force is
    the linearised -K(q0) dq (the nonlinear Q_k at a linear solution is far from equilibrium: the
    linearised rotations stretch the membrane), so the reaction balances lam Q_e.
    """
    q = model.expand(q_free)
    if linear:
        q0 = model.expand(model.q0)
        res = -(model.stiffness_full(q0) @ (q - q0)) + load_factor * model.external_force_full(q0, 0.0)
    else:
        res = model.elastic_force_full(q) + load_factor * model.external_force_full(q, 0.0)
    clamped = np.asarray(model.mesh.clamped, dtype=np.int64)
    if clamped.size == 0:
        return np.full(3, np.nan)
    return -res[9 * clamped[:, None] + np.arange(3)[None, :]].sum(axis=0)


def applied_load(model) -> np.ndarray:
    """(3,) resultant of the external loads at load factor 1 (sum of their position components)."""
    Q = model.external_force_full(model.expand(model.q0), 0.0)
    return Q.reshape(-1, 9)[:, 0:3].sum(axis=0)


def run_static(case, model=None) -> dict:
    from ..solvers.static import CONFIG_KEYS, solve_static

    if getattr(case, "rotor", None) is not None:  # the steady rotating state (analyses/rotating.py)
        from .rotating import run_rotating_static

        return run_rotating_static(case, model)

    t0 = time.perf_counter()
    timings = {}
    if model is None:
        model, timings = build_model(case)
    out = output_dir(case)
    names = sorted(model.mesh.points)
    rows, states, lams = [], [], []

    def on_step(lam, q, info):
        q_full = model.expand(q)
        lams.append(float(lam))
        states.append(q_full)
        row = [float(lam)]
        for name in names:
            row += model.displacement(name, q_full).tolist()
        row += [info.get("iterations", 0), info.get("residual", np.nan),
                int(bool(info.get("positive_definite", True)))]
        rows.append(row)
        log.info("load factor %.6g: %s iterations, residual %.3e", lam, info.get("iterations"),
                 info.get("residual", np.nan))

    kwargs = {k: getattr(case.solver, k) for k in CONFIG_KEYS}
    status, message, result = "ok", "", None
    t1 = time.perf_counter()
    on_step(0.0, model.q0, {"iterations": 0, "residual": 0.0})
    try:
        result = solve_static(model, on_step=on_step, **kwargs)
        if result.limit_point is not None and not result.converged:
            status = "limit_point"
            message = (f"limit point at load factor {result.limit_point:.6g}; last converged load factor "
                       f"{result.load_factor:.6g}: {result.reason}")
        elif not result.converged:
            status, message = "not_converged", result.reason
    except SolverError as exc:
        status, message = "not_converged", str(exc)
        result = getattr(exc, "result", None)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user; converged states so far are written"
    timings["solve_s"] = time.perf_counter() - t1

    # the solver calls on_step(0, q0) itself too: keep the first of equal leading rows
    if len(lams) > 1 and lams[1] == 0.0:
        del lams[1], states[1], rows[1]
    lam_last = lams[-1]
    q_last_full = states[-1]
    q_last = model.constraints.restrict(q_last_full)
    header = ["load_factor"] + [f"{n}_u{c}" for n in names for c in "xyz"] + [
        "iterations", "residual", "positive_definite"]
    write_csv(out / "load_path.csv", header, rows)
    write_npz(out / "states.npz", load_factors=np.array(lams), q=np.array(states))
    cells, composite = ply_outputs(model, q_last_full, out, linear=bool(case.solver.linear))
    if case.output.vtk:
        from ..io.vtk import write_surface_vtu

        write_surface_vtu(out / "deformed.vtu", model.mesh, q_last_full,
                          subdivisions=case.output.vtk_subdivisions,
                          point_data={"displacement": q_last_full - model.expand(model.q0)},
                          cell_data=cells)
    if case.output.plots and len(rows) > 1:
        from ..viz.plots import plot_load_path

        plot_load_path(np.array(lams), {n: np.array([r[1 + 3 * i: 4 + 3 * i] for r in rows])
                                        for i, n in enumerate(names)}, out / "load_deflection.png")
    timings["total_s"] = time.perf_counter() - t0
    summary = {
        "analysis": "static",
        "case": case.name,
        "status": status,
        "message": message,
        "model": model_summary(model),
        "mass": float(model.total_mass),
        "load_factor": lam_last,
        "limit_point": None if result is None else result.limit_point,
        "tip_displacements": {n: model.displacement(n, q_last_full).tolist() for n in names},
        "root_reaction": static_reaction(model, q_last, lam_last, linear=bool(case.solver.linear)).tolist(),
        "applied_load": (lam_last * applied_load(model)).tolist(),
        "solver_stats": {} if result is None else {
            "steps": result.steps, "rejected_steps": result.rejected_steps,
            "iterations": result.iterations, "tangent_evaluations": result.tangent_evaluations,
            "factorisations": result.factorisations, "reason": result.reason,
            "rounding_level": result.rounding_level},
        "model_stats": dict(model.stats),
        "timings": timings,
        **({"composite": composite} if composite is not None else {}),
        "output_dir": str(out),
    }
    write_json(out / "summary.json", summary)
    return summary
