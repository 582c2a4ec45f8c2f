"""Why the ANCF blade converges only at first order along the span: controlled numerical experiments
(docs/span_convergence.md).

The Example 1 blade (NACA 4412, c = 2 m, Ls = 10 m, twist 25 deg, t = 15 mm, E = 1 GPa, nu = 0.4,
rho = 1200 kg/m^3, clamped root, gravity -z) approaches CalculiX only at first order in the number of
span sections (docs/validation.md, "What explains the differences", item 1). This script measures the
linear gravity deflection at the tip (tip_mid u_z), the compliance Q_g . u and the first three natural
frequencies while it changes one thing at a time:

* sections (span element length) and elements per skin (chordwise element length), separately;
* thickness (15, 30, 60 mm: membrane locking would grow like (L_e / t)^2), twist (0 / 25 deg), taper
  (Example 2), the Gauss rule of the elastic force (4 x 4 / 5 x 5);
* the root clamp.  The package clamps a root node by holding all 9 coordinates [r, r_x, r_y].  Holding
  the cross-edge gradient r_y also holds its in-surface components, i.e. it forces the span-wise membrane
  strain e_yy = R_y . u_y and the shear strain R_x . u_y to zero at every root node, where the beam-like
  blade carries its largest bending strain.  A Kirchhoff shell clamp holds only the displacement of the
  edge (r and the along-edge gradient r_x) and the rotation, i.e. the *normal* component of r_y.  The
  script builds that clamp ("rotation"), and the variants that release only the axial or only the shear
  component, or the whole cross gradient ("free"), as an extra constant linear map q_full = B q + q_fixed
  (the full stiffness of the package, model.stiffness_full, reduced with this B: nothing in the package
  is changed);
* a root-graded mesh (only the root element split), to see whether the error sits at the root;
* a straight elliptic tube (no airfoil, no twist) under gravity and a flat cantilever strip loaded in
  its plane (edgewise bending, carried by membrane strain) and out of its plane (plate bending), both
  with the package clamp and with the rotation clamp.

Observed rates p = log2((e_h - e_h/2) / (e_h/2 - e_h/4)) from successive halvings, and Richardson
extrapolations from the finest three models of each series; nothing relies on CalculiX.

    PYTHONPATH=. python examples/span_convergence.py                 # small run (about 1-2 min on 2 cores)
    PYTHONPATH=. python examples/span_convergence.py --full          # every table (about 3-4 min)
    PYTHONPATH=. python examples/span_convergence.py --full --out /tmp/span_full \\
        --figures docs/figures                                      # also the figures of the write-up

Prints markdown tables; writes results.json and results.csv to --out (default: a new temp folder).
Linear statics and modal analyses only; the largest model has 768 elements.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

E, NU, RHO, T, G = 1.0e9, 0.4, 1200.0, 0.015, 9.81
CHORD, SPAN, TWIST = 2.0, 10.0, 25.0
#: CalculiX C2 (6912 S8R) for Example 1, from docs/validation.md (not re-run here): tip_mid u_z, f1..f3
CCX_C2 = {"tip_mid": -1.958, "f": (0.4309, 1.337, 2.136)}
CLAMPS = ("full", "rotation", "axial", "shear", "free")
CLAMP_TEXT = {
    "full": "package clamp: r, r_x, r_y held",
    "rotation": "Kirchhoff clamp: r, r_x and n . r_y held (axial and shear strain free)",
    "axial": "r, r_x, n . r_y and R_x . r_y held (axial strain free, shear strain held)",
    "shear": "r, r_x, n . r_y and R_y . r_y held (shear strain free, axial strain held)",
    "free": "r, r_x held, r_y free (no rotation clamp)",
}


# ----------------------------------------------------------------------------------------------- meshes
def blade(sections=8, eps=12, twist=TWIST, chord=CHORD, taper=0.0, stations=None):
    """Fitted-section blade mesh (joined skins, closed TE). ``stations``: span fractions 0 .. 1 of the
    stations (a graded mesh; default uniform ``sections``)."""
    from ancf_taichi.config import GeometryConfig
    from ancf_taichi.geometry import blade_mesh

    g = GeometryConfig(kind="blade", naca="4412", chord=chord, span=SPAN, taper_deg=taper, twist_deg=twist,
                       sections=sections if stations is None else len(stations) - 1, section_model="fit",
                       elements_per_skin=eps, skins="joined", trailing_edge="closed")
    mesh = blade_mesh(g)
    if stations is None:
        return mesh
    return _regrade(mesh, np.asarray(stations, dtype=float))


def _regrade(mesh, eta):
    """The same ruled blade with stations at span fractions eta (Eq. 20: positions and r_x interpolate
    linearly between root and tip, r_y is constant along each ruling, so only the stations move)."""
    st = mesh.info["station_index"]
    n_sec = int(st.max())
    if len(eta) != n_sec + 1 or eta[0] != 0.0 or eta[-1] != 1.0 or np.any(np.diff(eta) <= 0):
        raise ValueError("stations must rise from 0 to 1")
    nodes = mesh.nodes.copy()
    root = nodes[st == 0]
    tip = nodes[st == n_sec]
    for j in range(1, n_sec):
        sel = st == j
        nodes[sel, 0:6] = (1 - eta[j]) * root[:, 0:6] + eta[j] * tip[:, 0:6]
    size = mesh.size.copy()
    for side, grid in mesh.info["element_grid"].items():
        for j in range(n_sec):
            size[grid[j], 1] = SPAN * (eta[j + 1] - eta[j])
    points = {k: (e, x, float(size[e, 1]) if y > 0 else y) for k, (e, x, y) in mesh.points.items()}
    info = dict(mesh.info)
    info["station"] = SPAN * eta[st]
    return dataclasses.replace(mesh, nodes=nodes, size=size, points=points, info=info)


def root_resolved(n, smallest=1 / 256):
    """Span fractions: n uniform sections, the root one split by halving down to ``smallest``."""
    extra, h = [], 0.5 / n
    while h >= smallest - 1e-15:
        extra.append(h)
        h /= 2
    return sorted(set([0.0] + extra + [k / n for k in range(1, n + 1)]))


def _regrade_tube(n, smallest=1 / 256):
    """The straight tube on the stations of root_resolved (only the y coordinates of the rings move)."""
    eta = np.asarray(root_resolved(n, smallest))
    mesh = tube(len(eta) - 1)
    n_around = mesh.n_nodes // len(eta)
    nodes = mesh.nodes.copy()
    nodes[:, 1] = SPAN * eta[np.repeat(np.arange(len(eta)), n_around)]
    size = mesh.size.copy()
    size[:, 1] = SPAN * np.diff(eta)[np.repeat(np.arange(len(eta) - 1), n_around)]
    e, x, _ = mesh.points["tip_top"]
    return dataclasses.replace(mesh, nodes=nodes, size=size, points={"tip_top": (e, x, float(size[e, 1]))})


def tube(n_span, n_around=32, a_semi=1.0, b_semi=0.12, twist=0.0):
    """Closed elliptic tube (the blade's section size), straight or helicoidally twisted, clamped at y = 0;
    named point tip_top (the top of the ellipse at the tip)."""
    from ancf_taichi.geometry import Mesh

    beta = math.radians(twist)
    p = 2 * math.pi * np.arange(n_around) / n_around
    nodes = []
    for j in range(n_span + 1):
        y = j * SPAN / n_span
        c, s = math.cos(beta * y / SPAN), math.sin(beta * y / SPAN)
        R = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
        dR = np.array([[-s, 0, -c], [0, 0, 0], [c, 0, -s]]) * beta / SPAN
        for pi in p:
            r0 = np.array([a_semi * math.cos(pi), 0.0, b_semi * math.sin(pi)])
            g0 = np.array([-math.sin(pi), 0.0, b_semi / a_semi * math.cos(pi)])  # per unit of a_semi * p
            nodes.append(np.r_[R @ r0 + [0, y, 0], R @ g0, dR @ r0 + [0, 1, 0]])
    els = [(j * n_around + i, j * n_around + (i + 1) % n_around, (j + 1) * n_around + (i + 1) % n_around,
            (j + 1) * n_around + i) for j in range(n_span) for i in range(n_around)]
    size = np.tile([2 * math.pi * a_semi / n_around, SPAN / n_span], (len(els), 1))
    top = (n_span - 1) * n_around + n_around // 4  # element whose node 3 is the top of the tip ellipse
    return Mesh(nodes=np.array(nodes), elements=np.array(els, dtype=np.int64), size=size,
                points={"tip_top": (top, 0.0, SPAN / n_span)}, clamped=np.arange(n_around, dtype=np.int64),
                kind="plate", info={"station_index": np.repeat(np.arange(n_span + 1), n_around)})


# ----------------------------------------------------------------------------------------------- clamps
def clamp_matrix(mesh, variant="full"):
    """B (n_dofs, n) of q_full = B q + q_fixed for a root clamp variant (CLAMP_TEXT). The mesh's clamped
    nodes keep r and the along-edge gradient held; of the cross-edge gradient the variant holds all
    ("full", the package's default clamp), the normal component ("rotation", the package's
    root_clamp = "rotation"), the normal and the strain-carrying components named in CLAMP_TEXT
    ("axial", "shear") or nothing ("free"). At a node shared by two skins (tied coordinates) the
    conditions of both skins apply (sharp TE: the rotation clamp leaves only the direction along the TE
    line free). The conditions are imposed by the package's ``impose_conditions``."""
    from ancf_taichi.geometry.constraints import (build_constraints, cross_edge_gradients, impose_conditions,
                                                  normal_slope_conditions)

    if variant not in CLAMPS:
        raise ValueError(f"clamp {variant!r}: one of {CLAMPS}")
    if variant in ("full", "rotation"):
        return build_constraints(mesh, root_clamp=variant).B.tocsr()
    cross = cross_edge_gradients(mesh)
    root = sorted(int(n) for n in mesh.clamped)
    fixed = [(nd, comp) for nd in root for comp in range(9) if not cross[nd] <= comp < cross[nd] + 3]
    fc = np.concatenate([np.asarray(mesh.fixed_components, dtype=np.int64).reshape(-1, 2),
                         np.asarray(fixed, dtype=np.int64).reshape(-1, 2)])
    free = build_constraints(dataclasses.replace(mesh, clamped=np.zeros(0, np.int64), fixed_components=fc))
    if variant == "free":
        return free.B.tocsr()
    conditions = normal_slope_conditions(mesh, cross)
    for nd, c in cross.items():  # v . r_c = 0 for the strain-carrying direction the variant also holds
        X = mesh.nodes[nd]
        along, across = (X[3:6], X[6:9]) if c == 6 else (X[6:9], X[3:6])
        v = along if variant == "axial" else across  # axial: shear R_along . du_across held; shear: axial
        v = v / np.linalg.norm(v)
        conditions.append({9 * nd + c + comp: float(v[comp]) for comp in range(3)})
    return impose_conditions(free, conditions).B.tocsr()


# ----------------------------------------------------------------------------------------------- analysis
def analyse(mesh, *, thickness=T, nu=NU, rho=RHO, gravity=(0.0, 0.0, -G), edge_loads=(), points=("tip_mid",),
            clamps=("full", "rotation"), gauss=4, n_modes=3, profile=None):
    """Linear static (load Q, tangent at the reference) and the n_modes lowest frequencies for each clamp
    variant of one mesh: {clamp: {points: u (3,), compliance Q . u, f (Hz)}}."""
    from ancf_taichi.config import EdgeLoad, LoadsConfig, MaterialConfig
    from ancf_taichi.model import Model
    from ancf_taichi.solvers.modal import natural_modes

    loads = LoadsConfig(gravity=gravity, edge=tuple(EdgeLoad(edge=e, force=f) for e, f in edge_loads))
    m = Model(mesh, MaterialConfig(E=E, nu=nu, rho=rho, thickness=thickness), loads, gauss=gauss)
    K = m.stiffness_full(m.q0_full)
    out = {}
    for c in clamps:
        B = clamp_matrix(mesh, c)
        Kr = (B.T @ K @ B).tocsc()
        f = B.T @ m.Q_const
        du = spla.spsolve(Kr, f)
        q = m.q0_full + B @ du
        res = {"compliance": float(f @ du), "n_free": int(B.shape[1])}
        for p in points:
            res[p] = m.displacement(p, q).tolist()
        if n_modes:
            fr, _ = natural_modes(Kr, (B.T @ m.M_full @ B).tocsc(), n_modes)
            res["f"] = [float(x) for x in fr]
        if profile is not None:
            res["profile"] = axial_strain_profile(m, q, *profile)
        out[c] = res
    return out


def axial_strain_profile(m, q_full, element_column, x_local, n_per=12):
    """Linearised span-wise membrane strain e_yy = R_y . u_y / (R_y . R_y) (the linear part of the Green
    strain; q_full is a linear solution, whose quadratic part is not a strain) along the line at local x
    of one upper-skin element column: [(y, e_yy), ...]."""
    from ancf_taichi.element.shape import shape_functions

    mesh = m.mesh
    grid = mesh.info["element_grid"]["upper"]
    dofs = mesh.element_dofs()
    out, y0 = [], 0.0
    for j in range(grid.shape[0]):
        e = int(grid[j, element_column])
        a, b = mesh.size[e]
        ys = b * (np.arange(n_per) + 0.5) / n_per
        Ny = shape_functions(np.full(n_per, x_local), ys, a, b, 0, 1)
        ry = Ny @ q_full[dofs[e]].reshape(12, 3)
        Ry = Ny @ m.q0_full[dofs[e]].reshape(12, 3)
        eyy = ((ry - Ry) * Ry).sum(1) / (Ry * Ry).sum(1)
        out += [[float(y0 + y), float(v)] for y, v in zip(ys, eyy)]
        y0 += b
    return out


# ----------------------------------------------------------------------------------------------- series
def rates(values):
    """Observed orders p = log2(d_i / d_{i+1}) of successive differences of a halving sequence."""
    d = np.diff(np.asarray(values, dtype=float))
    return [float(math.log2(d[i] / d[i + 1])) if d[i + 1] != 0 and d[i] / d[i + 1] > 0 else float("nan")
            for i in range(len(d) - 1)]


def richardson(values):
    """(limit, p) from the last three values of a halving sequence (p observed; p < 0.5 or undefined:
    the last value, nan)."""
    if len(values) < 3:
        return float(values[-1]), float("nan")
    v0, v1, v2 = (float(x) for x in values[-3:])
    d1, d2 = v1 - v0, v2 - v1
    if d2 == 0 or d1 / d2 <= 1.0 + 1e-12:
        return v2, float("nan")
    p = math.log2(d1 / d2)
    if p < 0.5:  # no asymptotic range: the differences do not shrink
        return v2, float("nan")
    return v2 + d2 / (2**p - 1), p


class Study:
    """Runs the configurations, keeps the rows, writes results.json / results.csv."""

    def __init__(self, out: Path):
        self.out = out
        self.rows = []
        self.t0 = time.perf_counter()

    def run(self, experiment, label, mesh, quantity_points=("tip_mid",), **kw):
        t0 = time.perf_counter()
        res = analyse(mesh, points=quantity_points, **kw)
        for clamp, r in res.items():
            self.rows.append({"experiment": experiment, "label": label, "clamp": clamp,
                              "n_elements": int(mesh.n_elements), **r,
                              "options": {k: v for k, v in kw.items() if k not in ("clamps", "profile")}})
        print(f"  {experiment} {label}: {mesh.n_elements} elements, {time.perf_counter() - t0:.1f} s", flush=True)
        return res

    def get(self, experiment, clamp=None):
        return [r for r in self.rows if r["experiment"] == experiment and (clamp is None or r["clamp"] == clamp)]

    def save(self, extra):
        self.out.mkdir(parents=True, exist_ok=True)
        rows = [{k: v for k, v in r.items() if k != "profile"} for r in self.rows]
        (self.out / "results.json").write_text(json.dumps({"rows": self.rows, **extra}, indent=1, default=float))
        keys = ["experiment", "label", "clamp", "n_elements", "n_free", "compliance", "u_point", "f1", "f2", "f3"]
        with open(self.out / "results.csv", "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(keys)
            for r in rows:
                pt = next((r[p] for p in ("tip_mid", "tip_top") if p in r), None)
                comp = 1 if r["experiment"] == "strip_edgewise" else 2
                fs = (r.get("f") or []) + [float("nan")] * 3
                w.writerow([r["experiment"], r["label"], r["clamp"], r["n_elements"], r["n_free"],
                            f"{r['compliance']:.8g}", f"{pt[comp]:.8g}" if pt else "",
                            *(f"{x:.8g}" for x in fs[:3])])


# ----------------------------------------------------------------------------------------------- tables
def series_table(rows, key, title, ref=None, ref_label=None, h_name="sections"):
    """Markdown: one column block per clamp; values, error against the reference, observed rate."""
    lines = [f"**{title}**", ""]
    clamps = list(dict.fromkeys(r["clamp"] for r in rows))
    labels = list(dict.fromkeys(r["label"] for r in rows))
    vals = {c: [key(r) for r in rows if r["clamp"] == c] for c in clamps}
    lims = {c: richardson(vals[c]) for c in clamps}
    if ref is None:
        ref = lims.get("rotation", lims[clamps[0]])[0]
        ref_label = "Richardson limit of the rotation-clamp series"
    head = f"| {h_name} | " + " | ".join(f"{c} | err | p" for c in clamps) + " |"
    lines += [head, "|---|" + "---|---|---|" * len(clamps)]
    rts = {c: [float("nan"), float("nan")] + rates(vals[c]) for c in clamps}
    for i, lab in enumerate(labels):
        cells = []
        for c in clamps:
            v = vals[c][i]
            p = rts[c][i]
            cells.append(f"{v:.6g} | {pct(v / ref - 1)} | {'' if math.isnan(p) else f'{p:.2f}'}")
        lines.append(f"| {lab} | " + " | ".join(cells) + " |")
    lines.append("| Richardson limit | " + " | ".join(
        f"{lims[c][0]:.6g} | {pct(lims[c][0] / ref - 1)} | {lims[c][1]:.2f}" for c in clamps) + " |")
    lines += ["", f"(err: against {ref_label} = {ref:.6g}; p = log2 of the ratio of the two preceding "
              "differences, reported at the finer model.)", ""]
    return "\n".join(lines), ref


def pct(x):
    """A relative error as a percentage, or in powers of ten below 0.01 %."""
    return f"{100 * x:+.2f} %" if abs(x) >= 1e-4 else f"{x:+.1e}"


def uz(r):
    return r["tip_mid"][2]


# ----------------------------------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="every experiment and finer series (about 3-4 min)")
    ap.add_argument("--out", default=None, help="results folder (default: a new temp folder)")
    ap.add_argument("--figures", default="", help="folder for span_convergence*.png ('' for none)")
    args = ap.parse_args(argv)
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="span_convergence_"))

    from ancf_taichi.runtime import init_taichi

    init_taichi("cpu", "f64")
    S = Study(out)
    full = args.full
    span_n = (2, 4, 8, 16, 32) if full else (4, 8, 16)
    all_clamps = CLAMPS if full else ("full", "rotation")
    md = []

    print("1. span refinement, fit 12 per skin", flush=True)
    for n in span_n:
        S.run("span", str(n), blade(n), clamps=all_clamps, profile=(6, 0.0) if n in (8, 16, 32) else None)
    rows = S.get("span")
    t, ref_uz = series_table(rows, uz, "Table 1. Example 1, fit 12: linear tip_mid u_z (m) under 1 g")
    md.append(t)
    t, ref_f1 = series_table(rows, lambda r: r["f"][0], "Table 2. Example 1, fit 12: f1 (Hz)")
    md.append(t)
    md.append(series_table(rows, lambda r: r["compliance"], "Table 3. Example 1, fit 12: compliance Q_g . u (J)")[0])
    md.append(series_table(rows, lambda r: r["f"][1], "Table 3b. Example 1, fit 12: f2 (Hz)")[0])
    ccx = (f"CalculiX C2 (docs/validation.md, not re-run): tip_mid u_z = {CCX_C2['tip_mid']} m "
           f"({100 * (CCX_C2['tip_mid'] / ref_uz - 1):+.2f} % from the rotation-clamp limit), f1 = {CCX_C2['f'][0]} Hz "
           f"({100 * (CCX_C2['f'][0] / ref_f1 - 1):+.2f} %).")
    md.append(ccx + "\n")

    print("2. chordwise refinement at fixed sections", flush=True)
    chord_n = (8, 16) if full else (8,)
    for n in chord_n:
        for eps in (6, 12, 24):
            S.run(f"chord{n}", f"{eps} per skin", blade(n, eps=eps))
        md.append(plain_table(S.get(f"chord{n}"), f"Table 4. elements per skin at {n} sections",
                              ref_uz, ref_f1, first="elements per skin"))
    if full:
        for eps in (6, 24):
            for n in (4, 8, 16):
                S.run(f"eps{eps}", str(n), blade(n, eps=eps))
            md.append(series_table(S.get(f"eps{eps}"), uz, f"Table 4b. span refinement with {eps} per skin: "
                                   "tip_mid u_z (m)", ref_uz, "the fit-12 rotation-clamp limit")[0])

    print("3. thickness", flush=True)
    th_n = (4, 8, 16, 32) if full else (4, 8, 16)
    thick = (0.015, 0.03, 0.06) if full else (0.015, 0.06)
    for t_ in thick[1:]:
        for n in th_n:
            S.run(f"t{1000 * t_:.0f}", str(n), blade(n), thickness=t_, n_modes=1)
    for t_ in thick:
        if t_ == 0.015:
            rows = [r for r in S.get("span") if r["clamp"] in ("full", "rotation") and int(r["label"]) in th_n]
        else:
            rows = S.get(f"t{1000 * t_:.0f}")
        md.append(series_table(rows, uz, f"Table 5. thickness t = {1000 * t_:.0f} mm: tip_mid u_z (m)")[0])

    print("4. twist, taper, quadrature", flush=True)
    tw_n = (4, 8, 16, 32) if full else (4, 8, 16)
    for n in tw_n:
        S.run("twist0", str(n), blade(n, twist=0.0), n_modes=1)
    md.append(series_table(S.get("twist0"), uz, "Table 6. twist 0 deg: tip_mid u_z (m)")[0])
    if full:
        for n in (4, 8, 16, 32):
            S.run("example2", str(n), blade(n, chord=3.0, taper=3.0), n_modes=1)
        md.append(series_table(S.get("example2"), uz, "Table 6b. Example 2 (c1 = 3 m, taper 3 deg, twist 25 deg): "
                               "tip_mid u_z (m)")[0])
    gq_n = 16 if full else 8
    for gq in (4, 5):
        S.run("gauss", f"{gq} x {gq}", blade(gq_n), gauss=gq)
    md.append(plain_table(S.get("gauss"), f"Table 7. Gauss rule of the elastic force, {gq_n} sections",
                          ref_uz, ref_f1, first="rule"))

    print("5. root-graded meshes", flush=True)
    graded = {"8 uniform": None, "8, root element split in 4 (11 el.)": [0, 1 / 32, 1 / 16, 3 / 32] + [k / 8 for k in range(1, 9)],
              "8, root element split 1/64..1/8 (11 el.)": [0, 1 / 64, 1 / 32, 1 / 16] + [k / 8 for k in range(1, 9)]}
    if full:
        graded["4, root element split in 8 (11 el.)"] = [k / 32 for k in range(8)] + [k / 4 for k in range(1, 5)]
        graded["32 uniform"] = None
    for lab, stn in graded.items():
        n = int(lab.split()[0].strip(","))
        if stn is None and n == 8 and any(r["label"] == "8" for r in S.get("span")):
            for r in S.get("span"):
                if r["label"] == "8" and r["clamp"] in ("full", "rotation"):
                    S.rows.append({**r, "experiment": "graded", "label": lab})
            continue
        S.run("graded", lab, blade(n, stations=stn), n_modes=1)
    md.append(plain_table(S.get("graded"), "Table 8. graded span meshes (fit 12)", ref_uz, ref_f1, first="stations"))
    if full:
        for n in (4, 8, 16):
            S.run("rootres", str(n), blade(n, stations=root_resolved(n)), n_modes=1)
        md.append(series_table(S.get("rootres"), uz, "Table 8b. root element held at Ls/256 (uniform n sections, the "
                               "root one split by halving down to 0.039 m): tip_mid u_z (m)", ref_uz,
                               "the fit-12 rotation-clamp limit of Table 1", h_name="n (uniform part)")[0])
        for n in (4, 8, 16):
            S.run("rootres_t60", str(n), blade(n, stations=root_resolved(n)), thickness=0.06, n_modes=0)
        ref60 = richardson([uz(r) for r in S.get("t60", "rotation")])[0]
        md.append(series_table(S.get("rootres_t60"), uz, "Table 8c. the same root-resolved meshes at t = 60 mm: "
                               "tip_mid u_z (m)", ref60, "the rotation-clamp limit of Table 5, t = 60 mm",
                               h_name="n (uniform part)")[0])

    print("6. straight elliptic tube and flat strip", flush=True)
    tube_n = (4, 8, 16, 32) if full else (4, 8, 16)
    for n in tube_n:
        S.run("tube", str(n), tube(n), quantity_points=("tip_top",), n_modes=1)
    t9, ref_tube = series_table(S.get("tube"), lambda r: r["tip_top"][2],
                                "Table 9. straight elliptic tube (semi-axes 1 m, 0.12 m, 32 elements around), gravity: "
                                "tip_top u_z (m)")
    md.append(t9)
    if full:
        for n in (4, 8, 16):
            S.run("tube_rootres", str(n), _regrade_tube(n), quantity_points=("tip_top",), n_modes=0)
        md.append(series_table(S.get("tube_rootres"), lambda r: r["tip_top"][2],
                               "Table 9b. the tube with the root element held at Ls/256: tip_top u_z (m)", ref_tube,
                               "the rotation-clamp limit of Table 9", h_name="n (uniform part)")[0])
    strip_n = (2, 4, 8, 16, 32) if full else (2, 4, 8, 16)

    Ls, bs, ts, P = 1.0, 0.1, 0.01, 1.0
    for direction, comp in (("edgewise", 1), ("flatwise", 2)):
        force = [0.0, 0.0, 0.0]
        force[comp] = P
        for n in strip_n:
            _strip(S, direction, n, Ls, bs, ts, force)
    I_edge, I_flat = ts * bs**3 / 12, bs * ts**3 / 12
    beam_edge = P * Ls**3 / (3 * E * I_edge) + P * Ls / (5 / 6 * E / 2 * bs * ts)
    beam_flat = P * Ls**3 / (3 * E * I_flat)
    md.append(series_table(S.get("strip_edgewise"), lambda r: r["tip_mid"][1],
                           "Table 10. flat strip 1 m x 0.1 m x 10 mm, nu = 0, in-plane tip load (edgewise bending, "
                           "membrane): tip_mid u_y (m)", beam_edge, "Timoshenko beam PL^3/3EI + PL/(kGA)",
                           h_name="elements along")[0])
    md.append(series_table(S.get("strip_flatwise"), lambda r: r["tip_mid"][2],
                           "Table 11. the same strip, out-of-plane tip load (plate bending): tip_mid u_z (m)",
                           beam_flat, "PL^3/3EI", h_name="elements along")[0])

    text = "\n".join(md)
    print()
    print(text)
    S.save({"tables_markdown": text, "references": {"tip_mid_uz": ref_uz, "f1": ref_f1,
                                                     "strip_edge_beam": beam_edge, "strip_flat_beam": beam_flat},
            "calculix_c2": CCX_C2, "clamps": CLAMP_TEXT, "full": full,
            "wall_s": time.perf_counter() - S.t0})
    (out / "tables.md").write_text(text + "\n")
    print(f"\nresults: {out}/results.json, results.csv, tables.md ({time.perf_counter() - S.t0:.0f} s)")
    if args.figures:
        for p in figures(S, Path(args.figures), ref_uz, beam_edge):
            print(f"(figure {p})")


