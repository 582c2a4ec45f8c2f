"""Helpers shared by the transient example scripts (paper Figs 19, 21, 24, 26).

* :func:`example_case` - the paper's Example 1 case (``default_case()``) with a few overrides;
* :func:`run` - ``run_transient`` on a case, the tip histories read back as arrays;
* :func:`oscillation` - peak, first-cycle mean and period of a deflection history;
* :func:`parse_args` and the plotting helpers.

Everything here uses the package API (Case -> run_transient); nothing starts a subprocess.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
from pathlib import Path

import numpy as np

from ancf_taichi.config import OutputConfig, default_case

POINTS = ("tip_le", "tip_mid", "tip_te")
#: simulated time of the default (quick) runs and of --full (the paper's 2 s), s
T_QUICK, T_FULL = 0.5, 2.0


def example_case(name: str, results: str | Path, *, t_end: float = T_QUICK, dt_output: float = 0.01,
                 geometry: dict | None = None, loads: dict | None = None, solver: dict | None = None,
                 material: dict | None = None):
    """The paper's Example 1 case (Sec. 6: NACA 4412, c = 2 m, Ls = 10 m, twist 25 deg, t = 15 mm,
    E = 1 GPa, nu = 0.4, rho = 1200 kg/m^3, clamped root, gravity, HHT at rtol = atol = 1e-6) with the
    given section overrides (dicts of field values). Results go to ``results/name``; no VTK, no plots."""
    c = default_case()
    return c.replace(
        name=name,
        geometry=dataclasses.replace(c.geometry, **(geometry or {})),
        material=dataclasses.replace(c.material, **(material or {})),
        loads=dataclasses.replace(c.loads, **(loads or {})),
        solver=dataclasses.replace(c.solver, t_end=t_end, dt_output=dt_output, **(solver or {})),
        output=OutputConfig(dir=str(Path(results) / name), vtk=False, plots=False),
    )


def read_history(out_dir) -> tuple[np.ndarray, dict]:
    """tip_history.csv -> (t, {point: (n_t, 3) displacement, m})."""
    with open(Path(out_dir) / "tip_history.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    names = sorted({h.rsplit("_u", 1)[0] for h in header[1:]})
    return data[:, 0], {n: np.stack([data[:, header.index(f"{n}_u{c}")] for c in "xyz"], axis=1)
                        for n in names}


def run(case, progress: bool = False) -> dict:
    """Run the transient case; returns {"case", "summary", "t", "u" (point -> (n_t, 3)), "stats"}."""
    from ancf_taichi.analyses.transient import run_transient

    summary = run_transient(case, progress=progress)
    t, u = read_history(case.output.dir)
    return {"case": case, "summary": summary, "t": t, "u": u,
            "stats": {n: oscillation(t, u[n][:, 2]) for n in u}}


def static_sag(case) -> dict:
    """Static equilibrium of the same case (Newton with load stepping): point -> [ux, uy, uz] (m)."""
    from ancf_taichi.analyses.static import run_static

    c = case.replace(solver=dataclasses.replace(case.solver, kind="static"),
                     output=dataclasses.replace(case.output, dir=str(Path(case.output.dir) / "static")))
    s = run_static(c)
    return {"status": s["status"], "load_factor": s["load_factor"], "tip": s["tip_displacements"]}


def oscillation(t, u) -> dict:
    """Peak, period and first-cycle mean of a deflection history u(t) that starts at rest (step load).

    ``peak``/``t_peak``: the largest |u| and when. ``period``: the spacing of the first two minima of u
    when both fall inside the record, else twice the time of the first interior minimum (a suddenly
    applied load: the first trough comes at half a period), else None (the record is shorter than half a
    period). ``period_kind`` says which. ``mean``: (u(0) + u(first minimum)) / 2, the centre of the first
    swing, which for an undamped linear response is the static deflection. ``first_trough``: (t, u) of
    the first minimum, or None.
    """
    t, u = np.asarray(t, float), np.asarray(u, float)
    k = int(np.argmax(np.abs(u)))
    out = {"peak": float(u[k]), "t_peak": float(t[k]), "period": None, "period_kind": "record too short",
           "mean": None, "first_trough": None}
    from scipy.signal import find_peaks

    sign = -1.0 if u[k] < 0 else 1.0
    v = sign * u  # the swings towards the peak are maxima of v
    # real swings only: beyond 30 % of the peak, standing out by 2 % of it, and of the wiggles of the
    # higher modes near a trough only the deepest (troughs at least half the first one's time apart)
    kw = dict(height=0.3 * abs(u[k]), prominence=0.02 * abs(u[k]))
    troughs, _ = find_peaks(v, **kw)
    if len(troughs) > 1:
        dt = float(np.median(np.diff(t)))
        troughs, _ = find_peaks(v, distance=max(1, int(0.5 * (t[troughs[0]] - t[0]) / dt)), **kw)
    if len(troughs):
        i0 = int(troughs[0])
        out["mean"] = float(0.5 * (u[0] + u[i0]))
        out["first_trough"] = (float(t[i0]), float(u[i0]))
        if len(troughs) > 1:
            out["period"] = float(t[troughs[1]] - t[i0])
            out["period_kind"] = "between the first two troughs"
        else:
            out["period"], out["period_kind"] = float(2.0 * (t[i0] - t[0])), "twice the first trough"
    return out


def describe(label: str, stats: dict) -> str:
    p = stats["period"]
    per = f"{p:.3f} s ({stats['period_kind']})" if p else "not reached"
    mean = f", first-swing centre {stats['mean']:.4f} m" if stats["mean"] is not None else ""
    return f"{label:34s} peak {stats['peak']:+.4f} m at t = {stats['t_peak']:.3f} s, period {per}{mean}"


def parse_args(doc: str, argv=None, extra=None):
    """--full (the paper's 2 s), --out (PNG folder), --results (run folders), --t-end, --progress."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help=f"the paper's {T_FULL:g} s run (default {T_QUICK:g} s)")
    ap.add_argument("--t-end", type=float, default=None, help="simulated time, s (overrides --full)")
    ap.add_argument("--out", default="results/figures", help="folder for the PNG (default results/figures)")
    ap.add_argument("--results", default="results/examples", help="folder for the runs' result files")
    ap.add_argument("--progress", action="store_true", help="progress bars")
    if extra:
        extra(ap)
    args = ap.parse_args(argv)
    if args.t_end is None:
        args.t_end = T_FULL if args.full else T_QUICK
    return args


# -- plotting --------------------------------------------------------------------------------------------
def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path, dpi: int = 100) -> Path:
    """PNG written atomically (temporary file, then rename); small enough for docs/figures."""
    import os
    import tempfile

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    fig.savefig(tmp, dpi=dpi, bbox_inches="tight")
    os.replace(tmp, path)
    pyplot().close(fig)
    return path


