"""Geometry: NACA airfoils, ANCF section models, blade and plate meshes, constraints (pure numpy).

    airfoil (naca.NACA4) -> section (sections.build_section) -> mesh (blade.blade_mesh / plate.plate_mesh)
    -> constraints (constraints.build_constraints: q = B q_free + q_fixed)

:func:`build_mesh` turns a validated :class:`~ancf_taichi.config.GeometryConfig` into a :class:`Mesh`.
Deviation of sections from their profiles: :mod:`ancf_taichi.geometry.deviation` (not imported here, so
that ``python -m ancf_taichi.geometry.deviation`` runs cleanly).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from .blade import blade_mesh, chord_line, rotation_y, tip_chord
from .constraints import Constraints, build_constraints
from .mesh import Mesh, Tie
from .naca import NACA4
from .plate import plate_mesh
from .sections import Section, Skin, build_section, fit_section, paper2_section, paper6_section, paper6_table

if TYPE_CHECKING:  # pragma: no cover
    from ..config import GeometryConfig

__all__ = [
    "NACA4", "Section", "Skin", "build_section", "paper2_section", "paper6_section", "paper6_table",
    "fit_section", "blade_mesh", "chord_line", "rotation_y",
    "tip_chord", "plate_mesh", "Mesh", "Tie", "Constraints", "build_constraints", "build_mesh",
]


def build_mesh(geometry_config: "GeometryConfig") -> Mesh:
    """The mesh of a geometry case: :func:`blade_mesh` for ``kind = 'blade'``, the windIO blade
    (windio_mesh.windio_mesh, with the file's description in ``mesh.info["description"]``) for
    ``kind = 'windio'``, else :func:`plate_mesh`."""
    g = geometry_config
    if g.kind == "blade":
        return blade_mesh(g)
    if g.kind == "windio":
        from .windio_blade import load_blade
        from .windio_mesh import windio_mesh

        bd = load_blade(g.file, require_structure=not g.isotropic_fallback)
        mesh = windio_mesh(bd, g.windio_options())
        mesh.info["description"] = bd
        return mesh
    return plate_mesh(g.length, g.width, g.nx, g.ny, origin=g.origin, rotation_deg=g.rotation_deg, clamp=g.clamp)
