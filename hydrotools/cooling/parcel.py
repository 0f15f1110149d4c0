"""A gas parcel cooling at fixed density: T(t), u(t) as an xarray dataset."""

from __future__ import annotations

import numpy as np
import xarray as xr

from hydrotools.constants import M_PROTON, YEAR
from hydrotools.cooling.evolve import cool_parcel
from hydrotools.cooling.model import CoolingModel
from hydrotools.errors import ConvergenceError, InputError


def output_times(t_end: float, n_output: int) -> np.ndarray:
    """``n_output`` log-spaced times from ``1e-6 t_end`` to ``t_end`` (exactly)."""
    t = np.logspace(np.log10(t_end) - 6, np.log10(t_end), max(n_output, 2))
    t[-1] = t_end
    return t


def evolve_parcel(
    model: CoolingModel,
    nH: float,
    T0: float,
    t_end: float,
    step_fraction: float = 0.01,
    n_output: int = 200,
    max_steps: int = 10_000_000,
    dlnT_record: float = 0.02,
) -> xr.Dataset:
    """Cool a parcel of hydrogen density ``nH`` [cm^-3] from ``T0`` [K] for ``t_end`` [s].

    Integrates du/dt = -Lambda_net/rho with the backward-Euler step of
    :func:`hydrotools.cooling.evolve.cool_isochoric`, each step at most ``step_fraction`` of
    the current cooling time. The state is recorded at t = 0, at ``n_output`` log-spaced times
    and wherever ln T moved by more than ``dlnT_record`` in between (at most ``4 n_output``
    such records), so fast drops are resolved in the output.

    Returns
    -------
    xarray.Dataset
        Over ``time`` [yr]: ``T`` [K], ``u`` [erg g^-1], ``net_cooling`` [erg s^-1 cm^-3],
        ``x_e``, ``mu``; scalar ``n_H`` and ``rho``.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end!r} s")
    if not step_fraction > 0:
        raise InputError(f"step_fraction must be > 0, got {step_fraction!r}")
    u0 = float(model.internal_energy(nH, T0))
    rho = nH * M_PROTON / model.hydrogen_fraction
    t_out = output_times(t_end, n_output)
    rec = np.empty((t_out.size + 1 + 4 * n_output, 3))
    n, steps = cool_parcel(
        u0, rho, t_out, step_fraction, max_steps, dlnT_record, model.table, model.params, rec
    )
    if steps < 0:
        raise ConvergenceError(
            f"the parcel integration (n_H = {nH!r} cm^-3, T0 = {T0!r} K) failed or took more "
            f"than {max_steps} steps"
        )
    t, u_out, T_out = rec[:n].T
    eq = model.equilibrium(nH, T_out)
    net = model.net_cooling(nH, T_out)
    time = ("time", t / YEAR, {"long_name": "time since the start", "units": "yr"})
    ds = xr.Dataset(
        {
            "T": ("time", T_out, {"long_name": "temperature", "units": "K"}),
            "u": ("time", u_out, {"long_name": "specific internal energy", "units": "erg g^-1"}),
            "net_cooling": (
                "time",
                net,
                {"long_name": "net cooling rate Lambda_net", "units": "erg s^-1 cm^-3"},
            ),
            "x_e": ("time", eq["x_e"], {"long_name": "n_e / n_H", "units": "1"}),
            "mu": ("time", eq["mu"], {"long_name": "mean molecular weight", "units": "1"}),
            "n_H": ((), nH, {"long_name": "hydrogen number density", "units": "cm^-3"}),
            "rho": ((), rho, {"long_name": "gas density", "units": "g cm^-3"}),
        },
        coords={"time": time},
    )
    ds.attrs.update(
        title="Isochoric cooling of a gas parcel (backward Euler)",
        steps=int(steps),
        step_fraction=step_fraction,
        uv_background=model.uvb.describe(),
        redshift=model.redshift,
        hydrogen_fraction=model.hydrogen_fraction,
    )
    return ds
