"""A gas parcel cooling at fixed density: T(t), u(t) as an xarray dataset."""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from hydrotools.constants import M_PROTON, YEAR
from hydrotools.cooling.chemistry import chemistry_parcel
from hydrotools.cooling.cooling import U_PER_T
from hydrotools.cooling.evolve import cool_parcel
from hydrotools.cooling.model import SPECIES, CoolingModel
from hydrotools.cooling.tables import SPECIES_LONG_NAMES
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
    extra = {
        "net_cooling": (
            "time",
            net,
            {"long_name": "net cooling rate Lambda_net", "units": "erg s^-1 cm^-3"},
        ),
        "x_e": ("time", eq["x_e"], {"long_name": "n_e / n_H", "units": "1"}),
        "mu": ("time", eq["mu"], {"long_name": "mean molecular weight", "units": "1"}),
    }
    return _parcel_dataset(
        model,
        nH,
        rho,
        t,
        T_out,
        u_out,
        extra,
        title="Isochoric cooling of a gas parcel (backward Euler)",
        steps=int(steps),
        step_fraction=step_fraction,
    )


def _parcel_dataset(
    model: CoolingModel,
    nH: float,
    rho: float,
    t: np.ndarray,
    T: np.ndarray,
    u: np.ndarray,
    extra: dict,
    **attrs: Any,
) -> xr.Dataset:
    """A parcel's Dataset over ``time`` [yr]: T, u, the ``extra`` variables, n_H and rho, with
    ``attrs`` and the model's UV background, redshift and X."""
    data = {
        "T": ("time", T, {"long_name": "temperature", "units": "K"}),
        "u": ("time", u, {"long_name": "specific internal energy", "units": "erg g^-1"}),
        **extra,
        "n_H": ((), nH, {"long_name": "hydrogen number density", "units": "cm^-3"}),
        "rho": ((), rho, {"long_name": "gas density", "units": "g cm^-3"}),
    }
    time = ("time", t / YEAR, {"long_name": "time since the start", "units": "yr"})
    ds = xr.Dataset(data, coords={"time": time})
    ds.attrs.update(
        attrs,
        uv_background=model.uvb.describe(),
        redshift=model.redshift,
        hydrogen_fraction=model.hydrogen_fraction,
    )
    return ds


