#!/usr/bin/env python
"""HHT on a windIO blade under gravity applied suddenly, against modal superposition (issue 15).

One model (``[geometry] kind = "windio"``, root clamped, gravity along -z, the blade's own axis), then:

* HHT-alpha (alpha = -0.05, rtol = atol = 1e-6: the defaults of a transient case) with each predictor of
  ``--predictors`` (``split``: the default; ``extrapolated``: a1 = a_n; ``installed``: the defaults of the
  ancf_taichi imported: a copy of this script run outside the repository with PYTHONPATH=<old checkout>):
  steps, rejections, Newton iterations, tangents, factorisations, wall time, the tip history;
* two references by modal superposition, computed independently of the integrator (the step load
  f = Q_e from rest, ``--modes`` modes from shift-invert Lanczos):

  - ``linear``: about the reference state, ``u(t) = u_s - sum_i phi_i (phi_i^T M u_s) g_i(t)`` with
    ``u_s = K(q0)^-1 f`` (the mode-acceleration form of ``sum phi phi^T f (1 - g) / w^2``: the static
    part exact, the truncation only in the oscillating part), ``g_i = cos(w_i t)`` undamped; with
    ``--rayleigh A B`` (HHT's ``C = A M + B K(q0)``) the free decay of a mode of damping ratio
    ``zeta_i = phi_i^T C phi_i / (2 w_i)`` from unit displacement at rest, ``g = (s2 e^(s1 t) - s1 e^(s2 t))
    / (s2 - s1)``, ``s = -zeta w +- w sqrt(zeta^2 - 1)`` (exact here: the modes of K(q0) diagonalise C);
  - ``prestressed``: the same about the nonlinear static equilibrium q_s (solve_static), with K(q_s):
    the vibration linearised about the state it oscillates around, which holds the axial-compression
    softening of the blade standing up (the nonlinear static tip is ~2 % beyond the linear one); with
    damping, zeta_i from the diagonal of C in these modes (the off-diagonal coupling neglected).

  The truncated remainder ``u_s - sum phi_i phi_i^T M u_s`` at the tip is reported (it oscillates at
  frequencies above the last mode's).

The difference: max over the outputs of |u_tip(HHT) - u_tip(ref)| / max |u_tip(ref)| (3-vectors, the
three tip points). Prints a table and writes JSON.

Usage::

    python benchmarks/hht_windio_check.py --sections 40 --around 32 --t-end 1 \\
        --predictors split --out benchmarks/results/hht_windio_check_40x32_2core.json
"""
import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from ancf_taichi.geometry.windio_mesh import LAYER_EDGES  # noqa: E402

DEFAULT_OUT = Path(__file__).resolve().parent / "results" / "hht_windio_check_latest.json"
#: HHT's Newton settings for windIO blades (benchmarks/windio_blade.py; docs/time_integration.md)
PATIENT = {"max_newton": 20, "refresh_iterations": 12, "refresh_contraction": 0.9}


def step_decay(w, zeta, times):
    """(n_t, k) free decay g(t) of modes (w, zeta) from g = 1, g' = 0: g'' + 2 zeta w g' + w^2 g = 0."""
    root = w * np.sqrt(zeta.astype(complex) ** 2 - 1.0)
    s1, s2 = -zeta * w + root, -zeta * w - root
    t = np.asarray(times)[:, None]
    with np.errstate(invalid="ignore"):
        g = (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s2 - s1)
    g = np.where(zeta[None, :] == 0.0, np.cos(np.outer(times, w)), g.real)
    return g


