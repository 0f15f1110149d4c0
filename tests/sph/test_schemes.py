"""The scheme face: the registry, the thermal variable's conversions, the Courant step and
the per-particle state that other modules keep in ``Particles.extra``."""

import numpy as np
import pytest

from hydrotools.sph import schemes
from hydrotools.sph.config import SchemeConfig
from hydrotools.sph.kernels import KERNELS
from hydrotools.sph.particles import Particles, SPHParams
from hydrotools.sph.schemes import gadget2
from hydrotools.sph.step import courant_step


def test_registry_finds_the_scheme_of_the_parameters():
    assert schemes.of(SPHParams()) is gadget2
    assert SchemeConfig.name in schemes.SCHEMES


@pytest.mark.parametrize("formulation", ["entropy", "energy"])
def test_codes_follow_the_names(formulation):
    s = SchemeConfig(kernel="wendland_c2", viscosity="monaghan", formulation=formulation)
    assert s.kernel_code == KERNELS["wendland_c2"]
    assert s.viscosity_code == gadget2.MONAGHAN
    assert s.formulation_code == (gadget2.ENTROPY if formulation == "entropy" else gadget2.ENERGY)
    k = gadget2.constants(SPHParams(dim=2, gamma=1.4, scheme=s))
    assert (k.kernel, k.dim, k.viscosity, k.gamma) == (s.kernel_code, 2, s.viscosity_code, 1.4)


@pytest.mark.parametrize("formulation", ["entropy", "energy"])
def test_thermal_variable_conversions_invert_each_other(formulation):
    prm = SPHParams(gamma=5 / 3, scheme=SchemeConfig(formulation=formulation))
    rng = np.random.default_rng(1)
    rho = rng.uniform(0.1, 10.0, 50)
    u = rng.uniform(0.5, 2.0, 50)
    th = gadget2.thermal_from_energy(u, rho, prm)
    np.testing.assert_allclose(gadget2.internal_energy(th, rho, prm), u, rtol=1e-14)
    P = gadget2.pressure(th, rho, prm)
    np.testing.assert_allclose(P, (5 / 3 - 1) * rho * u, rtol=1e-14)
    np.testing.assert_allclose(gadget2.thermal_from_pressure(P, rho, prm), th, rtol=1e-14)
    np.testing.assert_allclose(gadget2.entropy(th, P, rho, prm), P / rho ** (5 / 3), rtol=1e-14)
    np.testing.assert_allclose(gadget2.sound_speed(P, rho, prm), np.sqrt(5 / 3 * P / rho))


def test_global_step_is_the_smallest_particle_step_of_the_coupled_gas():
    """min_i C (H_i / v_i) = C min_i (H_i / v_i) exactly (rounding is monotone), and decoupled
    winds limit no one's step."""
    rng = np.random.default_rng(2)
    n = 1000
    p = Particles(*(np.zeros((n, 3)),) * 2, np.ones(n), np.ones(n), rng.random(n), np.arange(n))
    p.v_sig = rng.uniform(0.5, 3.0, n)
    prm = SPHParams(scheme=SchemeConfig(courant=0.3))
    assert courant_step(p, prm) == 0.3 * np.min(p.H / p.v_sig)
    k = int(np.argmin(p.H / p.v_sig))
    p.extra["wind_until"] = np.where(np.arange(n) == k, 1.0, -np.inf)
    others = np.delete(p.H / p.v_sig, k)
    assert courant_step(p, prm) == 0.3 * np.min(others)


def test_reorder_keeps_the_extra_state_aligned():
    n = 7
    p = Particles(
        np.zeros((n, 3)), np.zeros((n, 3)), np.arange(n) + 1.0, np.ones(n), np.ones(n), np.arange(n)
    )
    p.extra["time_bin"] = np.arange(n) * 10
    p.extra["pair"] = np.arange(2 * n).reshape(n, 2)
    perm = np.array([6, 0, 3, 5])
    p.reorder(perm)
    np.testing.assert_array_equal(p.mass, perm + 1.0)
    np.testing.assert_array_equal(p.extra["time_bin"], perm * 10)
    np.testing.assert_array_equal(p.extra["pair"][:, 0], 2 * perm)
