"""Figures of a windIO blade model: the shell coloured by layup and part, its sections against the file's
airfoils, its mass per length against the file's."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .geometry import _element_grids, _pyplot, _save


def plot_windio_blade(mesh, skin, path, title: str = "", subdivisions: int = 4, dpi: int = 110) -> Path:
    """Two views of the shell: the whole blade from the suction side (span horizontal), coloured by
    layup (the TE panel and the webs in their own colours), and the root half seen from the tip with
    the webs."""
    plt = _pyplot()
    from matplotlib.collections import PolyCollection

    grids = _element_grids(mesh, subdivisions)
    part = mesh.info["part"]
    names = np.asarray(skin.data["layup"]) if skin is not None else np.array(["isotropic"] * mesh.n_elements)
    uniq = sorted(set(names.tolist()))
    cmap = plt.get_cmap("tab20")
    colour = {n: cmap(i % 20) for i, n in enumerate(uniq)}
    fig, axes = plt.subplots(2, 1, figsize=(9.0, 7.0), gridspec_kw={"height_ratios": [1.0, 1.6]})
    ax = axes[0]
    polys, faces = [], []
    order = np.argsort([g[..., 0].mean() for g in grids])  # suction side (x > 0) drawn last
    for e in order:
        g = grids[e]
        ring = np.concatenate([g[0, :], g[:, -1], g[-1, ::-1], g[::-1, 0]])
        polys.append(ring[:, [2, 1]])  # (span z, chordwise y)
        faces.append(colour[names[e]])
    ax.add_collection(PolyCollection(polys, facecolors=faces, edgecolors="k", linewidths=0.2))
    allp = np.concatenate([g.reshape(-1, 3) for g in grids])
    ax.set_xlim(allp[:, 2].min(), allp[:, 2].max())
    ax.set_ylim(allp[:, 1].max(), allp[:, 1].min())  # TE down (chordwise scale exaggerated)
    ax.set_xlabel("z, span (m)")
    ax.set_ylabel("y, to the TE (m)")
    ax.set_title(title or "shell by layup (seen from the suction side)", fontsize=9)
    handles = [plt.Line2D([], [], color=colour[n], lw=6) for n in uniq]
    ax.legend(handles, uniq, fontsize=6, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.3), frameon=False)
    # sections at the stations, seen from the tip, webs in red
    ax = axes[1]
    st = mesh.info["stations"]
    cm = plt.get_cmap("viridis")
    for e, g in enumerate(grids):
        j = np.searchsorted(st, mesh.info["element_s"][e]) - 1
        c = "red" if part[e] >= 2 else ("orange" if part[e] == 1 else cm(0.9 * j / max(st.size - 2, 1)))
        ax.plot(g[0, :, 1], g[0, :, 0], color=c, lw=0.7 if part[e] < 2 else 1.0)
    ax.set_aspect("equal")
    ax.set_xlabel("y, to the TE (m)")
    ax.set_ylabel("x, to the suction side (m)")
    ax.set_title("sections at the stations (root dark, tip light), TE panel orange, webs red", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path, dpi)


def plot_windio_sections(mesh, path, deviations: list[dict], dpi: int = 110) -> Path:
    """The ANCF section (Hermite edges, in the airfoil frame: chord units, LE at 0) at the span position
    of each of the file's airfoils, over the file's points; the max / rms deviation in the legend."""
    plt = _pyplot()
    from ..geometry.windio_mesh import section_polyline

    bd = mesh.info["description"]
    surface = mesh.info["surface"]
    n = len(bd.airfoils)
    cols = 4
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(11.0, 2.2 * rows))
    for k, ax in enumerate(np.atleast_1d(axes).ravel()):
        if k >= n:
            ax.axis("off")
            continue
        af, d = bd.airfoils[k], deviations[k]
        poly = surface.from_blade(d["s"], section_polyline(mesh, d["s"]))
        ax.plot(af.x, af.y, ".", ms=1.5, color="0.4", label="file")
        ax.plot(poly[:, 0], poly[:, 1], "-", lw=0.8, color="C3",
                label=f"ANCF: max {100 * d['max']:.2f} %, rms {100 * d['rms']:.3f} % c")
        ax.set_aspect("equal")
        ax.set_title(f"{af.name} at s = {d['s']:.3f}", fontsize=8)
        ax.legend(fontsize=6, loc="lower right")
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    return _save(fig, path, dpi)


def plot_mass_distribution(report: dict, path, title: str = "", dpi: int = 110) -> Path:
    """Mass per length of the model (per span element row) beside the file's inertia data."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    s = np.asarray(report["row_s"])
    ax.step(s, report["row_mass_per_length"], where="mid", color="C3",
            label=f"ANCF shell: {report['model_kg']:,.0f} kg")
    if "file_grid" in report:
        ax.plot(report["file_grid"], report["file_mass_per_length"], ".-", ms=3, color="0.3",
                label=f"file (inertia_matrix.mass): {report['file_kg']:,.0f} kg")
        ax.step(s, report["row_file_mass_per_length"], where="mid", color="0.6", ls=":",
                label="file, averaged per element row")
    ax.set_xlabel("span position s (-)")
    ax.set_ylabel("mass per length (kg/m)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return _save(fig, path, dpi)
