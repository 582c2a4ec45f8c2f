"""The windIO blade's sections three ways, station by station: the file's own 6x6 (elastic_properties),
the file's layup integrated over the file's airfoils by thin-walled laminate theory
(analyses/windio_sections.py: the layers alone, and with the trailing-edge filler that SONATA's windIO
converter adds beyond 50 % span), and the ANCF mesh's own sections (windio_checks.section_stiffness on
the mesh's element layups); then the cross-check beam (beam_reference.py) built from each set of
sections: frequencies and edgewise / flapwise gravity tip deflections.

    python examples/windio_sections.py --turbine iea15 --ancf 30x24 --out docs/figures

Writes <turbine>_section_stiffness.png, .md and .json to --out.
"""
from __future__ import annotations

import argparse
import json
import logging
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

TURBINES = {"iea15": "IEA-15-240-RWT", "iea22": "IEA-22-280-RWT"}
log = logging.getLogger("windio_sections")
G = 9.81


def ancf_sections(bd, sections: int, around: int, stations):
    """The ANCF mesh's thin-walled section properties (windio_checks.section_stiffness) in the span rows
    nearest each station (the mesh options' defaults, as examples/cases/iea15_blade.toml), and the
    ElasticProperties of every row (EA and the bending tensor turned back into the section frame with
    the twist; shear and torsion from the file) for the beam of the mesh's own sections."""
    from ancf_taichi.analyses.windio_checks import section_stiffness
    from ancf_taichi.geometry.windio_mesh import WindioMeshOptions, windio_mesh
    from ancf_taichi.materials.windio_layup import windio_skin

    mesh = windio_mesh(bd, WindioMeshOptions(sections=sections, elements_around=around))
    skin = windio_skin(mesh, bd)
    out = []
    for s in stations:
        r = section_stiffness(mesh, skin, float(s))
        out.append({"s": r["s"], "EA": r["EA"], "principal": np.linalg.eigvalsh(np.asarray(r["EI_root"])).tolist()})
    ep, st = bd.elastic, mesh.info["stations"]
    rows = 0.5 * (st[1:] + st[:-1])
    K = np.zeros((rows.size, 6, 6))
    for i, s in enumerate(rows):
        r = section_stiffness(mesh, skin, float(s))
        th = np.radians(float(bd.twist(s)))
        R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        D = R @ np.asarray(r["EI_root"]) @ R.T  # root frame -> section frame (windio_checks.file_section_stiffness)
        for j in (0, 1, 5):
            K[i, j, j] = np.interp(s, ep.stiffness_grid, ep.stiffness[:, j, j])
        K[i, 0, 1] = K[i, 1, 0] = np.interp(s, ep.stiffness_grid, ep.stiffness[:, 0, 1])  # K12
        K[i, 2, 2], K[i, 4, 4], K[i, 3, 3] = r["EA"], D[0, 0], D[1, 1]
        K[i, 3, 4] = K[i, 4, 3] = -D[0, 1]
    return out, replace(ep, stiffness_grid=rows, stiffness=K)


def glass_ud(bd) -> str:
    """The file's unidirectional glass (glass_uni in the 15-MW file, glass_uniax in the 22-MW one): the
    filler material of SONATA's converter."""
    hits = [m for m in bd.materials if m.lower().startswith("glass_uni")]
    if not hits:
        raise SystemExit(f"no glass_uni* material in {sorted(bd.materials)}: give --te-filler")
    return hits[0]


