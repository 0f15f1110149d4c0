"""Ideal-gas relations between primitive and conserved variables, and the physical flux.

Conserved q = (rho, rho u, rho v, rho w, E) with E = p / (gamma - 1) + rho |v|^2 / 2, and the
flux density along the normal direction F = (rho u, rho u^2 + p, rho u v, rho u w, (E + p) u)
(seed, "Equations in conservative form"). Here u is the velocity component normal to the
interface and v, w the two transverse components.
"""

from __future__ import annotations

import numba


@numba.njit(cache=True, error_model="numpy", inline="always")
def primitive(
    rho: float, m_n: float, m_t1: float, m_t2: float, E: float, gamma: float
) -> tuple[float, float, float, float, float]:
    """(rho, u, v, w, p) from (rho, rho u, rho v, rho w, E)."""
    u = m_n / rho
    v = m_t1 / rho
    w = m_t2 / rho
    p = (gamma - 1.0) * (E - 0.5 * rho * (u * u + v * v + w * w))
    return rho, u, v, w, p


@numba.njit(cache=True, error_model="numpy", inline="always")
def conserved(
    rho: float, u: float, v: float, w: float, p: float, gamma: float
) -> tuple[float, float, float, float, float]:
    """(rho, rho u, rho v, rho w, E) from (rho, u, v, w, p)."""
    return rho, rho * u, rho * v, rho * w, p / (gamma - 1.0) + 0.5 * rho * (u * u + v * v + w * w)


@numba.njit(cache=True, error_model="numpy", inline="always")
def physical_flux(
    rho: float, u: float, v: float, w: float, p: float, gamma: float
) -> tuple[float, float, float, float, float]:
    """Normal flux density (rho u, rho u^2 + p, rho u v, rho u w, (E + p) u) of one state."""
    E = p / (gamma - 1.0) + 0.5 * rho * (u * u + v * v + w * w)
    m = rho * u
    return m, m * u + p, m * v, m * w, (E + p) * u
