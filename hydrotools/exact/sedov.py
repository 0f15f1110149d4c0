"""The Sedov-Taylor point blast in a uniform medium: the full similarity solution.

A strong shock at r_s(t) = xi_0 (E t^2 / rho_1)^(1/5) moves at D = (2/5) r_s / t. Writing
lambda = r / r_s and

    v = D f(lambda),   rho = rho_1 g(lambda),   P = rho_1 D^2 h(lambda),

the spherical Euler equations become three ODEs (continuity, momentum, and constant entropy
along flow lines, using dD/dt = -(3/2) D^2 / r_s):

    (f - lambda) g' + g f'            = -2 g f / lambda
    (f - lambda) f' + h' / g          = (3/2) f
    (f - lambda) (h'/h - gamma g'/g)  = 3

solved here as a linear system for (f', g', h') and integrated inward from the strong-shock
jump conditions f = h = 2/(gamma+1), g = (gamma+1)/(gamma-1) at lambda = 1 (Sedov 1959; Landau
& Lifshitz, Fluid Mechanics section 106). Energy conservation fixes the constant:

    E = 4 pi rho_1 D^2 r_s^3 I,  I = int_0^1 (g f^2 / 2 + h / (gamma - 1)) lambda^2 d lambda
    =>  xi_0 = (25 / (16 pi I))^(1/5)

(1.15167 for gamma = 5/3, 1.0328 for 7/5). The ambient pressure is neglected (strong shock).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
from scipy.integrate import solve_ivp

from hydrotools.errors import InputError

_LAMBDA_MIN = 1e-5


@functools.lru_cache(maxsize=16)
def _profile(gamma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    g0 = gamma

    def rhs(lam, y):
        f, g, h = y
        a = f - lam
        # unknowns (f', g', h'):
        M = np.array([[g, a, 0.0], [a, 0.0, 1.0 / g], [0.0, -g0 * a / g, a / h]])
        b = np.array([-2.0 * g * f / lam, 1.5 * f, 3.0])
        return np.linalg.solve(M, b)

    y0 = [2.0 / (g0 + 1), (g0 + 1) / (g0 - 1), 2.0 / (g0 + 1)]
    # dense near the shock (where g drops steeply) and log-spaced toward the centre
    near_shock = 1.0 - np.logspace(-10, -0.5, 2000)
    lam = np.unique(np.concatenate([np.logspace(np.log10(_LAMBDA_MIN), 0, 4000), near_shock]))
    lam = np.clip(lam, _LAMBDA_MIN, 1.0)[::-1]
    sol = solve_ivp(
        rhs, (1.0, _LAMBDA_MIN), y0, t_eval=lam, method="DOP853", rtol=1e-11, atol=1e-14
    )
    if not sol.success:  # pragma: no cover - the ODE is smooth for gamma > 1
        raise RuntimeError(f"Sedov ODE integration failed: {sol.message}")
    lam = sol.t[::-1]
    f, g, h = (np.maximum(v[::-1], 0.0) for v in sol.y)  # g -> 0 at the centre: no undershoot
    integrand = (0.5 * g * f**2 + h / (g0 - 1)) * lam**2
    I = float(np.trapezoid(integrand, lam))
    xi0 = (25.0 / (16.0 * math.pi * I)) ** 0.2
    return lam, f, g, h, xi0


@dataclasses.dataclass(frozen=True)
class SedovSolution:
    """Sedov-Taylor blast of energy ``E`` in gas of density ``rho`` and adiabatic index ``gamma``.

    Parameters
    ----------
    E : float
        Blast energy (any consistent unit system).
    rho : float
        Ambient density.
    gamma : float
        Adiabatic index (> 1).
    P0 : float
        Ambient pressure used outside the shock (the solution itself neglects it).
    """

    E: float = 1.0
    rho: float = 1.0
    gamma: float = 5.0 / 3.0
    P0: float = 0.0

    def __post_init__(self) -> None:
        for name in ("E", "rho"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"Sedov {name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.gamma) and self.gamma > 1):
            raise InputError(f"gamma must be > 1, got {self.gamma!r}")
        if not (math.isfinite(self.P0) and self.P0 >= 0):
            raise InputError(f"P0 must be >= 0, got {self.P0!r}")

    @property
    def xi0(self) -> float:
        """Dimensionless shock-radius constant of R = xi0 (E t^2 / rho)^(1/5)."""
        return _profile(float(self.gamma))[4]

    def shock_radius(self, t: float) -> float:
        """R(t) = xi0 (E t^2 / rho)^(1/5)."""
        return self.xi0 * (self.E * t * t / self.rho) ** 0.2

    def profiles(self, r: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rho, v_r, P) at radii ``r`` and time ``t`` > 0 (ambient state outside the shock)."""
        if not (math.isfinite(t) and t > 0):
            raise InputError(f"t must be > 0, got {t!r}")
        lam_t, f, g, h, _ = _profile(float(self.gamma))
        r = np.asarray(r, dtype=float)
        R = self.shock_radius(t)
        D = 0.4 * R / t
        lam = r / R
        inside = lam < 1.0
        rho = np.full(r.shape, self.rho)
        v = np.zeros(r.shape)
        P = np.full(r.shape, self.P0)
        li = np.clip(lam[inside], lam_t[0], 1.0)
        rho[inside] = self.rho * np.interp(li, lam_t, g)
        v[inside] = D * np.interp(li, lam_t, f)
        P[inside] = np.maximum(self.rho * D * D * np.interp(li, lam_t, h), self.P0)
        return rho, v, P
