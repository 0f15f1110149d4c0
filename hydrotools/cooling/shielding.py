"""Self-shielding of dense gas from the UV background: Rahmati et al. (2013, MNRAS 430, 2427).

Their eq. (14) fits the photo-ionisation rate that radiative transfer gives in cosmological
simulations as a function of density,

    Gamma_phot / Gamma_UVB = (1 - f) [1 + (n_H / n_H,SSh)^beta]^alpha_1
                             + f [1 + n_H / n_H,SSh]^alpha_2,

with the best-fitting n_H,SSh, alpha_1, alpha_2, beta and 1 - f at each redshift of their
Table 2 (the Faucher-Giguere et al. 2009 background, z = 0..5). Between the tabulated redshifts
the parameters are interpolated linearly in z (log10 n_H,SSh likewise); beyond z = 5 the z = 5
row is used. The kernels evaluate the function (:func:`hydrotools.cooling.equilibrium.
shielding_factor`) from the five numbers :func:`rahmati13_parameters` packs into the parameter
vector; it multiplies the photo-ionisation and photo-heating rates of H0 and He0.
"""

from __future__ import annotations

import numpy as np

from hydrotools.errors import InputError

#: the self-shielding options by name
SHIELDING_NAMES = ("none", "rahmati13")

#: Rahmati et al. (2013) Table 2: z, log10 n_H,SSh [cm^-3], alpha_1, alpha_2, beta, 1 - f
RAHMATI13_TABLE2 = np.array(
    [
        [0.0, -2.94, -3.98, -1.09, 1.29, 0.99],
        [1.0, -2.29, -2.94, -0.90, 1.21, 0.97],
        [2.0, -2.06, -2.22, -1.09, 1.75, 0.97],
        [3.0, -2.13, -1.99, -0.88, 1.72, 0.96],
        [4.0, -2.23, -2.05, -0.75, 1.93, 0.98],
        [5.0, -2.35, -2.63, -0.57, 1.77, 0.99],
    ]
)
NO_SHIELDING = (0.0, 0.0, 0.0, 0.0, 0.0)


def rahmati13_parameters(redshift: float) -> tuple[float, float, float, float, float]:
    """(n_H,SSh [cm^-3], alpha_1, alpha_2, beta, f) of Rahmati et al. (2013) Table 2 at
    ``redshift`` (linear in z between rows, the z = 5 row beyond)."""
    t = RAHMATI13_TABLE2
    z = min(max(float(redshift), t[0, 0]), t[-1, 0])
    log_n, a1, a2, b, one_minus_f = (float(np.interp(z, t[:, 0], t[:, k])) for k in range(1, 6))
    return 10.0**log_n, a1, a2, b, 1.0 - one_minus_f


def shielding_parameters(name: str, redshift: float) -> tuple[float, float, float, float, float]:
    """The five numbers of the parameter vector for the option ``name`` at ``redshift``."""
    if name == "none":
        return NO_SHIELDING
    if name == "rahmati13":
        return rahmati13_parameters(redshift)
    raise InputError(f"unknown self-shielding {name!r}: use one of {', '.join(SHIELDING_NAMES)}")
