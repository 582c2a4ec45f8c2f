"""``[geometry] kind = "windio"`` cases: input checks, the isotropic fallback, and the modes of a modest
IEA 15-MW model against the cross-check beam of the file's own 6x6 properties."""
import copy
import logging

import numpy as np
import pytest

pytest.importorskip("windIO")

from ancf_taichi.config import Case, GeometryConfig
from ancf_taichi.errors import InputError
from ancf_taichi.geometry.windio_blade import blade_description, load_turbine

log = logging.getLogger(__name__)

BASE = {"kind": "windio", "file": "IEA-15-240-RWT", "sections": 6, "elements_around": 20}


@pytest.mark.parametrize("change, words", [
    ({"file": None}, "needs geometry.file"),
    ({"file": "no_such_turbine.yaml"}, "does not exist"),
    ({"sections": 1}, "geometry.sections"),
    ({"elements_around": 2}, "geometry.elements_around"),
    ({"thickness_at": "edge"}, "geometry.thickness_at"),
    ({"te_min_width": 0.5}, "geometry.te_min_width"),
    ({"webs": "yes"}, "geometry.webs"),
    ({"layup": "x"}, "do not apply to kind = 'windio'"),
])
def test_bad_windio_geometry_is_one_line(change, words):
    with pytest.raises(InputError) as err:
        GeometryConfig(**{**BASE, **change})
    msg = str(err.value)
    assert words in msg and "\n" not in msg


def test_no_internal_structure_needs_the_fallback():
    from ancf_taichi.geometry.windio_mesh import WindioMeshOptions, windio_mesh

    turbine = copy.deepcopy(load_turbine("IEA-15-240-RWT"))
    del turbine["components"]["blade"]["structure"]["layers"]
    with pytest.raises(InputError, match="no internal structure.*isotropic_fallback"):
        blade_description(turbine, "stripped")
    bd = blade_description(turbine, "stripped", require_structure=False)
    m = windio_mesh(bd, WindioMeshOptions(sections=4, elements_around=12))
    assert m.info["webs"] == {}  # web layers went with the structure
    assert m.info["keypoints"].per_interval.sum() == 12  # no region boundaries: one interval


def test_unknown_material_is_named():
    turbine = copy.deepcopy(load_turbine("IEA-15-240-RWT"))
    turbine["components"]["blade"]["structure"]["layers"][2]["material"] = "unobtainium"
    with pytest.raises(InputError, match="unobtainium"):
        blade_description(turbine, "edited")


def test_modes_of_a_small_iea15_model_against_the_beam(tmp_path):
    """First flap and edge frequencies of a modest (30 x 24) model within 5 % of the Euler-Bernoulli beam
    of the file's 6x6 properties (beam_reference.py, not the shell model); the mass within 2 % of the
    file's. Labels from the tip motion."""
    from ancf_taichi.analyses.modes import run_modes

    case = Case.from_dict({"geometry": {**BASE, "sections": 30, "elements_around": 24},
                           "solver": {"kind": "modes", "n_modes": 4},
                           "output": {"dir": str(tmp_path), "plots": False, "vtk": False}})
    s = run_modes(case)
    cmp = s["beam_comparison"]
    log.info("modes %s Hz, labels %s, beam %s", np.round(s["frequencies_hz"], 4),
             [lab["label"] for lab in s["mode_labels"]], cmp["beam"])
    assert [lab["label"] for lab in s["mode_labels"][:2]] == ["flap", "edge"]
    assert abs(cmp["relative"]["flap"]) < 0.05 and abs(cmp["relative"]["edge"]) < 0.05
    from ancf_taichi.geometry.windio_blade import load_blade

    ep = load_blade("IEA-15-240-RWT").elastic
    file_mass = float(np.trapezoid(ep.mass, ep.inertia_grid * load_blade("IEA-15-240-RWT").length))
    assert s["mass"] == pytest.approx(file_mass, rel=0.02)
