"""Time evolution of a multiphase SH03 parcel at fixed volume (the seed's "MultiPhase schemes").

State: rho_c, rho_h (cold and hot gas densities), rho_c u_c, rho_h u_h (their energy
densities) and rho_* (stars formed). With rho = rho_c + rho_h, t* and A from
:mod:`hydrotools.sfr.sh03`, Lambda = Lambda_net(rho_h, u_h) the Katz96 net cooling of the hot
phase at its own density, and f = 0 above rho_th (thermal instability on), 1 below:

    d rho_c / dt        = -rho_c/t* - A beta rho_c/t* + (1-f) Lambda / (u_h - u_c)
    d rho_h / dt        =  beta rho_c/t* + A beta rho_c/t* - (1-f) Lambda / (u_h - u_c)
    d (rho_c u_c) / dt  = -rho_c u_c/t* - A beta rho_c u_c/t* + (1-f) u_c Lambda / (u_h - u_c)
    d (rho_h u_h) / dt  =  beta rho_c/t* (u_SN + u_c) + A beta rho_c u_c/t*
                           - (u_h - f u_c) Lambda / (u_h - u_c)
    d rho_* / dt        =  (1 - beta) rho_c / t*

(SH03 eqs. 3-11). Gas + stars is conserved exactly by these equations. Below the threshold
there is no star formation or evaporation (t* = inf), as in SH03.

The system is stiff (hot-phase cooling takes ~Myr, star formation ~Gyr): it is integrated with
scipy's Radau in scaled variables (densities / rho_0, energy densities / (rho_0 u_SN), time /
t0*), with a bound on the number of right-hand-side evaluations.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.integrate import solve_ivp

from hydrotools.constants import M_PROTON, YEAR
from hydrotools.cooling.cooling import net_cooling_at_T, temperature_from_u
from hydrotools.errors import ConvergenceError, InputError
from hydrotools.sfr.sh03 import SH03Model, density_scalings


class _Budget(Exception):
    pass


def evolve_multiphase(
    model: SH03Model,
    nH: float,
    t_end: float,
    T_hot0: float = 1e6,
    x0: float = 0.0,
    n_output: int = 400,
    rtol: float = 1e-8,
    max_evaluations: int = 2_000_000,
) -> xr.Dataset:
    """Evolve a parcel of initial hydrogen density ``nH`` [cm^-3] for ``t_end`` [yr].

    Parameters
    ----------
    model : SH03Model
    nH : float
        Initial (total gas) hydrogen density [cm^-3].
    t_end : float
        Duration [yr].
    T_hot0 : float
        Initial temperature of the hot phase [K] (its u uses the equilibrium mu).
    x0 : float
        Initial cold mass fraction (cold gas at u_c).
    n_output : int
        Output times (log-spaced from 1e-4 t_end, plus t = 0).
    rtol : float
        Relative tolerance of the Radau integration.
    max_evaluations : int
        Bound on right-hand-side evaluations; exceeding it raises ConvergenceError.

    Returns
    -------
    xarray.Dataset
        Over ``time`` [yr]: ``rho_cold``, ``rho_hot``, ``rho_star`` [g cm^-3], ``u_cold``,
        ``u_hot``, ``u_eff`` (the specific effective energy (rho_c u_c + rho_h u_h)/rho)
        [erg g^-1], ``x_cold``, ``sfr_per_mass`` [yr^-1], and the quasi-static predictions at
        the parcel's current density ``x_cold_qs``, ``u_eff_qs``, ``sfr_per_mass_qs``.
    """
    for name, v in (("nH", nH), ("t_end", t_end), ("T_hot0", T_hot0)):
        if not (np.isfinite(v) and v > 0):
            raise InputError(f"{name} must be finite and > 0, got {v!r}")
    if not 0.0 <= x0 < 1.0:
        raise InputError(f"x0 must lie in [0, 1), got {x0!r}")
    p = model.params
    cool = model.cooling
    X = model.hydrogen_fraction
    rho0 = nH * M_PROTON / X
    u_SN, u_c, beta = model.u_SN, model.u_c, p.beta
    t0 = p.t0_star * YEAR
    rho_th = model.rho_th
    u_h0 = float(cool.internal_energy(nH, T_hot0))
    table, cparams = cool.table, cool.params
    count = [0]

    def hot_cooling(rho_h: float, u_h: float) -> float:
        """Lambda_net(rho_h, u_h) [erg s^-1 cm^-3]."""
        if rho_h <= 0.0:
            return 0.0
        nH_h = X * rho_h / M_PROTON
        T, xe, st = temperature_from_u(nH_h, u_h, -1.0, table, cparams)
        if st < 0:
            raise ConvergenceError(f"hot phase temperature failed at u_h = {u_h!r} erg/g")
        return net_cooling_at_T(nH_h, T, xe, table, cparams)[0]

    def rhs(tau, Y):
        count[0] += 1
        if count[0] > max_evaluations:
            raise _Budget
        c, h, cu, hu, _ = Y
        c = max(c, 0.0)
        h = max(h, 1e-300)
        rho = (c + h) * rho0
        u_h = hu / h * u_SN
        uc = cu / c if c > 1e-12 else u_c / u_SN  # the cold phase's own energy (stays u_c)
        if rho > rho_th:
            inv_t, A = density_scalings(rho, rho_th, p.A0)  # 1/t* in units of 1/t0*
            f = 0.0
        else:
            inv_t = 0.0
            A = 0.0
            f = 1.0
        lam = hot_cooling(h * rho0, u_h) * t0 / (rho0 * u_SN)  # scaled Lambda
        du = u_h / u_SN - uc
        sf = c * inv_t
        ti = (1.0 - f) * lam / du
        return [
            -sf - A * beta * sf + ti,
            beta * sf + A * beta * sf - ti,
            -sf * uc - A * beta * sf * uc + ti * uc,
            beta * sf * (1.0 + uc) + A * beta * sf * uc - (u_h / u_SN - f * uc) * lam / du,
            (1.0 - beta) * sf,
        ]

    Y0 = [x0, 1.0 - x0, x0 * u_c / u_SN, (1.0 - x0) * u_h0 / u_SN, 0.0]
    t_out = np.concatenate([[0.0], np.logspace(np.log10(t_end) - 4, np.log10(t_end), n_output)])
    tau_out = t_out * YEAR / t0
    tau_out[-1] = t_end * YEAR / t0
    try:
        sol = solve_ivp(
            rhs,
            (0.0, tau_out[-1]),
            Y0,
            method="Radau",
            t_eval=tau_out,
            rtol=rtol,
            atol=1e-14,
        )
    except _Budget:
        raise ConvergenceError(
            f"the multiphase integration needed more than {max_evaluations} evaluations"
        ) from None
    if not sol.success:
        raise ConvergenceError(f"the multiphase integration failed: {sol.message}")
    c, h, cu, hu, s = sol.y
    rho_gas = (c + h) * rho0
    u_cold = np.where(c > 0, cu / np.where(c > 0, c, 1.0) * u_SN, u_c)
    u_hot = hu / h * u_SN
    x = c / (c + h)
    u_eff = (cu + hu) / (c + h) * u_SN
    qs = model.evaluate(rho_gas)
    inv_t = np.where(rho_gas > rho_th, density_scalings(rho_gas, rho_th, p.A0)[0] / t0, 0.0)
    sfr = (1.0 - beta) * c / (c + h) * inv_t * YEAR

    def var(v, long, units):
        return ("time", v, {"long_name": long, "units": units})

    ds = xr.Dataset(
        {
            "rho_cold": var(c * rho0, "cold phase density", "g cm^-3"),
            "rho_hot": var(h * rho0, "hot phase density", "g cm^-3"),
            "rho_star": var(s * rho0, "density of stars formed", "g cm^-3"),
            "u_cold": var(u_cold, "cold phase specific energy", "erg g^-1"),
            "u_hot": var(u_hot, "hot phase specific energy", "erg g^-1"),
            "u_eff": var(
                u_eff, "specific effective energy (rho_c u_c + rho_h u_h)/rho", "erg g^-1"
            ),
            "x_cold": var(x, "cold gas mass fraction", "1"),
            "sfr_per_mass": var(sfr, "star formation rate per gas mass", "yr^-1"),
            "x_cold_qs": var(qs["x_cold"], "quasi-static cold fraction at rho(t)", "1"),
            "u_eff_qs": var(qs["u_eff"], "quasi-static effective energy at rho(t)", "erg g^-1"),
            "sfr_per_mass_qs": var(
                qs["sfr_per_mass"], "quasi-static SFR per gas mass at rho(t)", "yr^-1"
            ),
        },
        coords={"time": ("time", t_out, {"long_name": "time since the start", "units": "yr"})},
    )
    ds.attrs.update(
        title="SH03 multiphase parcel at fixed volume",
        kind="sh03_parcel",
        n_H_initial=nH,
        rho_initial=rho0,
        rho_threshold=rho_th,
        n_H_threshold=model.nH_th,
        rhs_evaluations=count[0],
        integrator=f"scipy solve_ivp Radau, rtol={rtol:g}",
    )
    return ds
