"""Godunov's flux from the exact Riemann solution sampled at x/t = 0 (Toro 2009 §4.5, §6.1).

The star region (p*, u*) comes from :func:`hydrotools.exact.riemann.star_region`, the Newton
solve of Toro eq. 4.5 that the reference solver uses too. The state at x/t = 0 is then picked
by the sampling procedure of Toro §4.5: outside a shock (speed from eq. 4.52 / 4.59) or
rarefaction head, the initial state; inside the star region, rho*_K from eq. 4.50 (shock) or
4.53 (rarefaction); inside a rarefaction fan, eqs. 4.56 (left) and 4.63 (right). Transverse
velocities are advected by the contact: those of the side x/t = 0 lies on.
"""

from __future__ import annotations

import math

import numba

from hydrotools.exact.riemann import star_region
from hydrotools.grid.eos import physical_flux


@numba.njit(cache=True, error_model="numpy")
def sample_at_zero(
    rho_l: float,
    u_l: float,
    p_l: float,
    rho_r: float,
    u_r: float,
    p_r: float,
    gamma: float,
) -> tuple[float, float, float, bool]:
    """(rho, u, p) of the exact solution at x/t = 0, and whether it lies left of the contact."""
    g = gamma
    p_s, u_s, _ = star_region(rho_l, u_l, p_l, rho_r, u_r, p_r, g)
    k = (g - 1.0) / (g + 1.0)
    if u_s >= 0.0:  # left of the contact
        c = math.sqrt(g * p_l / rho_l)
        ratio = p_s / p_l
        if p_s > p_l:  # left shock
            s = u_l - c * math.sqrt((g + 1) / (2 * g) * ratio + (g - 1) / (2 * g))
            if s >= 0.0:
                return rho_l, u_l, p_l, True
            return rho_l * (ratio + k) / (k * ratio + 1.0), u_s, p_s, True
        if u_l - c >= 0.0:  # left of the rarefaction head
            return rho_l, u_l, p_l, True
        c_s = c * ratio ** ((g - 1) / (2 * g))
        if u_s - c_s <= 0.0:  # right of the tail: star region
            return rho_l * ratio ** (1.0 / g), u_s, p_s, True
        f = 2.0 / (g + 1) + k / c * u_l  # inside the fan at x/t = 0 (eq. 4.56)
        return (
            rho_l * f ** (2 / (g - 1)),
            2 / (g + 1) * (c + 0.5 * (g - 1) * u_l),
            p_l * f ** (2 * g / (g - 1)),
            True,
        )
    c = math.sqrt(g * p_r / rho_r)
    ratio = p_s / p_r
    if p_s > p_r:  # right shock
        s = u_r + c * math.sqrt((g + 1) / (2 * g) * ratio + (g - 1) / (2 * g))
        if s <= 0.0:
            return rho_r, u_r, p_r, False
        return rho_r * (ratio + k) / (k * ratio + 1.0), u_s, p_s, False
    if u_r + c <= 0.0:  # right of the rarefaction head
        return rho_r, u_r, p_r, False
    c_s = c * ratio ** ((g - 1) / (2 * g))
    if u_s + c_s >= 0.0:  # left of the tail: star region
        return rho_r * ratio ** (1.0 / g), u_s, p_s, False
    f = 2.0 / (g + 1) - k / c * u_r  # inside the fan at x/t = 0 (eq. 4.63)
    return (
        rho_r * f ** (2 / (g - 1)),
        2 / (g + 1) * (-c + 0.5 * (g - 1) * u_r),
        p_r * f ** (2 * g / (g - 1)),
        False,
    )


@numba.njit(cache=True, error_model="numpy")
def flux(
    rho_l: float,
    u_l: float,
    v_l: float,
    w_l: float,
    p_l: float,
    rho_r: float,
    u_r: float,
    v_r: float,
    w_r: float,
    p_r: float,
    gamma: float,
) -> tuple[float, float, float, float, float]:
    """Godunov's flux (mass, normal momentum, two transverse momenta, energy) at x/t = 0."""
    rho, u, p, left = sample_at_zero(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma)
    if left:
        return physical_flux(rho, u, v_l, w_l, p, gamma)
    return physical_flux(rho, u, v_r, w_r, p, gamma)
