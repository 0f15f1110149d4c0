"""Sedov-Taylor similarity solution: xi_0, shock radius, jump, energy and central behaviour."""

import numpy as np
import pytest

from hydrotools.errors import InputError
from hydrotools.exact import SedovSolution


def test_xi0_published_values():
    # REFERENCES.md: 1.15167 (gamma 5/3), about 1.033 (7/5); ODE at rtol 1e-11, trapezoid on
    # 6000 nodes: 1e-5 relative
    assert SedovSolution(gamma=5 / 3).xi0 == pytest.approx(1.15167, rel=1e-5)
    assert SedovSolution(gamma=1.4).xi0 == pytest.approx(1.033, rel=1e-3)


def test_shock_radius_and_jump():
    s = SedovSolution(E=1.0, rho=1.0, gamma=5 / 3)
    R = s.shock_radius(0.05)
    assert R == pytest.approx(0.34747, rel=1e-5)
    rho, v, P = s.profiles(np.array([R * (1 - 1e-9), R * (1 + 1e-9)]), 0.05)
    assert rho[0] == pytest.approx(4.0, rel=1e-6)  # (gamma+1)/(gamma-1)
    assert rho[1] == 1.0 and v[1] == 0.0
    D = 0.4 * R / 0.05
    assert v[0] == pytest.approx(2 / (8 / 3) * D, rel=1e-6)  # 2 D / (gamma+1)
    assert P[0] == pytest.approx(2 / (8 / 3) * D * D, rel=1e-6)


@pytest.mark.parametrize("gamma", [5 / 3, 1.4])
def test_profiles_hold_the_blast_energy(gamma):
    s = SedovSolution(E=2.5, rho=0.7, gamma=gamma)
    t = 0.3
    R = s.shock_radius(t)
    r = np.linspace(0, R * (1 - 1e-12), 200_001)
    rho, v, P = s.profiles(r, t)
    E = np.trapezoid((0.5 * rho * v * v + P / (gamma - 1)) * 4 * np.pi * r * r, r)
    # linear interpolation of the tabulated profiles + trapezoid: 1e-4
    assert E == pytest.approx(2.5, rel=1e-4)


def test_central_density_power_law():
    # near the centre rho ~ r^(3/(gamma-1)) (Sedov 1959): 4.5 for gamma = 5/3
    s = SedovSolution()
    R = s.shock_radius(1.0)
    r = R * np.array([2e-3, 4e-3])
    rho, _, _ = s.profiles(r, 1.0)
    slope = np.log(rho[1] / rho[0]) / np.log(2)
    assert slope == pytest.approx(4.5, rel=0.01)


def test_ambient_outside_and_bad_input():
    s = SedovSolution(P0=1e-6)
    rho, v, P = s.profiles(np.array([10.0]), 0.05)
    assert (rho[0], v[0], P[0]) == (1.0, 0.0, 1e-6)
    with pytest.raises(InputError):
        SedovSolution(E=-1)
    with pytest.raises(InputError):
        SedovSolution(gamma=1.0)
    with pytest.raises(InputError):
        s.profiles(np.array([0.1]), 0.0)
