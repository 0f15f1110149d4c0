"""Wave-speed estimates shared by the HLL-type fluxes."""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, error_model="numpy", inline="always")
def einfeldt(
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
) -> tuple[float, float]:
    """S_L, S_R of Einfeldt (1988): min/max of the outer states' and the Roe average's waves.

    S_L = min(u_L - c_L, u~ - c~), S_R = max(u_R + c_R, u~ + c~), with the Roe averages
    u~ = (sqrt(rho_L) u_L + sqrt(rho_R) u_R) / (sqrt(rho_L) + sqrt(rho_R)), the same for the
    enthalpy H = (E + p) / rho, and c~^2 = (gamma - 1)(H~ - |v~|^2 / 2) (Toro 2009 §10.5).
    """
    sl = math.sqrt(rho_l)
    sr = math.sqrt(rho_r)
    norm = 1.0 / (sl + sr)
    g1 = gamma - 1.0
    h_l = gamma / g1 * p_l / rho_l + 0.5 * (u_l * u_l + v_l * v_l + w_l * w_l)
    h_r = gamma / g1 * p_r / rho_r + 0.5 * (u_r * u_r + v_r * v_r + w_r * w_r)
    u = (sl * u_l + sr * u_r) * norm
    v = (sl * v_l + sr * v_r) * norm
    w = (sl * w_l + sr * w_r) * norm
    h = (sl * h_l + sr * h_r) * norm
    c = math.sqrt(max(g1 * (h - 0.5 * (u * u + v * v + w * w)), 0.0))
    c_l = math.sqrt(gamma * p_l / rho_l)
    c_r = math.sqrt(gamma * p_r / rho_r)
    return min(u_l - c_l, u - c), max(u_r + c_r, u + c)
