"""The IEA 15-MW windIO blade on its hub (docs/rotation.md, section 8): the steady state at rated speed is
stable, and the first flap mode stiffens as the file's beam says (Southwell coefficient of its mode)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("windIO")

from ancf_taichi.analyses.beam_reference import (blade_beam, cantilever_modes,  # noqa: E402
                                                 southwell_coefficient)

CASE = Path(__file__).resolve().parents[1] / "examples" / "cases" / "iea15_rotor.toml"


def test_southwell_coefficient_of_a_uniform_cantilever():
    """Rotating uniform Euler-Bernoulli cantilever, first mode: k = 1.1925 at zero hub radius (Wright et al.
    1982's table: (4.1373^2 - 3.5160^2) / 4 = 1.189 from lam = 2; 1.193 published), and the in-plane mode
    one less (spin softening)."""
    s = np.linspace(0.0, 1.0, 61)
    f, sh = cantilever_modes(s, lambda x: np.tile(np.diag([1.0, 4.0]), (np.size(x), 1, 1)), np.ones_like, 2)

    class Beam:
        s_nodes, shapes, mass_grid, mass_per_length = s, sh, s, np.ones_like(s)

    assert southwell_coefficient(Beam, 0) == pytest.approx(1.193, abs=2e-3)  # flap (u)
    assert southwell_coefficient(Beam, 1) == pytest.approx(0.193, abs=2e-3)  # in the rotor plane (v)


@pytest.mark.slow
def test_iea15_flap_stiffening_at_rated_speed_against_the_beam():
    from ancf_taichi.analyses.common import build_model
    from ancf_taichi.analyses.rotating import CorotatingSystem, rotating_modes, steady_state
    from ancf_taichi.config import Case
    from ancf_taichi.geometry.windio_blade import load_blade
    from ancf_taichi.rotor import Rotor

    case = Case.load(CASE)
    model, _ = build_model(case)
    system = CorotatingSystem(model, Rotor(case.rotor))
    f0, _, _ = rotating_modes(system, model.q0, 2)
    q, info = steady_state(system, steps=3)  # InputError if the tangent turned indefinite on the way
    assert info["positive_definite"]
    f, _, _ = rotating_modes(system, q, 2)
    beam = blade_beam(load_blade(case.geometry.file), n_modes=2)
    assert beam.labels[0] == "flap"
    k = southwell_coefficient(beam, 0, case.rotor.hub_radius)
    n = system.omega / (2.0 * math.pi)
    beam_ratio = math.sqrt(1.0 + k * n * n / beam.frequencies[0] ** 2)
    assert f0[0] == pytest.approx(beam.frequencies[0], rel=0.05)  # docs/windio.md: -1.9 % at 16 x 20
    assert f[0] / f0[0] - 1.0 == pytest.approx(beam_ratio - 1.0, abs=0.005)  # +4.8 % at rated
