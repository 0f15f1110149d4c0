"""Static external potentials for galaxy set-ups: a point mass, Hernquist, NFW.

Each is spherical about a centre ``c``; with ``r = |x - c|``, ``M`` the mass parameter and
``a`` the scale radius (units of G x mass / length for the potential):

* ``point_mass`` (Plummer-softened by ``eps``): Phi = -G M / sqrt(r^2 + eps^2),
  a = -G M (x - c) / (r^2 + eps^2)^(3/2), v_c^2 = G M r^2 / (r^2 + eps^2)^(3/2);
* ``hernquist`` (Hernquist 1990, eqs. 2-3): Phi = -G M / (r + a), M(<r) = M r^2 / (r + a)^2,
  v_c^2 = G M r / (r + a)^2;
* ``nfw`` (Navarro, Frenk & White 1996; rho = rho_0 / (x (1 + x)^2), x = r / r_s, with
  M = M_s = 4 pi rho_0 r_s^3): Phi = -G M_s ln(1 + x) / r,
  M(<r) = M_s [ln(1 + x) - x / (1 + x)], v_c^2 = G M(<r) / r.

The acceleration of the last two is -G M(<r) (x - c) / r^3.
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: the kinds by name, the integer codes :func:`external_field` takes
KINDS = {"none": 0, "point_mass": 1, "hernquist": 2, "nfw": 3}


@numba.njit(inline="always", cache=True, nogil=True)
def _field(r: float, kind: int, mass: float, scale: float, eps: float) -> tuple[float, float]:
    """``(g, phi)``: the acceleration is ``-G g (x - c)``, the potential ``-G phi``."""
    if kind == 1:
        s2 = r * r + eps * eps
        if s2 <= 0.0:
            return 0.0, 0.0
        s = math.sqrt(s2)
        return mass / (s2 * s), mass / s
    if kind == 2:
        ra = r + scale
        return mass / (r * ra * ra) if r > 0.0 else 0.0, mass / ra
    if kind == 3:
        x = r / scale
        if x < 1e-4:  # series of ln(1 + x) - x / (1 + x) = x^2 / 2 - 2 x^3 / 3 + ...
            enclosed = mass * x * x * (0.5 - 2.0 * x / 3.0)
            phi = mass / scale * (1.0 - 0.5 * x + x * x / 3.0)
        else:
            lg = math.log1p(x)
            enclosed = mass * (lg - x / (1.0 + x))
            phi = mass * lg / r
        return enclosed / (r * r * r) if r > 0.0 else 0.0, phi
    return 0.0, 0.0


@numba.njit(parallel=True, cache=True, nogil=True)
def external_field(
    pos: np.ndarray,
    centre: np.ndarray,
    kind: int,
    mass: float,
    scale: float,
    eps: float,
    G: float,
    acc: np.ndarray,
    pot: np.ndarray,
) -> None:
    """Accelerations and potentials of an external potential at positions ``pos``.

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions (length).
    centre : ndarray, shape (3,)
        Centre of the potential (length).
    kind : int
        :data:`KINDS` code.
    mass, scale, eps : float
        Mass parameter (mass), scale radius (length; hernquist and nfw), softening (length;
        point_mass).
    G : float
        Gravitational constant in the units of the other arguments.
    acc : ndarray, shape (N, 3)
        Output: accelerations (length / time^2).
    pot : ndarray, shape (N,)
        Output: potentials (length^2 / time^2).
    """
    for i in numba.prange(pos.shape[0]):
        dx = pos[i, 0] - centre[0]
        dy = pos[i, 1] - centre[1]
        dz = pos[i, 2] - centre[2]
        g, phi = _field(math.sqrt(dx * dx + dy * dy + dz * dz), kind, mass, scale, eps)
        acc[i, 0] = -G * g * dx
        acc[i, 1] = -G * g * dy
        acc[i, 2] = -G * g * dz
        pot[i] = -G * phi
