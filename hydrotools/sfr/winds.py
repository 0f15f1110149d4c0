"""SH03 kinetic winds (SH03 section 4.1).

The wind carries a mass flux eta times the star formation rate and a fraction chi of the SN
energy: (1/2) eta rho_dot* v_w^2 = chi epsilon_SN rho_dot*, with epsilon_SN = beta u_SN /
(1 - beta) the SN energy per unit mass of stars formed, so

    v_w = sqrt(2 chi epsilon_SN / eta) = sqrt(2 beta chi u_SN / (eta (1 - beta))) .

With SH03's beta = 0.1 and T_SN = 1e8 K (u_SN = 2.11e16 erg/g), eta = 2 and chi = 0.25 give the
242 km/s of the seed's Figure 7 caption; chi = 1 doubles it.
"""

from __future__ import annotations

import math

import numpy as np

from hydrotools.sfr.sh03 import SH03Model


def wind_speed(model: SH03Model) -> float:
    """SH03 wind launch speed [cm s^-1] for the model's ``wind_eta`` and ``wind_chi``."""
    p = model.params
    return math.sqrt(2.0 * p.wind_chi * model.epsilon_SN / p.wind_eta)


def wind_launch_probability(eta: float, sf_fraction: np.ndarray) -> np.ndarray:
    """Probability that a star-forming gas particle joins the wind during a step.

    SH03 eq. 29: p_w = 1 - exp(-eta (1 - beta) x dt / t*), the wind mass eta times the mass
    turned into stars over the step.

    Parameters
    ----------
    eta : float
        Wind mass loading.
    sf_fraction : numpy.ndarray
        (1 - beta) x dt / t* of each particle (the exponent of its star formation
        probability; 0 where it forms no stars).

    Returns
    -------
    numpy.ndarray
        p_w, of the shape of ``sf_fraction``.
    """
    return -np.expm1(-eta * np.asarray(sf_fraction))
