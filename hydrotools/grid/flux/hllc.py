"""HLLC flux: HLL with the contact restored (Toro, Spruce & Speares 1994; Toro 2009 §10.4).

With S_L, S_R from :func:`hydrotools.grid.flux.speeds.einfeldt` (as Batten et al. 1997
recommend), the contact speed

    S* = (p_R - p_L + rho_L u_L (S_L - u_L) - rho_R u_R (S_R - u_R))
         / (rho_L (S_L - u_L) - rho_R (S_R - u_R)),

the star states U*_K = rho_K (S_K - u_K) / (S_K - S*) (1, S*, v_K, w_K,
E_K / rho_K + (S* - u_K)(S* + p_K / (rho_K (S_K - u_K)))), and the flux
F*_K = F_K + S_K (U*_K - U_K) on the side of the contact that x/t = 0 falls on.
"""

from __future__ import annotations

import numba

from hydrotools.grid.eos import physical_flux
from hydrotools.grid.flux.speeds import einfeldt


@numba.njit(cache=True, error_model="numpy", inline="always")
def _star_flux(
    rho: float, u: float, v: float, w: float, p: float, s: float, s_star: float, gamma: float
) -> tuple[float, float, float, float, float]:
    """F*_K = F_K + S_K (U*_K - U_K) for one side K."""
    f = physical_flux(rho, u, v, w, p, gamma)
    E = p / (gamma - 1.0) + 0.5 * rho * (u * u + v * v + w * w)
    a = rho * (s - u) / (s - s_star)
    e_star = a * (E / rho + (s_star - u) * (s_star + p / (rho * (s - u))))
    return (
        f[0] + s * (a - rho),
        f[1] + s * (a * s_star - rho * u),
        f[2] + s * (a * v - rho * v),
        f[3] + s * (a * w - rho * w),
        f[4] + s * (e_star - E),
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
    """The HLLC flux (mass, normal momentum, two transverse momenta, energy) at x/t = 0."""
    s_l, s_r = einfeldt(rho_l, u_l, v_l, w_l, p_l, rho_r, u_r, v_r, w_r, p_r, gamma)
    if s_l >= 0.0:
        return physical_flux(rho_l, u_l, v_l, w_l, p_l, gamma)
    if s_r <= 0.0:
        return physical_flux(rho_r, u_r, v_r, w_r, p_r, gamma)
    m_l = rho_l * (s_l - u_l)
    m_r = rho_r * (s_r - u_r)
    s_star = (p_r - p_l + m_l * u_l - m_r * u_r) / (m_l - m_r)
    if s_star >= 0.0:
        return _star_flux(rho_l, u_l, v_l, w_l, p_l, s_l, s_star, gamma)
    return _star_flux(rho_r, u_r, v_r, w_r, p_r, s_r, s_star, gamma)
