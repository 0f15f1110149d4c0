"""SPH runs from a config: problems, the state the shared run loop advances, snapshots.

:func:`run` drives an :class:`SPHSimulation` through :func:`hydrotools.runloop.run_loop`. A
run writes ``snapshot_NNN.hdf5`` (GADGET-4 format, :mod:`hydrotools.io.writers`) at
``n_snapshots`` evenly spaced times and ``diagnostics.nc`` (conserved quantities, step size and
neighbour counts per step), every file atomically; without an output folder the snapshots
stay in memory. ``resume=True`` restarts from the last snapshot in the folder; because the
state is stored in float64 and the force sums run in a fixed order, the resumed run reaches
the same state as an uninterrupted one.

Comoving runs (``cosmology.enabled``: problems ``zeldovich`` and ``cosmo``) take the scale
factor a as their time, from ``cosmology.z_start`` to ``z_end``, in global steps in ln a
(:func:`hydrotools.sph.step.comoving_kdk_step`, :func:`~hydrotools.sph.step.comoving_step`);
their snapshots are GADGET-4's cosmological ones (``Time`` = a, ``Redshift``, the cosmology,
``ComovingIntegrationOn`` = 1, ``Velocities`` = w / a^1.5, per-dataset ``a_scaling`` /
``h_scaling`` / ``to_cgs``) with the canonical velocities w beside them for exact restarts,
and their diagnostics hold physical energies, ``redshift`` and ``cosmic_time``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from hydrotools.config import describe
from hydrotools.constants import M_PROTON, M_SUN, YEAR
from hydrotools.cosmology.background import Background, Epoch
from hydrotools.errors import ConvergenceError, DataFileError, InputError
from hydrotools.io import read_snapshot, write_snapshot
from hydrotools.io.writers.swift import swift_kernel, write_swift_snapshot
from hydrotools.runloop import DiagnosticsLayout, OutputFormat, run_loop
from hydrotools.sph import ics, schemes
from hydrotools.sph.config import SchemeConfig, SPHRunConfig
from hydrotools.sph.gravity import EXTERNAL_POTENTIAL, GRAV_ACC, POTENTIAL, Gravity
from hydrotools.sph.particles import (
    DECOUPLED_UNTIL,
    Collisionless,
    Expansion,
    Particles,
    SPHParams,
    wrap,
)
from hydrotools.sph.step import (
    comoving_kdk_step,
    comoving_step,
    compute_forces,
    conserved,
    courant_step,
    kdk_step,
    sort_by_cell,
)
from hydrotools.sph.subgrid import (
    SFR,
    X_COLD,
    Stars,
    StepReport,
    Subgrid,
    equilibrium_state,
    species_from_snapshot,
    species_snapshot_fields,
)
from hydrotools.sph.timebins import advance, advance_comoving
from hydrotools.threads import serial_below
from hydrotools.units import UnitSystem

#: below this many gas particles a run steps on one thread: ``benchmarks/bench_threads.py``
#: found two threads no faster up to 2,304 particles (2-D Gresho, load 7 on 2 cores) and
#: 1.1x faster at 4,096
PARALLEL_MIN_PARTICLES = 4096


def scheme_params(cfg: SPHRunConfig) -> SPHParams:
    """The SPHParams a config describes (box from the problem)."""
    box = {
        "sod": (2.0, 0.25, 0.25),
        "sedov": (1.0, 1.0, 1.0),
        "gresho": (1.0, 1.0, 1.0),
        "box": (cfg.box_size,) * 3,
        "kh": (1.0, 1.0, 1.0),
        # isolated spheres (open boundaries): the box only places them, at its centre
        "evrard": (2.0, 2.0, 2.0),
        "plummer": (2.0, 2.0, 2.0),
        "zeldovich": (cfg.box_size,) * 3,
        "cosmo": (cfg.box_size,) * 3,
    }[cfg.problem]
    return SPHParams(
        dim=cfg.dim, box=box, periodic=cfg.periodic, gamma=cfg.gamma, scheme=cfg.scheme
    )


def initial_conditions(cfg: SPHRunConfig, prm: SPHParams) -> Particles:
    """Gas particles of the configured problem (none for plummer)."""
    if cfg.problem == "evrard":
        return ics.evrard(cfg.resolution, prm, G=cfg.gravity.constant(cfg.units.system()))
    if cfg.problem == "plummer":
        return ics.no_gas()
    if cfg.problem == "box":
        rho, u = box_state(cfg)
        return ics.uniform_box(cfg.resolution, prm, rho, u)
    if cfg.problem == "sod":
        cubes = None
        if cfg.glass_steps > 0 and cfg.dim == 3:
            unit = SPHParams(
                dim=3, scheme=SchemeConfig(kernel=prm.scheme.kernel, n_ngb=prm.scheme.n_ngb)
            )
            n_right = round(cfg.cross_section * (0.125) ** (1 / 3))
            cubes = tuple(
                ics.cached_glass(n, unit, cfg.glass_steps) for n in (cfg.cross_section, n_right)
            )
        return ics.sod(cfg.resolution, prm, n_cross=cfg.cross_section, cubes=cubes)
    pos = None
    if cfg.ic_file:
        snap = read_snapshot(cfg.ic_file)
        if snap["dim"] != cfg.dim:
            raise InputError(
                f"ic_file {cfg.ic_file} is a {snap['dim']}-D glass; the run is {cfg.dim}-D"
            )
        pos = np.array(snap["gas"]["Coordinates"], dtype=float)
        scale = np.ones(3)
        scale[: cfg.dim] = prm.length[: cfg.dim] / np.asarray(snap["box"])[: cfg.dim]
        pos *= scale
    if cfg.problem == "sedov":
        return ics.sedov(cfg.resolution, prm, pos=pos)
    if cfg.problem == "kh":
        return ics.kelvin_helmholtz(cfg.resolution, prm, pos=pos)
    return ics.gresho(cfg.resolution, prm, pos=pos)


def dark_matter_conditions(cfg: SPHRunConfig, prm: SPHParams) -> Collisionless:
    """Dark matter particles of the configured problem (none but for plummer)."""
    if cfg.problem == "plummer":
        G = cfg.gravity.constant(cfg.units.system())
        return ics.plummer(cfg.resolution, prm, G=G, seed=cfg.seed)
    return Collisionless()


def box_state(cfg: SPHRunConfig) -> tuple[float, float]:
    """Density and specific energy [internal units] of the uniform box: n_H = ``box_nH``
    and equilibrium gas at ``box_T`` (mu of the run's cooling model)."""
    units = cfg.units.system()
    rho, u = equilibrium_state(cfg.physics, cfg.box_nH, cfg.box_T)
    return rho / units.density, u / units.specific_energy


def gas_particle_mass(cfg: SPHRunConfig) -> float:
    """The initial gas particle mass of the box [internal units]."""
    rho, _ = box_state(cfg)
    return rho * cfg.box_size**3 / cfg.resolution**3


def snapshot_times(cfg: SPHRunConfig) -> np.ndarray:
    """Output times t_end k / n_snapshots, k = 1..n_snapshots; in a comoving run scale
    factors evenly spaced in ln a, a_start (a_end / a_start)^(k / n_snapshots), or those of
    ``output_redshifts`` and a_end."""
    if not cfg.comoving:
        return cfg.t_end * np.arange(1, cfg.n_snapshots + 1) / cfg.n_snapshots
    a0, a1 = cfg.cosmology.a_start, cfg.cosmology.a_end
    if cfg.output_redshifts:
        a = {1.0 / (1.0 + z) for z in cfg.output_redshifts} | {a1}
        return np.array(sorted(a))
    k = np.arange(1, cfg.n_snapshots + 1) / cfg.n_snapshots
    out = a0 * np.exp(k * math.log(a1 / a0))
    out[-1] = a1
    return out


def comoving_conditions(
    cfg: SPHRunConfig, prm: SPHParams, bg: Background
) -> tuple[Particles, Collisionless]:
    """Gas and dark matter of a comoving problem at a_start: the Zel'dovich pancake, or the
    particles of ``ic_file`` (:func:`hydrotools.cosmology.ics.read_ic`) checked against the
    config. Velocities are the canonical w = a^2 dx/dt; the gas's thermal variable is
    provisional (:meth:`SPHSimulation` sets it from the specific energy at the SPH density).

    Raises
    ------
    InputError
        When the file's box, particle counts, scale factor, cosmology or units disagree with
        the config.
    """
    a = cfg.cosmology.a_start
    if cfg.problem == "zeldovich":
        z = cfg.zeldovich
        rho_b, rho_dm = bg.mean_density("baryons"), bg.mean_density("dark_matter")
        u = _neutral_energy(cfg, z.T_start) / bg.units.specific_energy
        a_c = 1.0 / (1.0 + z.z_caustic)
        return ics.zeldovich(cfg.resolution, prm, a, a_c, float(bg.hubble(a)), rho_b, rho_dm, u)
    from hydrotools.cosmology.ics import read_ic

    ic = read_ic(cfg.ic_file)
    _check_ics(cfg, ic)
    gas, dm = ic.gas, ic.dark_matter
    if gas and len(gas["Masses"]):
        pos = np.array(gas["Coordinates"], dtype=float).reshape(-1, 3)
        wrap(pos, prm)
        m = np.array(gas["Masses"], dtype=float)
        rho = bg.mean_density("baryons")
        H = (prm.scheme.n_ngb * m / (4.0 * math.pi / 3.0 * rho)) ** (1.0 / 3.0)
        u = np.array(gas["InternalEnergy"], dtype=float)
        p = Particles(
            pos,
            ic.a**1.5 * np.array(gas["Velocities"], dtype=float).reshape(-1, 3),
            m,
            (cfg.gamma - 1.0) * u / (rho / a**3) ** (cfg.gamma - 1.0),
            H,
            np.array(gas["ParticleIDs"], dtype=np.int64),
            time=a,
        )
        p.extra[_START_ENERGY] = u
    else:
        p = ics.no_gas()
    pos = np.array(dm["Coordinates"], dtype=float).reshape(-1, 3)
    wrap(pos, prm)
    dark = Collisionless(
        pos,
        ic.a**1.5 * np.array(dm["Velocities"], dtype=float).reshape(-1, 3),
        np.array(dm["Masses"], dtype=float),
        np.array(dm["ParticleIDs"], dtype=np.int64),
    )
    return p, dark


#: the :attr:`Particles.extra` entry of the initial physical specific energy of ``cosmo``
#: gas (read from the file), turned into the entropy at the SPH density at the start
_START_ENERGY = "start_energy"

#: relative tolerance of the comparisons of an IC file's header with the config (the file
#: stores float64; GADGET-4 writes the parameters it was given)
_IC_RTOL = 1e-6


def _check_ics(cfg: SPHRunConfig, ic) -> None:
    """Refuse initial conditions that are not those of the configured run."""
    where = f"ic_file {cfg.ic_file}"
    if not math.isclose(ic.box, cfg.box_size, rel_tol=_IC_RTOL):
        raise InputError(f"{where}: its box is {ic.box!r}, the config's box_size {cfg.box_size!r}")
    n3 = cfg.resolution**3
    n_dm = len(ic.dark_matter.get("Masses", ()))
    n_gas = len(ic.gas.get("Masses", ()))
    if n_dm != n3 or n_gas not in (0, n3):
        raise InputError(
            f"{where}: it holds {n_gas} gas and {n_dm} dark matter particles; resolution "
            f"{cfg.resolution} means {n3} dark matter (and {n3} or no gas) particles"
        )
    if not math.isclose(ic.a, cfg.cosmology.a_start, rel_tol=1e-4):
        raise InputError(
            f"{where}: its redshift is {ic.redshift:.6g}, the config's cosmology.z_start "
            f"{cfg.cosmology.z_start!r}"
        )
    for key, value in (
        ("h", ic.h),
        ("Omega_m", ic.Omega_m),
        ("Omega_Lambda", ic.Omega_Lambda),
        ("Omega_b", ic.Omega_b if n_gas else None),
    ):
        want = getattr(cfg.cosmology, key)
        if value is not None and not math.isclose(value, want, rel_tol=1e-4, abs_tol=1e-6):
            raise InputError(
                f"{where}: its {key} is {value!r}, the config's cosmology.{key} {want!r}"
            )
    mine = cfg.units.system()
    for name in ("length", "mass", "velocity"):
        if not math.isclose(getattr(ic.units, name), getattr(mine, name), rel_tol=_IC_RTOL):
            raise InputError(
                f"{where}: its unit {name} is {getattr(ic.units, name)!r} cm/g/cm s^-1, the "
                f"config's units.{name} {getattr(mine, name)!r}"
            )


def _neutral_energy(cfg: SPHRunConfig, T: float) -> float:
    """Specific energy [erg g^-1] of neutral primordial gas at temperature ``T`` [K]
    (mu = 4 / (1 + 3 X))."""
    from hydrotools.constants import K_BOLTZMANN

    mu = 4.0 / (1.0 + 3.0 * cfg.physics.gas.hydrogen_fraction)
    return K_BOLTZMANN * T / ((cfg.gamma - 1.0) * mu * M_PROTON)


def _gas(
    p: Particles, prm: SPHParams, units: UnitSystem, gravity: bool = False
) -> dict[str, np.ndarray]:
    out = {
        "Coordinates": p.pos,
        "Velocities": p.vel,
        "Masses": p.mass,
        "ParticleIDs": p.ids.astype(np.uint64),
        "Density": p.rho,
        "SmoothingLength": p.H,
        # the force state of the last step, so that a restart continues exactly as the
        # uninterrupted run would
        "Acceleration": p.acc,
        "SignalVelocity": p.v_sig,
        "NumberOfNeighbours": p.n_ngb,
        "VelocityDivergence": p.div_v,
        **schemes.of(prm).snapshot_fields(p, prm),
    }
    if SFR in p.extra:  # subgrid state (GADGET-4's StarFormationRate is in Msun/yr)
        out["StarFormationRate"] = p.extra[SFR] * units.mass / units.time * YEAR / M_SUN
        out["ColdGasFraction"] = p.extra[X_COLD]
    if DECOUPLED_UNTIL in p.extra:
        out["WindDecoupledUntil"] = p.extra[DECOUPLED_UNTIL]
    out.update(species_snapshot_fields(p))  # non-equilibrium chemistry's species
    if gravity:
        out["GravitationalAcceleration"] = p.extra[GRAV_ACC]
        out.update(_potentials(p))
    return out


def _potentials(s: Particles | Collisionless) -> dict[str, np.ndarray]:
    """A set's gravitational potentials (self-gravity, external) as snapshot datasets."""
    return {"Potential": s.extra[POTENTIAL], "ExternalPotential": s.extra[EXTERNAL_POTENTIAL]}


def _collisionless(s: Collisionless, gravity: bool) -> dict[str, np.ndarray]:
    """A collisionless set's datasets (with its gravitational state when gravity is on)."""
    out = s.snapshot()
    if gravity:
        out["Acceleration"] = s.acc
        out.update(_potentials(s))
    return out


def _read_gravity(s: Particles | Collisionless, group: dict[str, np.ndarray]) -> None:
    """The gravitational state a snapshot stores for a restart (when it has one)."""
    if "Potential" in group:
        s.extra[POTENTIAL] = np.array(group["Potential"], dtype=float)
        s.extra[EXTERNAL_POTENTIAL] = np.array(group["ExternalPotential"], dtype=float)
    if "GravitationalAcceleration" in group:
        s.extra[GRAV_ACC] = np.array(group["GravitationalAcceleration"], dtype=float)
    if isinstance(s, Collisionless) and "Acceleration" in group:
        s.acc = np.array(group["Acceleration"], dtype=float).reshape(-1, 3)


def write_glass(p: Particles, prm: SPHParams, path: Path, parameters: dict) -> Path:
    """Write a glass (or any particle set) as a snapshot usable as ``ic_file``."""
    units = UnitSystem(1.0, 1.0, 1.0)  # a glass is dimensionless: positions scale to any box
    return write_snapshot(
        path,
        time=0.0,
        box=prm.length,
        periodic=prm.periodic,
        dim=prm.dim,
        units=units.gadget_attributes(),
        gas=_gas(p, prm, units),
        parameters=parameters,
    )


def particles_from_snapshot(snap: dict, prm: SPHParams) -> Particles:
    """Particles from a snapshot written by :func:`run` (restart) with the scheme of ``prm``."""
    g = snap["gas"]
    scheme = schemes.of(prm)
    try:
        p = Particles(
            np.array(g["Coordinates"], dtype=float),
            np.array(g["Velocities"], dtype=float),
            np.array(g["Masses"], dtype=float),
            np.array(g[scheme.THERMAL], dtype=float),
            # SWIFT's layout stores h = H / gamma_K
            np.array(g["SmoothingLength"], dtype=float) * snap.get("kernel_gamma", 1.0),
            np.array(g["ParticleIDs"], dtype=np.int64),
            time=snap["time"],
        )
    except KeyError as exc:
        raise DataFileError(f"snapshot lacks {exc} needed to restart") from None
    if "Acceleration" in g:
        p.acc = np.array(g["Acceleration"], dtype=float)
        p.v_sig = np.array(g["SignalVelocity"], dtype=float)
        p.rho = np.array(g["Density"], dtype=float)
        p.n_ngb = np.array(g["NumberOfNeighbours"], dtype=np.int64)
        p.div_v = np.array(g["VelocityDivergence"], dtype=float)
        scheme.read_force_state(p, g)
    if "WindDecoupledUntil" in g:
        p.extra[DECOUPLED_UNTIL] = np.array(g["WindDecoupledUntil"], dtype=float)
    species_from_snapshot(p, g)
    _read_gravity(p, g)
    return p


#: running totals of the subgrid physics, carried over a resume
CUMULATIVE = (
    "radiated_energy",
    "feedback_energy",
    "expected_stellar_mass",
    "wind_mass",
    "n_wind_launches",
    "n_off_table",
)


def _diag_row(
    p: Particles,
    prm: SPHParams,
    dt: float,
    stars: Stars,
    sub: Subgrid | None,
    totals: dict[str, float],
    updates: int,
    dm: Collisionless | None = None,
    gravity: Gravity | None = None,
    epoch: Epoch | None = None,
) -> dict[str, float]:
    """One row of the diagnostics: conserved totals of gas, dark matter and stars (with
    gravity, the potential energy in the total), the step, neighbour counts and, with
    subgrid physics, star formation and temperatures. With an ``epoch`` (comoving runs) the
    energies are physical: K = sum m (w / a)^2 / 2, the thermal energy of u = A (rho a^-3)^
    (gamma-1) / (gamma-1) and W = (1/2) sum m phi / a (Layzer-Irvine's K and W), and the row
    holds the redshift and the cosmic time."""
    row = conserved(p, prm)
    for s in (dm, stars):
        if s is None or not s.n:
            continue
        m = s.mass
        row["mass"] += float(m.sum())
        centre = 0.5 * prm.length
        mom = (m[:, None] * s.vel).sum(axis=0)
        ang = (m[:, None] * np.cross(s.pos - centre, s.vel)).sum(axis=0)
        for k, ax in enumerate("xyz"):
            row[f"momentum_{ax}"] += float(mom[k])
            row[f"angular_momentum_{ax}"] += float(ang[k])
        kin = 0.5 * float(np.sum(m * (s.vel**2).sum(axis=1)))
        row["kinetic_energy"] += kin
        row["total_energy"] += kin
    if gravity is not None:
        pot = gravity.potential_energy(p)
        row["potential_energy"] = pot
        row["total_energy"] += pot
    if epoch is not None:
        _physical_energies(row, p, prm, [s for s in (dm, stars) if s is not None], epoch)
    has_gas = p.n > 0
    row.update(
        time=p.time,
        dt=dt,
        ngb_min=float(p.n_ngb.min()) if has_gas else 0.0,
        ngb_mean=float(p.n_ngb.mean()) if has_gas else 0.0,
        ngb_max=float(p.n_ngb.max()) if has_gas else 0.0,
        particle_updates=float(updates),
    )
    if sub is not None:
        T = sub.temperatures(p, prm) if epoch is None else sub.temperatures(p, prm, epoch=epoch)
        x_cold, sfr = p.extra.get(X_COLD), p.extra.get(SFR)
        multiphase = x_cold > 0 if x_cold is not None else np.zeros(p.n, dtype=bool)
        X = sub.cfg.gas.hydrogen_fraction
        if epoch is None:
            nH = X * p.rho * sub.units.density / M_PROTON
        else:  # physical: comoving rho a^-3
            nH = X * epoch.physical_density(p.rho) / M_PROTON
        row.update(
            mean_nH=float(np.average(nH, weights=p.mass)),
            sfr=float(sfr.sum()) if sfr is not None else 0.0,
            stellar_mass=float(stars.mass.sum()),
            n_star_particles=float(stars.n),
            mean_temperature=float(np.average(T, weights=p.mass)),
            median_temperature=float(np.median(T)),
            multiphase_mass=float(p.mass[multiphase].sum()),
            **totals,
        )
    return row


def _physical_energies(
    row: dict[str, float],
    p: Particles,
    prm: SPHParams,
    others: list[Collisionless],
    epoch: Epoch,
) -> None:
    """The physical energies of a comoving run's diagnostics row (in place)."""
    a = epoch.a
    kin = 0.5 * float(np.sum(p.mass * (p.vel**2).sum(axis=1))) / a**2
    for s in others:
        if s.n:
            kin += 0.5 * float(np.sum(s.mass * (s.vel**2).sum(axis=1))) / a**2
    u = schemes.of(prm).internal_energy(p.thermal, p.rho * epoch.a3inv, prm) if p.n else 0.0
    thermal = float(np.sum(p.mass * u))
    pot = row.get("potential_energy", 0.0) / a
    row.update(
        kinetic_energy=kin,
        thermal_energy=thermal,
        potential_energy=pot,
        total_energy=kin + thermal + pot,
    )


def _diagnostics_layout(units: UnitSystem) -> DiagnosticsLayout:
    """Units of the diagnostics, derived from the run's unit system."""
    U = units
    energy = f"{U.energy:.7g} erg"
    mass = f"{U.mass:.7g} g"
    unit_of = {
        "mass": mass,
        "kinetic_energy": energy,
        "thermal_energy": energy,
        "potential_energy": energy,
        "total_energy": energy,
        "dt": f"{U.time:.7g} s",
        "ngb_min": "1",
        "ngb_mean": "1",
        "ngb_max": "1",
        "sfr": f"{U.mass / U.time:.7g} g s^-1",
        "stellar_mass": mass,
        "n_star_particles": "1",
        "mean_temperature": "K",
        "mean_nH": "cm^-3",
        "median_temperature": "K",
        "multiphase_mass": mass,
        "radiated_energy": energy,
        "feedback_energy": energy,
        "expected_stellar_mass": mass,
        "wind_mass": mass,
        "n_off_table": "1",
        "n_wind_launches": "1",
        "particle_updates": "1",
    }
    for ax in "xyz":
        unit_of[f"momentum_{ax}"] = f"{U.mass * U.velocity:.7g} g cm s^-1"
        unit_of[f"angular_momentum_{ax}"] = f"{U.mass * U.length * U.velocity:.7g} g cm^2 s^-1"
    long_names = {
        "mass": "total mass (gas, dark matter and stars)",
        "potential_energy": "gravitational potential energy, self (1/2 sum m phi) and external",
        "total_energy": "kinetic + thermal (+ potential with gravity) energy",
        "sfr": "star formation rate of the gas (model rate)",
        "mean_temperature": "mass-weighted mean gas temperature",
        "mean_nH": "mass-weighted mean hydrogen number density",
        "radiated_energy": "energy removed by cooling and multiphase relaxation (running total)",
        "feedback_energy": "Katz96 supernova energy added (running total)",
        "expected_stellar_mass": "running total of the expected mass turned into stars",
        "wind_mass": "mass launched in winds (running total)",
        "n_wind_launches": "wind particles launched (running total)",
        "particle_updates": "particles that got new forces in the step",
        "n_off_table": "particles clamped to the cooling table (running total)",
    }
    return DiagnosticsLayout(
        units=unit_of,
        time_units=f"{U.time:.7g} s",
        long_names=long_names,
        attrs={
            "UnitLength_in_cm": U.length,
            "UnitMass_in_g": U.mass,
            "UnitVelocity_in_cm_per_s": U.velocity,
        },
    )


def _comoving_layout(cfg: SPHRunConfig, bg: Background) -> DiagnosticsLayout:
    """The diagnostics of a comoving run: over the scale factor, energies physical (in
    :attr:`Background.units`, h applied), with the redshift, the cosmic time and GADGET's
    cosmological attributes (the unit system under its h-scaled labels)."""
    base = _diagnostics_layout(bg.units)
    units = dict(base.units, redshift="1", cosmic_time=f"{bg.units.time:.7g} s")
    long_names = dict(
        base.long_names,
        redshift="redshift 1/a - 1",
        cosmic_time="cosmic time since the big bang",
        kinetic_energy="physical peculiar kinetic energy sum m (w/a)^2 / 2",
        thermal_energy="physical thermal energy",
        potential_energy="physical peculiar potential energy (1/2) sum m phi / a",
        dt="cosmic time of the step",
    )
    c, labels = cfg.cosmology, cfg.units.system()
    attrs = {
        "UnitLength_in_cm": labels.length,
        "UnitMass_in_g": labels.mass,
        "UnitVelocity_in_cm_per_s": labels.velocity,
        "ComovingIntegrationOn": 1,
        "HubbleParam": c.h,
        "Omega0": c.Omega_m,
        "OmegaLambda": c.Omega_Lambda,
        "OmegaBaryon": c.Omega_b,
        "BoxSize": cfg.box_size,
    }
    return dataclasses.replace(
        base,
        units=units,
        time_units="1",
        time_long_name="scale factor",
        long_names=long_names,
        attrs=attrs,
    )


class _TimelinePhysics:
    """A run's :class:`~hydrotools.sph.subgrid.Subgrid` as individual time steps take it
    (:class:`hydrotools.sph.timebins.StepPhysics`): each call works on the gas rows whose
    steps end now, at the epoch of ``p.time``, and adds to the run's totals. Momentum is not
    conserved to round-off with individual steps, so the forces are not recomputed after
    star formation (the global step does that)."""

    def __init__(self, sim: SPHSimulation) -> None:
        self.sim = sim

    def apply(self, rows: np.ndarray, dt: np.ndarray, stream: int) -> np.ndarray | None:
        sim = self.sim
        rep, sim.next_id = sim.sub.apply(
            sim.particles, sim.stars, sim.prm, dt, sim.next_id, sim.epoch, rows, stream
        )
        sim._add_totals(rep)
        return rep.kept

    def time_steps(self, idx: np.ndarray) -> np.ndarray:
        sim = self.sim
        return sim.sub.time_steps(sim.particles, sim.prm, idx, sim.epoch)


class SPHSimulation:
    """An SPH run's state as :func:`hydrotools.runloop.run_loop` drives it: the particles,
    the stars, the subgrid physics with its running totals, and the step count.

    Parameters
    ----------
    cfg : SPHRunConfig
    snap : dict, optional
        A snapshot written by :func:`run` (as :func:`read_snapshot` returns it) to restart
        from; None starts from the configured initial conditions.
    last_row : dict, optional
        The last diagnostics row up to the snapshot's time: the subgrid running totals
        continue from it.
    """

    def __init__(
        self, cfg: SPHRunConfig, snap: dict | None = None, last_row: dict | None = None
    ) -> None:
        self.cfg = cfg
        self.prm = prm = scheme_params(cfg)
        self.units = cfg.units.system()
        self.parameters = describe(cfg)
        #: the expansion history of a comoving run (None otherwise)
        self.background = None
        if cfg.comoving:
            self.background = Background(cfg.cosmology, self.units, cfg.gamma)
        bg = self.background
        if snap is None:
            if bg is not None:
                p, self.dm = comoving_conditions(cfg, prm, bg)
            else:
                p = initial_conditions(cfg, prm)
                self.dm = dark_matter_conditions(cfg, prm)
            self.stars = Stars()
        else:
            p = particles_from_snapshot(snap, prm)
            self.stars = Stars.from_snapshot(snap["stars"])
            self.dm = Collisionless.from_snapshot(snap.get("dark_matter", {}))
            _read_gravity(self.stars, snap["stars"])
            _read_gravity(self.dm, snap.get("dark_matter", {}))
            if bg is not None:
                for s, group in ((p, snap["gas"]), (self.stars, snap["stars"])):
                    _read_canonical(s, group, p.time)
                _read_canonical(self.dm, snap.get("dark_matter", {}), p.time)
        if bg is not None:
            p.time = cfg.cosmology.a_start if snap is None else p.time
        self.particles = p
        p.check(prm)
        self.dm.check(prm, "dark matter")
        self.gravity = None
        if cfg.gravity.enabled:
            sets = {"dark_matter": self.dm, "stars": self.stars}
            if bg is None:
                self.gravity = Gravity(cfg.gravity, self.units, prm, sets)
            else:
                self.gravity = Gravity(cfg.gravity, bg.units, prm, sets, comoving=True)
                self.gravity.scale_factor = p.time
        self.sub = None
        if cfg.physics.active:
            m0 = gas_particle_mass(cfg) if cfg.problem == "box" else float(np.mean(p.mass))
            if bg is None:
                self.sub = Subgrid(cfg.physics, self.units, m0)
            else:  # the contract of issue 15: Subgrid takes the background
                self.sub = Subgrid(cfg.physics, bg.units, m0, background=bg)
        row = last_row or {}
        self.totals = {k: float(row.get(k, 0.0)) for k in CUMULATIVE}
        self.next_id = 1 + int(
            max((s.ids.max() for s in (p, self.stars, self.dm) if s.n), default=0)
        )
        #: steps taken by this process (``max_steps`` bounds them)
        self.steps = 0
        if p.acc is None and bg is not None:  # a comoving start
            ex = self.expansion
            compute_forces(p, prm, grid=sort_by_cell(p, prm) if p.n else None, expansion=ex)
            if p.n and snap is None:
                # start at the specific energy of the ICs at the SPH density
                u = p.extra.pop(_START_ENERGY, None)
                if u is None:
                    u = _neutral_energy(cfg, cfg.zeldovich.T_start) / bg.units.specific_energy
                g1 = cfg.gamma - 1.0
                p.thermal = g1 * u / (p.rho / p.time**3) ** g1 * np.ones(p.n)
                compute_forces(p, prm, expansion=ex)
            self.gravity.forces(p)
        elif p.acc is None:  # fresh start (or a snapshot without the force state)
            compute_forces(p, prm, grid=sort_by_cell(p, prm) if p.n else None)
            if cfg.problem in ("box", "evrard") and snap is None:
                # start at exactly T0 (u0): the energy of the SPH density, not of the nominal one
                G = cfg.gravity.constant(self.units)
                u0 = box_state(cfg)[1] if cfg.problem == "box" else ics.evrard_energy(G)
                p.thermal = schemes.of(prm).thermal_from_energy(np.full(p.n, u0), p.rho, prm)
                compute_forces(p, prm)
            if self.gravity is not None:
                self.gravity.forces(p)
        elif self.gravity is not None and POTENTIAL not in p.extra:
            raise DataFileError("the snapshot has no gravitational state to restart with gravity")

    @property
    def time(self) -> float:
        """Simulation time (internal units; the scale factor of a comoving run)."""
        return self.particles.time

    @property
    def epoch(self) -> Epoch | None:
        """The :class:`~hydrotools.cosmology.background.Epoch` now (None unless comoving)."""
        return None if self.background is None else self.background.epoch(self.time)

    @property
    def expansion(self) -> Expansion | None:
        """a and H now, as the SPH forces take them (None unless comoving)."""
        ep = self.epoch
        return None if ep is None else Expansion(ep.a, ep.hubble)

    def start_row(self) -> dict[str, float]:
        """The diagnostics of the start; with subgrid physics after a step of zero length
        (the rates and phases of the initial state)."""
        if self.sub is not None:
            p, prm = self.particles, self.prm
            if self.background is None:
                _, self.next_id = self.sub.apply(p, self.stars, prm, 0.0, self.next_id)
            else:
                ep = self.epoch
                _, self.next_id = self.sub.apply(p, self.stars, prm, 0.0, self.next_id, epoch=ep)
        return self._row(0.0, 0)

    def _row(self, dt: float, updates: int) -> dict[str, float]:
        ep = self.epoch
        row = _diag_row(
            self.particles,
            self.prm,
            dt,
            self.stars,
            self.sub,
            self.totals,
            updates,
            self.dm,
            self.gravity,
            ep,
        )
        if ep is not None:
            row.update(redshift=ep.redshift, cosmic_time=self.background.age(ep.a))
        return row

    def advance(self, t_target: float, on_step: Callable[[dict[str, float]], None]) -> None:
        """Step to exactly ``t_target`` (global steps: the last one cut to land on it;
        individual steps: :func:`hydrotools.sph.timebins.advance`).

        Raises
        ------
        ConvergenceError
            If the step collapses below ``dt_min``, every gas particle turned into stars, or
            the run takes more than ``max_steps`` steps.
        """
        with serial_below(self.particles.n, PARALLEL_MIN_PARTICLES):
            self._advance(t_target, on_step)

    def _advance(self, t_target: float, on_step: Callable[[dict[str, float]], None]) -> None:
        p, prm, cfg = self.particles, self.prm, self.cfg
        if self.background is not None:
            self._advance_comoving(t_target, on_step)
            return
        if cfg.scheme.time_steps == "individual":

            def step_done(dt_sys: float, updated: int) -> None:
                on_step(self._row(dt_sys, updated))

            passive = [self.stars] if self.gravity is None and self.sub is not None else []
            self.steps += advance(
                p,
                prm,
                t_target,
                step_done,
                cfg.max_steps - self.steps,
                self.gravity,
                self._timeline_physics(),
                passive,
            )
            p.time = t_target
            return
        sub = self.sub
        hit = False
        while not hit:
            dt = courant_step(p, prm)
            if sub is not None:
                dt = min(dt, sub.time_step(p, prm))
            if self.gravity is not None:
                dt = min(dt, self.gravity.min_time_step(p))
            if not math.isfinite(dt) or dt < cfg.dt_min:
                raise ConvergenceError(
                    f"the time step collapsed to {dt!r} (< dt_min = {cfg.dt_min!r}) "
                    f"at t = {p.time!r}"
                )
            hit = dt >= t_target - p.time
            if hit:
                dt = t_target - p.time
            kdk_step(p, prm, dt, self.gravity)
            if hit:
                p.time = t_target
            if self.gravity is None:  # with gravity the stars drifted (and were kicked) above
                self.stars.drift(dt, prm)
            if sub is not None:
                self._subgrid(dt)
            self.steps += 1
            if self.steps > cfg.max_steps:
                raise ConvergenceError(f"more than max_steps = {cfg.max_steps} steps")
            on_step(self._row(dt, p.n + self.dm.n + (self.stars.n if self.gravity else 0)))

    def _advance_comoving(
        self, a_target: float, on_step: Callable[[dict[str, float]], None]
    ) -> None:
        """Global steps in ln a up to exactly ``a_target`` (the last one cut to land on it):
        the smallest of the Courant and gravitational steps turned into d ln a
        (:func:`~hydrotools.sph.step.comoving_step`), ``max_step_log_a`` and the subgrid
        physics' cosmic-time limit times H."""
        p, prm, cfg, bg, sub = self.particles, self.prm, self.cfg, self.background, self.sub
        if cfg.scheme.time_steps == "individual":

            def step_done(dt_sys: float, updated: int) -> None:
                on_step(self._row(dt_sys, updated))

            self.steps += advance_comoving(
                p,
                prm,
                a_target,
                bg,
                self.gravity,
                cfg.max_step_log_a,
                step_done,
                cfg.max_steps - self.steps,
                self._timeline_physics(),
            )
            p.time = self.gravity.scale_factor = a_target
            return
        hit = False
        while not hit:
            a = p.time
            dlna = min(comoving_step(p, prm, bg, self.gravity), cfg.max_step_log_a)
            if sub is not None:
                ep = bg.epoch(a)
                dlna = min(dlna, ep.hubble * sub.time_step(p, prm, epoch=ep))
            if not math.isfinite(dlna) or dlna < cfg.dt_min:
                raise ConvergenceError(
                    f"the step in ln a collapsed to {dlna!r} (< dt_min = {cfg.dt_min!r}) "
                    f"at a = {a!r} (z = {1.0 / a - 1.0:.6g})"
                )
            hit = dlna >= math.log(a_target / a)
            a1 = a_target if hit else a * math.exp(dlna)
            dt = comoving_kdk_step(p, prm, a, a1, bg, self.gravity)
            if sub is not None:
                self._subgrid(dt)
            self.steps += 1
            if self.steps > cfg.max_steps:
                raise ConvergenceError(f"more than max_steps = {cfg.max_steps} steps")
            on_step(self._row(dt, p.n + self.dm.n + self.stars.n))

    def _subgrid(self, dt: float) -> None:
        """Cooling and star formation over the step, added to the running totals (a
        comoving run passes the cosmic time of the step and the epoch at its end)."""
        p = self.particles
        rep, self.next_id = self.sub.apply(
            p, self.stars, self.prm, dt, self.next_id, epoch=self.epoch
        )
        self._add_totals(rep)
        if rep.n_stars or rep.n_winds:
            # the accelerations were summed with the masses (and neighbours) before star
            # formation and wind launches; recompute them so that the next kick keeps the
            # pairwise antisymmetry, i.e. conserves momentum exactly
            compute_forces(p, self.prm, expansion=self.expansion)
            if self.gravity is not None:
                self.gravity.forces(p)

    def _add_totals(self, rep: StepReport) -> None:
        """Add a subgrid step's report to the running totals."""
        totals = self.totals
        totals["radiated_energy"] += rep.radiated_energy
        totals["feedback_energy"] += rep.feedback_energy
        totals["expected_stellar_mass"] += rep.expected_star_mass
        totals["wind_mass"] += rep.wind_mass
        totals["n_wind_launches"] += rep.n_winds
        totals["n_off_table"] += rep.off_table
        if self.particles.n == 0:
            raise ConvergenceError(
                f"every gas particle turned into stars by t = {self.particles.time!r}"
            )

    def _timeline_physics(self) -> _TimelinePhysics | None:
        """The subgrid physics as individual time steps take it (None without)."""
        return None if self.sub is None else _TimelinePhysics(self)

    def output(self) -> dict:
        """The current snapshot, laid out as :func:`read_snapshot` returns one (copies)."""
        p, prm = self.particles, self.prm
        grav = self.gravity is not None
        copy = lambda group: {k: np.array(v) for k, v in group.items()}  # noqa: E731
        snap = {
            "time": p.time,
            "box": np.array(prm.length, dtype=float),
            "periodic": prm.periodic,
            "dim": prm.dim,
            "units": self.units.gadget_attributes(),
            "parameters": self.parameters,
            "kernel_gamma": 1.0,  # SmoothingLength is H
            "gas": copy(_gas(p, prm, self.units_of_rates, grav)),
            "stars": copy(_collisionless(self.stars, grav)) if self.sub is not None else {},
            "dark_matter": copy(_collisionless(self.dm, grav)) if self.dm.n else {},
        }
        if self.background is not None:
            _comoving_snapshot(snap, p, prm, self.cfg)
        return snap

    @property
    def units_of_rates(self) -> UnitSystem:
        """The units the star formation rates are converted with (h applied when comoving)."""
        return self.units if self.background is None else self.background.units


def _read_canonical(s: Particles | Collisionless, group: dict, a: float) -> None:
    """The canonical velocities w of a comoving snapshot's group (``canonical_velocity``,
    stored for exact restarts; else w = a^1.5 x GADGET's Velocities)."""
    if not group:
        return
    if "canonical_velocity" in group:
        s.vel = np.array(group["canonical_velocity"], dtype=float).reshape(-1, 3)
    else:
        s.vel = a**1.5 * np.array(group["Velocities"], dtype=float).reshape(-1, 3)


def _comoving_snapshot(snap: dict, p: Particles, prm: SPHParams, cfg: SPHRunConfig) -> None:
    """Turn a snapshot of :meth:`SPHSimulation.output` into a comoving run's (in place):
    GADGET's ``Velocities`` = w / a^1.5 beside the canonical w, the physical specific
    energy, and the cosmology for the writer."""
    a = p.time
    for name in ("gas", "dark_matter", "stars"):
        group = snap[name]
        if group:
            w = group["Velocities"]
            group["canonical_velocity"] = w
            group["Velocities"] = w / a**1.5
    if p.n:
        u = schemes.of(prm).internal_energy(p.thermal, p.rho / a**3, prm)
        snap["gas"]["InternalEnergy"] = u
    c = cfg.cosmology
    snap["cosmology"] = {
        "a": a,
        "Hubble": Background(c, cfg.units.system(), cfg.gamma).H0,
        "HubbleParam": c.h,
        "Omega0": c.Omega_m,
        "OmegaLambda": c.Omega_Lambda,
        "OmegaBaryon": c.Omega_b,
    }


def _write_snapshot(snap: dict, path: Path) -> Path:
    """Write a snapshot of :meth:`SPHSimulation.output` (atomically) in the run's
    ``snapshot_format`` (of its parameters)."""
    if snap["parameters"].get("snapshot_format") == "swift":
        return _write_swift(snap, path)
    return write_snapshot(
        path,
        time=snap["time"],
        box=snap["box"],
        periodic=snap["periodic"],
        dim=snap["dim"],
        units=snap["units"],
        gas=snap["gas"],
        parameters=snap["parameters"],
        stars=snap["stars"] or None,
        dark_matter=snap.get("dark_matter") or None,
        cosmology=snap.get("cosmology"),
    )


def _swift_units(gamma: float, formulation: str) -> dict[str, tuple[tuple[float, ...], str]]:
    """Unit exponents (U_M, U_L, U_t, U_T, U_I) of the fields of :func:`_gas` that SWIFT's
    layout has no name for."""
    entropy = (1.0 - gamma, 3.0 * gamma - 1.0, -2.0, 0.0, 0.0)
    thermal = entropy if formulation == "entropy" else (0.0, 2.0, -2.0, 0.0, 0.0)
    rate = (*thermal[:2], thermal[2] - 1.0, 0.0, 0.0)
    return {
        "Entropies": (entropy, "Entropies per unit mass A = P / rho^gamma"),
        "thermal_variable": (thermal, f"the scheme's thermal variable ({formulation})"),
        "ThermalRate": (rate, "rate of change of the thermal variable"),
        "Acceleration": ((0, 1, -2, 0, 0), "hydrodynamic accelerations of the last step"),
        "SignalVelocity": ((0, 1, -1, 0, 0), "maximal signal velocities"),
        "VelocityDivergence": ((0, 0, -1, 0, 0), "velocity divergences"),
        "NumberOfNeighbours": ((0, 0, 0, 0, 0), "neighbours within the kernel support"),
        "GradHFactor": ((0, 0, 0, 0, 0), "grad-h correction factors f"),
        "BalsaraFactor": ((0, 0, 0, 0, 0), "Balsara switch factors"),
        "ColdGasFraction": ((0, 0, 0, 0, 0), "SH03 cold cloud mass fraction"),
        "WindDecoupledUntil": ((0, 0, 1, 0, 0), "time until which a wind particle is decoupled"),
        "GravitationalAcceleration": ((0, 1, -2, 0, 0), "gravitational accelerations"),
        "Potential": ((0, 2, -2, 0, 0), "gravitational potentials (self-gravity)"),
        "ExternalPotential": ((0, 2, -2, 0, 0), "potentials of the external potential"),
    }


def _write_swift(snap: dict, path: Path) -> Path:
    """A snapshot of :meth:`SPHSimulation.output` in SWIFT's layout
    (:mod:`hydrotools.io.writers.swift`): SFR back in internal units, Entropy renamed."""
    units, prm = snap["units"], snap["parameters"]
    gamma, kernel, formulation = prm["gamma"], prm["scheme"]["kernel"], prm["scheme"]["formulation"]
    gas = dict(snap["gas"])
    gas["Entropies"] = gas.pop("Entropy")
    if "StarFormationRate" in gas:  # Msun/yr -> internal mass / internal time
        unit_time = units["UnitLength_in_cm"] / units["UnitVelocity_in_cm_per_s"]
        gas["StarFormationRate"] = (
            gas["StarFormationRate"] * (M_SUN / YEAR) / (units["UnitMass_in_g"] / unit_time)
        )
    parts = {0: gas}
    for ptype, name in ((1, "dark_matter"), (4, "stars")):
        if snap.get(name):
            parts[ptype] = snap[name]
    return write_swift_snapshot(
        path,
        time=snap["time"],
        box=snap["box"],
        periodic=snap["periodic"],
        dim=snap["dim"],
        units=units,
        parts=parts,
        parameters=snap["parameters"],
        kernel=swift_kernel(kernel, snap["dim"]),
        hydro={
            "Adiabatic index": float(gamma),
            "Scheme": "Gadget-2 version of SPH (Springel 2005), hydrotools",
        },
        field_units=_swift_units(gamma, formulation),
    )


SNAPSHOTS = OutputFormat(
    name="snapshot_{:03d}.hdf5",
    glob="snapshot_*.hdf5",
    noun="snapshot",
    count_key="n_snapshots",
    write=_write_snapshot,
    read=read_snapshot,
    time=lambda snap: snap["time"],
    parameters=lambda snap: snap["parameters"],
)

#: the parameters a resume may not change: they set the particles (their number, masses,
#: positions) or what the stored numbers mean (gamma turns entropy into pressure, the units)
RESUME_KEYS = (
    "problem",
    "dim",
    "resolution",
    "cross_section",
    "glass_steps",
    "ic_file",
    "box_size",
    "box_nH",
    "box_T",
    "gamma",
    "units",
    # a comoving run's background and start (z_end may move on, as t_end may)
    "cosmology.enabled",
    "cosmology.Omega_m",
    "cosmology.Omega_b",
    "cosmology.Omega_Lambda",
    "cosmology.h",
    "cosmology.h_scaled",
    "cosmology.z_start",
    "zeldovich",
)


@dataclasses.dataclass
class SPHRun:
    """The end of :func:`run`.

    Attributes
    ----------
    particles : Particles
        The gas at the last output time.
    stars : Stars
    diagnostics : xarray.Dataset
        The diagnostics over time (resumed rows included), as ``diagnostics.nc`` holds them.
    snapshots : list of dict
        Without an output folder, every snapshot in memory (as :func:`read_snapshot` returns
        one); empty when they were written.
    steps : int
        Steps since the start of the run (system steps with individual time steps).
    """

    particles: Particles
    stars: Stars
    diagnostics: xr.Dataset
    snapshots: list[dict]
    steps: int
    dark_matter: Collisionless = dataclasses.field(default_factory=Collisionless)


def run(
    cfg: SPHRunConfig,
    out_dir: str | Path | None = None,
    resume: bool = False,
    progress: Callable[[int, float, float], None] | None = None,
    command: str = "",
) -> SPHRun:
    """Run the configured problem: snapshots at :func:`snapshot_times` and diagnostics.

    Parameters
    ----------
    cfg : SPHRunConfig
    out_dir : str or Path, optional
        Folder for ``snapshot_NNN.hdf5`` and ``diagnostics.nc``; None keeps the snapshots in
        memory (:attr:`SPHRun.snapshots`) and writes nothing.
    resume : bool
        Continue from the last snapshot in ``out_dir``.
    progress : callable, optional
        ``progress(step, t, dt)`` after every step.
    command : str
        Command line stored in ``diagnostics.nc``.

    Raises
    ------
    InputError
        For bad particles, or a resume whose snapshot times do not fit the config or whose
        snapshot was written with other values of :data:`RESUME_KEYS`.
    ConvergenceError
        If the time step collapses or ``max_steps`` is exceeded.
    """
    units = cfg.units.system()
    layout = _diagnostics_layout(units)
    if cfg.comoving:
        layout = _comoving_layout(cfg, Background(cfg.cosmology, units, cfg.gamma))
    result = run_loop(
        lambda snap, last_row: SPHSimulation(cfg, snap, last_row),
        snapshot_times(cfg),
        SNAPSHOTS,
        layout,
        out_dir,
        resume=resume,
        resume_keys=RESUME_KEYS,
        parameters=describe(cfg),
        command=command,
        progress=progress,
    )
    sim = result.simulation
    return SPHRun(
        sim.particles, sim.stars, result.diagnostics, result.outputs, result.steps, sim.dm
    )
