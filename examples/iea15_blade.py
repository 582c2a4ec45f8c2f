"""The IEA 15-MW (two shear webs) or 22-MW (three) reference blade from its windIO file as a composite
ANCF shell: mass per length against the file, first six modes against the cross-check beam of the file's
own 6x6 sectional properties, and their convergence with the span sections and the elements around.

Case: ``examples/cases/iea15_blade.toml`` or ``iea22_blade.toml`` (``--turbine iea15 | iea22``;
``[geometry] kind = "windio"``, the files shipped with windio, root clamped, webs bonded, TE panel
bonded). The beam: analyses/beam_reference.py (Euler-Bernoulli, condensed 6x6 bending stiffness,
twist-coupled, 60 elements). examples/iea22_blade.py runs this script with ``--turbine iea22``.

Figures (``--out``, prefix the turbine): ``iea15_mass.png`` (mass per length, model rows and the file's
inertia_matrix.mass), ``iea15_modes.png`` (frequencies of the model at each resolution beside the beam's),
and a table ``iea15_convergence.md`` / ``.json`` (mass, f1 to f6 with labels, wall time per resolution).

    python examples/iea15_blade.py --out docs/figures [--grid 20x32,30x32,40x32,60x32,40x24,40x48]
    python examples/iea15_blade.py --turbine iea22 --out docs/figures --grid 20x32,30x32,40x32,60x32
    python examples/iea15_blade.py --layer-edges bonded --out /tmp/bonded --grid 40x32,80x32,120x48,200x64
"""
from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np

from ancf_taichi.config import Case
from ancf_taichi.geometry.windio_mesh import LAYER_EDGES

CASES = Path(__file__).with_name("cases")
TURBINES = {"iea15": ("IEA-15-240-RWT", "IEA 15-MW"), "iea22": ("IEA-22-280-RWT", "IEA 22-MW")}
log = logging.getLogger("iea_blade")


def run_one(sections: int, around: int, out: Path, turbine: str = "iea15", te_filler: str | None = None,
            layer_edges: str | None = None) -> dict:
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.modes import compute_modes
    from ancf_taichi.analyses.windio_checks import beam_comparison, mass_report, mode_labels

    case = Case.load(CASES / f"{turbine}_blade.toml")
    g = dict(case.geometry.__dict__, sections=sections, elements_around=around)
    if te_filler is not None:
        g["te_filler"] = te_filler
    if layer_edges is not None:
        g["layer_edges"] = layer_edges
    case = Case.from_dict({"name": f"{turbine}_{sections}x{around}", "geometry": g,
                           "solver": {"kind": "modes", "n_modes": 6},
                           "output": {"dir": str(out / f"{turbine}_{sections}x{around}"), "plots": False,
                                      "vtk": False}})
    t0 = time.perf_counter()
    model, _ = build_model(case)
    t1 = time.perf_counter()
    freqs, modes = compute_modes(model, 6)
    t2 = time.perf_counter()
    shapes = np.stack([model.constraints.expand_rate(modes[:, i]) for i in range(modes.shape[1])])
    labels = mode_labels(model.mesh, shapes)
    return {"sections": sections, "elements_around": around, "n_elements": model.mesh.n_elements,
            "n_free": model.n, "mass_kg": float(model.total_mass),
            "frequencies_hz": [float(f) for f in freqs], "labels": [lab["label"] for lab in labels],
            "beam": beam_comparison(model.mesh, freqs, labels),
            "mass": mass_report(model.mesh, model.skin), "setup_s": t1 - t0, "eigen_s": t2 - t1}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--turbine", choices=sorted(TURBINES), default="iea15")
    p.add_argument("--out", default="results/figures")
    p.add_argument("--grid", default="20x32,30x32,40x32,60x32,40x24,40x48",
                   help="comma-separated SECTIONSxAROUND resolutions")
    p.add_argument("--from-json", help="replot a previous <turbine>_convergence.json")
    p.add_argument("--te-filler", default=None, help="geometry.te_filler (e.g. glass_uni; the case's otherwise)")
    p.add_argument("--layer-edges", default=None, choices=LAYER_EDGES,
                   help="geometry.layer_edges (the case's otherwise)")
    a = p.parse_args(argv)
    tag = a.turbine
    file, title = TURBINES[tag]
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    if a.from_json:
        rows = json.loads(Path(a.from_json).read_text())["rows"]
    else:
        from ancf_taichi.runtime import init_taichi

        init_taichi("cpu", "f64")
        rows = []
        for item in a.grid.split(","):
            ns, na = (int(v) for v in item.lower().split("x"))
            rows.append(run_one(ns, na, out / "runs", tag, a.te_filler, a.layer_edges))
            log.info("%d x %d: %s Hz", ns, na, np.round(rows[-1]["frequencies_hz"], 4))
        (out / f"{tag}_convergence.json").write_text(json.dumps({"rows": rows}, indent=1))
    from ancf_taichi.analyses.beam_reference import blade_beam
    from ancf_taichi.geometry.windio_blade import load_blade

    beam = blade_beam(load_blade(file))
    lines = ["| sections x around | elements | free coords | mass (kg) | vs file | f1 | f2 | f3 | f4 | f5 | f6 | "
             "set-up + eigen (s) |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fs = " | ".join(f"{f:.4f} {lab[0]}" for f, lab in zip(r["frequencies_hz"], r["labels"]))
        lines.append(f"| {r['sections']} x {r['elements_around']} | {r['n_elements']} | {r['n_free']} | "
                     f"{r['mass_kg']:,.0f} | {100 * r['mass']['relative']:+.2f} % | {fs} | "
                     f"{r['setup_s']:.0f} + {r['eigen_s']:.0f} |")
    fb = " | ".join(f"{f:.4f} {lab[0]}" for f, lab in zip(beam.frequencies, beam.labels))
    lines.append(f"| beam (60 EB elements) | | | {beam.mass:,.0f} | | {fb} | |")
    (out / f"{tag}_convergence.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    from ancf_taichi.viz.windio import plot_mass_distribution

    finest = max(rows, key=lambda r: (r["sections"], r["elements_around"]))
    plot_mass_distribution(finest["mass"], out / f"{tag}_mass.png",
                           title=f"{title} blade, {finest['sections']} x {finest['elements_around']} "
                                 "ANCF shell vs the windIO file")
    from ancf_taichi.viz.geometry import _pyplot, _save

    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 3.8))
    for k, r in enumerate(rows):
        x = np.arange(1, 7) + 0.07 * (k - len(rows) / 2)
        for f, lab, xi in zip(r["frequencies_hz"], r["labels"], x):
            ax.plot(xi, f, "o" if lab == "flap" else ("s" if lab == "edge" else "^"), ms=4,
                    color=plt.get_cmap("viridis")(k / max(len(rows) - 1, 1)))
        ax.plot([], [], "-", color=plt.get_cmap("viridis")(k / max(len(rows) - 1, 1)),
                label=f"ANCF {r['sections']} x {r['elements_around']}")
    for i, (f, lab) in enumerate(zip(beam.frequencies, beam.labels)):
        ax.plot([i + 0.6, i + 1.4], [f, f], "k--", lw=0.8, label="beam (file 6x6)" if i == 0 else None)
        ax.text(i + 1.42, f, lab, fontsize=6, va="center")
    ax.set_xlabel("mode number (o flap, s edge, ^ torsion; dashed: the beam's k-th mode)")
    ax.set_ylabel("frequency (Hz)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"{title} blade, clamped: ANCF composite shell vs Euler-Bernoulli beam", fontsize=9)
    _save(fig, out / f"{tag}_modes.png", 110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