def run(turbine: str, ancf: str | None, samples: int = 1200, filler: str | None = None,
        shear: bool = False) -> dict:
    from ancf_taichi.analyses.beam_reference import blade_beam, gravity_tip_deflection
    from ancf_taichi.analyses.windio_sections import file_section, thin_walled_elastic, windio_section
    from ancf_taichi.geometry.windio_blade import load_blade
    from ancf_taichi.geometry.windio_surface import BladeSurface

    bd = load_blade(TURBINES[turbine])
    surf = BladeSurface(bd)
    filler = filler or glass_ud(bd)
    stations = [float(s) for s in bd.elastic.stiffness_grid if s < 0.999]
    rows = []
    t0 = time.perf_counter()
    for s in stations:
        f = file_section(bd, s)
        bare = windio_section(bd, s, surf, samples=samples)
        fill = windio_section(bd, s, surf, samples=samples, te_filler=filler)
        row = {"s": s, "file": {"EA": f["EA"], "flap": f["D"][0, 0], "edge": f["D"][1, 1],
                                "principal": f["principal"].tolist(), "mass": f["mass"],
                                "cm_y": float(f["mass_centre"][1])}}
        for key, t in (("layers", bare), ("filler", fill)):
            row[key] = {"EA": t["EA"], "flap": t["D"][0, 0], "edge": t["D"][1, 1], "principal": t["principal"].tolist(),
                        "mass": t["mass"], "cm_y": float(t["mass_centre"][1]),
                        "edge_by_region": t["edge_by_region"]}
        if shear:
            from ancf_taichi.analyses.thin_walled_section import shear_stiffness
            from ancf_taichi.analyses.windio_sections import windio_section_walls

            S = shear_stiffness(windio_section_walls(bd, s, surf, samples=samples)[0])["S"]
            K = bd.elastic.stiffness
            g = bd.elastic.stiffness_grid
            # (u, v) = (y_s, x_s): S[0, 0] edgewise against K22, S[1, 1] flapwise against K11
            row["shear"] = {"edge": float(S[0, 0]), "flap": float(S[1, 1]),
                            "file_K22": float(np.interp(s, g, K[:, 1, 1])), "file_K11": float(np.interp(s, g, K[:, 0, 0]))}
        rows.append(row)
    log.info("sections: %.1f s", time.perf_counter() - t0)
    out = {"turbine": TURBINES[turbine], "rows": rows, "samples": samples, "te_filler": filler}
    ancf_elastic = None
    if ancf:
        ns, na = (int(v) for v in ancf.lower().split("x"))
        secs, ancf_elastic = ancf_sections(bd, ns, na, stations)
        for row, a in zip(rows, secs):
            t = windio_section(bd, a["s"], surf, samples=samples)  # the layers at the row's own centre
            a["layers_at_row"] = {"EA": t["EA"], "principal": t["principal"].tolist()}
            row["ancf"] = a
        out["ancf_grid"] = ancf
    # beams from each set of sections (the file's mass per length in all of them)
    from ancf_taichi.analyses.timoshenko_beam import timoshenko_gravity_tip, timoshenko_modes

    beams = {}
    gravity = {"flapwise (g along -x)": (-G, 0.0, 0.0), "edgewise (g along +y)": (0.0, G, 0.0)}
    sets = [("file", bd), ("layers", replace(bd, elastic=thin_walled_elastic(bd, surface=surf, samples=samples))),
            ("filler", replace(bd, elastic=thin_walled_elastic(bd, surface=surf, samples=samples, te_filler=filler)))]
    if ancf_elastic is not None:
        sets.append((f"ANCF {ancf} rows", replace(bd, elastic=ancf_elastic)))
    for key, b in sets:
        res = blade_beam(b)
        beams[f"{key}, Euler-Bernoulli"] = {
            "frequencies_hz": [float(v) for v in res.frequencies], "labels": list(res.labels),
            "tip_m": {k: gravity_tip_deflection(b, g).tolist() for k, g in gravity.items()}}
        # the same sections with the file's shear stiffness (Timoshenko); its tip scaled by the Timoshenko /
        # Euler-Bernoulli ratio of the straight beam, so the prebend's moment arms stay the beam_reference ones
        fr, lab = timoshenko_modes(b)
        tip = {}
        for k, g in gravity.items():
            ratio = timoshenko_gravity_tip(b, g) / timoshenko_gravity_tip(b, g, shear=False)
            tip[k] = (np.asarray(beams[f"{key}, Euler-Bernoulli"]["tip_m"][k])[:2] * ratio).tolist()
        beams[f"{key}, Timoshenko"] = {"frequencies_hz": fr.tolist(), "labels": lab, "tip_m": tip}
    out["beams"] = beams
    return out


