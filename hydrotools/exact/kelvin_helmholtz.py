"""The smooth-interface Kelvin-Helmholtz problem of McNally, Lyra & Passy (2012, ApJS 201, 18).

In the periodic unit square two streams of density rho_1 (outer, |y - 1/2| > 1/4) and rho_2
(inner) move at u_1 and u_2 along x; the interfaces at y = 1/4 and 3/4 are smoothed over a
width L with exponentials (their eqs. 1-4; rho_m = (rho_1 - rho_2)/2, u_m = (u_1 - u_2)/2):

    y < 1/4:        rho = rho_1 - rho_m exp((y - 1/4)/L),   u = u_1 - u_m exp((y - 1/4)/L)
    1/4 <= y < 1/2: rho = rho_2 + rho_m exp((1/4 - y)/L),   u = u_2 + u_m exp((1/4 - y)/L)
    1/2 <= y < 3/4: rho = rho_2 + rho_m exp((y - 3/4)/L),   u = u_2 + u_m exp((y - 3/4)/L)
    y >= 3/4:       rho = rho_1 - rho_m exp((3/4 - y)/L),   u = u_1 - u_m exp((3/4 - y)/L)

with uniform pressure and the seed perturbation v_y = A sin(4 pi x). The amplitude of the
k = 4 pi mode of v_y is measured as in their section 3.1 by projecting v_y on sin and cos of
4 pi x with the weight exp(-4 pi |y - 1/4|) (y < 1/2) or exp(-4 pi |(1 - y) - 1/4|) (y >= 1/2):

    M = 2 sqrt[(sum s_i dV_i / sum d_i dV_i)^2 + (sum c_i dV_i / sum d_i dV_i)^2].

:func:`linear_growth_rate` gives the growth rate of that mode from linear theory for this
compressible, smoothly stratified shear flow (no gravity): the linearised Euler equations for
perturbations exp(i k x + sigma t) with background rho(y), u(y) and uniform P,

    sigma rho' = -i k u rho' - v' rho_y - rho (i k u' + v'_y)
    sigma u'   = -i k u u' - u_y v' - i k p' / rho
    sigma v'   = -i k u v' - p'_y / rho
    sigma p'   = -i k u p' - gamma P (i k u' + v'_y),

discretised in y with Fourier spectral derivatives and solved as a matrix eigenvalue problem;
the most unstable eigenvalue is the rate. Without gravity rho' does not act back on u', v', p'
(its own eigenvalues, -i k u, are neutral), so the problem is solved for (u', v', p') alone.
For a sharp interface and incompressible flow the rate is
k |u_1 - u_2| sqrt(rho_1 rho_2) / (rho_1 + rho_2) (Chandrasekhar 1961, ch. XI), which
:func:`incompressible_growth_rate` returns for comparison.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.linalg


def profiles(
    y: np.ndarray,
    rho1: float = 1.0,
    rho2: float = 2.0,
    u1: float = 0.5,
    u2: float = -0.5,
    L: float = 0.025,
) -> tuple[np.ndarray, np.ndarray]:
    """Background density and x-velocity at heights ``y`` in [0, 1) (McNally et al. eqs. 1-4)."""
    y = np.asarray(y, dtype=float) % 1.0
    rm = 0.5 * (rho1 - rho2)
    um = 0.5 * (u1 - u2)
    rho = np.empty_like(y)
    u = np.empty_like(y)
    for lo, hi, sign, e in (
        (0.0, 0.25, -1.0, (y - 0.25) / L),
        (0.25, 0.5, 1.0, (0.25 - y) / L),
        (0.5, 0.75, 1.0, (y - 0.75) / L),
        (0.75, 1.0, -1.0, (0.75 - y) / L),
    ):
        sel = (y >= lo) & (y < hi)
        base_rho, base_u = (rho1, u1) if sign < 0 else (rho2, u2)
        rho[sel] = base_rho + sign * rm * np.exp(e[sel])
        u[sel] = base_u + sign * um * np.exp(e[sel])
    return rho, u


def mode_amplitude(x: np.ndarray, y: np.ndarray, vy: np.ndarray, dV: np.ndarray) -> float:
    """McNally et al. (2012) amplitude M of the k = 4 pi mode of v_y.

    Parameters
    ----------
    x, y, vy, dV : numpy.ndarray
        Positions in the unit square, transverse velocities and volumes (cell volumes on a
        grid, m / rho for particles), all of the same shape.
    """
    x, y, vy, dV = (np.ravel(np.asarray(a, dtype=float)) for a in (x, y, vy, dV))
    d = np.where(
        y < 0.5, np.exp(-4 * np.pi * np.abs(y - 0.25)), np.exp(-4 * np.pi * np.abs(0.75 - y))
    )
    norm = np.sum(d * dV)
    s = np.sum(vy * np.sin(4 * np.pi * x) * d * dV) / norm
    c = np.sum(vy * np.cos(4 * np.pi * x) * d * dV) / norm
    return float(2.0 * math.hypot(s, c))


def incompressible_growth_rate(
    rho1: float = 1.0, rho2: float = 2.0, u1: float = 0.5, u2: float = -0.5, k: float = 4 * np.pi
) -> float:
    """k |u1 - u2| sqrt(rho1 rho2) / (rho1 + rho2): a sharp interface, incompressible gas."""
    return k * abs(u1 - u2) * math.sqrt(rho1 * rho2) / (rho1 + rho2)


@functools.lru_cache(maxsize=16)
def linear_growth_rate(
    rho1: float = 1.0,
    rho2: float = 2.0,
    u1: float = 0.5,
    u2: float = -0.5,
    L: float = 0.025,
    pressure: float = 2.5,
    gamma: float = 5.0 / 3.0,
    k: float = 4 * np.pi,
    n: int = 256,
) -> float:
    """Growth rate sigma (1/time) of the most unstable mode of wavenumber ``k`` from linear theory.

    ``n`` Fourier collocation points in y over [0, 1) (the profiles have a discontinuous second
    derivative at the interfaces, so the error falls algebraically: n = 256 agrees with n = 512
    to better than 1e-3 relative for the default set-up). Results are cached: a dense
    eigenvalue problem of size 3n costs about half a second at n = 256.
    """
    y = np.arange(n) / n
    rho, u = profiles(y, rho1, rho2, u1, u2, L)
    # Fourier differentiation matrix on the periodic grid (even n)
    h = 1.0 / n
    j = np.arange(n)
    diff = j[:, None] - j[None, :]
    with np.errstate(divide="ignore"):
        D = np.where(diff == 0, 0.0, 0.5 * (-1.0) ** diff / np.tan(np.pi * diff * h))
    D *= 2 * np.pi  # d/dy on a period of 1
    u_y = D @ u
    Z = np.zeros((n, n))
    iku = np.diag(1j * k * u)
    A = np.block(  # acting on (u', v', p')
        [
            [-iku, -np.diag(u_y), -1j * k * np.diag(1.0 / rho)],
            [Z, -iku, -np.diag(1.0 / rho) @ D],
            [-1j * k * gamma * pressure * np.eye(n), -gamma * pressure * D, -iku],
        ]
    )
    sigma = scipy.linalg.eigvals(A)
    return float(np.max(sigma.real))
