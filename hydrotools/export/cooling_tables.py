"""Katz96 cooling in the table formats production codes read.

SWIFT's EAGLE cooling (Wiersma, Schaye & Smith 2009; SWIFT's ``src/cooling/EAGLE/
cooling_tables.c``, which fixes the format):

* a folder with ``redshifts.dat`` (first line: the number of redshifts, which must be 49;
  then one redshift per line, increasing) and one HDF5 file per redshift named
  ``z_%1.3f.hdf5``, plus ``z_8.989nocompton.hdf5`` and ``z_photodis.hdf5`` that SWIFT reads
  above the last redshift (it then adds Compton cooling off the CMB analytically);
* every file holds ``Header/Number_of_temperature_bins`` (176), ``Number_of_density_bins``
  (41), ``Number_of_helium_fractions`` (7), ``Number_of_metals`` (9),
  ``Header/Abundances/Number_of_abundances`` (11) and ``Solar_mass_fractions``; the axes
  ``Solar/Temperature_bins`` [K], ``Solar/Hydrogen_density_bins`` [cm^-3],
  ``Metal_free/Helium_mass_fraction_bins`` (Y / (X + Y)) and
  ``Metal_free/Temperature/Energy_density_bins`` [erg g^-1], each evenly spaced (in log10 for
  T, n_H and u) because SWIFT locates a value by its distance from the first bin;
* ``Metal_free/Net_Cooling`` (He, T, n_H): Lambda_net / n_H^2 [erg cm^3 s^-1], positive for
  cooling (SWIFT takes du/dt = -Net_Cooling n_H X / m_p); ``Metal_free/Electron_density_over_n_h``
  (He, T, n_H); ``Metal_free/Temperature/Temperature`` (He, u, n_H) [K], from which SWIFT
  interpolates log10 T in log10 u; ``Solar/Electron_density_over_n_h`` (T, n_H) and
  ``<Element>/Net_Cooling`` (T, n_H) for the nine metals, which scale metal-line cooling.

hydrotools writes the metal-free part from its Katz96 equilibrium (with the table's UV
background and Compton term at each redshift) and zero metal-line rates, so that SWIFT's
EAGLE cooling of metal-free gas reproduces Katz96 cooling up to its table interpolation.

GADGET-4's TREECOOL (its ``coolsfr::ReadIonizeParams``): seven columns per row, log10(1+z),
Gamma_HI, Gamma_HeI, Gamma_HeII [s^-1], eps_HI, eps_HeI, eps_HeII [erg s^-1]; rows after the
first with Gamma_HI = 0 are ignored and a table must keep at least one, so a background of
zero rates cannot be written (GADGET-4 switches the background off in non-comoving runs
anyway); GADGET-4 interpolates log10 of the rates linearly in log10(1+z) and sets them to zero
beyond the last row.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from hydrotools.cooling.equilibrium import P_COMPTON
from hydrotools.cooling.model import CoolingModel
from hydrotools.cooling.uvb import NoUVB, TreecoolUVB, UVBackground, read_treecool
from hydrotools.errors import InputError
from hydrotools.io.datasets import atomic_path

#: SWIFT's compile-time sizes of the EAGLE tables (``cooling_tables.h``).
N_REDSHIFTS, N_TEMPERATURE, N_DENSITY, N_HE, N_METALS, N_ABUNDANCES = 49, 176, 41, 7, 9, 11

#: The metals in the order SWIFT reads their groups.
METALS = (
    "Carbon",
    "Nitrogen",
    "Oxygen",
    "Neon",
    "Magnesium",
    "Silicon",
    "Sulphur",
    "Calcium",
    "Iron",
)

#: Axes of the exported tables: log10 T = 2..9 (0.04 dex), log10 n_H = -8..2 (0.25 dex).
LOG_T_RANGE = (2.0, 9.0)
LOG_NH_RANGE = (-8.0, 2.0)
#: Spacing of the 7 helium mass fractions, centred on the model's 1 - X.
HE_STEP = 0.01
#: The last table redshift (SWIFT's high-redshift file names carry it).
Z_MAX = 8.989


def eagle_redshifts() -> np.ndarray:
    """49 redshifts from 0 to 8.989, evenly spaced in log10(1+z), rounded to the 3 decimals
    of SWIFT's file names (``z_%1.3f.hdf5``)."""
    lz = np.linspace(0.0, np.log10(1.0 + Z_MAX), N_REDSHIFTS)
    return np.round(10.0**lz - 1.0, 3)


