"""The plate case of benchmarks/exudyn_plate.py (issue 6) on the ancf_taichi side alone: no Exudyn, no
timing. The steel cantilever plate 10 m x 1 m x 0.05 m under gravity against Euler-Bernoulli statics,
and the benchmark's own references (closed forms, elastica, modal sum) against each other.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import exudyn_plate as xp  # noqa: E402


def test_references_consistent():
    st = xp.analytic_static()
    EI, mu, q = xp.beam_props()
    assert st["euler_bernoulli"] == pytest.approx(-q * xp.LENGTH**4 / (8 * EI), rel=1e-12)
    assert st["euler_bernoulli"] == pytest.approx(-2.20024, abs=1e-4)
    # the elastica under this dead load (q L^3 / EI = 1.76) is a few per cent below the linear value
    assert 0.95 < st["elastica_inextensible"] / st["euler_bernoulli"] < 0.99
    # the modal sum of the suddenly applied load: starts at rest, time average is the static deflection
    t = np.linspace(0.0, 2000.0, 200001)
    z = xp.analytic_linear_history(t)
    assert z[0] == 0.0
    assert z.mean() == pytest.approx(st["euler_bernoulli"], rel=2e-3)
    assert xp.first_frequency_hz() == pytest.approx(0.41776, rel=1e-4)


def test_peak_period_of_a_cosine():
    t = np.arange(0.0, 3.0 + 1e-12, 1e-3)
    z = -1.0 + np.cos(2 * np.pi * t / 2.4)
    p = xp.peak_period(t, z)
    assert p["t_peak"] == pytest.approx(1.2, abs=1e-6)
    assert p["z_peak"] == pytest.approx(-2.0, abs=1e-6)
    assert p["period"] == pytest.approx(2.4, abs=1e-6)
    assert p["mean"] == pytest.approx(-1.0, abs=1e-6)


@pytest.mark.usefixtures("taichi_runtime")
def test_plate_case_linear_static_against_euler_bernoulli():
    """8 x 1 elements, Gauss 5 x 5 as in the benchmark: mass exact, the linear tip deflection between the
    wide-plate value E-B (1 - nu^2) and the beam value, within 2 % of the beam (b = 1 m on L = 10 m: the
    clamp restrains the anticlastic curvature only near the root)."""
    from ancf_taichi.config import LoadsConfig, MaterialConfig
    from ancf_taichi.geometry.plate import plate_mesh
    from ancf_taichi.model import Model
    from ancf_taichi.solvers.static import solve_static

    mat = MaterialConfig(E=xp.E_MOD, nu=xp.NU, rho=xp.RHO, thickness=xp.THICK)
    m = Model(plate_mesh(xp.LENGTH, xp.WIDTH, 8, 1), mat, LoadsConfig(gravity=(0.0, 0.0, -xp.GRAV)), gauss=5)
    assert m.total_mass == pytest.approx(xp.RHO * xp.THICK * xp.LENGTH * xp.WIDTH, rel=1e-12)
    st = xp.analytic_static()
    w = m.displacement("tip_mid", solve_static(m, linear=True).q)[2]
    assert st["euler_bernoulli"] < w < st["plate_bending_1_minus_nu2"]
    assert w / st["euler_bernoulli"] == pytest.approx(1.0, abs=0.02)