def annotate_stats(ax, stats: dict, color, label: str = "") -> None:
    """Mark the first trough (else the peak) and write its value and the period next to it."""
    p = stats["period"]
    t0, u0 = stats["first_trough"] or (stats["t_peak"], stats["peak"])
    txt = f"{label}{u0:.3f} m at {t0:.2f} s" + (f", T = {p:.2f} s" if p else "")
    ax.plot([t0], [u0], "o", color=color, ms=4)
    ax.annotate(txt, (t0, u0), textcoords="offset points", xytext=(6, -12), fontsize=7, color=color)


# -- the refined model and CalculiX (--refined) -----------------------------------------------------------
#: the refined ANCF model of --refined: fitted NACA section, 12 elements per skin, this many span sections
REFINED_EPS, REFINED_SECTIONS = 12, 8
#: CalculiX shells of --refined: C1 of docs/validation.md (768 S8R for Example 1: the surface of 8 span
#: sections, s = 2 shell elements per ANCF element edge)
CCX_SHELL_SECTIONS, CCX_SUBDIVISIONS = 8, 2
#: wall-clock limit of the CalculiX dynamic run, s (it is stopped there; its last converged increment is kept)
CCX_TIMEOUT = 900.0


def add_refined_args(ap) -> None:
    """--refined, --refined-sections, --no-ccx, --ccx-timeout (the second figure of each example)."""
    ap.add_argument("--refined", action="store_true",
                    help="also the refined ANCF model (fit, 12 elements per skin) under the full loads and "
                         "CalculiX shells of its surface: a second figure *_refined.png")
    ap.add_argument("--refined-sections", type=int, default=REFINED_SECTIONS,
                    help=f"span sections of the refined model (default {REFINED_SECTIONS})")
    ap.add_argument("--no-ccx", action="store_true", help="--refined without the CalculiX run")
    ap.add_argument("--ccx-timeout", type=float, default=CCX_TIMEOUT,
                    help=f"wall-clock limit of the CalculiX dynamic run, s (default {CCX_TIMEOUT:g})")


