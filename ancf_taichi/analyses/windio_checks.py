"""Checks of a windIO blade model against its own file: mass and its span-wise distribution (the file's
inertia data), sections (the file's airfoils), mode labels and frequencies (the cross-check beam of
beam_reference.py, built from the file's 6x6 sectional properties). Used by ``ancf-blade geometry`` and
``modes`` on ``kind = 'windio'`` cases and by examples/iea15_blade.py."""
from __future__ import annotations

import numpy as np


def mass_report(mesh, skin, n_bins: int | None = None) -> dict:
    """Mass of the model (the skin's areal densities times the element areas) against the file's mass
    per length: total, and per span element row (kg/m, binned by element centre) beside the file's."""
    from ..materials.windio_layup import element_areas

    bd = mesh.info["description"]
    L = bd.length
    area = element_areas(mesh)
    m_el = area * skin.data["areal_density"]
    s_st = mesh.info["stations"]
    s_el = mesh.info["element_s"]
    row = np.clip(np.searchsorted(s_st, s_el) - 1, 0, s_st.size - 2)
    per_row = np.bincount(row, weights=m_el, minlength=s_st.size - 1)
    out = {"model_kg": float(m_el.sum()), "by_part_kg": {}}
    for p, name in enumerate(mesh.info["part_names"]):
        out["by_part_kg"][name] = float(m_el[mesh.info["part"] == p].sum())
    out["row_s"] = (0.5 * (s_st[:-1] + s_st[1:])).tolist()
    out["row_mass_per_length"] = (per_row / (np.diff(s_st) * L)).tolist()
    ep = bd.elastic
    if ep is not None:
        file_total = float(np.trapezoid(ep.mass, ep.inertia_grid * L))
        sf = np.linspace(0.0, 1.0, 4001)
        mf = np.interp(sf, ep.inertia_grid, ep.mass)
        rows_file = [float(np.trapezoid(mf[(sf >= a) & (sf <= b)], sf[(sf >= a) & (sf <= b)] * L)
                           / ((b - a) * L)) for a, b in zip(s_st[:-1], s_st[1:])]
        out.update(file_kg=file_total, relative=float(m_el.sum() / file_total - 1.0),
                   file_grid=ep.inertia_grid.tolist(), file_mass_per_length=ep.mass.tolist(),
                   row_file_mass_per_length=rows_file)
    return out


def mode_labels(mesh, shapes_full: np.ndarray) -> list[dict]:
    """Per mode: the tip section's mean displacement along x (flap: to the suction side), y (edge: to the
    TE) and the rotation about z (torsion, as the tip nodes' tangential displacement about their centre),
    normalised, and the label of the largest."""
    tip = mesh.info["skin_grid"][-1]
    X = mesh.nodes[tip, :3]
    c = X.mean(axis=0)
    out = []
    for u in shapes_full:
        ut = u.reshape(-1, 9)[tip, :3]
        mean = ut.mean(axis=0)
        d = X[:, :2] - c[:2]
        r2 = np.maximum(np.sum(d * d, axis=1), 1e-300)
        phi = np.sum(d[:, 0] * (ut[:, 1] - mean[1]) - d[:, 1] * (ut[:, 0] - mean[0])) / np.sum(r2)
        rho = np.sqrt(np.mean(r2))
        parts = {"flap": abs(mean[0]), "edge": abs(mean[1]), "torsion": abs(phi) * rho}
        norm = max(sum(parts.values()), 1e-300)
        out.append({"label": max(parts, key=parts.get), **{k: float(v / norm) for k, v in parts.items()}})
    return out


def beam_comparison(mesh, freqs: np.ndarray, labels: list[dict]) -> dict | None:
    """First flap and edge frequencies of the model beside the cross-check beam's (beam_reference.py)
    and the published ones (where known)."""
    from .beam_reference import PUBLISHED, blade_beam

    bd = mesh.info["description"]
    if bd.elastic is None:
        return None
    beam = blade_beam(bd)
    out = {"beam": {}, "model": {}, "relative": {}}
    for kind in ("flap", "edge"):
        fb = [float(f) for f, lab in zip(beam.frequencies, beam.labels) if lab == kind]
        fm = [float(f) for f, lab in zip(freqs, labels) if lab["label"] == kind]
        if fb and fm:
            out["beam"][kind], out["model"][kind] = fb[0], fm[0]
            out["relative"][kind] = fm[0] / fb[0] - 1.0
    for name, pub in PUBLISHED.items():
        if name.lower() in str(bd.source).lower():
            out["published"] = pub
    return out
