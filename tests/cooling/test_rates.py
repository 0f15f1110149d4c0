"""Katz96 Tables 1-2: each numba rate against a hand evaluation of the printed formula, and
against the values GADGET-4's implementation of the same tables gives.

The hand evaluations below are the formulas of the seed's Table 1/2 typed out again in plain
Python (math module), term by term as printed; both sides are double precision evaluations of
the same expression in different operation orders, so they agree to a few ulp: rtol 1e-12.
Retyping can repeat a misreading of the table, so :data:`GADGET4` adds reference values from
an independent transcription: GADGET-4's own.
"""

import math

import numpy as np
import pytest

from hydrotools.cooling import rates

TEMPS = [30.0, 1e3, 8e3, 1.5e4, 1e5, 3e6, 1e8, 1e9]


def ci(T):
    return 1.0 / (1.0 + (T / 1e5) ** 0.5)


def rec(T):
    return (T / 1e3) ** -0.2 / (1.0 + (T / 1e6) ** 0.7)


HAND = {
    "alpha_HII": lambda T: 8.4e-11 * T**-0.5 * rec(T),
    "alpha_HeII": lambda T: 1.5e-10 * T**-0.6353,
    "alpha_d": lambda T: (
        1.9e-3 * T**-1.5 * math.exp(-470000.0 / T) * (1 + 0.3 * math.exp(-94000.0 / T))
    ),
    "alpha_HeIII": lambda T: 3.36e-10 * T**-0.5 * rec(T),
    "gamma_eHI": lambda T: 5.85e-11 * T**0.5 * math.exp(-157809.1 / T) * ci(T),
    "gamma_eHeI": lambda T: 2.38e-11 * T**0.5 * math.exp(-285335.4 / T) * ci(T),
    "gamma_eHeII": lambda T: 5.68e-12 * T**0.5 * math.exp(-631515.0 / T) * ci(T),
    "excitation_HI": lambda T: 7.50e-19 * math.exp(-118348.0 / T) * ci(T),
    "excitation_HeII": lambda T: 5.54e-17 * T**-0.397 * math.exp(-473638.0 / T) * ci(T),
    "ionisation_HI": lambda T: 1.27e-21 * T**0.5 * math.exp(-157809.1 / T) * ci(T),
    "ionisation_HeI": lambda T: 9.38e-22 * T**0.5 * math.exp(-285335.4 / T) * ci(T),
    "ionisation_HeII": lambda T: 4.95e-22 * T**0.5 * math.exp(-631515.0 / T) * ci(T),
    "recombination_HII": lambda T: 8.70e-27 * T**0.5 * rec(T),
    "recombination_HeII": lambda T: 1.55e-26 * T**0.3647,
    "recombination_HeIII": lambda T: 3.48e-26 * T**0.5 * rec(T),
    "dielectronic_HeII": lambda T: (
        1.24e-13 * T**-1.5 * math.exp(-470000.0 / T) * (1 + 0.3 * math.exp(-94000.0 / T))
    ),
    "free_free": lambda T: (
        1.42e-27 * (1.1 + 0.34 * math.exp(-((5.5 - math.log10(T)) ** 2) / 3.0)) * T**0.5
    ),
}


def test_every_table_entry_has_a_hand_evaluation():
    assert set(HAND) == set(rates.RATE_NAMES)


@pytest.mark.parametrize("name", rates.RATE_NAMES)
@pytest.mark.parametrize("T", TEMPS)
def test_rate_matches_hand_evaluation(name, T):
    got = getattr(rates, name)(T)
    want = HAND[name](T)
    if want == 0.0:  # exp underflow at the lowest T: both must underflow
        assert got == 0.0
    else:
        assert got == pytest.approx(want, rel=1e-12, abs=0)


def test_a_few_rates_by_pencil():
    # Worked by hand (calculator) from the printed formulas:
    # alpha_H+(1e4 K) = 8.4e-11 * 1e-2 * 10^-0.2 / (1 + 0.01^0.7) = 5.0249e-13 cm^3/s
    assert rates.alpha_HII(1e4) == pytest.approx(8.4e-13 * 10**-0.2 / (1 + 0.01**0.7), rel=1e-12)
    assert rates.alpha_HII(1e4) == pytest.approx(5.0249e-13, rel=1e-4)
    # g_ff(10^5.5 K) = 1.1 + 0.34 = 1.44 exactly at the peak of the Gaussian
    assert rates.gaunt_ff(10**5.5) == pytest.approx(1.44, rel=1e-14)


def test_rate_table_rows_are_the_functions_at_the_nodes():
    table = rates.build_rate_table(1.0, 9.0, 0.01)
    assert table.shape == (801, rates.N_RATES)
    T = 10.0 ** np.linspace(1.0, 9.0, 801)
    for k, name in enumerate(rates.RATE_NAMES):
        for i in (0, 300, 400, 800):
            assert table[i, k] == pytest.approx(getattr(rates, name)(T[i]), rel=1e-14, abs=0)


