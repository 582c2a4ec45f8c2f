"""The IEA-15 file's own layup integrated over its own airfoils (analyses/windio_sections.py) against the
file's sectional data (elastic_properties: from SONATA/ANBA4 section meshes): the file's layers alone
are too soft edgewise beyond 80 % span; with the trailing-edge filler SONATA's windIO converter adds
(glass_uni behind a closing web beyond 50 % span) the section matches the file there."""
import numpy as np
import pytest

from ancf_taichi.errors import InputError

pytest.importorskip("windIO")


@pytest.fixture(scope="module")
def blade():
    from ancf_taichi.geometry.windio_blade import load_blade
    from ancf_taichi.geometry.windio_surface import BladeSurface

    bd = load_blade("IEA-15-240-RWT")
    return bd, BladeSurface(bd)


def test_root_circle_matches_the_file(blade):
    """At the root (a 5.2 m circle of two triax layers and gelcoat, no webs) EA, both EI, the mass and
    its centre agree with the file to 0.5 %: frames, units and the laminate condensation are right."""
    from ancf_taichi.analyses.windio_sections import file_section, windio_section

    bd, surf = blade
    t, f = windio_section(bd, 0.0, surf), file_section(bd, 0.0)
    assert t["EA"] == pytest.approx(f["EA"], rel=5e-3)
    assert t["principal"] == pytest.approx(f["principal"], rel=5e-3)
    assert t["mass"] == pytest.approx(f["mass"], rel=5e-3)
    assert t["mass_centre"] == pytest.approx(f["mass_centre"], abs=5e-3)


def test_outboard_edgewise_gap_is_the_te_filler(blade):
    """Beyond 80 % span the file's layers give 55-80 % of the file's edgewise EI (flapwise within 4 %);
    the TE filler brings edgewise EI, the mass and the mass centre's chordwise position to the file's."""
    from ancf_taichi.analyses.windio_sections import file_section, windio_section

    bd, surf = blade
    for s in (0.85, 0.95):
        f = file_section(bd, s)
        bare = windio_section(bd, s, surf, samples=1200)
        fill = windio_section(bd, s, surf, samples=1200, te_filler="glass_uni")
        assert 0.5 < bare["D"][1, 1] / f["D"][1, 1] < 0.8
        assert bare["D"][0, 0] == pytest.approx(f["D"][0, 0], rel=0.04)
        assert fill["D"][1, 1] == pytest.approx(f["D"][1, 1], rel=0.04)
        assert fill["mass"] == pytest.approx(f["mass"], rel=0.03)
        assert fill["mass_centre"][1] == pytest.approx(f["mass_centre"][1], abs=0.02)
        assert bare["mass_centre"][1] < f["mass_centre"][1] - 0.05
        assert fill["edge_by_region"]["te_filler"] > 0.2 * fill["D"][1, 1]
    with pytest.raises(InputError, match="te_filler"):
        windio_section(bd, 0.9, surf, te_filler="unobtainium")
    with pytest.raises(InputError, match="te_panel"):
        windio_section(bd, 0.9, surf, te_panel="both")


def test_ancf_te_filler_option(blade):
    """geometry.te_filler puts the filler on the skin elements near the TE beyond 50 % span: the mesh's
    edgewise EI in the row nearest s = 0.85 (0.825 at 20 sections) rises from under 90 % of the file's by
    more than a fifth (the filler smeared over the coarse TE elements overshoots there: 1.17), the
    flapwise EI moves by under 3 %, inboard rows are untouched; an unknown material is a one-line error
    naming the key."""
    from ancf_taichi.analyses.windio_checks import section_stiffness
    from ancf_taichi.analyses.windio_sections import file_section
    from ancf_taichi.geometry.windio_mesh import WindioMeshOptions, windio_mesh
    from ancf_taichi.materials.windio_layup import windio_skin

    bd, _ = blade
    out = {}
    for fill in ("none", "glass_uni"):
        mesh = windio_mesh(bd, WindioMeshOptions(sections=20, elements_around=24, te_filler=fill))
        skin = windio_skin(mesh, bd)
        out[fill] = [section_stiffness(mesh, skin, s) for s in (0.3, 0.85)]
    for k, s in enumerate((0.3, 0.85)):
        f = file_section(bd, out["none"][k]["s"])
        p0, p1 = (np.linalg.eigvalsh(np.asarray(out[x][k]["EI_root"])) for x in ("none", "glass_uni"))
        if s < 0.5:
            assert p1 == pytest.approx(p0, rel=1e-12)
        else:
            assert p0[1] / f["principal"][1] < 0.9
            assert 1.2 * p0[1] < p1[1] < 1.3 * f["principal"][1]
            assert p1[0] == pytest.approx(p0[0], rel=0.03)
    with pytest.raises(InputError, match="geometry.te_filler"):
        windio_skin(windio_mesh(bd, WindioMeshOptions(sections=4, elements_around=16, te_filler="unobtainium")), bd)
