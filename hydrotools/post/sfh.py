"""Star formation histories of a snapshot's stars and of a run's diagnostics, as datasets
(``hydrotools post sfh``, ``hydrotools sfr history``); the arithmetic is
:mod:`hydrotools.sfr.history`'s.

What a snapshot stores of its stars:

* GADGET-4 (and hydrotools' GADGET-4 dialect): ``PartType4/StellarFormationTime``, the scale
  factor at formation when ``ComovingIntegrationOn`` is 1, the simulation time otherwise;
  ``Masses`` are the stars' masses, which in GADGET-4's SH03 model (and ours) never change
  after formation (no stellar mass loss: the fraction beta returned by supernovae is taken out
  of the rate, StarFormationRate = (1 - beta) x m_cold / t*), so they are the initial masses
  and the history integrates to the stellar mass in the box. These are read as stored, with
  only the file's unit system and h (``UnitMass_in_g / HubbleParam``), so that fields without
  per-dataset unit attributes (GADGET-4 writes none on StellarFormationTime) do not matter.
* SWIFT: ``BirthScaleFactors`` (cosmological runs) or ``BirthTimes``, and ``InitialMasses``
  when the stellar model stores them (else ``Masses``), through the reader's units.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

from hydrotools.constants import M_SUN, YEAR
from hydrotools.errors import InputError
from hydrotools.sfr import history as H

if TYPE_CHECKING:
    from hydrotools.io.readers import Snapshot

#: the SFR density's units and the stellar mass fraction's definition, as every output says
SFRD_UNITS = "Msun yr^-1 Mpc^-3"
FRACTION_DEFINITION = (
    "stellar mass / (Omega_b rho_crit,0 V), the fraction of the cosmic baryons in stars as "
    "Springel & Hernquist (2003) quote it (rho_crit,0 = 3 H0^2 / (8 pi G), V the comoving box)"
)


@dataclasses.dataclass(frozen=True)
class StarRecord:
    """What one snapshot says of its stars' formation.

    Attributes
    ----------
    source : str
    comoving : bool
        Formation times are scale factors (else times [Gyr] since the run's start).
    formation : numpy.ndarray, shape (N,)
        Scale factor (comoving) or time [Gyr] of each star's formation.
    mass_msun : numpy.ndarray, shape (N,)
        Mass each star formed with [Msun].
    mass_field : str
        The dataset the masses came from (``Masses`` or SWIFT's ``InitialMasses``).
    time : float
        The snapshot's scale factor (comoving) or time [Gyr].
    volume_mpc3 : float
        Box volume [comoving Mpc^3, h divided out].
    omega_m, omega_b, h : float or None
        The cosmology (comoving snapshots).
    gas_sfr_msun_yr : float or None
        The total StarFormationRate the snapshot's gas records, if it has one [Msun yr^-1].
    """

    source: str
    comoving: bool
    formation: np.ndarray
    mass_msun: np.ndarray
    mass_field: str
    time: float
    volume_mpc3: float
    omega_m: float | None = None
    omega_b: float | None = None
    h: float | None = None
    gas_sfr_msun_yr: float | None = None

    def cosmology(self) -> Any:
        """The astropy cosmology (comoving snapshots)."""
        return H.flat_lcdm(self.omega_m, self.h, self.omega_b)


def _swift_cosmology(snap: Snapshot) -> tuple[float, float, float]:
    from hydrotools.io.readers.base import open_h5, scalar

    with open_h5(snap.meta.path) as f:
        c = dict(f["Cosmology"].attrs) if "Cosmology" in f else {}
    try:
        return tuple(float(scalar(c[k])) for k in ("Omega_m", "Omega_b", "h"))
    except KeyError as exc:
        raise InputError(f"{snap.meta.path}: Cosmology has no {exc.args[0]}") from None


def _gadget_cosmology(snap: Snapshot) -> tuple[float, float, float]:
    """Omega0, OmegaBaryon and h from the ``Parameters`` group's attributes (hydrotools'
    files keep their run's parameter set as JSON in ``meta.parameters``, GADGET-4's attributes
    beside it)."""
    from hydrotools.io.readers.base import open_h5, scalar

    with open_h5(snap.meta.path) as f:
        p = dict(f["Parameters"].attrs) if "Parameters" in f else {}
    p = {**snap.meta.parameters, **{k: scalar(v) for k, v in p.items()}}
    missing = [k for k in ("Omega0", "OmegaLambda", "OmegaBaryon") if k not in p]
    if missing:
        raise InputError(f"{snap.meta.path}: Parameters has no {', '.join(missing)}")
    om, ol = float(p["Omega0"]), float(p["OmegaLambda"])
    if abs(om + ol - 1.0) > 1e-3:
        raise InputError(
            f"{snap.meta.path}: Omega0 + OmegaLambda = {om + ol:g}: only flat cosmologies are "
            "supported"
        )
    # HubbleParam from the attributes: the hydrotools reader's meta.hubble looks in the
    # Header and the JSON only
    return om, float(p["OmegaBaryon"]), float(p.get("HubbleParam", snap.meta.hubble))


def _positive_sum(part: dict[str, np.ndarray], offset: int) -> float:
    """A chunk's total star formation rate: SWIFT's negative values are the last star
    formation times, not rates."""
    sfr = part["StarFormationRate"]
    return float(np.sum(np.where(sfr > 0, sfr, 0.0)))


def read_stars(snap: Snapshot, allow_none: bool = False, stream: Any = None) -> StarRecord:
    """The formation record of ``snap``'s stars (PartType4); InputError without stars unless
    ``allow_none`` (a run before its first star: an empty record). The stars' formation
    times and masses are read whole (stars are a fraction of the particles); the gas's total
    star formation rate is summed chunk by chunk on ``stream`` (a
    :class:`~hydrotools.post.chunked.Stream`; default one thread)."""
    from hydrotools.io.readers.swift import SwiftReader

    m = snap.meta
    none = m.counts.get(4, 0) == 0
    if none and not allow_none:
        raise InputError(f"{m.path}: no stars (PartType4 is empty or absent)")
    fields = [] if none else snap.fields(4)
    swift = isinstance(snap.reader, SwiftReader)
    om, ob, h = (None, None, None)
    if m.comoving:
        om, ob, h = _swift_cosmology(snap) if swift else _gadget_cosmology(snap)
    # the h in the file's units (SWIFT's have none)
    hubble = m.hubble if swift or h is None else h
    time_unit_s = m.units["UnitLength_in_cm"] / m.units["UnitVelocity_in_cm_per_s"] / hubble
    if none:
        formation, mass, mass_field = np.zeros(0), np.zeros(0), "Masses"
    elif swift:
        name = "BirthScaleFactors" if m.comoving else "StellarFormationTime"
        if name not in fields:
            raise InputError(f"{m.path}: PartType4 has no {name} (SWIFT's birth times)")
        values = np.asarray(snap.particles(4, [name])[name].values, dtype=float)
        formation = values if m.comoving else values / H.GYR  # BirthTimes in s
        mass_field = "InitialMasses" if "InitialMasses" in fields else "Masses"
        mass = np.asarray(snap.particles(4, [mass_field])[mass_field].values) / M_SUN
    else:
        if "StellarFormationTime" not in fields:
            raise InputError(f"{m.path}: PartType4 has no StellarFormationTime")
        stored = np.asarray(snap.stored(4, "StellarFormationTime"), dtype=float)
        formation = stored if m.comoving else stored * time_unit_s / H.GYR
        mass_field = "Masses"
        mass = (
            np.asarray(snap.stored(4, "Masses"), dtype=float)
            * m.units["UnitMass_in_g"]
            / hubble
            / M_SUN
        )
    time = m.scale_factor if m.comoving else m.time * time_unit_s / H.GYR
    box_mpc = m.box * m.units["UnitLength_in_cm"] / hubble / H.MPC  # comoving
    gas_sfr = None
    if m.counts.get(0, 0) and "StarFormationRate" in snap.fields(0):
        from hydrotools.post.chunked import Stream, run

        stream = stream or Stream()
        gas = snap.particles(0, ["StarFormationRate"])
        total = run(gas, ["StarFormationRate"], _positive_sum, stream, stream.chunk(8))
        gas_sfr = float(total or 0.0) * YEAR / M_SUN
    return StarRecord(
        source=str(m.path),
        comoving=m.comoving,
        formation=formation,
        mass_msun=mass,
        mass_field=mass_field,
        time=float(time),
        volume_mpc3=float(np.prod(box_mpc)),
        omega_m=om,
        omega_b=ob,
        h=h,
        gas_sfr_msun_yr=gas_sfr,
    )


def _var(dims: str | tuple[str, ...], values: Any, units: str, long_name: str) -> xr.Variable:
    return xr.Variable(
        dims, np.asarray(values, dtype=float), {"units": units, "long_name": long_name}
    )


def star_history(rec: StarRecord, bins: int, t_start_gyr: float | None = None) -> xr.Dataset:
    """The SFR density of ``rec``'s stars in ``bins`` equal bins of cosmic time (of time, for
    a non-comoving snapshot) from ``t_start_gyr`` (default: the first star's formation) to
    the snapshot, with Poisson errors, the stellar mass fraction at each bin's end and, for a
    comoving snapshot, the HS03 and Madau & Dickinson references in its cosmology.

    Dataset: dims ``bin`` and (comoving) ``model``; every variable with units and long_name.
    """
    if rec.comoving:
        cosmo = rec.cosmology()
        t_form = H.cosmic_time_gyr(cosmo, rec.formation)
        t_end = float(H.cosmic_time_gyr(cosmo, rec.time))
    else:
        t_form, t_end = rec.formation, rec.time
    t0 = float(np.min(t_form)) if t_start_gyr is None else float(t_start_gyr)
    if not t0 < t_end:
        raise InputError(f"{rec.source}: the stars formed at the snapshot's time: no history")
    late = t_form > t_end * (1 + 1e-9)
    if np.any(late):
        raise InputError(
            f"{rec.source}: {int(late.sum())} stars formed after the snapshot's time "
            f"({'a' if rec.comoving else 't'} = {rec.time:g})"
        )
    edges = np.linspace(t0, t_end, bins + 1)
    binned = H.sfrd_from_stars(np.minimum(t_form, t_end), rec.mass_msun, edges, rec.volume_mpc3)
    tlabel = "cosmic time" if rec.comoving else "time"
    data = {
        "time_min": _var("bin", edges[:-1], "Gyr", f"{tlabel} at the bin's start"),
        "time_max": _var("bin", edges[1:], "Gyr", f"{tlabel} at the bin's end"),
        "time": _var("bin", binned.t_mid, "Gyr", f"{tlabel} at the bin's centre"),
        "sfrd": _var("bin", binned.sfrd, SFRD_UNITS, "comoving SFR density from the stars"),
        "sfrd_error": _var(
            "bin", binned.sfrd_error, SFRD_UNITS, "Poisson error of sfrd (star count per bin)"
        ),
        "n_stars": _var("bin", binned.count, "1", "stars formed in the bin"),
        "mass_formed": _var("bin", binned.mass, "Msun", "stellar mass formed in the bin"),
    }
    attrs: dict[str, Any] = {
        "kind": "star_formation_history",
        "source": rec.source,
        "comoving": int(rec.comoving),
        "volume_mpc3": rec.volume_mpc3,
        "stellar_mass_msun": float(np.sum(rec.mass_msun)),
        "n_stars": int(rec.mass_msun.size),
        "mass_field": rec.mass_field,
        "masses": "initial masses: the stars' masses do not change after formation"
        if rec.mass_field == "Masses"
        else "SWIFT's InitialMasses",
        "bins": "equal intervals of cosmic time" if rec.comoving else "equal intervals of time",
    }
    if rec.comoving:
        z_of = lambda t: 1.0 / H.scale_factor_at(cosmo, t, a_max=1.0) - 1.0  # noqa: E731
        data["redshift"] = _var("bin", z_of(binned.t_mid), "1", "redshift at the bin's centre")
        data["redshift_max"] = _var("bin", z_of(edges[:-1]), "1", "redshift at the bin's start")
        data["redshift_min"] = _var("bin", z_of(edges[1:]), "1", "redshift at the bin's end")
        baryons = rec.omega_b * H.critical_density_msun_mpc3(cosmo) * rec.volume_mpc3
        data["stellar_fraction"] = _var(
            "bin", np.cumsum(binned.mass) / baryons, "1", "stellar mass fraction at the bin's end"
        )
        z_model = np.linspace(0.0, max(10.0, float(data["redshift_max"].values[0])), 501)
        data["model_redshift"] = _var("model", z_model, "1", "redshift of the references")
        E = np.asarray(cosmo.efunc(z_model), dtype=float)
        data["sfrd_hs03"] = _var(
            "model",
            H.hernquist_springel(E),
            SFRD_UNITS,
            "Hernquist & Springel (2003) fit in this cosmology",
        )
        data["sfrd_md14"] = _var(
            "model",
            H.madau_dickinson(z_model),
            SFRD_UNITS,
            "Madau & Dickinson (2014) eq. 15 (Salpeter IMF)",
        )
        attrs.update(
            redshift=1.0 / rec.time - 1.0,
            scale_factor=rec.time,
            HubbleParam=rec.h,
            Omega0=rec.omega_m,
            OmegaBaryon=rec.omega_b,
            stellar_fraction=float(np.sum(rec.mass_msun) / baryons),
            stellar_fraction_definition=FRACTION_DEFINITION,
            baryon_mass_msun=baryons,
            hs03="rho_dot(0) chi^2 / (1 + alpha (chi-1)^3 exp(beta chi^1.75)), chi = "
            f"(H/H0)^(2/3), alpha = {H.HS03_ALPHA}, beta = {H.HS03_BETA}, rho_dot(0) = "
            f"{H.HS03_RHO0} Msun/yr/Mpc^3 (HS03's h = 0.7 normalisation, kept)",
            md14="0.015 (1+z)^2.7 / (1 + ((1+z)/2.9)^5.6) Msun/yr/Mpc^3, Salpeter IMF",
        )
    else:
        attrs["time_gyr"] = rec.time
    if rec.gas_sfr_msun_yr is not None:
        gas = H.sfrd_from_rates(rec.gas_sfr_msun_yr, rec.volume_mpc3)
        last, err = float(binned.sfrd[-1]), float(binned.sfrd_error[-1])
        attrs.update(
            gas_sfrd=float(gas),
            gas_sfrd_note="the gas's own StarFormationRate at the snapshot / V [Msun/yr/Mpc^3]",
            last_bin_minus_gas_sigma=(last - gas) / err if err > 0 else float("nan"),
        )
    return xr.Dataset(data, attrs=attrs)


@dataclasses.dataclass(frozen=True)
class DiagnosticsHistory:
    """The SFR history of a cosmological run's ``diagnostics.nc``.

    Attributes
    ----------
    a : numpy.ndarray, shape (m,)
        Scale factor of each row.
    sfrd : numpy.ndarray, shape (m,)
        Comoving SFR density [Msun yr^-1 Mpc^-3].
    stellar_mass_msun : numpy.ndarray, shape (m,) or None
    volume_mpc3, omega_m, omega_b, h : float
    """

    a: np.ndarray
    sfrd: np.ndarray
    stellar_mass_msun: np.ndarray | None
    volume_mpc3: float
    omega_m: float
    omega_b: float
    h: float


DIAGNOSTICS_ATTRS = (
    "HubbleParam",
    "Omega0",
    "OmegaBaryon",
    "BoxSize",
    "UnitLength_in_cm",
    "UnitMass_in_g",
    "UnitVelocity_in_cm_per_s",
)


def diagnostics_history(diag: xr.Dataset, where: str = "diagnostics.nc") -> DiagnosticsHistory:
    """The SFR density against a of a cosmological run's diagnostics: ``sfr`` [internal mass
    / internal time] over the comoving box (``BoxSize`` [internal length]); h-scaled units
    (length/h, mass/h) are converted with ``HubbleParam`` (the SFR's h cancels: (M/h)/(T/h)).

    Raises
    ------
    InputError
        A run that is not cosmological, without ``sfr``, or without the attributes needed.
    """
    if int(diag.attrs.get("ComovingIntegrationOn", 0) or 0) != 1:
        raise InputError(
            f"{where}: not a cosmological run (ComovingIntegrationOn is not 1): the cosmic "
            "star formation history needs comoving integration"
        )
    missing = [k for k in DIAGNOSTICS_ATTRS if k not in diag.attrs]
    if missing:
        raise InputError(f"{where}: attributes {', '.join(missing)} are missing")
    if "sfr" not in diag:
        raise InputError(f"{where}: no sfr variable (a run without star formation)")
    g = {k: float(diag.attrs[k]) for k in DIAGNOSTICS_ATTRS}
    h = g["HubbleParam"]
    unit_time = g["UnitLength_in_cm"] / g["UnitVelocity_in_cm_per_s"]  # x 1/h, as the mass
    sfr_msun_yr = np.asarray(diag["sfr"].values, dtype=float) * (
        g["UnitMass_in_g"] / unit_time * YEAR / M_SUN
    )
    volume = (g["BoxSize"] * g["UnitLength_in_cm"] / h / H.MPC) ** 3
    stellar = None
    if "stellar_mass" in diag:
        stellar = np.asarray(diag["stellar_mass"].values) * g["UnitMass_in_g"] / h / M_SUN
    return DiagnosticsHistory(
        a=np.asarray(diag["time"].values, dtype=float),
        sfrd=H.sfrd_from_rates(sfr_msun_yr, volume),
        stellar_mass_msun=stellar,
        volume_mpc3=volume,
        omega_m=g["Omega0"],
        omega_b=g["OmegaBaryon"],
        h=h,
    )


def run_history(diag: DiagnosticsHistory, rec: StarRecord, bins: int) -> xr.Dataset:
    """Both estimates of a run: its diagnostics' SFR density (rows ``step``, and averaged
    over the stars' bins of cosmic time) beside the last snapshot's stars
    (:func:`star_history`, binned from the run's first row), with the pull
    (stars - diagnostics) / Poisson error per bin."""
    if not rec.comoving:
        raise InputError(f"{rec.source}: not a comoving snapshot, unlike the run's diagnostics")
    for name, ours, theirs in (
        ("Omega0", diag.omega_m, rec.omega_m),
        ("HubbleParam", diag.h, rec.h),
        ("comoving volume [Mpc^3]", diag.volume_mpc3, rec.volume_mpc3),
    ):
        if not np.isclose(ours, theirs, rtol=1e-6):
            raise InputError(
                f"{rec.source}: {name} = {theirs:g}, the diagnostics {ours:g}: not this run's "
                "snapshot"
            )
    cosmo = rec.cosmology()
    t_rows = H.cosmic_time_gyr(cosmo, diag.a)
    ds = star_history(rec, bins, t_start_gyr=float(t_rows[0]))
    binned = H.bin_average(t_rows, diag.sfrd, np.append(ds["time_min"].values, ds["time_max"][-1]))
    err = ds["sfrd_error"].values
    with np.errstate(divide="ignore", invalid="ignore"):
        pull = np.where(err > 0, (ds["sfrd"].values - binned) / err, np.nan)
    ds["diagnostics_redshift"] = _var("step", 1.0 / diag.a - 1.0, "1", "redshift of the row")
    ds["diagnostics_sfrd"] = _var(
        "step", diag.sfrd, SFRD_UNITS, "comoving SFR density of the gas (diagnostics sfr / V)"
    )
    ds["diagnostics_sfrd_binned"] = _var(
        "bin", binned, SFRD_UNITS, "diagnostics SFR density averaged over the bin's time"
    )
    ds["pull"] = _var("bin", pull, "1", "(sfrd - diagnostics_sfrd_binned) / sfrd_error")
    if diag.stellar_mass_msun is not None:
        baryons = ds.attrs["baryon_mass_msun"]
        ds["diagnostics_stellar_fraction"] = _var(
            "step", diag.stellar_mass_msun / baryons, "1", "stellar mass fraction (diagnostics)"
        )
    filled = np.isfinite(pull)
    ds.attrs.update(
        pull_chi2=float(np.sum(pull[filled] ** 2)),
        pull_bins=int(filled.sum()),
        pull_max_abs=float(np.max(np.abs(pull[filled]))) if filled.any() else float("nan"),
    )
    return ds