def modal_reference(model, K, M, u_s, n_modes, times, names, C=None):
    """Tip histories (n_t, n_points, 3) of u(t) = u_s - sum phi_i (phi_i^T M u_s) g_i(t), the tip of
    the truncated remainder, the frequencies (Hz), the modal damping ratios."""
    from ancf_taichi.solvers.modal import natural_modes

    f_hz, phi = natural_modes(K, M, n_modes)
    w = 2.0 * np.pi * f_hz
    phi = phi / np.sqrt(np.einsum("ik,ik->k", phi, M @ phi))  # mass-normalised
    zeta = np.zeros_like(w) if C is None else np.einsum("ik,ik->k", phi, C @ phi) / (2.0 * w)
    c = phi.T @ (M @ u_s)
    q0 = model.q0

    def tip(u):  # the tip points' displacement of a free-coordinate displacement u (linear in u)
        return np.array([model.displacement(n, q0 + u) for n in names])

    tip_phi = np.array([tip(phi[:, i]) for i in range(phi.shape[1])])  # (k, points, 3)
    tip_s = tip(u_s)
    hist = tip_s[None] - np.einsum("ti,ipc->tpc", step_decay(w, zeta, times), c[:, None, None] * tip_phi)
    remainder = tip(u_s - phi @ c)
    return hist, remainder, f_hz, zeta


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--turbine", default="IEA-15-240-RWT")
    ap.add_argument("--sections", type=int, default=40)
    ap.add_argument("--around", type=int, default=32)
    ap.add_argument("--layer-edges", default="continuous", choices=LAYER_EDGES)
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--rayleigh", type=float, nargs=2, default=(0.0, 0.0), metavar=("A", "B"),
                    help="Rayleigh damping C = A M + B K(q0) of the HHT runs and the references")
    ap.add_argument("--dt-output", type=float, default=0.005)
    ap.add_argument("--predictors", nargs="*", default=["split"], choices=["split", "extrapolated", "installed"],
                    help="HHT runs: the predictor of each ('installed': the HHTAlpha defaults of whichever "
                         "ancf_taichi is imported, e.g. an older checkout through PYTHONPATH)")
    ap.add_argument("--modes", type=int, default=80)
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args(argv)

    import scipy.sparse as sp

    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.config import Case
    from ancf_taichi.io.results import write_json
    from ancf_taichi.solvers.hht import HHTAlpha, output_grid
    from ancf_taichi.solvers.linalg import SPDFactor
    from ancf_taichi.solvers.static import solve_static
    from ancf_taichi.solvers.system import rayleigh_damping

    case = Case.from_dict({"geometry": {"kind": "windio", "file": args.turbine, "sections": args.sections,
                                        "elements_around": args.around, "layer_edges": args.layer_edges},
                           "loads": {"gravity": [0.0, 0.0, -9.81]},
                           "solver": {"kind": "transient", "t_end": args.t_end, "rayleigh": list(args.rayleigh),
                                      **PATIENT},
                           "output": {"dir": "/tmp/hht_windio_check", "vtk": False}})
    model, _ = build_model(case)
    names = sorted(model.mesh.points)
    times = output_grid(0.0, args.t_end, args.dt_output)
    res = {"command": " ".join(["benchmarks/hht_windio_check.py"] + (argv if argv is not None else sys.argv[1:])),
           "turbine": args.turbine, "sections": args.sections, "elements_around": args.around,
           "layer_edges": args.layer_edges, "rayleigh": list(args.rayleigh),
           "n_free": int(model.n), "t_end": args.t_end, "points": names, "cpus": os.cpu_count(),
           "load_avg_start": os.getloadavg(), "runs": {}, "references": {}}
    hist = {}
    for pred in args.predictors:
        rec = []
        integ = HHTAlpha.from_config(case.solver, **({} if pred == "installed" else {"predictor": pred}))
        w0, c0 = time.perf_counter(), time.process_time()
        n_steps = [0]

        def progress(t, h):
            n_steps[0] += 1
            if n_steps[0] % 50 == 0:
                print(f"  {pred}: t = {t:.4f} s, h = {h:.3g} s, {n_steps[0]} steps, "
                      f"{time.perf_counter() - w0:.0f} s", flush=True)

        st = integ.integrate(model, model.q0, np.zeros(model.n), args.t_end, times,
                             lambda t, q, v, a: rec.append([model.displacement(n, q) for n in names]),
                             progress=progress)
        st["wall_s"], st["cpu_s"] = time.perf_counter() - w0, time.process_time() - c0
        hist[pred] = np.array(rec)
        res["runs"][pred] = {k: (float(v) if isinstance(v, (float, np.floating)) else v) for k, v in st.items()}
        res["runs"][pred]["tip_history"] = hist[pred].tolist()
        print(f"HHT {pred}: {st['steps']} steps, {st['rejected_newton']} Newton / {st['rejected_error']} error "
              f"rejections, {st['newton_iterations']} iterations, {st['tangent_evaluations']} tangents, "
              f"{st['factorisations']} factorisations, h {st['h_smallest']:.3g}-{st['h_largest']:.3g} s, "
              f"{st['wall_s']:.1f} s wall, {st['cpu_s']:.1f} s CPU", flush=True)
    if not args.no_reference:
        M = sp.csr_matrix(model.mass())
        f = np.asarray(model.external_force(model.q0, 0.0), dtype=float)
        K0 = sp.csr_matrix(model.stiffness(model.q0))
        u_lin = SPDFactor(K0).solve(f)
        nl = solve_static(model, load_steps=5, tolerance=1e-6)
        if not nl.converged:
            raise SystemExit(f"nonlinear static did not converge: {nl.reason}")
        q_s = nl.path[-1][1]
        Ks = sp.csr_matrix(model.stiffness(q_s))
        C = rayleigh_damping(model, *args.rayleigh)  # the integrator's own C
        for name, K, u_s in (("linear", K0, u_lin), ("prestressed", Ks, q_s - model.q0)):
            h, rem, f_hz, zeta = modal_reference(model, K, M, u_s, args.modes, times, names, C)
            hist[name] = h
            res["references"][name] = {"frequencies_hz": f_hz.tolist(), "damping_ratios": zeta.tolist(),
                                       "remainder_tip": rem.tolist(), "tip_history": h.tolist()}
            print(f"reference {name}: {args.modes} modes ({f_hz[0]:.4f}-{f_hz[-1]:.1f} Hz, damping ratio "
                  f"{zeta[0]:.3g}-{zeta[-1]:.3g}), |remainder at the tip| {np.abs(rem).max():.2e} m, peak "
                  f"|u_tip| {np.linalg.norm(h, axis=2).max():.4f} m", flush=True)
        res["static_tip"] = {"linear": [model.displacement(n, model.q0 + u_lin).tolist() for n in names],
                             "nonlinear": [model.displacement(n, q_s).tolist() for n in names]}
    res["differences"] = {}
    print(f"{'run':>14} | {'reference':>12} | max |du_tip| / peak |u_tip|")
    keys = list(hist)
    for a in args.predictors:
        for b in keys:
            if b == a:
                continue
            d = float(np.linalg.norm(hist[a] - hist[b], axis=2).max() / np.linalg.norm(hist[b], axis=2).max())
            res["differences"][f"{a} vs {b}"] = d
            print(f"{a:>14} | {b:>12} | {d:.3e}")
    res["times"] = times.tolist()
    res["load_avg_end"] = os.getloadavg()
    write_json(args.out, res)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
