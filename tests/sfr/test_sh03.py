"""SH03 quasi-static model: threshold, continuity, limits, and GADGET-4's own SFRs."""

import numpy as np
import pytest

from hydrotools.constants import K_BOLTZMANN, M_PROTON, M_SUN, YEAR
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.errors import InputError
from hydrotools.sfr import SH03Model, SH03Params
from hydrotools.sfr.sh03 import cold_fraction, effective_eos_dataset, mu_ionised, mu_neutral
from tests.shared_data import shared_file


@pytest.fixture(scope="module")
def sh03():
    return SH03Model()


def test_mean_molecular_weights_and_energies():
    # REFERENCES.md: fully ionised 0.588235, neutral 1.219512 for X = 0.76
    assert mu_ionised(0.76) == pytest.approx(0.588235, rel=1e-6)
    assert mu_neutral(0.76) == pytest.approx(1.219512, rel=1e-6)
    p = SH03Model()
    assert p.u_SN == pytest.approx(1.5 * K_BOLTZMANN * 1e8 / (0.5882353 * M_PROTON), rel=1e-6)
    assert p.u_c == pytest.approx(1.5 * K_BOLTZMANN * 1e3 / (1.2195122 * M_PROTON), rel=1e-6)


def test_x_th_is_about_0p9(sh03):
    p = sh03
    assert p.x_th == pytest.approx(1 + 1001 * (p.u_c - p.u_4) / p.u_SN, rel=1e-14)
    assert 0.89 < p.x_th < 0.92


@pytest.mark.parametrize("y", [1e-8, 1e-3, 0.5, 1.0, 7.0, 1e4, 1e10])
def test_cold_fraction_solves_the_quadratic(y):
    x = cold_fraction(y)
    # y (1 - x)^2 = x (1 - x computed from x loses ~eps/(1-x): 1e-11 at y = 1e10), and the
    # closed form of SH03 eq. 18 where that form is itself well conditioned
    assert y * (1 - x) ** 2 == pytest.approx(x, rel=1e-9)
    if 1e-3 <= y <= 1e4:
        assert x == pytest.approx(1 + 1 / (2 * y) - np.sqrt(1 / y + 1 / (4 * y * y)), rel=1e-9)
    assert cold_fraction(0.0) == 0.0 and cold_fraction(-1.0) == 0.0


def test_single_phase_below_threshold(sh03):
    rho = sh03.rho_th * np.array([1e-4, 0.1, 0.999])
    e = sh03.evaluate(rho)
    assert np.all(e["x_cold"] == 0) and np.all(e["sfr_per_mass"] == 0)
    np.testing.assert_allclose(e["u_eff"], sh03.u_4, rtol=1e-14)
    np.testing.assert_allclose(e["T_eff"], 1e4, rtol=1e-12)


def test_jump_to_x_th_with_continuous_pressure(sh03):
    lo, hi = sh03.evaluate(sh03.rho_th * np.array([1 - 1e-9, 1 + 1e-9]))["P_eff"]
    e = sh03.evaluate(sh03.rho_th * (1 + 1e-9))
    # the threshold is solved to 1e-13; the step of 2e-9 in rho moves P by ~4e-9
    assert float(e["x_cold"]) == pytest.approx(sh03.x_th, rel=1e-6)
    assert float(e["u_eff"]) == pytest.approx(sh03.u_4, rel=1e-6)
    assert hi == pytest.approx(lo, rel=1e-6)


def test_x_tends_to_one_and_eos_is_stiff(sh03):
    rho = sh03.rho_th * np.logspace(0.001, 5, 400)
    e = sh03.evaluate(rho)
    assert e["x_cold"][-1] > 0.99
    slope = np.gradient(np.log(e["P_eff"]), np.log(rho))
    # stiffer than isothermal over three decades above threshold (2.2 at threshold, 1.1 at
    # 1e3 rho_th); beyond that u_h saturates at u_SN (A -> 1) and the EOS softens
    assert np.all(slope[rho < 1e3 * sh03.rho_th] > 1.0)
    assert slope[0] > 2.0


def test_scalings_of_t_star_and_A(sh03):
    rho = sh03.rho_th * np.array([2.0, 8.0])
    e = sh03.evaluate(rho)
    assert e["t_star"][0] / e["t_star"][1] == pytest.approx(2.0, rel=1e-12)  # (4)^(1/2)
    assert e["A"][0] / e["A"][1] == pytest.approx(4**0.8, rel=1e-12)
    np.testing.assert_allclose(e["sfr_per_mass"], (1 - 0.1) * e["x_cold"] / e["t_star"], rtol=1e-12)
    np.testing.assert_allclose(e["u_hot"], sh03.u_SN / (1 + e["A"]) + sh03.u_c, rtol=1e-14)