def eagle_axes(hydrogen_fraction: float) -> dict[str, np.ndarray]:
    """The T [K], n_H [cm^-3] and helium-fraction axes of the exported tables."""
    y0 = 1.0 - hydrogen_fraction
    he = y0 + HE_STEP * (np.arange(N_HE) - N_HE // 2)
    if he[0] <= 0.0 or he[-1] >= 1.0:
        raise InputError(
            f"gas.hydrogen_fraction = {hydrogen_fraction}: the helium axis leaves (0, 1)"
        )
    return {
        "T": 10.0 ** np.linspace(*LOG_T_RANGE, N_TEMPERATURE),
        "nH": 10.0 ** np.linspace(*LOG_NH_RANGE, N_DENSITY),
        "He": he,
    }


def _energy_axis(models: list[CoolingModel], T: np.ndarray, nH: np.ndarray) -> np.ndarray:
    """u [erg/g] bins, evenly spaced in log10 u, inside the u(T) range of every model and
    density (so that every T(u) lies on the rate tables)."""
    lo = max(float(m.internal_energy(nH, T[0]).max()) for m in models)
    hi = min(float(m.internal_energy(nH, T[-1]).min()) for m in models)
    return 10.0 ** np.linspace(np.log10(lo) + 1e-6, np.log10(hi) - 1e-6, N_TEMPERATURE)


def _slice(
    models: list[CoolingModel], axes: dict[str, np.ndarray], u: np.ndarray, z: float, compton: bool
) -> dict[str, np.ndarray]:
    """The metal-free tables of one redshift."""
    T, nH = axes["T"], axes["nH"]
    net = np.empty((N_HE, N_TEMPERATURE, N_DENSITY))
    xe = np.empty_like(net)
    temp = np.empty_like(net)
    for k, base in enumerate(models):
        m = base.with_redshift(z)
        if not compton:  # SWIFT adds Compton cooling itself above the last table redshift
            m.params[P_COMPTON] = 0.0
        res = m.channels(nH[:, None], T[None, :])  # (n_H, T)
        net[k] = (res["net_cooling"] / nH[:, None] ** 2).T
        xe[k] = res["x_e"].T
        temp[k] = m.temperature(nH[:, None], u[None, :]).T
    return {"net": net, "xe": xe, "temp": temp}


def write_eagle_tables(
    out_dir: str | Path, hydrogen_fraction: float, uvb: UVBackground, log_T_step: float = 1e-3
) -> list[Path]:
    """Write SWIFT's EAGLE cooling tables (metal-free part) of a Katz96 model.

    Parameters
    ----------
    out_dir : str or Path
        The folder (``EAGLECooling:dir_name``); created.
    hydrogen_fraction : float
        X of the model; the helium axis is centred on 1 - X.
    uvb : UVBackground
    log_T_step : float
        Rate-table step of the :class:`CoolingModel`.

    Returns
    -------
    list of Path
        The files written (``redshifts.dat`` first).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    axes = eagle_axes(hydrogen_fraction)
    models = [CoolingModel(1.0 - y, uvb, 0.0, log_T_step) for y in axes["He"]]
    u = _energy_axis(models, axes["T"], axes["nH"])
    zs = eagle_redshifts()
    written = [out / "redshifts.dat"]
    with atomic_path(written[0]) as tmp:
        Path(tmp).write_text(f"{N_REDSHIFTS}\n" + "".join(f"{z:.3f}\n" for z in zs))
    y0 = N_HE // 2
    jobs = [(f"z_{z:.3f}.hdf5", float(z), True) for z in zs]
    jobs += [(f"z_{Z_MAX:.3f}nocompton.hdf5", Z_MAX, False), ("z_photodis.hdf5", Z_MAX, False)]
    for name, z, compton in jobs:
        tab = _slice(models, axes, u, z, compton)
        path = out / name
        with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
            h = f.create_group("Header")
            for key, n in (
                ("Number_of_temperature_bins", N_TEMPERATURE),
                ("Number_of_density_bins", N_DENSITY),
                ("Number_of_helium_fractions", N_HE),
                ("Number_of_metals", N_METALS),
            ):
                h.create_dataset(key, data=np.int32(n))
            h.create_dataset("Redshift", data=np.float32(z))
            h.attrs["written_by"] = "hydrotools export cooling-table (Katz96 primordial cooling)"
            h.attrs["uv_background"] = uvb.describe()
            ab = h.create_group("Abundances")
            ab.create_dataset("Number_of_abundances", data=np.int32(N_ABUNDANCES))
            # placeholders: only ratios of the particles' metal fractions to these enter
            # SWIFT's rates, and every metal-line rate here is zero
            solar = np.full(N_ABUNDANCES, 1e-3)
            solar[:2] = hydrogen_fraction, 1.0 - hydrogen_fraction
            ab.create_dataset("Solar_mass_fractions", data=solar.astype(np.float32))
            s = f.create_group("Solar")
            s.create_dataset("Temperature_bins", data=axes["T"].astype(np.float32))
            s.create_dataset("Hydrogen_density_bins", data=axes["nH"].astype(np.float32))
            s.create_dataset("Electron_density_over_n_h", data=tab["xe"][y0].astype(np.float32))
            mf = f.create_group("Metal_free")
            mf.create_dataset("Helium_mass_fraction_bins", data=axes["He"].astype(np.float32))
            mf.create_dataset("Net_Cooling", data=tab["net"].astype(np.float32))
            mf.create_dataset("Electron_density_over_n_h", data=tab["xe"].astype(np.float32))
            t = mf.create_group("Temperature")
            t.create_dataset("Energy_density_bins", data=u.astype(np.float32))
            t.create_dataset("Temperature", data=tab["temp"].astype(np.float32))
            zero = np.zeros((N_TEMPERATURE, N_DENSITY), dtype=np.float32)
            for metal in METALS:
                f.create_group(metal).create_dataset("Net_Cooling", data=zero)
        written.append(path)
    return written


def treecool_rows(uvb: UVBackground, log_zp1_max: float = 1.0, step: float = 0.005) -> np.ndarray:
    """TREECOOL rows (log10(1+z), six rates) of a background: a TREECOOL file's own rows, or
    the rates every ``step`` in log10(1+z) up to ``log_zp1_max``."""
    if isinstance(uvb, NoUVB):
        raise InputError(
            "uvb none has no TREECOOL: GADGET-4 needs at least one row with Gamma_HI > 0 "
            "(and switches the background off in non-comoving runs)"
        )
    if isinstance(uvb, TreecoolUVB):
        return read_treecool(Path(uvb.path))
    lz = np.arange(0.0, log_zp1_max + step / 2, step)
    rows = [np.concatenate([[x], uvb.rates(10.0**x - 1.0).as_array()]) for x in lz]
    rows = [r for r in rows if r[1] > 0.0]
    return np.array(rows)


def write_treecool(path: str | Path, uvb: UVBackground) -> Path:
    """Write the TREECOOL file of a UV background (GADGET-4's ``TreecoolFile``)."""
    rows = treecool_rows(uvb)
    path = Path(path)
    lines = [f"{r[0]:.4f} " + " ".join(f"{v:.6e}" for v in r[1:]) + "\n" for r in rows]
    with atomic_path(path) as tmp:
        Path(tmp).write_text("".join(lines))
    return path
