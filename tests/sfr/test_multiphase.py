"""The time-dependent two-phase equations relax to the quasi-static SH03 solution."""

import numpy as np
import pytest

from hydrotools.errors import ConvergenceError, InputError
from hydrotools.sfr import SH03Model
from hydrotools.sfr.multiphase import evolve_multiphase


@pytest.fixture(scope="module")
def sh03():
    return SH03Model()


def relax_time(model, nH):
    """t* / (1 + A beta): the rate at which cold gas is turned over (star formation and
    evaporation) -- the parcel's relaxation time."""
    rho = nH * 1.6726e-24 / 0.76
    e = model.evaluate(rho)
    return float(e["t_star"] / (1 + e["A"] * model.params.beta))


@pytest.mark.parametrize(
    ("nH", "T_hot0", "x0"), [(0.5, 1e6, 0.0), (0.5, 1e4, 0.0), (0.5, 1e7, 0.6), (0.5, 1e6, 0.97)]
)
def test_relaxes_to_quasi_static_within_1_percent(sh03, nH, T_hot0, x0):
    ds = evolve_multiphase(sh03, nH, 1e9, T_hot0=T_hot0, x0=x0)
    late = ds["time"].values > 5 * relax_time(sh03, nH)
    assert late.sum() > 50
    ex = np.abs(ds["x_cold"].values[late] / ds["x_cold_qs"].values[late] - 1)
    eu = np.abs(ds["u_eff"].values[late] / ds["u_eff_qs"].values[late] - 1)
    assert ex.max() < 0.01 and eu.max() < 0.01, (ex.max(), eu.max())


@pytest.mark.parametrize("nH", [1.0, 3.0, 10.0])
def test_denser_gas_relaxes_up_to_the_depletion_term(sh03, nH):
    """The quasi-static solution neglects the depletion of gas by star formation; the hot
    phase then lags by ~ (1-x)(1-beta) x / (beta (1+A)) (0.6% at n_H = 1, 2% at 10)."""
    ds = evolve_multiphase(sh03, nH, 1e9)
    late = ds["time"].values > 5 * relax_time(sh03, nH)
    e = sh03.evaluate(ds["rho_cold"].values[late] + ds["rho_hot"].values[late])
    x, A, beta = e["x_cold"], e["A"], 0.1
    depletion = (1 - x) * (1 - beta) * x / (beta * (1 + A))
    ex = np.abs(ds["x_cold"].values[late] / ds["x_cold_qs"].values[late] - 1)
    eu = np.abs(ds["u_eff"].values[late] / ds["u_eff_qs"].values[late] - 1)
    assert np.all(ex < 0.005)
    assert np.all(eu < 0.005 + 2 * depletion), (eu.max(), depletion.max())


def test_mass_is_conserved_and_cold_energy_constant(sh03):
    ds = evolve_multiphase(sh03, 1.0, 2e9, x0=0.3)
    total = ds["rho_cold"] + ds["rho_hot"] + ds["rho_star"]
    # the equations conserve gas + stars exactly; Radau at rtol 1e-8 keeps it to ~1e-12
    np.testing.assert_allclose(total.values, total.values[0], rtol=1e-10)
    np.testing.assert_allclose(ds["u_cold"].values, sh03.u_c, rtol=1e-8)


def test_stars_follow_the_integrated_rate(sh03):
    ds = evolve_multiphase(sh03, 0.5, 2e9, n_output=800)
    t = ds["time"].values * 3.15576e7
    late = ds["time"].values > 5 * relax_time(sh03, 0.5)
    rho_gas = (ds["rho_cold"] + ds["rho_hot"]).values
    rate_qs = ds["sfr_per_mass_qs"].values / 3.15576e7 * rho_gas
    i0 = int(np.argmax(late))
    integral = np.trapezoid(rate_qs[i0:], t[i0:])
    formed = ds["rho_star"].values[-1] - ds["rho_star"].values[i0]
    # quasi-static SFR within 0.2% of the parcel's (x to 0.1%); trapezoid error on 800
    # log-spaced outputs ~1e-5
    assert formed == pytest.approx(integral, rel=0.01)
    assert formed > 0.2 * rho_gas[0]  # a real amount of gas was turned into stars


def test_bad_input(sh03):
    with pytest.raises(InputError, match="nH must be finite and > 0"):
        evolve_multiphase(sh03, -1.0, 1e9)
    with pytest.raises(InputError, match="x0 must lie in"):
        evolve_multiphase(sh03, 1.0, 1e9, x0=1.0)
    with pytest.raises(ConvergenceError, match="more than 10 evaluations"):
        evolve_multiphase(sh03, 1.0, 1e9, max_evaluations=10)
