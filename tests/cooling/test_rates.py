"""Katz96 Tables 1-2: each numba rate against a hand evaluation of the printed formula.

The hand evaluations below are the formulas of the seed's Table 1/2 typed out again in plain
Python (math module), term by term as printed; both sides are double precision evaluations of
the same expression in different operation orders, so they agree to a few ulp: rtol 1e-12.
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
