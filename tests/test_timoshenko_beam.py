"""The Timoshenko cross-check beam (analyses/timoshenko_beam.py): a uniform cantilever's tip under a
uniform load, q L^4 / (8 EI) + q L^2 / (2 GA), in both planes with a twist; its Euler-Bernoulli limit
against the analytic cantilever frequencies and against beam_reference.blade_beam on the IEA-15 file."""
import numpy as np
import pytest

from ancf_taichi.analyses.timoshenko_beam import timoshenko_gravity_tip, timoshenko_modes
from conftest import uniform_blade

BETA_L = np.array([1.875104069, 4.694091133, 7.854757438])


@pytest.mark.parametrize("twist", [0.0, 30.0])
def test_uniform_load_tip_with_shear(twist):
    EI_f, EI_e, GA_f, GA_e, m, L, g = 1.0e6, 9.0e6, 2.0e5, 5.0e5, 2.0, 20.0, 9.81
    b = uniform_blade(EI_f, EI_e, GA_f, GA_e, m, L, twist_deg=twist)
    q = m * g
    th = np.radians(twist)
    for k, (EI, GA) in enumerate(((EI_f, GA_f), (EI_e, GA_e))):
        # load along the section axis k, turned into the root frame (x_s = (cos, -sin), y_s = (sin, cos))
        d = np.array([np.cos(th), -np.sin(th)]) if k == 0 else np.array([np.sin(th), np.cos(th)])
        tip = timoshenko_gravity_tip(b, np.append(g * d, 0.0), n_elements=400)
        exact = q * L ** 4 / (8 * EI) + q * L ** 2 / (2 * GA)
        assert tip @ d == pytest.approx(exact, rel=1e-4)
        assert abs(tip @ np.array([-d[1], d[0]])) < 1e-6 * exact
        stiff = timoshenko_gravity_tip(b, np.append(g * d, 0.0), n_elements=400, shear=False)
        assert stiff @ d == pytest.approx(q * L ** 4 / (8 * EI), rel=5e-4)


def test_euler_bernoulli_limit_frequencies():
    EI, m, L = 1.0e6, 2.0, 20.0
    b = uniform_blade(EI, 16 * EI, 1.0, 1.0, m, L)
    f, lab = timoshenko_modes(b, n_elements=400, n_modes=3, shear=False)
    exact = BETA_L ** 2 / (2 * np.pi) * np.sqrt(EI / (m * L ** 4))
    np.testing.assert_allclose(f[[0, 2]], exact[:2], rtol=2e-4)
    assert lab[0] == "flap" and lab[1] == "edge"
    fs, _ = timoshenko_modes(uniform_blade(EI, 16 * EI, 3.0e5, 3.0e5, m, L), n_elements=400, n_modes=1)
    assert fs[0] < f[0] * 0.999


def test_iea15_limit_matches_blade_beam():
    pytest.importorskip("windIO")
    from ancf_taichi.analyses.beam_reference import blade_beam
    from ancf_taichi.geometry.windio_blade import load_blade

    bd = load_blade("IEA-15-240-RWT")
    f_eb = blade_beam(bd).frequencies
    f_lim, _ = timoshenko_modes(bd, n_elements=240, shear=False)
    np.testing.assert_allclose(f_lim, f_eb, rtol=2e-3)
    f_sh, lab = timoshenko_modes(bd, n_elements=240)
    assert np.all(f_sh < f_lim) and lab[:4] == ["flap", "edge", "flap", "edge"]