def refined_case(case, sections: int = REFINED_SECTIONS, elements_per_skin: int = REFINED_EPS,
                 reduced_order: bool = False):
    """``case`` with the fitted NACA section (``elements_per_skin`` per skin) and ``sections`` span
    sections; its own results folder (``<dir>_fit<eps>x<sections>``)."""
    g = dataclasses.replace(case.geometry, section_model="fit", elements_per_skin=elements_per_skin,
                            sections=sections, reduced_order=reduced_order)
    tag = f"fit{elements_per_skin}x{sections}" + ("_reduced" if reduced_order else "")
    return case.replace(name=f"{case.name}_{tag}", geometry=g,
                        output=dataclasses.replace(case.output, dir=f"{case.output.dir}_{tag}"))


def _refined_settings(case, ccx: bool) -> dict:
    from ancf_taichi.io.case_toml import case_to_toml

    return {"case": case_to_toml(case), "ccx": bool(ccx), "shell_sections": CCX_SHELL_SECTIONS,
            "subdivisions": CCX_SUBDIVISIONS}


def refined_run(case, *, ccx: bool = True, ccx_timeout: float = CCX_TIMEOUT, progress: bool = False,
                reuse: bool = True) -> dict:
    """The transient of ``case`` (a refined_case()) with its full loads applied suddenly, followed as far as
    the HHT integrator gets, and with ``ccx`` the CalculiX dynamic run of shells of the same surface
    (``ancf-blade crosscheck --analyses dynamic``: S8R, dt <= solver.dt_output, HHT alpha, NLGEOM) until it
    stops (no convergence, or ``ccx_timeout``). A finished run of the same case and settings in the same
    folder is read back instead of run again (``reuse``).

    Returns {"case", "t", "u" (point -> (n, 3) ANCF), "ancf_status", "ancf_t_reached", "ccx" (point ->
    (t (m,), u (m, 3)) or {}), "ccx_t_reached", "ccx_error", "summary" (crosscheck.json or the transient
    summary), "stats" (point -> oscillation() of the ANCF u_z)}.
    """
    import json

    out = Path(case.output.dir)
    settings = _refined_settings(case, ccx)
    marker = out / "refined.json"
    if not (reuse and marker.is_file() and json.loads(marker.read_text()) == settings):
        if ccx:
            from ancf_taichi.analyses.crosscheck import CrosscheckOptions, run_crosscheck

            opts = CrosscheckOptions(subdivisions=CCX_SUBDIVISIONS, shell_sections=CCX_SHELL_SECTIONS,
                                     analyses=("dynamic",), t_end=case.solver.t_end, dt=case.solver.dt_output,
                                     ccx_timeout=ccx_timeout)
            run_crosscheck(case, opts, progress=progress)
        else:
            from ancf_taichi.analyses.transient import run_transient
            from ancf_taichi.errors import SolverError

            c = case.replace(output=dataclasses.replace(case.output, dir=str(out / "ancf" / "transient")))
            try:
                run_transient(c, progress=progress)
            except SolverError:
                pass  # results up to where the integrator stopped are written
        marker.write_text(json.dumps(settings))
    tdir = out / "ancf" / "transient"
    tsum = json.loads((tdir / "summary.json").read_text())
    t, u = read_history(tdir)
    res = {"case": case, "t": t, "u": u, "ancf_status": tsum["status"], "ancf_t_reached": tsum["t_reached"],
           "ccx": {}, "ccx_t_reached": None, "ccx_error": None, "summary": tsum,
           "stats": {n: oscillation(t, u[n][:, 2]) for n in u}}
    cj = out / "crosscheck.json"
    if ccx and cj.is_file():
        summ = json.loads(cj.read_text())
        res["summary"] = summ
        run = summ.get("ccx_runs", {}).get("dynamic", {})
        res["ccx_error"] = run.get("error") or None
        res["ccx_wall_s"] = run.get("wall_s")
        hist = out / "calculix_tip_history.csv"
        if hist.is_file():
            with open(hist, newline="") as f:
                rows = list(csv.reader(f))
            head, data = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
            for n in POINTS:
                if f"{n}_t" in head:
                    k = head.index(f"{n}_t")
                    ok = np.isfinite(data[:, k])
                    res["ccx"][n] = (data[ok, k], data[ok, k + 1:k + 4])
            if res["ccx"]:
                res["ccx_t_reached"] = float(max(v[0][-1] for v in res["ccx"].values()))
    return res


