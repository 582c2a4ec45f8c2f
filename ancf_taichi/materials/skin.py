"""The laminated skin of a case: a layup per element, the element's ShellSection, ply results.

Glue between the case file (config.Case: [materials.*], [layups.*], geometry.layup and
geometry.regions), the layups (laminate.py, regions.py), the element (element/constitutive.py's
ShellSection, textbook CLT conventions) and the ply results (recovery.py, failure.py).
"""
from __future__ import annotations

import numpy as np

from .laminate import Laminate
from .recovery import laminate_frames, ply_results
from .regions import assign_layups, section_arrays

#: the per-element results written as VTK cell data and summarised in summary.json
CELL_RESULTS = ("max_fibre_strain", "max_strain_index", "tsai_wu_index")


class LaminatedSkin:
    """A layup per element of ``mesh`` and the per-element CLT data.

    Attributes
    ----------
    laminates : list of Laminate (n_elem,)
    data : dict of A, B, D (n_elem, 3, 3), ref_dir (n_elem, 3), areal_density, thickness (n_elem,),
        layup (n_elem,) names (regions.section_arrays)
    """

    def __init__(self, mesh, laminates: list, recovery_gauss: int = 2):
        self.mesh = mesh
        self.laminates = list(laminates)
        self.data = section_arrays(mesh, self.laminates)
        self.recovery_gauss = recovery_gauss
        self._geo = None

    @classmethod
    def from_case(cls, case, mesh) -> "LaminatedSkin | None":
        """The skin of a case with layups (None for the isotropic [material] shorthand)."""
        if not case.is_composite:
            return None
        g = case.geometry
        if g.kind == "windio":  # the file's layers (materials/windio_layup.py)
            from .windio_layup import windio_skin

            bd = mesh.info["description"]
            if not bd.layers:  # isotropic_fallback = true and a file without internal structure
                return None
            return windio_skin(mesh, bd, g.thickness_at, g.laminate_curvature)
        return cls(mesh, assign_layups(mesh, g.layup, g.regions, case.laminates()))

    @classmethod
    def isotropic(cls, mesh, material) -> "LaminatedSkin":
        """The isotropic shorthand as a skin (one mid-plane ply per element)."""
        lam = Laminate.isotropic(material.E, material.nu, material.rho, material.thickness)
        return cls(mesh, [lam] * mesh.n_elements)

    def shell_section(self):
        """The element's ShellSection (element/constitutive.py) of this skin."""
        from ..element.constitutive import ShellSection

        d = self.data
        return ShellSection(A=d["A"], B=d["B"], D=d["D"], ref_dir=d["ref_dir"],
                            areal_density=d["areal_density"], thickness=d["thickness"])

    def results(self, q_full: np.ndarray, linear: bool = False) -> dict:
        """Ply results (recovery.ply_results) at the full coordinates q_full (``linear``: of the
        linearised strains, for linear analyses)."""
        if self._geo is None:
            self._geo = laminate_frames(self.mesh, self.data["ref_dir"], self.recovery_gauss)
        return ply_results(self.mesh, self.laminates, self.data["ref_dir"], q_full, self.recovery_gauss,
                           geo=self._geo, linear=linear)

    def cell_data(self, res: dict) -> dict:
        """VTK cell data (n_elem,) of a results dict: the three per-element maxima and their plies."""
        out = {}
        for k in CELL_RESULTS:
            out[k] = res[k]
            out[k + "_ply"] = res[k + "_ply"].astype(float)
        return out

    def padded_gauss(self, res: dict) -> dict:
        """Gauss-point ply strains and stresses as arrays (n_elem, n_gp, max_plies, 2, 3), NaN-padded
        where an element has fewer plies, with eps0 and kappa (n_elem, n_gp, 3)."""
        n_p = max(len(lam.plies) for lam in self.laminates)
        g = res["gauss"]
        n_gp = g[0]["eps0"].shape[0]
        strain = np.full((len(g), n_gp, n_p, 2, 3), np.nan)
        stress = np.full_like(strain, np.nan)
        for e, ge in enumerate(g):
            k = ge["strain"].shape[1]
            strain[e, :, :k] = ge["strain"]
            stress[e, :, :k] = ge["stress"]
        return {"ply_strain": strain, "ply_stress": stress,
                "eps0": np.stack([ge["eps0"] for ge in g]), "kappa": np.stack([ge["kappa"] for ge in g])}

    def summary(self, res: dict) -> dict:
        """summary.json entry: the layups, the areal mass, and the worst element and ply."""
        names, counts = np.unique(self.data["layup"], return_counts=True)
        return {
            "layups": {str(n): int(c) for n, c in zip(names, counts)},
            "worst": res["worst"],
        }


class Envelope:
    """The largest per-element results over a time history (transient runs)."""

    def __init__(self, skin: LaminatedSkin):
        self.skin = skin
        ne = skin.mesh.n_elements
        self.value = {k: np.full(ne, np.nan) for k in CELL_RESULTS}
        self.ply = {k: np.full(ne, -1, dtype=np.int64) for k in CELL_RESULTS}
        self.time = {k: np.full(ne, np.nan) for k in CELL_RESULTS}

    def update(self, t: float, res: dict) -> None:
        for k in CELL_RESULTS:
            new, old = res[k], self.value[k]
            mag_new = np.abs(new) if k == "max_fibre_strain" else new
            mag_old = np.abs(old) if k == "max_fibre_strain" else old
            take = np.isfinite(mag_new) & ~(mag_new <= mag_old)
            old[take] = new[take]
            self.ply[k][take] = res[k + "_ply"][take]
            self.time[k][take] = t

    def as_results(self) -> dict:
        from .recovery import worst_summary

        res = {}
        for k in CELL_RESULTS:
            res[k] = self.value[k]
            res[k + "_ply"] = self.ply[k]
        worst = worst_summary(res, self.skin.laminates)
        for k, w in worst.items():
            if w is not None:
                w["t"] = float(self.time[k][w["element"]])
        res["worst"] = worst
        return res