def _strip(S, direction, n, Ls, bs, ts, force):
    from ancf_taichi.geometry import plate_mesh

    mesh = plate_mesh(Ls, bs, n, 2)
    return S.run(f"strip_{direction}", str(n), mesh, thickness=ts, nu=0.0, rho=1.0, gravity=(0.0, 0.0, 0.0),
                 edge_loads=(("x_max", tuple(force)),), n_modes=0)


def plain_table(rows, title, ref_uz, ref_f1, first="model"):
    lines = [f"**{title}**", "", f"| {first} | clamp | elements | tip_mid u_z (m) | err | f1 (Hz) | err |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        f1 = r.get("f", [float("nan")])[0] if r.get("f") else float("nan")
        ef = "" if ref_f1 is None or math.isnan(f1) else pct(f1 / ref_f1 - 1)
        lines.append(f"| {r['label']} | {r['clamp']} | {r['n_elements']} | {uz(r):.6g} | "
                     f"{pct(uz(r) / ref_uz - 1)} | {'' if math.isnan(f1) else f'{f1:.6g}'} | {ef} |")
    lines += ["", f"(err: against the Richardson limits of Tables 1 and 2, u_z = {ref_uz:.6g} m"
              + (f", f1 = {ref_f1:.6g} Hz" if ref_f1 else "") + ")", ""]
    return "\n".join(lines)


def figures(S, folder, ref_uz, beam_edge):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.5))
    mk = {"full": "o-", "rotation": "s-", "axial": "^--", "shear": "v--", "free": "x:"}
    for c in CLAMPS:
        rs = S.get("span", c)
        if not rs:
            continue
        n = [int(r["label"]) for r in rs]
        axs[0].loglog(n, [abs(uz(r) / ref_uz - 1) for r in rs], mk[c], mfc="none", label=f"blade, {c}")
    for c in ("full", "rotation"):
        rs = S.get("tube", c)
        lim = richardson([r["tip_top"][2] for r in S.get("tube", "rotation")])[0]
        axs[0].loglog([int(r["label"]) for r in rs], [abs(r["tip_top"][2] / lim - 1) for r in rs],
                      mk[c], color="grey", mfc="none", label=f"straight tube, {c}")
        rs = S.get("strip_edgewise", c)
        axs[0].loglog([int(r["label"]) for r in rs], [abs(r["tip_mid"][1] / beam_edge - 1) for r in rs],
                      mk[c], color="tab:purple", mfc="none", ms=4, label=f"flat strip edgewise, {c}")
    nn = np.array([2.0, 32.0])
    axs[0].loglog(nn, 0.2 / nn, "k:", lw=0.8, label="slope -1")
    axs[0].loglog(nn, 0.2 / nn**2, "k-.", lw=0.8, label="slope -2")
    axs[0].set_xlabel("elements along the span (blade, tube) / along the strip")
    axs[0].set_ylabel("|relative error| of the tip deflection")
    axs[0].set_title("refinement along the span", fontsize=10)
    axs[0].grid(alpha=0.3, which="both")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    axs[0].xaxis.set_major_locator(FixedLocator([2, 4, 8, 16, 32]))
    axs[0].xaxis.set_major_formatter(ScalarFormatter())
    axs[0].xaxis.set_minor_formatter(NullFormatter())
    axs[0].set_ylim(1e-5, 1.0)
    axs[0].legend(fontsize=6.5, loc="lower left", ncol=2)
    for r in S.rows:
        if r["experiment"] == "span" and "profile" in r and r["clamp"] in ("full", "rotation"):
            p = np.array(r["profile"])
            axs[1].plot(p[:, 0], 1e3 * p[:, 1], "-" if r["clamp"] == "full" else "--",
                        lw=1.6 if r["label"] == "8" else 0.8, label=f"{r['label']} sections, {r['clamp']}")
    axs[1].set_xlim(0, 3)
    axs[1].set_xlabel("span y (m)")
    axs[1].set_ylabel("membrane strain e_yy (1e-3)")
    axs[1].set_title("linear span-wise membrane strain, upper skin, root x = 0.49 m", fontsize=10)
    axs[1].grid(alpha=0.3)
    axs[1].legend(fontsize=7)
    fig.suptitle("Example 1 blade, linear 1 g: the package clamp (r, r_x, r_y held) against a rotation clamp",
                 fontsize=10)
    p1 = folder / "span_convergence.png"
    fig.savefig(p1, dpi=80, bbox_inches="tight")
    plt.close(fig)
    paths.append(p1)
    return paths


if __name__ == "__main__":
    main()
