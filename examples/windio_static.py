"""Linear static tip deflection of a windIO blade (ANCF composite shell, root clamped) under gravity at
several blade azimuths and under a span-wise uniform flapwise line load, against the cross-check beam of
the file's 6x6 sectional properties (analyses/beam_reference.py: ``gravity_tip_deflection``,
``static_tip_deflection``; Euler-Bernoulli, the file's reference axis with prebend and sweep as the moment
arms, torsion rigid).

Load cases (root frame: x to the suction side, y to the TE, z along the pitch axis; the rotor axis is
about x, so turning the blade in azimuth turns gravity in the y-z plane):

- flapwise gravity, g along -x (the parked blade with its pressure side down);
- azimuth 90 and 270 deg: g along +y and -y (horizontal blade, edgewise gravity both signs);
- azimuth 0 and 180 deg: g along -z and +z (blade up, blade down: axial, bends the prebent blade);
- azimuth 45 deg: g (0, sin 45, -cos 45) 9.81;
- a uniform line load q = 1 kN/m along -x on the skin's LE node column (``[[loads.edge]] edge = "le"``).

The ANCF tip displacement is the mean over the tip section's skin nodes (the beam's axis moves with the
section; a twist of the tip does not move the mean), and the TE tip point beside it.

    python examples/windio_static.py --turbine iea15 --grid 30x24 --out benchmarks/results
"""
from __future__ import annotations

import argparse
import json
import logging
import tempfile
from pathlib import Path

import numpy as np

from ancf_taichi.config import Case, LoadsConfig, EdgeLoad, SolverConfig

CASES = Path(__file__).with_name("cases")
G = 9.81
log = logging.getLogger("windio_static")


def load_cases(q_line: float):
    s45 = np.sqrt(0.5)
    return [("flapwise gravity (g along -x)", (-G, 0.0, 0.0), None),
            ("azimuth 90: edgewise gravity +y", (0.0, G, 0.0), None),
            ("azimuth 270: edgewise gravity -y", (0.0, -G, 0.0), None),
            ("azimuth 0: blade up (g along -z)", (0.0, 0.0, -G), None),
            ("azimuth 180: blade down (g along +z)", (0.0, 0.0, G), None),
            ("azimuth 45: g (0, 0.71, -0.71) 9.81", (0.0, G * s45, -G * s45), None),
            (f"uniform flapwise line load {q_line / 1e3:g} kN/m along -x (LE column)", (0.0, 0.0, 0.0),
             (-q_line, 0.0, 0.0))]


def run(turbine: str, sections: int, around: int, q_line: float = 1.0e3, te_filler: str | None = None) -> dict:
    from ancf_taichi.analyses.beam_reference import gravity_tip_deflection, static_tip_deflection
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.static import run_static
    from ancf_taichi.loads.concentrated import edge_length

    base = Case.load(CASES / f"{turbine}_blade.toml")
    tmp = Path(tempfile.mkdtemp(prefix="windio_static_"))
    g = dict(base.geometry.__dict__, sections=sections, elements_around=around)
    if te_filler is not None:
        g["te_filler"] = te_filler
    case = Case.from_dict({"name": f"{turbine}_static", "geometry": g, "solver": {"kind": "static", "linear": True},
                           "output": {"dir": str(tmp), "plots": False, "vtk": False}})
    model, _ = build_model(case)
    mesh = model.mesh
    bd = mesh.info["description"]
    tip = mesh.info["skin_grid"][-1]
    L_le = edge_length(mesh, "le")
    rows = []
    for name, grav, line in load_cases(q_line):
        edges = () if line is None else (EdgeLoad(edge="le", force=tuple(np.asarray(line) * L_le)),)
        model.set_constant_loads(LoadsConfig(gravity=grav, edge=edges))
        st = run_static(case.replace(solver=SolverConfig(kind="static", linear=True)), model)
        q = np.load(Path(st["output_dir"]) / "states.npz")["q"][-1]
        u_mean = (q - model.expand(model.q0)).reshape(-1, 9)[tip, :3].mean(axis=0)
        if line is None:
            ub = gravity_tip_deflection(bd, grav)
        else:
            ub = static_tip_deflection(bd, lambda x: np.tile(np.asarray(line, float), (x.size, 1)))
        rows.append({"load": name, "gravity": list(grav), "line_load_n_per_m": None if line is None else list(line),
                     "ancf_tip_mean_m": u_mean.tolist(), "ancf_tip_te_m": st["tip_displacements"]["tip_te"],
                     "beam_tip_m": ub.tolist(), "root_reaction_n": st["root_reaction"]})
        log.info("%s: ANCF %s m, beam %s m", name, np.round(u_mean, 4), np.round(ub, 4))
    return {"turbine": bd.turbine, "file": str(bd.source), "sections": sections, "elements_around": around,
            "n_elements": mesh.n_elements, "le_column_length_m": L_le, "blade_length_m": bd.length,
            "mass_kg": float(model.total_mass), "rows": rows}


def table(res: dict) -> str:
    lines = [f"{res['turbine']}, {res['sections']} x {res['elements_around']} ({res['n_elements']} elements), "
             "linear static, root clamped; ANCF: mean of the tip section's skin nodes; beam: file 6x6, "
             "reference axis with prebend and sweep",
             "| load | ANCF u_x | beam u_x | ANCF u_y | beam u_y | ANCF u_z | beam u_z | dominant: ANCF / beam |",
             "|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        a, b = np.asarray(r["ancf_tip_mean_m"]), np.asarray(r["beam_tip_m"])
        k = int(np.argmax(np.abs(b)))
        lines.append(f"| {r['load']} | {a[0]:.4f} | {b[0]:.4f} | {a[1]:.4f} | {b[1]:.4f} | {a[2]:.4f} | "
                     f"{b[2]:.4f} | {'xyz'[k]}: {a[k] / b[k] - 1:+.1%} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--turbine", choices=["iea15", "iea22"], default="iea15")
    p.add_argument("--grid", default="30x24", help="SECTIONSxAROUND")
    p.add_argument("--out", default="results")
    p.add_argument("--te-filler", default=None, help="geometry.te_filler (e.g. glass_uni; the case's otherwise)")
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    ns, na = (int(v) for v in a.grid.lower().split("x"))
    res = run(a.turbine, ns, na, te_filler=a.te_filler)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{a.turbine}_static.json").write_text(json.dumps(res, indent=1))
    print(table(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
