"""Katz, Weinberg & Hernquist (1996, ApJS 105, 19) Tables 1 and 2 as numba functions of T.

Table 2 (recombination and collisional-ionisation coefficients, cm^3 s^-1) and the
coefficients of Table 1 (cooling rates, erg s^-1 cm^-3, written here *without* their density
factors, so in erg cm^3 s^-1: multiply by ``n_e n_X`` as the table says). T is in K;
``T_n = T / 10^n``. The same tables are reproduced in the seed's "Cooling" section.

Every function is a scalar ``numba.njit`` function; :func:`build_rate_table` tabulates all of
them on a fine uniform grid in log10 T, which is what the equilibrium solver interpolates.
"""

import numba
import numpy as np

_JIT = {"cache": True, "nogil": True, "fastmath": False}


@numba.njit(**_JIT)
def _ci_factor(T: float) -> float:
    """The collisional factor (1 + T_5^{1/2})^{-1} shared by Table 1 and 2 entries."""
    return 1.0 / (1.0 + np.sqrt(T / 1e5))


@numba.njit(**_JIT)
def _rec_factor(T: float) -> float:
    """The recombination factor T_3^{-0.2} (1 + T_6^{0.7})^{-1} of the H+ and He++ rates."""
    return (T / 1e3) ** -0.2 / (1.0 + (T / 1e6) ** 0.7)


# -- Table 2: rate coefficients [cm^3 s^-1] ----------------------------------------------------
@numba.njit(**_JIT)
def alpha_HII(T: float) -> float:
    """Recombination H+ -> H0, alpha_H+ = 8.4e-11 T^{-1/2} T_3^{-0.2} (1+T_6^{0.7})^{-1}."""
    return 8.4e-11 / np.sqrt(T) * _rec_factor(T)


@numba.njit(**_JIT)
def alpha_HeII(T: float) -> float:
    """Radiative recombination He+ -> He0, alpha_He+ = 1.5e-10 T^{-0.6353}."""
    return 1.5e-10 * T**-0.6353


@numba.njit(**_JIT)
def alpha_d(T: float) -> float:
    """Dielectronic recombination He+ -> He0, 1.9e-3 T^{-1.5} e^{-470000/T}(1+0.3e^{-94000/T})."""
    return 1.9e-3 * T**-1.5 * np.exp(-470000.0 / T) * (1.0 + 0.3 * np.exp(-94000.0 / T))


@numba.njit(**_JIT)
def alpha_HeIII(T: float) -> float:
    """Recombination He++ -> He+, alpha_He++ = 3.36e-10 T^{-1/2} T_3^{-0.2} (1+T_6^{0.7})^{-1}."""
    return 3.36e-10 / np.sqrt(T) * _rec_factor(T)


