"""The simple star formation scheme of Katz, Weinberg & Hernquist (1996, section 2.3), with
thermal supernova feedback (the seed's "Star formation, feedback... simple schemes").

Gas forms stars where it is Jeans unstable and converging,

    h / c > t_dyn = 1 / sqrt(4 pi G rho),   div v < 0,   n_H > n_min ,

at the rate ``d rho_* / dt = c_* rho / t_g`` with ``t_g = max(t_dyn, t_cool)``. Each solar mass
of stars returns ``E_SN N_SN`` erg of thermal energy to the gas, with ``N_SN`` the number of
stars above ``m_SN`` per unit stellar mass of a power-law IMF (Salpeter by default).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hydrotools.config import ConfigError, check_fields, fraction, non_negative, param, positive
from hydrotools.constants import G_NEWTON, M_SUN
from hydrotools.errors import InputError


def sn_per_mass(
    slope: float = 2.35, m_lo: float = 0.1, m_hi: float = 100.0, m_sn: float = 8.0
) -> float:
    """Stars above ``m_sn`` per solar mass formed for dN/dm ~ m^-slope on [m_lo, m_hi] [Msun^-1].

    N = int_{m_sn}^{m_hi} m^-s dm / int_{m_lo}^{m_hi} m^(1-s) dm  (closed forms; s != 1, 2).
    """
    if not (0 < m_lo < m_sn < m_hi) or slope in (1.0, 2.0):
        raise InputError(
            "IMF needs 0 < m_lo < m_sn < m_hi and slope not 1 or 2; "
            f"got slope {slope}, masses {m_lo}, {m_sn}, {m_hi}"
        )
    num = (m_hi ** (1 - slope) - m_sn ** (1 - slope)) / (1 - slope)
    den = (m_hi ** (2 - slope) - m_lo ** (2 - slope)) / (2 - slope)
    return num / den


@dataclasses.dataclass(frozen=True)
class Katz96SF:
    """Katz96 star formation parameters (their defaults), the ``katz96:`` config section.

    Parameters
    ----------
    c_star : float
        Star formation efficiency, in (0, 1] (0.1).
    n_H_min : float
        Density floor [cm^-3] (0.1, Katz96's physical density threshold).
    E_SN : float
        Energy per supernova [erg] (1e51).
    imf_slope, m_lo, m_hi, m_sn : float
        Power-law IMF (Salpeter 2.35 on 0.1-100 Msun, slope not 1 or 2) and the SN progenitor
        mass (8 Msun), with m_lo < m_sn < m_hi.
    convergent_flow : bool
        Require div v < 0 (Katz96's criterion; off for tests in static boxes, where div v is
        zero up to noise).
    """

    c_star: float = param(0.1, doc="star formation efficiency", check=fraction)
    n_H_min: float = param(0.1, unit="cm^-3", doc="density floor", check=non_negative)
    E_SN: float = param(1e51, unit="erg", doc="energy per supernova", check=positive)
    imf_slope: float = param(2.35, doc="IMF slope (dN/dm ~ m^-slope)", check=positive)
    m_lo: float = param(0.1, unit="Msun", doc="IMF lower mass", check=positive)
    m_hi: float = param(100.0, unit="Msun", doc="IMF upper mass", check=positive)
    m_sn: float = param(8.0, unit="Msun", doc="lowest SN progenitor mass", check=positive)
    convergent_flow: bool = param(True, doc="form stars only where div v < 0 (Katz96)")

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.m_lo < self.m_sn < self.m_hi:
            raise ConfigError(
                "m_sn",
                f"must lie between m_lo ({self.m_lo!r} Msun) and m_hi ({self.m_hi!r} Msun), "
                f"got {self.m_sn!r} Msun",
            )
        if self.imf_slope in (1.0, 2.0):
            raise ConfigError("imf_slope", "must not be 1 or 2 (the closed forms divide by 0)")

    @property
    def feedback_energy_per_mass(self) -> float:
        """Thermal SN energy per gram of stars formed, E_SN N_SN / Msun [erg g^-1]."""
        return self.E_SN * sn_per_mass(self.imf_slope, self.m_lo, self.m_hi, self.m_sn) / M_SUN

    def sfr_density(
        self,
        rho: np.ndarray,
        nH: np.ndarray,
        h: np.ndarray,
        c_sound: np.ndarray,
        div_v: np.ndarray,
        t_cool: np.ndarray,
    ) -> np.ndarray:
        """Star formation rate density d rho_*/dt [g cm^-3 s^-1] of gas elements.

        Parameters
        ----------
        rho : gas density [g cm^-3]; nH : hydrogen density [cm^-3]; h : smoothing length [cm];
        c_sound : sound speed [cm s^-1]; div_v : velocity divergence [s^-1];
        t_cool : cooling time [s] (inf where the gas does not cool). All broadcast together.
        """
        rho, nH, h, c, div_v, t_cool = np.broadcast_arrays(rho, nH, h, c_sound, div_v, t_cool)
        t_dyn = 1.0 / np.sqrt(4.0 * np.pi * G_NEWTON * rho)
        eligible = (
            (h / c > t_dyn) & ((div_v < 0) | (not self.convergent_flow)) & (nH > self.n_H_min)
        )
        t_g = np.maximum(t_dyn, t_cool)
        return np.where(eligible, self.c_star * rho / t_g, 0.0)