def table(res: dict) -> str:
    lines = ["| s | EA layers / file | EA filler / file | EI_flap layers / file | EI_flap filler / file "
             "| EI_edge layers / file | EI_edge filler / file | mass layers / file | mass filler / file "
             "| cm_y file / layers / filler (m) | ANCF row s | ANCF / layers at the row: EA, EI_1, EI_2 |",
             "|" + "---|" * 12]
    for r in res["rows"]:
        f, a, b = r["file"], r["layers"], r["filler"]
        an = r.get("ancf")
        q = lambda x, y: f"{x / y:.3f}"
        if an:
            lr = an["layers_at_row"]
            anc = (f"{an['s']:.3f} | {q(an['EA'], lr['EA'])}, {q(an['principal'][0], lr['principal'][0])}, "
                   f"{q(an['principal'][1], lr['principal'][1])}")
        else:
            anc = "- | -"
        lines.append(f"| {r['s']:.3f} | {q(a['EA'], f['EA'])} | {q(b['EA'], f['EA'])} | {q(a['flap'], f['flap'])} | "
                     f"{q(b['flap'], f['flap'])} | {q(a['edge'], f['edge'])} | {q(b['edge'], f['edge'])} | "
                     f"{q(a['mass'], f['mass'])} | {q(b['mass'], f['mass'])} | "
                     f"{f['cm_y']:.3f} / {a['cm_y']:.3f} / {b['cm_y']:.3f} | {anc} |")
    if "shear" in res["rows"][0]:
        lines += ["", "| s | GA_edge layers (thin-walled shear flow) / file K22 | GA_flap layers / file K11 | file K22 (N) | file K11 (N) |",
                  "|---|---|---|---|---|"]
        for r in res["rows"]:
            h = r["shear"]
            lines.append(f"| {r['s']:.3f} | {h['edge'] / h['file_K22']:.3f} | {h['flap'] / h['file_K11']:.3f} | "
                         f"{h['file_K22']:.3e} | {h['file_K11']:.3e} |")
    lines += ["", "| beam from | " + " | ".join(f"f{i + 1}" for i in range(6)) + " | flapwise tip u_x (m) | edgewise tip u_y (m) |",
              "|" + "---|" * 9]
    for k, v in res["beams"].items():
        fr = " | ".join(f"{f:.4f} {lab[0]}" for f, lab in zip(v["frequencies_hz"], v["labels"]))
        t = v["tip_m"]
        lines.append(f"| {k} | {fr} | {t['flapwise (g along -x)'][0]:.4f} | {t['edgewise (g along +y)'][1]:.4f} |")
    return "\n".join(lines)


def figure(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.array([r["s"] for r in res["rows"]])
    n = 4 if "ancf" in res["rows"][0] else 3
    fig, ax = plt.subplots(1, n, figsize=(4.75 * n, 4.2), sharex=True)
    for i, (key, lab) in enumerate((("edge", "EI_edge"), ("flap", "EI_flap"), ("mass", "mass per length"))):
        f = np.array([r["file"][key] for r in res["rows"]])
        ax[i].plot(s, [r["layers"][key] / fv for r, fv in zip(res["rows"], f)], "o-", label="file's layers (thin-walled)")
        ax[i].plot(s, [r["filler"][key] / fv for r, fv in zip(res["rows"], f)], "s-", label="+ SONATA's TE filler")
        ax[i].set_ylabel(f"{lab} / file's")
        ax[i].set_ylim(0.4, 1.4)
    ax[0].legend(fontsize=8, loc="lower left")
    if "ancf" in res["rows"][0]:
        sa = [r["ancf"]["s"] for r in res["rows"]]
        for j, (lab, mk) in enumerate((("EI_1 (flap)", "^--"), ("EI_2 (edge)", "v--"))):
            ax[3].plot(sa, [r["ancf"]["principal"][j] / r["ancf"]["layers_at_row"]["principal"][j] for r in res["rows"]],
                       mk, label=lab)
        ax[3].plot(sa, [r["ancf"]["EA"] / r["ancf"]["layers_at_row"]["EA"] for r in res["rows"]], "x:", label="EA")
        ax[3].set_ylabel(f"ANCF mesh {res['ancf_grid']} / file's layers, same s")
        ax[3].set_ylim(0.8, 1.2)
        ax[3].legend(fontsize=8)
    for a in ax:
        a.axhline(1.0, color="k", lw=0.8)
        a.set_xlabel("span position s")
        a.grid(alpha=0.3)
    fig.suptitle(f"{res['turbine']}: sections against the file's elastic_properties")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--turbine", choices=sorted(TURBINES), default="iea15")
    p.add_argument("--ancf", default="30x24", help="SECTIONSxAROUND of the ANCF mesh to compare ('' for none)")
    p.add_argument("--samples", type=int, default=1200, help="wall segments around a section")
    p.add_argument("--te-filler", default=None, help="the filler's material (default: the file's glass_uni*)")
    p.add_argument("--out", default="results/figures")
    p.add_argument("--from-json", help="redraw the table and figure of a previous <turbine>_section_stiffness.json")
    p.add_argument("--shear", action="store_true", help="also the layers' shear stiffness by thin-walled shear flow")
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = (json.loads(Path(a.from_json).read_text()) if a.from_json
           else run(a.turbine, a.ancf or None, a.samples, a.te_filler, a.shear))
    md = table(res)
    (out / f"{a.turbine}_section_stiffness.md").write_text(md + "\n")
    (out / f"{a.turbine}_section_stiffness.json").write_text(json.dumps(res, indent=1, default=float))
    figure(res, out / f"{a.turbine}_section_stiffness.png")
    print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