@numba.njit(**_JIT)
def gamma_eHI(T: float) -> float:
    """Collisional ionisation of H0, 5.85e-11 T^{1/2} e^{-157809.1/T} (1+T_5^{1/2})^{-1}."""
    return 5.85e-11 * np.sqrt(T) * np.exp(-157809.1 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def gamma_eHeI(T: float) -> float:
    """Collisional ionisation of He0, 2.38e-11 T^{1/2} e^{-285335.4/T} (1+T_5^{1/2})^{-1}."""
    return 2.38e-11 * np.sqrt(T) * np.exp(-285335.4 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def gamma_eHeII(T: float) -> float:
    """Collisional ionisation of He+, 5.68e-12 T^{1/2} e^{-631515.0/T} (1+T_5^{1/2})^{-1}."""
    return 5.68e-12 * np.sqrt(T) * np.exp(-631515.0 / T) * _ci_factor(T)


# -- Table 1: cooling coefficients [erg cm^3 s^-1], multiply by n_e n_X -----------------------
@numba.njit(**_JIT)
def excitation_HI(T: float) -> float:
    """Collisional excitation of H0: 7.50e-19 e^{-118348/T} (1+T_5^{1/2})^{-1} (x n_e n_H0)."""
    return 7.50e-19 * np.exp(-118348.0 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def excitation_HeII(T: float) -> float:
    """Collisional excitation of He+: 5.54e-17 T^{-0.397} e^{-473638/T} (1+T_5^{1/2})^{-1}."""
    return 5.54e-17 * T**-0.397 * np.exp(-473638.0 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def ionisation_HI(T: float) -> float:
    """Collisional ionisation of H0: 1.27e-21 T^{1/2} e^{-157809.1/T} (1+T_5^{1/2})^{-1}."""
    return 1.27e-21 * np.sqrt(T) * np.exp(-157809.1 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def ionisation_HeI(T: float) -> float:
    """Collisional ionisation of He0: 9.38e-22 T^{1/2} e^{-285335.4/T} (1+T_5^{1/2})^{-1}."""
    return 9.38e-22 * np.sqrt(T) * np.exp(-285335.4 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def ionisation_HeII(T: float) -> float:
    """Collisional ionisation of He+: 4.95e-22 T^{1/2} e^{-631515.0/T} (1+T_5^{1/2})^{-1}."""
    return 4.95e-22 * np.sqrt(T) * np.exp(-631515.0 / T) * _ci_factor(T)


@numba.njit(**_JIT)
def recombination_HII(T: float) -> float:
    """Recombination of H+: 8.70e-27 T^{1/2} T_3^{-0.2} (1+T_6^{0.7})^{-1} (x n_e n_H+)."""
    return 8.70e-27 * np.sqrt(T) * _rec_factor(T)


@numba.njit(**_JIT)
def recombination_HeII(T: float) -> float:
    """Recombination of He+: 1.55e-26 T^{0.3647} (x n_e n_He+)."""
    return 1.55e-26 * T**0.3647


@numba.njit(**_JIT)
def recombination_HeIII(T: float) -> float:
    """Recombination of He++: 3.48e-26 T^{1/2} T_3^{-0.2} (1+T_6^{0.7})^{-1} (x n_e n_He++)."""
    return 3.48e-26 * np.sqrt(T) * _rec_factor(T)


@numba.njit(**_JIT)
def dielectronic_HeII(T: float) -> float:
    """Dielectronic recombination of He+: 1.24e-13 T^{-1.5} e^{-470000/T}(1+0.3e^{-94000/T})."""
    return 1.24e-13 * T**-1.5 * np.exp(-470000.0 / T) * (1.0 + 0.3 * np.exp(-94000.0 / T))


@numba.njit(**_JIT)
def gaunt_ff(T: float) -> float:
    """Free-free Gaunt factor g_ff = 1.1 + 0.34 exp[-(5.5 - log10 T)^2 / 3]."""
    return 1.1 + 0.34 * np.exp(-((5.5 - np.log10(T)) ** 2) / 3.0)


@numba.njit(**_JIT)
def free_free(T: float) -> float:
    """Bremsstrahlung: 1.42e-27 g_ff T^{1/2} (x (n_H+ + n_He+ + 4 n_He++) n_e)."""
    return 1.42e-27 * gaunt_ff(T) * np.sqrt(T)


#: Column order of the rate table (one column per function above).
RATE_NAMES: tuple[str, ...] = (
    "alpha_HII",
    "alpha_HeII",
    "alpha_d",
    "alpha_HeIII",
    "gamma_eHI",
    "gamma_eHeI",
    "gamma_eHeII",
    "excitation_HI",
    "excitation_HeII",
    "ionisation_HI",
    "ionisation_HeI",
    "ionisation_HeII",
    "recombination_HII",
    "recombination_HeII",
    "recombination_HeIII",
    "dielectronic_HeII",
    "free_free",
)
(
    A_HII,
    A_HEII,
    A_D,
    A_HEIII,
    G_EHI,
    G_EHEI,
    G_EHEII,
    C_EXC_HI,
    C_EXC_HEII,
    C_ION_HI,
    C_ION_HEI,
    C_ION_HEII,
    C_REC_HII,
    C_REC_HEII,
    C_REC_HEIII,
    C_DIEL_HEII,
    C_FF,
) = range(len(RATE_NAMES))
N_RATES = len(RATE_NAMES)


@numba.njit(**_JIT)
def _fill_table(T: np.ndarray, out: np.ndarray) -> None:
    for i in range(T.size):
        t = T[i]
        out[i, A_HII] = alpha_HII(t)
        out[i, A_HEII] = alpha_HeII(t)
        out[i, A_D] = alpha_d(t)
        out[i, A_HEIII] = alpha_HeIII(t)
        out[i, G_EHI] = gamma_eHI(t)
        out[i, G_EHEI] = gamma_eHeI(t)
        out[i, G_EHEII] = gamma_eHeII(t)
        out[i, C_EXC_HI] = excitation_HI(t)
        out[i, C_EXC_HEII] = excitation_HeII(t)
        out[i, C_ION_HI] = ionisation_HI(t)
        out[i, C_ION_HEI] = ionisation_HeI(t)
        out[i, C_ION_HEII] = ionisation_HeII(t)
        out[i, C_REC_HII] = recombination_HII(t)
        out[i, C_REC_HEII] = recombination_HeII(t)
        out[i, C_REC_HEIII] = recombination_HeIII(t)
        out[i, C_DIEL_HEII] = dielectronic_HeII(t)
        out[i, C_FF] = free_free(t)


def build_rate_table(log_T_min: float, log_T_max: float, log_T_step: float) -> np.ndarray:
    """Tabulate every rate on a uniform grid in log10 T.

    Parameters
    ----------
    log_T_min, log_T_max : float
        Grid ends, log10 of K.
    log_T_step : float
        Spacing in dex; the grid has ``round((max - min) / step) + 1`` nodes.

    Returns
    -------
    numpy.ndarray, shape (n_T, N_RATES)
        Row ``i`` holds the rates at ``T = 10**(log_T_min + i * step)`` in the column order of
        :data:`RATE_NAMES` (cm^3 s^-1 for Table 2, erg cm^3 s^-1 for Table 1). Rows are
        contiguous so that one interpolation reads one cache line pair.
    """
    n = round((log_T_max - log_T_min) / log_T_step) + 1
    T = 10.0 ** np.linspace(log_T_min, log_T_max, n)
    out = np.empty((n, N_RATES))
    _fill_table(T, out)
    return out
