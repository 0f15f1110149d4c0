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

from hydrotools.errors import InputError
from hydrotools.sfr.sh03 import SH03Params


def wind_speed(params: SH03Params, eta: float, chi: float) -> float:
    """SH03 wind launch speed [cm s^-1] for mass loading ``eta`` and energy fraction ``chi``."""
    if not (math.isfinite(eta) and eta > 0):
        raise InputError(f"wind_eta must be > 0, got {eta!r}")
    if not (math.isfinite(chi) and 0 < chi <= 1):
        raise InputError(f"wind_chi must lie in (0, 1], got {chi!r}")
    return math.sqrt(2.0 * chi * params.epsilon_SN / eta)


def wind_launch_probability(
    params: SH03Params, eta: float, x: float, dt: float, t_star: float
) -> float:
    """Probability that a star-forming gas particle joins the wind during ``dt`` [s].

    SH03 eq. 29: p_w = 1 - exp(-eta (1 - beta) x dt / t*), the wind mass eta times the mass
    turned into stars over the step (``t_star`` in s).
    """
    if t_star <= 0 or not math.isfinite(t_star):
        return 0.0
    return 1.0 - math.exp(-eta * (1.0 - params.beta) * x * dt / t_star)
