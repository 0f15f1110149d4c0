"""Exact Riemann solver for the 1-D ideal-gas Euler equations (Toro 2009, chapter 4).

The star-region pressure solves f(p) = f_L(p) + f_R(p) + (u_R - u_L) = 0 (Toro eq. 4.5) with

* shock (p > p_K):       f_K = (p - p_K) sqrt(A_K / (p + B_K)),  A_K = 2 / ((gamma+1) rho_K),
                         B_K = (gamma-1)/(gamma+1) p_K                          (eq. 4.21)
* rarefaction (p <= p_K): f_K = 2 c_K / (gamma-1) [(p/p_K)^((gamma-1)/(2 gamma)) - 1]   (eq. 4.26)

solved by Newton's method from the two-rarefaction guess (eq. 4.46) to |dp| / p < 1e-14 in
:func:`star_region`, compiled with numba so that the grid's Godunov flux
(:mod:`hydrotools.grid.flux.exact`) runs the same code; then
u* = (u_L + u_R)/2 + (f_R - f_L)/2 (eq. 4.9), rho*_K from the shock (eq. 4.50) or isentropic
(eq. 4.53) relations, and the solution is sampled at x/t over all wave patterns (section 4.5).
Vacuum generation, (2/(gamma-1))(c_L + c_R) <= u_R - u_L (eq. 4.40), is reported as
:class:`VacuumError`.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from hydrotools.errors import ConvergenceError, InputError


class VacuumError(InputError):
    """The initial states generate a vacuum (Toro eq. 4.40): no star region exists."""


@dataclasses.dataclass(frozen=True)
class State:
    """A primitive state (rho, u, p)."""

    rho: float
    u: float
    p: float

    def check(self, side: str) -> None:
        """Raise InputError unless rho, p > 0 and everything is finite."""
        for name in ("rho", "u", "p"):
            v = getattr(self, name)
            if not math.isfinite(v):
                raise InputError(f"{side} {name} must be finite, got {v!r}")
        if self.rho <= 0 or self.p <= 0:
            raise InputError(
                f"{side} state needs rho > 0 and p > 0, got rho={self.rho!r}, p={self.p!r}"
            )


@dataclasses.dataclass(frozen=True)
class RiemannSolution:
    """The exact solution of one Riemann problem; call :meth:`sample` for profiles.

    Attributes
    ----------
    left, right : State
    gamma : float
    p_star, u_star, rho_star_L, rho_star_R : float
        Star-region pressure, velocity and the densities either side of the contact.
    iterations : int
        Newton iterations used.
    """

    left: State
    right: State
    gamma: float
    p_star: float
    u_star: float
    rho_star_L: float
    rho_star_R: float
    iterations: int

    def wave_speeds(self) -> dict[str, float]:
        """Speeds of the waves: a shock speed, or the head and tail of a rarefaction, per side."""
        g = self.gamma
        out = {}
        for side, st, rs, sgn in (
            ("L", self.left, self.rho_star_L, -1),
            ("R", self.right, self.rho_star_R, 1),
        ):
            c = math.sqrt(g * st.p / st.rho)
            if self.p_star > st.p:
                q = math.sqrt((g + 1) / (2 * g) * self.p_star / st.p + (g - 1) / (2 * g))
                out[f"shock_{side}"] = st.u + sgn * c * q
            else:
                c_star = math.sqrt(g * self.p_star / rs)
                out[f"head_{side}"] = st.u + sgn * c
                out[f"tail_{side}"] = self.u_star + sgn * c_star
        out["contact"] = self.u_star
        return out

    def sample(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rho, u, p) at similarity coordinates ``s = (x - x0) / t`` (Toro section 4.5)."""
        s = np.asarray(s, dtype=float)
        g = self.gamma
        rho = np.empty_like(s)
        u = np.empty_like(s)
        p = np.empty_like(s)
        for side, st, rs, sgn in (
            ("L", self.left, self.rho_star_L, -1.0),
            ("R", self.right, self.rho_star_R, 1.0),
        ):
            mask = s <= self.u_star if side == "L" else s > self.u_star
            c = math.sqrt(g * st.p / st.rho)
            # sgn * s measured outward from the contact: outward = away from the star region
            if self.p_star > st.p:  # shock
                q = math.sqrt((g + 1) / (2 * g) * self.p_star / st.p + (g - 1) / (2 * g))
                S = st.u + sgn * c * q
                outside = mask & (sgn * s >= sgn * S)
                inside = mask & ~outside
                rho[inside], u[inside], p[inside] = rs, self.u_star, self.p_star
            else:  # rarefaction
                c_star = c * (self.p_star / st.p) ** ((g - 1) / (2 * g))
                head = st.u + sgn * c
                tail = self.u_star + sgn * c_star
                outside = mask & (sgn * s >= sgn * head)
                star = mask & (sgn * s <= sgn * tail)
                fan = mask & ~outside & ~star
                rho[star], u[star], p[star] = rs, self.u_star, self.p_star
                sf = s[fan]
                # inside the fan (Toro eqs. 4.56 and 4.63)
                k = 2.0 / (g + 1) - sgn * (g - 1) / ((g + 1) * c) * (st.u - sf)
                rho[fan] = st.rho * k ** (2 / (g - 1))
                u[fan] = 2.0 / (g + 1) * (-sgn * c + (g - 1) / 2 * st.u + sf)
                p[fan] = st.p * k ** (2 * g / (g - 1))
            rho[outside], u[outside], p[outside] = st.rho, st.u, st.p
        return rho, u, p


