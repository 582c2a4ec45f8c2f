"""``ancf-blade geometry``: draw the blade and export its reference surface (no Taichi needed)."""
from __future__ import annotations

import time

import numpy as np

from ..io.results import write_json
from .common import output_dir


def surface_area(mesh, subdivisions: int = 16) -> float:
    """Area of the ANCF reference surface, from a fine triangulation of the sampled elements (m^2)."""
    from ..io.vtk import sample_surface

    s = subdivisions
    pts = sample_surface(mesh, None, s)[0].reshape(mesh.n_elements, s + 1, s + 1, 3)  # (e, y, x, 3)
    a, b = pts[:, :-1, :-1], pts[:, :-1, 1:]
    c, d = pts[:, 1:, 1:], pts[:, 1:, :-1]
    tri = 0.5 * (np.linalg.norm(np.cross(b - a, c - a), axis=-1) + np.linalg.norm(np.cross(c - a, d - a), axis=-1))
    return float(tri.sum())


def _windio_geometry(case, mesh, out, files) -> dict:
    """Summary entries (and figures) of a windIO blade: mass against the file, section deviations."""
    from ..geometry.windio_mesh import section_deviation
    from ..materials.skin import LaminatedSkin
    from .windio_checks import mass_report

    bd = mesh.info["description"]
    skin = LaminatedSkin.from_case(case, mesh)
    res = {"turbine": bd.turbine, "blade_length": bd.length, "span_stations": mesh.info["stations"].tolist(),
           "webs": {k: [int(v[1]), int(v[2])] for k, v in mesh.info["webs"].items()}}
    dev = section_deviation(mesh, bd)
    res["section_deviation"] = dev
    if skin is not None:
        rep = mass_report(mesh, skin)
        res["mass"] = rep["model_kg"]
        res["mass_check"] = rep
        names, index = np.unique(skin.data["layup"], return_inverse=True)
        res["layups"] = {str(k): int(v) for k, v in zip(names, np.bincount(index))}
        res["layup_ids"] = {str(k): i for i, k in enumerate(names)}  # the VTK cell field layup_id
        res["_cell_data"] = {"layup_id": index.astype(float), "thickness": skin.data["thickness"],
                             "areal_density": skin.data["areal_density"],
                             "n_plies": np.array([len(lam.plies) for lam in skin.laminates], float)}
    if case.output.plots:
        from ..viz.windio import plot_mass_distribution, plot_windio_blade, plot_windio_sections

        files["blade_png"] = str(plot_windio_blade(mesh, skin, out / "blade.png",
                                                   title=f"{bd.turbine}: {mesh.n_elements} elements, by layup"))
        files["sections_png"] = str(plot_windio_sections(mesh, out / "sections.png", dev))
        if skin is not None:
            files["mass_png"] = str(plot_mass_distribution(res["mass_check"], out / "mass.png",
                                                           title=f"{bd.turbine}: mass per length"))
    return res


def run_geometry(case) -> dict:
    from ..geometry import build_mesh
    from ..io.vtk import write_surface_vtu

    t0 = time.perf_counter()
    g = case.geometry
    mesh = build_mesh(g)
    out = output_dir(case)
    files = {}
    summary = {"analysis": "geometry", "case": case.name, "status": "ok",
               "model": {"kind": mesh.kind, "n_elements": mesh.n_elements, "n_nodes": mesh.n_nodes,
                         "n_coordinates": mesh.n_dofs},
               "reference_area": surface_area(mesh),
               "points": {k: list(v) for k, v in mesh.points.items()}}
    summary["mass"] = case.material.rho * case.material.thickness * summary["reference_area"]
    if mesh.kind == "windio":
        summary.update(_windio_geometry(case, mesh, out, files))
    elif mesh.kind == "blade":
        from ..geometry.blade import section_of
        from ..geometry.deviation import section_deviation

        section = section_of(g)
        dev = section_deviation(section, n_samples=4000)
        summary["section_deviation"] = {"max_fraction_of_chord": dev.max, "rms_fraction_of_chord": dev.rms}
        summary["chord_root"] = float(mesh.info.get("chord_root", g.chord))
        summary["chord_tip"] = float(mesh.info.get("chord_tip", g.chord))
        if case.output.plots:
            from ..viz.geometry import plot_blade, plot_sections

            files["sections_png"] = str(plot_sections([section], out / "sections.png", deviations=[dev]))
            files["blade_png"] = str(plot_blade(mesh, out / "blade.png",
                                                title=f"NACA {g.naca}, {mesh.n_elements} elements"))
    elif case.output.plots:
        from ..viz.geometry import plot_blade

        files["plate_png"] = str(plot_blade(mesh, out / "plate.png", title="plate"))
    cells = summary.pop("_cell_data", None)  # windIO layup fields (layup_id, thickness, ...)
    if case.output.vtk:
        files["vtu"] = str(write_surface_vtu(out / "reference.vtu", mesh, cell_data=cells,
                                             subdivisions=case.output.vtk_subdivisions))
    summary["files"] = files
    summary["output_dir"] = str(out)
    summary["timings"] = {"total_s": time.perf_counter() - t0}
    write_json(out / "summary.json", summary)
    return summary