def test_threshold_satisfies_eq23_and_moves_with_the_parameters(sh03):
    def eq23(model):
        p, m = model.params, model
        u_h = m.u_SN / (1 + p.A0) + m.u_c
        lam = model._lambda_over_rho2(model.rho_th, u_h)
        return (
            m.x_th
            / (1 - m.x_th) ** 2
            * (p.beta * m.u_SN - (1 - p.beta) * m.u_c)
            / (p.t0_star * YEAR * lam)
        )

    assert sh03.rho_th == pytest.approx(eq23(sh03), rel=1e-12)
    for change in ({"t0_star": 4.2e9}, {"beta": 0.2}, {"A0": 3000.0}, {"T_SN": 5e7}):
        other = SH03Model(SH03Params(**change))
        assert other.rho_th == pytest.approx(eq23(other), rel=1e-12)
        assert abs(other.rho_th / sh03.rho_th - 1) > 0.05, change
    # t0* enters only as 1/t0*: doubling it halves rho_th (Lambda/rho^2 barely depends on rho)
    assert SH03Model(SH03Params(t0_star=4.2e9)).rho_th == pytest.approx(sh03.rho_th / 2, rel=1e-3)


def test_threshold_near_sh03_value(sh03):
    # SH03 quote n_th ~ 0.13 cm^-3 for their defaults (t0* = 2.1 Gyr)
    assert sh03.nH_th == pytest.approx(0.13, rel=0.05)


def test_against_gadget4_star_formation_rates():
    """GADGET-4 (226f62e) SH03 run: per-particle SFR of its 1262 gas particles."""
    import h5py

    path = shared_file("gadget4_sf_box_1Gyr.hdf5")
    with h5py.File(path) as f:
        g = f["PartType0"]
        rho = g["Density"][:].astype(float) * g["Density"].attrs["to_cgs"]
        mass = g["Masses"][:].astype(float) * g["Masses"].attrs["to_cgs"]
        sfr = g["StarFormationRate"][:].astype(float)  # Msun / yr
        t0 = float(f["Parameters"].attrs["MaxSfrTimescale"]) * 3.085678e21 / 1e5 / YEAR
    model = SH03Model(SH03Params(t0_star=t0), CoolingModel(0.76, uvb_from_name("treecool"), 0.0))
    ours = model.evaluate(rho)["sfr_per_mass"] * mass / M_SUN
    # the snapshot README: n_H = 1.84 cm^-3 is 10x GADGET's threshold
    assert model.nH_th == pytest.approx(0.184, rel=0.03)
    # same equations, different cooling-code details and float32 storage: 1% per particle
    # (0.5% seen)
    np.testing.assert_allclose(ours, sfr, rtol=0.01)


def test_dataset_has_units_and_threshold(sh03):
    ds = effective_eos_dataset(sh03, np.logspace(-3, 4, 50))
    for name, var in {**ds.coords, **ds.data_vars}.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    assert ds.attrs["n_H_threshold"] == pytest.approx(sh03.nH_th)
    assert ds["rho"].dims == ("n_H",)
    assert "ionised" in ds.attrs["mu_note"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"beta": 1.0}, r"beta: must lie in \(0, 1\)"),
        ({"beta": 0.0}, r"beta: must lie in \(0, 1\)"),
        ({"t0_star": -1.0}, "t0_star: must be > 0"),
        ({"t0_star": float("inf")}, "t0_star: must be finite"),
        ({"T_SN": 0.0}, "T_SN: must be > 0"),
        ({"T_cold": 2e8}, "T_cold: must be below T_SN"),
        ({"A0": float("nan")}, "A0: must be finite"),
        ({"wind_chi": 1.5}, r"wind_chi: must lie in \(0, 1\]"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(InputError, match=match):
        SH03Params(**kwargs)


@pytest.mark.parametrize("rho", [0.0, -1e-24, float("nan")])
def test_bad_densities(sh03, rho):
    with pytest.raises(InputError, match="rho must be finite and > 0"):
        sh03.evaluate(rho)


def test_density_scalings_and_relaxation():
    """t* and A (SH03 eqs. 19, 21) written once, and the relaxation of u towards u_eff."""
    import math

    from hydrotools.sfr.sh03 import density_scalings, relaxed_energy

    root, A = density_scalings(4e-24, 1e-24, 1000.0)
    assert root == 2.0 and A == pytest.approx(1000.0 * 4**-0.8, rel=1e-15)
    # tau = t* (1 - x) / (x beta (1 + A)) = 1e15 * 0.5 / (0.5 * 0.1 * 10) = 1e15 s
    got = relaxed_energy(3.0, 1e15, 0.5, 1.0, 1e15, 9.0, 0.1)
    assert got == pytest.approx(1.0 + 2.0 * math.exp(-1.0), rel=1e-15)
    assert relaxed_energy(3.0, 0.0, 0.5, 1.0, 1e15, 9.0, 0.1) == 3.0
    assert relaxed_energy(3.0, 1e10, 0.0, 1.0, 1e15, 9.0, 0.1) == 1.0  # x = 0: at once
