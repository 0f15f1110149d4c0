"""The Gresho-Chan vortex: a stationary rotating solution of the 2-D Euler equations.

Gresho & Chan (1990), in the form of Liska & Wendroff (2003) and Springel (2010, §8.2): a
uniform density rho = 1 whose azimuthal velocity rises linearly to 1 at r = 0.2, falls back
to 0 at r = 0.4, and whose pressure balances the centrifugal force, dP/dr = rho v_phi^2 / r,
with P(0) = 5:

    v_phi = 5 r,          P = 5 + 12.5 r^2                                   (r < 0.2)
    v_phi = 2 - 5 r,      P = 9 + 12.5 r^2 - 20 r + 4 ln(5 r)                (0.2 <= r < 0.4)
    v_phi = 0,            P = 3 + 4 ln 2                                      (r >= 0.4)
"""

from __future__ import annotations

import numpy as np


def gresho_state(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Azimuthal velocity and pressure of the Gresho-Chan vortex (rho = 1).

    Parameters
    ----------
    r : numpy.ndarray
        Distance from the vortex centre (code units, any shape).

    Returns
    -------
    v_phi, P : numpy.ndarray
        Azimuthal velocity and pressure, the shape of ``r`` (code units, rho = 1).
    """
    v = np.where(r < 0.2, 5 * r, np.where(r < 0.4, 2 - 5 * r, 0.0))
    with np.errstate(divide="ignore"):
        P = np.where(
            r < 0.2,
            5 + 12.5 * r * r,
            np.where(
                r < 0.4,
                9 + 12.5 * r * r - 20 * r + 4 * np.log(np.maximum(5 * r, 1e-300)),
                3 + 4 * np.log(2.0),
            ),
        )
    return v, P