def describe_refined(label: str, r: dict) -> str:
    """One paragraph: where ANCF and CalculiX got, and the tip positions there."""
    lines = [f"{label}: ANCF {r['case'].geometry.elements_per_skin} per skin x {r['case'].geometry.sections} "
             f"sections, {r['ancf_status']} to t = {r['ancf_t_reached']:.3f} s"]
    for n in ("tip_le", "tip_te"):
        u = r["u"][n][-1]
        lines.append(f"  {n:8s} ANCF at t = {r['t'][-1]:.3f} s: u = [{u[0]:+.3f}, {u[1]:+.3f}, {u[2]:+.3f}] m; "
                     + describe("", r["stats"][n]).strip())
    if r["ccx"]:
        lines.append(f"  CalculiX to t = {r['ccx_t_reached']:.3f} s" + (f" ({r['ccx_error']})" if r["ccx_error"]
                                                                      else ""))
        for n in ("tip_le", "tip_te"):
            tc, uc = r["ccx"][n]
            k = int(np.searchsorted(r["t"], tc[-1] - 1e-9))
            ua = r["u"][n][min(k, len(r["t"]) - 1)]
            lines.append(f"  {n:8s} CalculiX at t = {tc[-1]:.3f} s: u = [{uc[-1, 0]:+.3f}, {uc[-1, 1]:+.3f}, "
                         f"{uc[-1, 2]:+.3f}] m (ANCF there [{ua[0]:+.3f}, {ua[1]:+.3f}, {ua[2]:+.3f}] m)")
    return "\n".join(lines)


def plot_refined(path, title: str, refined: dict, coarse: dict | None = None, coarse_label: str = "",
                 extra: dict | None = None, points=("tip_le", "tip_te")) -> Path:
    """Second figure of --refined: u_z (left) and u_y (right) of the tip edge points against time; the
    refined ANCF model solid, CalculiX dashed up to its last converged increment (marked x), the paper's
    model (``coarse``, one section of six elements) dotted. ``extra``: label -> another refined_run()
    dict, drawn thin."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
    colors = {"tip_le": "tab:blue", "tip_mid": "tab:green", "tip_te": "tab:red"}
    g = refined["case"].geometry
    for comp, ax in zip((2, 1), axes):
        for n in points:
            c = colors[n]
            ax.plot(refined["t"], refined["u"][n][:, comp], color=c, lw=1.6,
                    label=f"{n}, ANCF fit {g.elements_per_skin} x {g.sections} sections")
            for lab, r in (extra or {}).items():
                ax.plot(r["t"], r["u"][n][:, comp], color=c, lw=0.9, alpha=0.7, ls="-.", label=f"{n}, {lab}")
            if n in refined["ccx"]:
                tc, uc = refined["ccx"][n]
                ax.plot(tc, uc[:, comp], color=c, lw=1.2, ls="--", label=f"{n}, CalculiX S8R shells")
                ax.plot([tc[-1]], [uc[-1, comp]], "x", color=c, ms=7, mew=1.5)
            if coarse is not None:
                ax.plot(coarse["t"], coarse["u"][n][:, comp], color=c, lw=1.0, ls=":",
                        label=f"{n}, {coarse_label}")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"u_{'xyz'[comp]} (m)")
        ax.grid(alpha=0.3)
    if refined["ccx"]:
        why = ("stopped at its wall-clock limit" if "timed out" in str(refined.get("ccx_error") or "")
               else "its last converged increment")
        axes[0].annotate(f"x: CalculiX at t = {refined['ccx_t_reached']:.2f} s,\n{why}",
                         xy=(0.02, 0.03), xycoords="axes fraction", fontsize=7)
    axes[0].set_title("transverse deflection u_z", fontsize=9)
    axes[1].set_title("span-wise displacement u_y (the tip moving towards the root)", fontsize=9)
    axes[1].legend(fontsize=6.5, loc="lower left")
    fig.suptitle(title, fontsize=10)
    return save(fig, path)


def refined_path(figure: str, out) -> Path:
    return Path(out) / figure.replace(".png", "_refined.png")