@numba.njit(cache=True, error_model="numpy")
def pressure_function(
    p: float, rho_k: float, p_k: float, c_k: float, g: float
) -> tuple[float, float]:
    """Toro's f_K(p) and its derivative f_K'(p) for one side K (eqs. 4.21, 4.26, 4.37)."""
    if p > p_k:
        A = 2.0 / ((g + 1) * rho_k)
        B = (g - 1) / (g + 1) * p_k
        sq = math.sqrt(A / (p + B))
        return (p - p_k) * sq, sq * (1.0 - 0.5 * (p - p_k) / (B + p))
    ratio = p / p_k
    return (
        2.0 * c_k / (g - 1) * (ratio ** ((g - 1) / (2 * g)) - 1.0),
        1.0 / (rho_k * c_k) * ratio ** (-(g + 1) / (2 * g)),
    )


@numba.njit(cache=True, error_model="numpy")
def star_region(
    rho_l: float,
    u_l: float,
    p_l: float,
    rho_r: float,
    u_r: float,
    p_r: float,
    g: float,
) -> tuple[float, float, int]:
    """Star-region pressure and velocity (p*, u*) and the Newton iterations used.

    Newton's method on f(p) = f_L(p) + f_R(p) + u_R - u_L = 0 (Toro eq. 4.5) from the
    two-rarefaction guess (eq. 4.46) to |dp| <= 1e-14 (p_new + p); u* from eq. 4.9. Returns
    iterations = -1 if 100 iterations did not converge. States must have rho, p > 0; a
    vacuum-generating pair (eq. 4.40) drives p towards 0 by halving and reports -1.
    """
    c_l = math.sqrt(g * p_l / rho_l)
    c_r = math.sqrt(g * p_r / rho_r)
    du = u_r - u_l
    z = (g - 1) / (2 * g)
    base = (c_l + c_r - 0.5 * (g - 1) * du) / (c_l / p_l**z + c_r / p_r**z)
    p = max(base, 0.0) ** (1 / z)  # eq. 4.46
    p = max(p, 1e-14 * min(p_l, p_r))
    iterations = -1
    for k in range(100):
        f_l, d_l = pressure_function(p, rho_l, p_l, c_l, g)
        f_r, d_r = pressure_function(p, rho_r, p_r, c_r, g)
        p_new = p - (f_l + f_r + du) / (d_l + d_r)
        if p_new <= 0:
            p_new = 0.5 * p
        if abs(p_new - p) <= 1e-14 * (p_new + p):
            p = p_new
            iterations = k + 1
            break
        p = p_new
    f_l, _ = pressure_function(p, rho_l, p_l, c_l, g)
    f_r, _ = pressure_function(p, rho_r, p_r, c_r, g)
    return p, 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l), iterations


def solve_riemann(
    left: tuple[float, float, float], right: tuple[float, float, float], gamma: float = 1.4
) -> RiemannSolution:
    """Solve the Riemann problem between ``left`` and ``right`` (rho, u, p) states.

    Raises
    ------
    VacuumError
        If the states generate a vacuum.
    InputError
        For non-positive densities or pressures, or gamma <= 1.
    """
    if not (math.isfinite(gamma) and gamma > 1.0):
        raise InputError(f"gamma must be > 1, got {gamma!r}")
    L, R = State(*map(float, left)), State(*map(float, right))
    L.check("left")
    R.check("right")
    g = gamma
    cL, cR = math.sqrt(g * L.p / L.rho), math.sqrt(g * R.p / R.rho)
    du = R.u - L.u
    if 2.0 / (g - 1) * (cL + cR) <= du:
        raise VacuumError(
            f"the states generate a vacuum: 2/(gamma-1)(c_L + c_R) = {2 / (g - 1) * (cL + cR):.6g} "
            f"<= u_R - u_L = {du:.6g} (Toro eq. 4.40)"
        )
    p, u, iterations = star_region(L.rho, L.u, L.p, R.rho, R.u, R.p, g)
    if iterations < 0:
        raise ConvergenceError("the star-pressure Newton iteration did not converge")

    def rho_star(st: State) -> float:
        ratio = p / st.p
        if p > st.p:  # eq. 4.50
            k = (g - 1) / (g + 1)
            return st.rho * (ratio + k) / (k * ratio + 1)
        return st.rho * ratio ** (1 / g)  # eq. 4.53

    return RiemannSolution(L, R, g, p, u, rho_star(L), rho_star(R), iterations)
