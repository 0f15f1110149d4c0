"""The Kennicutt law of a self-gravitating gas sheet with the SH03 effective EOS.

Hydrostatic equilibrium of a plane-parallel sheet, dP/dz = -rho g and dg/dz = 4 pi G rho with
g(0) = 0, integrates once in the half-column s(z) = int_0^z rho dz' (g = 4 pi G s):

    dP/ds = -4 pi G s   =>   P(s) = P_0 - 2 pi G s^2 .

So the total column is Sigma_gas = 2 sqrt(P_0 / (2 pi G)) whatever the EOS, and the star
formation surface density is an integral over the column,

    Sigma_SFR = 2 int_0^{s_max} (rho_dot* / rho)(rho(P_0 - 2 pi G s^2)) ds ,

where rho(P) inverts the effective EOS P_eff(rho) (monotonic: isothermal at 1e4 K below
rho_th, stiffer above). Only gas above rho_th (P > P_th) forms stars, so the integrand is
smooth on [0, s_th] and Gauss-Legendre quadrature converges fast.

Kennicutt (1998, ApJ 498, 541): Sigma_SFR = 2.5e-4 (Sigma_gas / 1 Msun pc^-2)^1.4 Msun yr^-1 kpc^-2.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from hydrotools.constants import G_NEWTON, KPC, M_PROTON, M_SUN, YEAR
from hydrotools.errors import InputError
from hydrotools.sfr.sh03 import SH03Model

PC = KPC / 1e3
#: Kennicutt (1998) normalisation [Msun yr^-1 kpc^-2] and slope
KENNICUTT_A = 2.5e-4
KENNICUTT_N = 1.4
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(96)


def kennicutt_1998(sigma_gas: np.ndarray) -> np.ndarray:
    """Kennicutt (1998) Sigma_SFR [Msun yr^-1 kpc^-2] for Sigma_gas [Msun pc^-2]."""
    return KENNICUTT_A * np.asarray(sigma_gas) ** KENNICUTT_N


def sheet_columns(
    log_P: np.ndarray,
    rate_per_mass: np.ndarray,
    P0: np.ndarray,
    P_cut: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Columns of hydrostatic self-gravitating sheets for a tabulated EOS.

    Parameters
    ----------
    log_P : numpy.ndarray, shape (n,)
        ln P [dyn cm^-2] of the EOS on a density grid, P increasing with density.
    rate_per_mass : numpy.ndarray, shape (n,)
        rho_dot* / rho [s^-1] on the same grid.
    P0 : numpy.ndarray, shape (m,)
        Midplane pressures [dyn cm^-2].
    P_cut : float
        Pressure below which the rate is zero (the threshold), [dyn cm^-2].

    Returns
    -------
    (sigma, sigma_rate) : tuple of numpy.ndarray, shape (m,)
        2 sqrt(P0 / (2 pi G)) [g cm^-2] and 2 int rate rho dz [g cm^-2 s^-1], the latter by
        96-point Gauss-Legendre quadrature over the star-forming part of the column.
    """
    if np.any(np.diff(log_P) <= 0):
        raise InputError("the effective EOS is not monotonic on this density range")
    sigma = 2.0 * np.sqrt(P0 / (2.0 * np.pi * G_NEWTON))
    out = np.zeros(P0.shape)
    for k, p0 in enumerate(P0):
        if p0 <= P_cut:
            continue
        s_cut = np.sqrt((p0 - P_cut) / (2.0 * np.pi * G_NEWTON))
        s = 0.5 * s_cut * (_GL_NODES + 1.0)
        lp = np.log(p0 - 2.0 * np.pi * G_NEWTON * s**2)
        rate = np.interp(lp, log_P, rate_per_mass)
        out[k] = 2.0 * 0.5 * s_cut * np.sum(_GL_WEIGHTS * rate)
    return sigma, out


