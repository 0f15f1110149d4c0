"""HLLE flux: the two-wave HLL flux (Harten, Lax & van Leer 1983) with Einfeldt's speeds.

F = F_L if S_L >= 0; F_R if S_R <= 0; otherwise
F_hll = (S_R F_L - S_L F_R + S_L S_R (U_R - U_L)) / (S_R - S_L)   (Toro 2009 eq. 10.21),
with S_L, S_R from :func:`hydrotools.grid.flux.speeds.einfeldt`.
"""

from __future__ import annotations

import numba

from hydrotools.grid.eos import conserved, physical_flux
from hydrotools.grid.flux.speeds import einfeldt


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
    """The HLLE flux (mass, normal momentum, two transverse momenta, energy) at x/t = 0."""
    s_l, s_r = einfeldt(rho_l, u_l, v_l, w_l, p_l, rho_r, u_r, v_r, w_r, p_r, gamma)
    f_l = physical_flux(rho_l, u_l, v_l, w_l, p_l, gamma)
    if s_l >= 0.0:
        return f_l
    f_r = physical_flux(rho_r, u_r, v_r, w_r, p_r, gamma)
    if s_r <= 0.0:
        return f_r
    q_l = conserved(rho_l, u_l, v_l, w_l, p_l, gamma)
    q_r = conserved(rho_r, u_r, v_r, w_r, p_r, gamma)
    a = 1.0 / (s_r - s_l)
    return (
        (s_r * f_l[0] - s_l * f_r[0] + s_l * s_r * (q_r[0] - q_l[0])) * a,
        (s_r * f_l[1] - s_l * f_r[1] + s_l * s_r * (q_r[1] - q_l[1])) * a,
        (s_r * f_l[2] - s_l * f_r[2] + s_l * s_r * (q_r[2] - q_l[2])) * a,
        (s_r * f_l[3] - s_l * f_r[3] + s_l * s_r * (q_r[3] - q_l[3])) * a,
        (s_r * f_l[4] - s_l * f_r[4] + s_l * s_r * (q_r[4] - q_l[4])) * a,
    )
