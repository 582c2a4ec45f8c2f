"""The IEA 22-MW blade's mass against its file (numpy only, no Taichi): the layers exist only over their
thickness grids, the span-mean thickness follows the steep root buildup, and the flatback TE panel carries
only the layers of both TE corners (``te_panel_layers = "skins"``, as examples/cases/iea22_blade.toml)
(docs/windio.md, "IEA-22-280-RWT")."""
import logging

import numpy as np
import pytest

pytest.importorskip("windIO")

from ancf_taichi.analyses.windio_checks import mass_report
from ancf_taichi.geometry.windio_blade import load_blade
from ancf_taichi.geometry.windio_mesh import WindioMeshOptions, windio_mesh
from ancf_taichi.materials.windio_layup import element_areas, element_laminates, windio_skin

log = logging.getLogger(__name__)


@pytest.fixture(scope="module")
def iea22():
    return load_blade("IEA-22-280-RWT")


@pytest.fixture(scope="module")
def mesh22(iea22):
    m = windio_mesh(iea22, WindioMeshOptions(sections=20, elements_around=32, te_panel_layers="skins"))
    m.info["description"] = iea22  # as geometry.build_mesh does
    return m


def test_layers_vanish_outside_their_grid(iea22):
    """The spar caps' grid starts at s = 0.05 with 47 mm: no carbon at the root, none beyond s = 0.98."""
    cap = next(ly for ly in iea22.layers if ly.name == "spar_cap_ss")
    assert cap.thickness.grid[0] == pytest.approx(0.05) and cap.thickness.values[0] > 0.04
    assert cap.thickness(0.0) == 0.0 and cap.thickness(0.049) == 0.0 and cap.thickness(0.99) == 0.0
    assert cap.thickness(0.05) == pytest.approx(cap.thickness.values[0])


def test_total_and_span_mass_against_the_file(mesh22, iea22):
    """Total within the issue's 2 % and each quarter of the span within 4 % of the file's mass per
    length (trapezoid), at a coarse 20 x 32 mesh (the default rules: span-mean thickness, curvature
    correction)."""
    m, bd = mesh22, iea22
    rep = mass_report(m, windio_skin(m, bd))
    log.info("22-MW mass at 20 x 32: model %.0f kg, file %.0f kg (%+.2f %%), parts %s", rep["model_kg"],
             rep["file_kg"], 100 * rep["relative"], {k: round(v) for k, v in rep["by_part_kg"].items()})
    assert abs(rep["relative"]) < 0.02
    s_row, L = np.asarray(rep["row_s"]), bd.length
    ds = np.diff(m.info["stations"]) * L
    model_row = np.asarray(rep["row_mass_per_length"]) * ds
    file_row = np.asarray(rep["row_file_mass_per_length"]) * ds
    for a, b in ((0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)):
        sel = (s_row >= a) & (s_row < b)
        assert model_row[sel].sum() == pytest.approx(file_row[sel].sum(), rel=0.04), (a, b)
    # the root row (s < 0.05, the buildup falling from 52 to 17 mm between s = 0.02 and 0.05)
    assert model_row[0] == pytest.approx(file_row[0], rel=0.03)


def test_centre_thickness_overestimates_the_root_buildup(mesh22, iea22):
    """The element-centre thickness takes the buildup's value at s = 0.025 for the whole 0-0.05 row:
    the root row is then well above the file's, the span-mean rule is not (a test that can fail if the
    rules were swapped or the same)."""
    m, bd = mesh22, iea22
    area = element_areas(m)
    row0 = m.info["element_s"] < m.info["stations"][1]
    mass = {rule: sum(lam.areal_density * a for lam, a, r in zip(element_laminates(m, bd, rule), area, row0) if r)
            for rule in ("centre", "mean")}
    log.info("22-MW root row (flat laminates): centre %.0f kg, mean %.0f kg", mass["centre"], mass["mean"])
    assert mass["centre"] > 1.08 * mass["mean"]


def test_te_panel_layers(mesh22, iea22):
    """"skins": the flatback panel without the TE reinforcement (glass_uniax); "suction": with it where
    the reinforcement has thickness, 1.4 t more (the file's mass does not have it)."""
    m, bd = mesh22, iea22
    area = element_areas(m)
    panel = np.nonzero(m.info["part"] == 1)[0]
    skins = element_laminates(m, bd)
    for e in panel:
        names = {p.material.name for p in skins[e].plies}
        assert "glass_uniax" not in names and "glass_triax" in names, (e, names)
    m2 = windio_mesh(bd, WindioMeshOptions(sections=20, elements_around=32, te_panel_layers="suction"))
    suction = element_laminates(m2, bd)
    extra = sum((suction[e].areal_density - skins[e].areal_density) * area[e] for e in panel)
    log.info("flatback TE panel with the suction-side stack: +%.0f kg (flat laminates)", extra)
    assert 1.0e3 < extra < 2.0e3
    assert any("glass_uniax" in {p.material.name for p in suction[e].plies} for e in panel)


def test_reference_surface_does_not_fold(iea22):
    """The 22-MW root opens its flatback from 0.004 to 0.36 chords between s = 0.02 and 0.06, within one
    span element at 30 sections: with the surface's exact span-wise slope at s = 0.033 the TE panel's two
    corner edges crossed inside element 15 (its normal turned over, cos -0.996); limited slopes
    (windio_mesh.limited_slopes) keep every element unfolded (docs/windio.md, "Span-wise slopes")."""
    m = windio_mesh(iea22, WindioMeshOptions(sections=30, elements_around=12, te_panel_layers="skins"))
    al = m.normal_alignment()
    log.info("22-MW 30 x 12: smallest cos(normal, element mean normal) %.3f", al.min())
    assert np.all(al > 0.0), np.nonzero(al <= 0.0)[0]
