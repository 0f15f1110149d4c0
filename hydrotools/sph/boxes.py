"""Checks of the subgrid test boxes against the stand-alone models they couple.

Each box (``configs/sph/{cooling_box,sf_box,wind_box,katz96_box}.yaml``) writes a
``diagnostics.nc``; :func:`box_checks` reads the run's parameters back from it and compares:

* cooling boxes: the mass-weighted mean temperature against ``hydrotools cooling evolve``
  (:func:`hydrotools.cooling.parcel.evolve_parcel`) for gas at the box's density and initial
  temperature. Where T drops on a time scale much shorter than t (|d ln T / d ln t| > 10, the
  fall through the hydrogen peak) a relative error in T measures nothing but a tiny shift in
  time, so there the times at which the two cross fixed temperatures are compared instead;
* star-forming boxes: the stellar mass formed against the running integral of the expected
  mass sum_i m_i [1 - exp(-r_i dt)] of the model rates, in units of its Poisson scatter
  m_* sqrt(N) (N the expected number of star particles);
* wind boxes: the launched wind mass against eta times the stellar mass.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import xarray as xr

from hydrotools.config import build
from hydrotools.constants import M_SUN, YEAR
from hydrotools.cooling.parcel import evolve_parcel, evolve_parcel_species
from hydrotools.errors import DataFileError
from hydrotools.runloop import require_complete
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import gas_particle_mass

#: temperatures whose crossing times are compared in cooling boxes [K]
CROSSINGS = (5e5, 2e5, 1e5, 5e4, 2e4)


def run_config(ds: xr.Dataset) -> SPHRunConfig:
    """The config of the run that wrote the diagnostics ``ds``."""
    if "parameters" not in ds.attrs or "mean_nH" not in ds:
        raise DataFileError("not the diagnostics.nc of an SPH box with subgrid physics")
    return build(SPHRunConfig, json.loads(ds.attrs["parameters"]))


def cooling_reference(ds: xr.Dataset, cfg: SPHRunConfig) -> xr.Dataset:
    """``cooling evolve`` for the box's gas: its initial mean n_H and T, the run's UVB (and
    ``--non-equilibrium`` when the run's chemistry is)."""
    ph = cfg.physics
    model = ph.gas.cooling()
    t_end = float(ds["time"][-1]) * _time_unit(ds)
    step = ph.cooling_time_step if ph.cooling_time_step > 0 else 0.01
    nH0 = float(ds["mean_nH"][0])
    T0 = float(ds["mean_temperature"][0])
    if ph.chemistry == "non_equilibrium":  # the same chemistry, sub-steps of at most step
        return evolve_parcel_species(model, nH0, T0, t_end, n_output=400, step_factor=step)
    return evolve_parcel(model, nH0, T0, t_end, step, n_output=400)


def _time_unit(ds: xr.Dataset) -> float:
    return float(ds.attrs["UnitLength_in_cm"]) / float(ds.attrs["UnitVelocity_in_cm_per_s"])


def box_checks(ds: xr.Dataset, source: str = "diagnostics.nc") -> dict[str, Any]:
    """The check numbers of a box's diagnostics (see the module docstring).

    Raises
    ------
    InputError
        If the run did not reach its end (:func:`hydrotools.runloop.require_complete`):
        the numbers of a run that stopped part-way would be scored as if it had finished.
    """
    cfg = run_config(ds)
    require_complete(ds, source)
    ph = cfg.physics
    t = ds["time"].values * _time_unit(ds)
    out: dict[str, Any] = {"t_end_Myr": float(t[-1] / YEAR / 1e6)}
    E0 = float(ds["total_energy"][0])
    if ph.star_formation == "none":
        ref = cooling_reference(ds, cfg)
        t_ref = ref["time"].values * YEAR
        T_ref = ref["T"].values
        T = ds["mean_temperature"].values
        T_at = np.exp(np.interp(t, t_ref, np.log(T_ref)))
        slope = np.gradient(np.log(T_at), np.log(np.maximum(t, t[1] * 1e-3)))
        smooth = np.abs(slope) < 10
        out["max_T_error_smooth"] = float(np.max(np.abs(T[smooth] / T_at[smooth] - 1)))
        crossing = []
        for level in CROSSINGS:
            if T.min() < level < T[0] and T_ref.min() < level:
                tb = np.interp(-np.log(level), -np.log(T), t)
                tr = np.interp(-np.log(level), -np.log(T_ref), t_ref)
                crossing.append(abs(tb / tr - 1))
        out["max_crossing_time_error"] = float(max(crossing)) if crossing else 0.0
        out["final_T_K"] = float(T[-1])
        out["final_T_reference_K"] = float(T_ref[-1])
        out["final_T_error"] = float(T[-1] / T_ref[-1] - 1)
        drift = ds["total_energy"] + ds["radiated_energy"] - E0
        out["energy_plus_radiated_drift"] = float(np.max(np.abs(drift)) / abs(E0))
        return out
    m_star = gas_particle_mass(cfg) / ph.stars_per_gas
    unit_mass_msun = float(ds.attrs["UnitMass_in_g"]) / M_SUN
    M = float(ds["stellar_mass"][-1])
    E = float(ds["expected_stellar_mass"][-1])
    n_expected = E / m_star
    out.update(
        stellar_mass_Msun=M * unit_mass_msun,
        expected_stellar_mass_Msun=E * unit_mass_msun,
        star_particles=int(ds["n_star_particles"][-1]),
        expected_star_particles=float(n_expected),
        stellar_mass_sigma=float((M - E) / (m_star * np.sqrt(max(n_expected, 1e-300)))),
    )
    if ph.winds:
        W = float(ds["wind_mass"][-1])
        eta = ph.sh03.wind_eta
        n_w = float(ds["n_wind_launches"][-1])
        rel = np.sqrt(1.0 / max(n_w, 1e-300) + 1.0 / max(n_expected, 1e-300))
        out.update(
            wind_mass_Msun=W * unit_mass_msun,
            wind_to_star_ratio=float(W / M) if M > 0 else float("nan"),
            eta=eta,
            wind_ratio_sigma=float((W / (eta * M) - 1.0) / rel) if M > 0 else float("nan"),
        )
    return out