# GADGET-4 (Springel et al. 2021), src/cooling_sfr/cooling.cc: the rate coefficients of
# coolsfr::MakeRateTable() (RateT[i].AlphaHp ... GammaeHep, BetaH0, BetaHep, Betaff) and the
# cooling terms per n_e n_X of coolsfr::CoolingRate() (LambdaIonH0 = 2.18e-11 GammaeH0, ...,
# LambdaRecHp = 1.036e-16 T AlphaHp, ..., LambdaRecHepd = 6.526e-11 Alphad), evaluated at
# T = 1e5 and 1e6 K from the C expressions of GrGadget/Gadget4 commit 371f8a1 (the public
# GADGET-4 code) in double precision, rounded to 7 digits. Ours -> GADGET-4's name: value.
GADGET4 = {
    1e5: {
        "alpha_HII": 8.815958e-14,  # AlphaHp
        "alpha_HeII": 9.990593e-14,  # AlphaHep
        "alpha_d": 6.105144e-13,  # Alphad
        "alpha_HeIII": 3.526383e-13,  # AlphaHepp = 4 AlphaHp
        "gamma_eHI": 1.908841e-09,  # GammaeH0
        "gamma_eHeI": 2.169457e-10,  # GammaeHe0
        "gamma_eHeII": 1.624365e-12,  # GammaeHep
        "excitation_HI": 1.148292e-19,  # BetaH0
        "excitation_HeII": 2.514757e-21,  # BetaHep
        "ionisation_HI": 4.161272e-20,  # 2.18e-11 GammaeH0
        "ionisation_HeI": 8.547661e-21,  # 3.94e-11 GammaeHe0
        "ionisation_HeII": 1.416446e-22,  # 8.72e-11 GammaeHep
        "recombination_HII": 9.133333e-25,  # 1.036e-16 T AlphaHp
        "recombination_HeII": 1.035025e-24,  # 1.036e-16 T AlphaHep
        "recombination_HeIII": 3.653333e-24,  # 1.036e-16 T AlphaHepp
        "dielectronic_HeII": 3.984217e-23,  # 6.526e-11 Alphad
        "free_free": 6.388830e-25,  # Betaff
    },
    1e6: {
        "alpha_HII": 1.054992e-14,
        "alpha_HeII": 2.313616e-14,
        "alpha_d": 1.511794e-12,
        "alpha_HeIII": 4.219969e-14,
        "gamma_eHI": 1.200298e-08,
        "gamma_eHeI": 4.298593e-09,
        "gamma_eHeII": 7.256945e-10,
        "excitation_HI": 1.600783e-19,
        "excitation_HeII": 3.439381e-20,
        "ionisation_HI": 2.616650e-19,
        "ionisation_HeI": 1.693646e-19,
        "ionisation_HeII": 6.328056e-20,
        "recombination_HII": 1.092972e-24,
        "recombination_HeII": 2.396906e-24,
        "recombination_HeIII": 4.371888e-24,
        "dielectronic_HeII": 9.865966e-23,
        "free_free": 2.020326e-24,
    },
}
#: GADGET-4 writes the Table 1 ionisation and recombination coefficients as a threshold energy
#: (2.18e-11 erg, ...) or k_B-like factor (1.036e-16 erg/K) times the Table 2 rate; those
#: products differ from the printed Table 1 coefficients by their rounding, at most 0.42%
#: (2.18e-11 x 5.85e-11 = 1.2753e-21 against 1.27e-21 for H0)
PRODUCT_ROUNDING = 4.5e-3
PRODUCTS = {
    "ionisation_HI",
    "ionisation_HeI",
    "ionisation_HeII",
    "recombination_HII",
    "recombination_HeII",
    "recombination_HeIII",
    "dielectronic_HeII",
}


@pytest.mark.parametrize("T", sorted(GADGET4))
@pytest.mark.parametrize("name", rates.RATE_NAMES)
def test_rate_matches_gadget4(name, T):
    got = getattr(rates, name)(T)
    want = GADGET4[T][name]
    if name == "free_free":
        # GADGET-4's table uses 1.43e-27 (Cen 1992); Katz96 Table 1, and GADGET-4's own
        # T > Tmax branch, print 1.42e-27
        assert got == pytest.approx(want * 1.42 / 1.43, rel=1e-6)
    elif name in PRODUCTS:
        assert got == pytest.approx(want, rel=PRODUCT_ROUNDING)
    else:  # the same printed coefficients: equal to the 7 digits quoted
        assert got == pytest.approx(want, rel=1e-6)