def kennicutt_relation(model: SH03Model, nH0: np.ndarray) -> xr.Dataset:
    """Sigma_gas and Sigma_SFR of hydrostatic sheets with midplane densities ``nH0`` [cm^-3].

    Returns
    -------
    xarray.Dataset
        Over ``n_H0`` (midplane hydrogen density): ``sigma_gas`` [Msun pc^-2], ``sigma_sfr``
        [Msun yr^-1 kpc^-2], ``sigma_sfr_kennicutt`` (the 1998 law at the same Sigma_gas),
        ``ratio`` (model / Kennicutt), ``P0`` [dyn cm^-2]; attributes ``slope`` (log-log fit
        over 20 <= Sigma_gas <= 1000 Msun pc^-2), ``slope_dense`` (over the densest half of the
        midplanes) and ``ratio_median`` (median model/Kennicutt over 20-1000 Msun pc^-2).
    """
    nH0 = np.asarray(nH0, dtype=float)
    if nH0.ndim != 1 or nH0.size < 2 or not np.all(np.isfinite(nH0) & (nH0 > 0)):
        raise InputError("midplane densities must be at least two finite values > 0 cm^-3")
    X = model.hydrogen_fraction
    rho0 = nH0 * M_PROTON / X
    # tabulate the EOS from well below threshold to the densest midplane (fine in log rho)
    rho_grid = np.logspace(np.log10(model.rho_th) - 3, np.log10(rho0.max()) + 1e-9, 4000)
    grid = model.evaluate(rho_grid)
    P0 = model.evaluate(rho0)["P_eff"]
    P_th = float(model.evaluate(model.rho_th)["P_eff"])
    sigma, sfr = sheet_columns(np.log(grid["P_eff"]), grid["sfr_per_mass"] / YEAR, P0, P_th)
    sigma_gas = sigma / M_SUN * PC**2
    sigma_sfr = sfr / M_SUN * YEAR * KPC**2
    ks = kennicutt_1998(sigma_gas)

    def fit(sel: np.ndarray) -> float:
        sel = sel & (sigma_sfr > 0)
        if sel.sum() < 2:
            return float("nan")
        return float(np.polyfit(np.log10(sigma_gas[sel]), np.log10(sigma_sfr[sel]), 1)[0])

    disks = (sigma_gas >= 20.0) & (sigma_gas <= 1000.0)
    slope = fit(disks)
    slope_dense = fit(np.arange(nH0.size) >= nH0.size // 2)
    ratio_median = float(np.median((sigma_sfr / ks)[disks])) if disks.any() else float("nan")
    ds = xr.Dataset(
        {
            "sigma_gas": (
                "n_H0",
                sigma_gas,
                {"long_name": "gas surface density", "units": "Msun pc^-2"},
            ),
            "sigma_sfr": (
                "n_H0",
                sigma_sfr,
                {"long_name": "star formation rate surface density", "units": "Msun yr^-1 kpc^-2"},
            ),
            "sigma_sfr_kennicutt": (
                "n_H0",
                ks,
                {"long_name": "Kennicutt (1998) law at sigma_gas", "units": "Msun yr^-1 kpc^-2"},
            ),
            "ratio": (
                "n_H0",
                sigma_sfr / ks,
                {"long_name": "sigma_sfr / Kennicutt (1998)", "units": "1"},
            ),
            "P0": ("n_H0", P0, {"long_name": "midplane effective pressure", "units": "dyn cm^-2"}),
        },
        coords={
            "n_H0": (
                "n_H0",
                nH0,
                {"long_name": "midplane hydrogen number density", "units": "cm^-3"},
            )
        },
    )
    ds.attrs.update(
        title="Kennicutt relation of self-gravitating SH03 sheets",
        kind="sh03_kennicutt",
        slope=slope,
        slope_range="fit over 20 <= Sigma_gas <= 1000 Msun/pc^2",
        slope_dense=slope_dense,
        ratio_median=ratio_median,
        kennicutt="Kennicutt 1998: 2.5e-4 (Sigma_gas / Msun pc^-2)^1.4 Msun/yr/kpc^2",
        rho_threshold=model.rho_th,
        n_H_threshold=model.nH_th,
    )
    return ds
