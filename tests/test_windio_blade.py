"""windIO blades: loading and validation with windio's own schema, the blade description, and the cross-check
beam built from the file's sectional 6x6 properties (against the analytic cantilever and the published
values of the IEA 15-MW blade)."""
from __future__ import annotations

import copy

import numpy as np
import pytest

windIO = pytest.importorskip("windIO", reason="windio not installed (pip install 'ancf_taichi[windio]')")

from ancf_taichi.analyses.beam_reference import PUBLISHED, blade_beam, cantilever_modes  # noqa: E402
from ancf_taichi.errors import InputError  # noqa: E402
from ancf_taichi.geometry.windio_blade import blade_description, load_turbine, resolve_turbine_file  # noqa: E402
from conftest import uniform_blade  # noqa: E402

# beta_n L of a clamped-free Euler-Bernoulli beam (roots of cos x cosh x = -1)
BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382])


def analytic(EI, m, L):
    return BETA_L**2 / (2 * np.pi) * np.sqrt(EI / (m * L**4))


@pytest.fixture(scope="module")
def iea15():
    data = load_turbine("IEA-15-240-RWT")
    return data, blade_description(data, "IEA-15-240-RWT")


def test_uniform_cantilever_against_analytic():
    L, EI, m = 10.0, 2.0e6, 3.0
    f, _ = cantilever_modes(np.linspace(0, L, 17), lambda s: np.full((len(s), 1, 1), EI),
                            lambda s: np.full(len(s), m), 3)
    np.testing.assert_allclose(f, analytic(EI, m, L), rtol=5e-5)


@pytest.mark.parametrize("twist", [0.0, 30.0])
def test_twisted_uniform_beam_keeps_both_planes(twist):
    """A constant twist only turns the principal axes: flap and edge stay the analytic frequencies."""
    EI_f, EI_e, m, L = 1.0e6, 9.0e6, 2.0, 20.0
    r = blade_beam(uniform_blade(EI_f, EI_e, m=m, L=L, twist_deg=twist), n_elements=20, n_modes=4)
    fa, ea = analytic(EI_f, m, L), analytic(EI_e, m, L)
    np.testing.assert_allclose(r.frequencies, np.sort(np.concatenate([fa, ea]))[:4], rtol=1e-4)
    if twist == 0.0:
        assert r.labels[0] == "flap" and r.first("edge") == pytest.approx(ea[0], rel=1e-4)


def test_load_by_name_and_description(iea15):
    data, b = iea15
    assert resolve_turbine_file("IEA-15-240-RWT").name == "IEA-15-240-RWT.yaml"
    assert b.reference_axis[-1, 2] == pytest.approx(117.0)           # z of the tip, m
    assert b.reference_axis[-1, 0] == pytest.approx(-4.0)            # prebend (x to the suction side), m
    assert 117.0 < b.length < 117.5
    assert len(b.webs) == 2 and len(b.layers) == 18
    carbon = b.materials["CarbonUD"]
    assert carbon.orthotropic and carbon.E[0] == pytest.approx(114.5e9)
    spar = next(ly for ly in b.layers if ly.name == "Spar_Cap_SS")
    assert spar.material == "CarbonUD" and spar.start_nd_arc is not None and spar.thickness(0.5) > 0
    names = [a.name for a in b.airfoils]
    assert names[0] == "circular" and "FFA-W3-211" in names
    assert b.airfoils[0].x.size == b.airfoils[0].y.size > 10
    assert b.elastic is not None and b.elastic.stiffness.shape[1:] == (6, 6)
    np.testing.assert_allclose(b.elastic.stiffness, np.swapaxes(b.elastic.stiffness, 1, 2))


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(InputError, match="does not exist") as exc:
        load_turbine(tmp_path / "nope.yaml")
    assert "\n" not in str(exc.value)
    with pytest.raises(InputError, match="IEA-15-240-RWT"):
        load_turbine("IEA-99-RWT")


def test_schema_failure_is_one_line(tmp_path):
    # a copy of the shipped file with the blade's chord values (the line after the first "chord:") broken
    lines = resolve_turbine_file("IEA-15-240-RWT").read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.strip() == "chord:")
    j = next(k for k in range(i + 1, i + 4) if lines[k].strip().startswith("values:"))
    lines[j] = lines[j][: lines[j].index("values:")] + "values: wide"
    path = tmp_path / "broken.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as exc:
        load_turbine(path)
    msg = str(exc.value)
    assert "\n" not in msg and "fails the windIO schema" in msg
    assert "chord" in msg and "'wide'" in msg                      # the field's path and windio's message


def test_blade_without_structure(iea15):
    data, _ = iea15
    bare = copy.deepcopy(data)
    del bare["components"]["blade"]["structure"]
    with pytest.raises(InputError, match="no internal structure"):
        blade_description(bare, "bare")
    bad = copy.deepcopy(data)
    bad["components"]["blade"]["structure"]["layers"][2]["material"] = "unobtainium"
    with pytest.raises(InputError, match="unobtainium"):
        blade_description(bad, "bad")


def test_iea15_beam_converges_and_against_published(iea15):
    _, b = iea15
    coarse, fine = blade_beam(b, 40), blade_beam(b, 80)
    for label in ("flap", "edge"):
        assert abs(coarse.first(label) / fine.first(label) - 1) < 1e-4
    pub = PUBLISHED["IEA-15-240-RWT"]
    # the shipped file is a later version than the 2020 report ("taped chord tip design", 2.7 % heavier):
    # docs/windio.md gives the numbers; these bounds say how far from the report the later blade is
    assert fine.mass == pytest.approx(pub["mass"], rel=0.03)
    assert fine.first("flap") == pytest.approx(pub["flap"], rel=0.10)
    assert fine.first("edge") == pytest.approx(pub["edge"], rel=0.15)
    assert fine.labels[0] == "flap" and fine.first("flap") < fine.first("edge")