def evolve_parcel_species(
    model: CoolingModel,
    nH: float,
    T0: float,
    t_end: float,
    n_output: int = 200,
    pieces: int = 32,
    step_factor: float = 0.01,
    max_substeps: int = 1_000_000,
    dlnT_record: float = 0.02,
    species0: dict | None = None,
) -> xr.Dataset:
    """Cool a parcel with non-equilibrium chemistry (:mod:`hydrotools.cooling.chemistry`).

    The parcel of hydrogen density ``nH`` [cm^-3] starts at ``T0`` [K] with the equilibrium
    species of ``model`` (or ``species0``, checked by :meth:`CoolingModel.check_species`) and
    is integrated for ``t_end`` [s]: species by backward differentiation, sub-cycled on the
    chemistry and cooling time scales (each sub-step at most ``step_factor`` of the shortest;
    0.01, as :func:`evolve_parcel`'s default, where runs would take Grackle's 0.1). Records
    as :func:`evolve_parcel`; each output interval is cut into ``pieces`` parts where events
    may be recorded.

    Returns
    -------
    xarray.Dataset
        Over ``time`` [yr]: ``T``, ``u``, ``net_cooling`` (with the parcel's own species),
        ``x_HI`` ... ``x_e``, ``mu`` and ``x_e_equilibrium`` (the equilibrium x_e at the
        parcel's T: the ionisation lag is ``x_e - x_e_equilibrium``); scalar ``n_H``, ``rho``.
    """
    if not (np.isfinite(t_end) and t_end > 0):
        raise InputError(f"t_end must be finite and > 0, got {t_end!r} s")
    if not (np.isfinite(step_factor) and step_factor > 0):
        raise InputError(f"step_factor must be finite and > 0, got {step_factor!r}")
    eq0 = model.equilibrium(nH, T0)
    ions = model.check_species(eq0 if species0 is None else species0)
    s0 = tuple(float(a) for a in ions)
    xe0 = s0[1] + s0[3] + 2.0 * s0[4]
    mu0 = (1.0 + 4.0 * model.y) / (1.0 + model.y + xe0)
    u0 = U_PER_T * T0 / mu0
    rho = nH * M_PROTON / model.hydrogen_fraction
    t_out = output_times(t_end, n_output)
    rec = np.empty((t_out.size + 1 + 4 * n_output, 9))
    n, steps = chemistry_parcel(
        nH,
        rho,
        u0,
        s0,
        t_out,
        pieces,
        dlnT_record,
        step_factor,
        max_substeps,
        model.table,
        model.params,
        rec,
    )
    if steps < 0:
        raise ConvergenceError(
            f"the non-equilibrium parcel (n_H = {nH!r} cm^-3, T0 = {T0!r} K) failed or took "
            f"more than {max_substeps} sub-steps in one interval"
        )
    rec = rec[:n]
    t, u_out, T_out = rec[:, 0], rec[:, 1], rec[:, 2]
    sp = {name: rec[:, 3 + j] for j, name in enumerate(SPECIES)}
    net = model.net_cooling_species(nH, T_out, sp)
    eq = model.equilibrium(nH, T_out)
    mu = (1.0 + 4.0 * model.y) / (1.0 + model.y + sp["x_e"])
    extra = {
        "net_cooling": (
            "time",
            net,
            {
                "long_name": "net cooling rate Lambda_net of the parcel's species",
                "units": "erg s^-1 cm^-3",
            },
        ),
    }
    for name in SPECIES:
        extra[name] = ("time", sp[name], {"long_name": SPECIES_LONG_NAMES[name], "units": "1"})
    extra["mu"] = ("time", mu, {"long_name": "mean molecular weight", "units": "1"})
    extra["x_e_equilibrium"] = (
        "time",
        eq["x_e"],
        {"long_name": "n_e / n_H in ionisation equilibrium at the parcel's T", "units": "1"},
    )
    return _parcel_dataset(
        model,
        nH,
        rho,
        t,
        T_out,
        u_out,
        extra,
        title="Isochoric cooling of a gas parcel with non-equilibrium H+He chemistry",
        chemistry="non_equilibrium (backward differentiation, sub-cycled; Anninos et al. 1997)",
        steps=int(steps),
        step_factor=step_factor,
    )


def non_equilibrium_parcel(
    model: CoolingModel,
    nH: float,
    T0: float,
    t_end: float,
    step_fraction: float = 0.01,
    n_output: int = 200,
) -> xr.Dataset:
    """:func:`evolve_parcel_species` with the equilibrium parcel of :func:`evolve_parcel`
    (the same start, steps and outputs) beside it, on its own time axis ``time_equilibrium``:
    ``T_equilibrium_parcel``, ``x_e_equilibrium_parcel`` (what ``cooling evolve
    --non-equilibrium`` writes and plots)."""
    ds = evolve_parcel_species(model, nH, T0, t_end, n_output=n_output, step_factor=step_fraction)
    eq = evolve_parcel(model, nH, T0, t_end, step_fraction, n_output)
    ds = ds.assign_coords(
        time_equilibrium=(
            "time_equilibrium",
            eq["time"].values,
            {"long_name": "time since the start, equilibrium parcel", "units": "yr"},
        )
    )
    ds["T_equilibrium_parcel"] = (
        "time_equilibrium",
        eq["T"].values,
        {"long_name": "temperature of the equilibrium-chemistry parcel", "units": "K"},
    )
    ds["x_e_equilibrium_parcel"] = (
        "time_equilibrium",
        eq["x_e"].values,
        {"long_name": "n_e / n_H of the equilibrium-chemistry parcel", "units": "1"},
    )
    ds.attrs["equilibrium_parcel_steps"] = int(eq.attrs["steps"])
    return ds
