"""The quasi-static effective model of Springel & Hernquist (2003, MNRAS 339, 289; "SH03").

Gas above a threshold density rho_th is a two-phase medium: cold clouds (mass fraction x, at
u_c) embedded in a hot ambient phase (u_h) heated by supernovae. With the SH03 notation

* t*(rho) = t0* (rho / rho_th)^(-1/2)                              (SH03 eq. 21)
* A(rho) = A0 (rho / rho_th)^(-4/5)                                (cloud evaporation, eq. 19)
* u_h = u_SN / (1 + A) + u_c                                       (eq. 15)
* y = t* Lambda_net(rho, u_h) / (rho [beta u_SN - (1 - beta) u_c])   (eq. 16)
* x = 1 + 1/(2y) - sqrt(1/y + 1/(4y^2)),  i.e. y (1 - x)^2 = x       (eq. 18)
* P_eff = (gamma - 1) rho [(1 - x) u_h + x u_c],  rho_dot* = (1 - beta) x rho / t*   (eq. 12)

and the threshold follows from requiring that the effective EOS join ordinary gas at 1e4 K:

* x_th = 1 + (A0 + 1)(u_c - u_4) / u_SN                             (eq. 22)
* rho_th = x_th / (1 - x_th)^2 (beta u_SN - (1 - beta) u_c)
           / (t0* Lambda_net(rho_th, u_h) / rho_th^2)                (eq. 23)

solved here self-consistently for rho_th (Lambda_net / rho^2 depends on rho through the
ionisation state when a UV background is on, and through Compton cooling).

Mean molecular weights (as SH03 and GADGET): u_SN, u_4 and the hot phase use fully ionised
primordial gas, mu = 4 / (8 - 5 (1 - X)) = 0.588 for X = 0.76; the cold clouds use neutral gas,
mu = 4 / (1 + 3 X) = 1.220. Lambda_net is the Katz96 net cooling of :mod:`hydrotools.cooling`
at the hot phase's temperature, found from u_h with mu iterated by the equilibrium solver.

Below rho_th gas is ordinary: x = 0, u = u_4 (1e4 K, ionised mu), no star formation.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numba
import numpy as np

from hydrotools.config import (
    ConfigError,
    check_fields,
    fraction,
    open_unit_interval,
    param,
    positive,
)
from hydrotools.constants import GAMMA, K_BOLTZMANN, M_PROTON, YEAR
from hydrotools.cooling import CoolingModel
from hydrotools.cooling.cooling import net_cooling_at_T, temperature_from_u
from hydrotools.errors import ConvergenceError, InputError
from hydrotools.units import flat_broadcast, positive_finite

_JIT = {"cache": True, "nogil": True}

#: Temperature at which the effective EOS joins ordinary gas [K] (SH03 section 3)
T_JOIN = 1e4


def mu_ionised(X: float) -> float:
    """Mean molecular weight of fully ionised H+He gas, 4 / (8 - 5 (1 - X))."""
    return 4.0 / (8.0 - 5.0 * (1.0 - X))


def mu_neutral(X: float) -> float:
    """Mean molecular weight of neutral H+He gas, 4 / (1 + 3 X)."""
    return 4.0 / (1.0 + 3.0 * X)


def u_from_T(T: float, mu: float) -> float:
    """Specific internal energy k T / ((gamma - 1) mu m_p) [erg g^-1]."""
    return K_BOLTZMANN * T / ((GAMMA - 1.0) * mu * M_PROTON)


@dataclasses.dataclass(frozen=True)
class SH03Params:
    """SH03 model parameters (defaults: SH03's), the ``sh03:`` config section.

    GADGET-4 names them ``MaxSfrTimescale``, ``FactorSN``, ``FactorEVP``, ``TempSupernova``,
    ``TempClouds``, ``WindEfficiency`` and ``WindEnergyFraction``. The hydrogen fraction is
    the gas's (:class:`~hydrotools.cooling.Gas`), so the energies that depend on it are
    properties of :class:`SH03Model`.

    Parameters
    ----------
    t0_star : float
        Star formation timescale at the threshold [yr] (2.1 Gyr).
    beta : float
        Mass fraction of massive stars that explode at once, in (0, 1) (0.1).
    A0 : float
        Cloud evaporation efficiency at the threshold (1000).
    T_SN : float
        Supernova temperature [K] (1e8); u_SN uses the ionised mu.
    T_cold : float
        Cold cloud temperature [K] (1000), below T_SN; u_c uses the neutral mu.
    wind_eta : float
        Wind mass loading eta (2, SH03 section 4.1).
    wind_chi : float
        Fraction chi of the SN energy carried by the wind, in (0, 1] (0.25).
    """

    t0_star: float = param(2.1e9, unit="yr", doc="SF timescale at threshold", check=positive)
    beta: float = param(0.1, doc="mass fraction of massive stars", check=open_unit_interval)
    A0: float = param(1000.0, doc="cloud evaporation efficiency at threshold", check=positive)
    T_SN: float = param(1e8, unit="K", doc="supernova temperature", check=positive)
    T_cold: float = param(1000.0, unit="K", doc="cold cloud temperature", check=positive)
    wind_eta: float = param(2.0, doc="wind mass loading", check=positive)
    wind_chi: float = param(0.25, doc="fraction of SN energy in the wind", check=fraction)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.T_cold < self.T_SN:
            raise ConfigError(
                "T_cold", f"must be below T_SN ({self.T_SN!r} K), got {self.T_cold!r} K"
            )


# -- kernels ------------------------------------------------------------------------------------
# layout of the SH03 parameter vector
S_T0, S_BETA, S_A0, S_USN, S_UC, S_U4, S_RHOTH, S_X, N_S = range(9)


@numba.njit(inline="always", **_JIT)
def density_scalings(rho, rho_th, A0):
    """``(t0* / t*, A)`` at gas density ``rho`` above the threshold ``rho_th`` (same units).

    t*(rho) = t0* (rho / rho_th)^(-1/2) (SH03 eq. 21) and A(rho) = A0 (rho / rho_th)^(-4/5)
    (eq. 19); scalars or arrays.
    """
    r = rho / rho_th
    return np.sqrt(r), A0 * r**-0.8


@numba.njit(inline="always", **_JIT)
def relaxed_energy(u, dt, x, u_eff, t_star, A, beta):
    """Specific energy of multiphase gas after ``dt``, relaxed towards ``u_eff``.

    u(t + dt) = u_eff + (u - u_eff) exp(-dt / tau), tau = t* (1 - x) / (x beta (1 + A)): the
    time on which the SN heating beta x rho / t* times (1 + A) evaporates the cold phase back
    into equilibrium (SH03 section 3, as GADGET-2 and GADGET-4 relax it); ``u_eff`` at once
    when x = 0. ``dt`` and ``t_star`` in the same unit, energies in the same unit.
    """
    if x > 0.0:
        tau = t_star * (1.0 - x) / (x * beta * (1.0 + A))
        return u_eff + (u - u_eff) * np.exp(-dt / tau)
    return u_eff


@numba.njit(inline="always", **_JIT)
def sfr_per_mass(x, t_star, beta):
    """Star formation rate per unit gas mass, rho_dot* / rho = (1 - beta) x / t* (SH03 eq. 12),
    in the inverse unit of ``t_star``; x the cold fraction, beta the massive-star fraction."""
    return (1.0 - beta) * x / t_star


@numba.njit(inline="always", **_JIT)
def cold_fraction(y: float) -> float:
    """x = 1 + 1/(2y) - sqrt(1/y + 1/(4y^2)) (SH03 eq. 18), written to stay accurate for small
    and large y: x = 2y / (1 + 2y + sqrt(1 + 4y)); 0 for y <= 0 (net heating)."""
    if y <= 0.0:
        return 0.0
    return 2.0 * y / (1.0 + 2.0 * y + np.sqrt(1.0 + 4.0 * y))


@numba.njit(**_JIT)
def effective_state(rho, s, table, params):
    """SH03 quasi-static state of gas at density ``rho`` [g cm^-3].

    Returns ``(x, u_h, u_eff, t_star [s], A, status)``; below rho_th: ``(0, u_4, u_4, inf, 0, 0)``.
    ``status`` is the cooling solver's (0 = fine).
    """
    rho_th = s[S_RHOTH]
    if rho <= rho_th:
        return 0.0, s[S_U4], s[S_U4], np.inf, 0.0, 0
    root_r, A = density_scalings(rho, rho_th, s[S_A0])
    t_star = s[S_T0] / root_r
    u_h = s[S_USN] / (1.0 + A) + s[S_UC]
    nH = s[S_X] * rho / M_PROTON
    T_h, xe, st = temperature_from_u(nH, u_h, -1.0, table, params)
    net, _, it = net_cooling_at_T(nH, T_h, xe, table, params)
    if it < 0:
        st = -1
    y = t_star * net / (rho * (s[S_BETA] * s[S_USN] - (1.0 - s[S_BETA]) * s[S_UC]))
    x = cold_fraction(y)
    u_eff = (1.0 - x) * u_h + x * s[S_UC]
    return x, u_h, u_eff, t_star, A, st


@numba.njit(parallel=True, **_JIT)
def effective_grid(rho, s, table, params, out, status):
    """:func:`effective_state` for every rho[k]; ``out`` (n, 5): x, u_h, u_eff, t_star, A."""
    for k in numba.prange(rho.size):
        x, u_h, u_eff, t_star, A, st = effective_state(rho[k], s, table, params)
        out[k, 0], out[k, 1], out[k, 2], out[k, 3], out[k, 4] = x, u_h, u_eff, t_star, A
        status[k] = st


# -- the model ------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class SH03Model:
    """SH03 parameters + the Katz96 cooling of the hot phase, with the threshold solved for.

    Parameters
    ----------
    params : SH03Params
    cooling : CoolingModel
        Net cooling of the hot phase; its hydrogen fraction is the model's.

    Attributes
    ----------
    rho_th : float
        Threshold density [g cm^-3] (SH03 eq. 23, solved self-consistently).
    """

    params: SH03Params = dataclasses.field(default_factory=SH03Params)
    cooling: CoolingModel = dataclasses.field(default_factory=CoolingModel)
    rho_th: float = dataclasses.field(init=False)
    vector: np.ndarray = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        p = self.params
        if not 0.0 < self.x_th < 1.0:
            raise InputError(
                f"x_th = {self.x_th:.4g} lies outside (0, 1): with A0 = {p.A0:g} the SN energy "
                f"(T_SN = {p.T_SN:g} K) cannot keep the hot phase above 1e4 K"
            )
        s = np.zeros(N_S)
        s[S_T0] = p.t0_star * YEAR
        s[S_BETA], s[S_A0], s[S_USN], s[S_UC], s[S_U4] = p.beta, p.A0, self.u_SN, self.u_c, self.u_4
        s[S_X] = self.hydrogen_fraction
        object.__setattr__(self, "vector", s)
        object.__setattr__(self, "rho_th", self._solve_threshold())
        s[S_RHOTH] = self.rho_th

    @property
    def hydrogen_fraction(self) -> float:
        """X of the gas (the cooling model's)."""
        return self.cooling.hydrogen_fraction

    @property
    def u_SN(self) -> float:
        """Supernova specific energy [erg g^-1] (T_SN, ionised mu)."""
        return u_from_T(self.params.T_SN, mu_ionised(self.hydrogen_fraction))

    @property
    def u_c(self) -> float:
        """Cold cloud specific energy [erg g^-1] (T_cold, neutral mu)."""
        return u_from_T(self.params.T_cold, mu_neutral(self.hydrogen_fraction))

    @property
    def u_4(self) -> float:
        """Specific energy of ordinary gas at 1e4 K [erg g^-1] (ionised mu, as SH03)."""
        return u_from_T(T_JOIN, mu_ionised(self.hydrogen_fraction))

    @property
    def epsilon_SN(self) -> float:
        """SN energy per unit mass of stars formed, beta u_SN / (1 - beta) [erg g^-1]."""
        return self.params.beta * self.u_SN / (1.0 - self.params.beta)

    @property
    def x_th(self) -> float:
        """Cold fraction at the threshold, 1 + (A0 + 1)(u_c - u_4) / u_SN (SH03 eq. 22)."""
        return 1.0 + (self.params.A0 + 1.0) * (self.u_c - self.u_4) / self.u_SN

    def _lambda_over_rho2(self, rho: float, u_h: float) -> float:
        nH = self.hydrogen_fraction * rho / M_PROTON
        T, xe, st = temperature_from_u(nH, u_h, -1.0, self.cooling.table, self.cooling.params)
        if st != 0:
            raise ConvergenceError(f"hot phase u_h = {u_h!r} erg/g has no temperature on the table")
        net = net_cooling_at_T(nH, T, xe, self.cooling.table, self.cooling.params)[0]
        return net / rho**2

    def _solve_threshold(self) -> float:
        """Fixed-point iteration of SH03 eq. 23 for rho_th (Lambda/rho^2 varies slowly with rho)."""
        p = self.params
        x = self.x_th
        u_h = self.u_SN / (1.0 + p.A0) + self.u_c
        energy = p.beta * self.u_SN - (1.0 - p.beta) * self.u_c
        factor = x / (1.0 - x) ** 2 * energy / (p.t0_star * YEAR)
        rho = 1e-24
        for _ in range(200):
            lam = self._lambda_over_rho2(rho, u_h)
            if not lam > 0:
                raise ConvergenceError(
                    f"no SH03 threshold: the hot phase (u_h = {u_h:.4g} erg/g) is net heated"
                )
            new = factor / lam
            if abs(new - rho) <= 1e-13 * new:
                return new
            rho = new
        raise ConvergenceError("the SH03 threshold iteration did not converge in 200 steps")

    @property
    def nH_th(self) -> float:
        """Threshold as a hydrogen number density [cm^-3]."""
        return self.hydrogen_fraction * self.rho_th / M_PROTON

    def evaluate(self, rho: Any) -> dict[str, np.ndarray]:
        """The quasi-static effective model at gas densities ``rho`` [g cm^-3].

        Returns
        -------
        dict of str to numpy.ndarray
            ``x_cold``, ``u_hot`` and ``u_eff`` [erg g^-1], ``t_star`` [yr] (inf below the
            threshold), ``A``, ``P_eff`` [erg cm^-3 = dyn cm^-2], ``T_eff`` [K] (u_eff with the
            ionised mu), ``sfr_per_mass`` [yr^-1] = (1 - beta) x / t*, and ``rho_sfr``
            [g cm^-3 s^-1], each of the shape of ``rho``.
        """
        r = positive_finite(rho, "g/cm^3", "rho")
        (flat,), shape = flat_broadcast(r)
        out = np.empty((flat.size, 5))
        status = np.empty(flat.size, dtype=np.int64)
        effective_grid(flat, self.vector, self.cooling.table, self.cooling.params, out, status)
        if np.any(status != 0):
            k = int(np.argmax(status != 0))
            raise ConvergenceError(f"the hot-phase cooling failed at rho = {flat[k]!r} g/cm^3")
        x, u_h, u_eff, t_star, A = (out[:, j].reshape(shape) for j in range(5))
        p = self.params
        with np.errstate(divide="ignore"):
            sfr_per_s = sfr_per_mass.py_func(x, t_star, p.beta)
        return {
            "x_cold": x,
            "u_hot": u_h,
            "u_eff": u_eff,
            "t_star": t_star / YEAR,
            "A": A,
            "P_eff": (GAMMA - 1.0) * r * u_eff,
            "T_eff": u_eff
            * (GAMMA - 1.0)
            * mu_ionised(self.hydrogen_fraction)
            * M_PROTON
            / K_BOLTZMANN,
            "sfr_per_mass": sfr_per_s * YEAR,
            "rho_sfr": sfr_per_s * r,
        }


def effective_eos_dataset(model: SH03Model, nH: np.ndarray) -> Any:
    """The quasi-static model over hydrogen densities ``nH`` [cm^-3] as an xarray Dataset.

    Dims ``n_H`` (with ``rho`` [g cm^-3] as a second coordinate); variables ``P_eff``, ``u_eff``,
    ``T_eff``, ``x_cold``, ``t_star``, ``sfr_per_mass``, ``u_hot``, ``A`` and ``gamma_eff``
    (d ln P_eff / d ln rho, by finite differences on the grid); attributes hold the
    threshold (``rho_threshold`` g cm^-3, ``n_H_threshold`` cm^-3), x_th, the mean molecular
    weights and every parameter.
    """
    import xarray as xr

    p = model.params
    X = model.hydrogen_fraction
    nH = positive_finite(nH, "cm^-3", "n_H")
    rho = nH * M_PROTON / X
    e = model.evaluate(rho)
    meta = {
        "P_eff": ("effective pressure (gamma-1) rho u_eff", "dyn cm^-2"),
        "u_eff": ("effective specific energy (1-x) u_h + x u_c", "erg g^-1"),
        "T_eff": ("effective temperature of u_eff (fully ionised mu)", "K"),
        "x_cold": ("cold cloud mass fraction", "1"),
        "t_star": ("star formation timescale t*", "yr"),
        "sfr_per_mass": ("star formation rate per gas mass (1-beta) x / t*", "yr^-1"),
        "u_hot": ("hot phase specific energy", "erg g^-1"),
        "A": ("cloud evaporation efficiency", "1"),
    }
    e["gamma_eff"] = np.gradient(np.log(e["P_eff"]), np.log(rho)) if rho.size > 1 else np.ones(1)
    meta["gamma_eff"] = ("effective polytropic index d ln P_eff / d ln rho", "1")
    ds = xr.Dataset(
        {
            k: ("n_H", e[k], {"long_name": long, "units": units})
            for k, (long, units) in meta.items()
        },
        coords={
            "n_H": ("n_H", nH, {"long_name": "hydrogen number density", "units": "cm^-3"}),
            "rho": ("n_H", rho, {"long_name": "gas density", "units": "g cm^-3"}),
        },
    )
    ds.attrs.update(
        title="SH03 quasi-static effective equation of state",
        kind="sh03_eos",
        rho_threshold=model.rho_th,
        n_H_threshold=model.nH_th,
        x_threshold=model.x_th,
        mu_hot=mu_ionised(X),
        mu_cold=mu_neutral(X),
        mu_note="u_SN, u_4 and the hot phase: fully ionised mu; cold clouds: neutral mu",
        u_SN=model.u_SN,
        u_cold=model.u_c,
        u_4=model.u_4,
        t0_star_yr=p.t0_star,
        beta=p.beta,
        A0=p.A0,
        T_SN=p.T_SN,
        T_cold=p.T_cold,
        hydrogen_fraction=X,
        cooling=(
            f"Katz96, UV background {model.cooling.uvb.describe()}, z = {model.cooling.redshift:g}"
        ),
    )
    return ds
