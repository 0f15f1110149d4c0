"""The SPH run loop: problems from a config, snapshots, diagnostics, resume.

A run writes ``snapshot_NNN.hdf5`` (GADGET-4 format, :mod:`hydrotools.io.snapshots`) at
``n_snapshots`` evenly spaced times and ``diagnostics.nc`` (conserved quantities, step size and
neighbour counts per step). Every file is written atomically. ``resume=True`` restarts from the
last snapshot in the folder; because the state is stored in float64 and the force sums run in
a fixed order, the resumed run reaches the same state as an uninterrupted one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import xarray as xr

from hydrotools.config import describe
from hydrotools.constants import M_PROTON, M_SUN, YEAR
from hydrotools.errors import ConvergenceError, DataFileError, InputError
from hydrotools.io.datasets import open_dataset, write_dataset
from hydrotools.io.snapshots import read_snapshot, write_snapshot
from hydrotools.sph import forces as F
from hydrotools.sph import ics
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.integrate import (
    Particles,
    SPHParams,
    compute_forces,
    conserved,
    courant_step,
    internal_energy,
    kdk_step,
    sort_by_cell,
)
from hydrotools.sph.kernels import KERNELS
from hydrotools.sph.subgrid import Stars, Subgrid
from hydrotools.sph.timebins import advance
from hydrotools.units import UnitSystem


def scheme_params(cfg: SPHRunConfig) -> SPHParams:
    """The SPHParams a config describes (box from the problem)."""
    box = {
        "sod": (2.0, 0.25, 0.25),
        "sedov": (1.0, 1.0, 1.0),
        "gresho": (1.0, 1.0, 1.0),
        "box": (cfg.box_size,) * 3,
        "kh": (1.0, 1.0, 1.0),
    }[cfg.problem]
    s = cfg.scheme
    return SPHParams(
        dim=cfg.dim,
        box=box,
        periodic=True,
        gamma=cfg.gamma,
        kernel=KERNELS[s.kernel],
        n_ngb=s.n_ngb,
        viscosity=F.VISCOSITIES[s.viscosity],
        alpha=s.alpha,
        beta=s.beta,
        balsara=s.balsara,
        formulation=F.FORMULATIONS[s.formulation],
        courant=s.courant,
    )


def initial_conditions(cfg: SPHRunConfig, prm: SPHParams) -> Particles:
    """Particles of the configured problem."""
    if cfg.problem == "box":
        rho, u = box_state(cfg)
        return ics.uniform_box(cfg.resolution, prm, rho, u)
    if cfg.problem == "sod":
        cubes = None
        if cfg.glass_steps > 0 and cfg.dim == 3:
            unit = SPHParams(dim=3, n_ngb=prm.n_ngb, kernel=prm.kernel)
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


def box_state(cfg: SPHRunConfig) -> tuple[float, float]:
    """Density and specific energy [internal units] of the uniform box: n_H = ``box_nH``
    and equilibrium gas at ``box_T`` (mu of the run's cooling model)."""
    units = cfg.units.system()
    ph = cfg.physics
    model = ph.gas.cooling()
    rho = cfg.box_nH * M_PROTON / ph.gas.hydrogen_fraction / units.density
    u = float(model.internal_energy(cfg.box_nH, cfg.box_T)) / units.specific_energy
    return rho, u


def gas_particle_mass(cfg: SPHRunConfig) -> float:
    """The initial gas particle mass of the box [internal units]."""
    rho, _ = box_state(cfg)
    return rho * cfg.box_size**3 / cfg.resolution**3


def snapshot_times(cfg: SPHRunConfig) -> np.ndarray:
    """Output times t_end k / n_snapshots, k = 1..n_snapshots."""
    return cfg.t_end * np.arange(1, cfg.n_snapshots + 1) / cfg.n_snapshots


def _gas(p: Particles, prm: SPHParams, units: UnitSystem) -> dict[str, np.ndarray]:
    u = internal_energy(p, prm)
    A = p.thermal if prm.formulation == F.ENTROPY else p.P / p.rho**prm.gamma
    out = {
        "Coordinates": p.pos,
        "Velocities": p.vel,
        "Masses": p.mass,
        "ParticleIDs": p.ids.astype(np.uint64),
        "InternalEnergy": u,
        "Density": p.rho,
        "SmoothingLength": p.H,
        "Entropy": A,
        "Pressure": p.P,
        "thermal_variable": p.thermal,
        # the force state of the last step (computed with predicted v and A), so that a
        # restart continues exactly as the uninterrupted run would
        "Acceleration": p.acc,
        "ThermalRate": p.dthermal,
        "SignalVelocity": p.v_sig,
        "NumberOfNeighbours": p.n_ngb,
        "VelocityDivergence": p.div_v,
        "GradHFactor": p.f_grad,
        "BalsaraFactor": p.balsara,
    }
    if p.sfr is not None:  # subgrid state (GADGET-4's StarFormationRate is in Msun/yr)
        out["StarFormationRate"] = p.sfr * units.mass / units.time * YEAR / M_SUN
        out["ColdGasFraction"] = p.x_cold
    if p.wind_until is not None:
        out["WindDecoupledUntil"] = p.wind_until
    return out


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


def particles_from_snapshot(snap: dict) -> Particles:
    """Particles from a snapshot written by :func:`run` (restart)."""
    g = snap["gas"]
    try:
        p = Particles(
            np.array(g["Coordinates"], dtype=float),
            np.array(g["Velocities"], dtype=float),
            np.array(g["Masses"], dtype=float),
            np.array(g["thermal_variable"], dtype=float),
            np.array(g["SmoothingLength"], dtype=float),
            np.array(g["ParticleIDs"], dtype=np.int64),
            time=snap["time"],
        )
    except KeyError as exc:
        raise DataFileError(f"snapshot lacks {exc} needed to restart") from None
    if "Acceleration" in g:
        p.acc = np.array(g["Acceleration"], dtype=float)
        p.dthermal = np.array(g["ThermalRate"], dtype=float)
        p.v_sig = np.array(g["SignalVelocity"], dtype=float)
        p.rho = np.array(g["Density"], dtype=float)
        p.P = np.array(g["Pressure"], dtype=float)
        p.n_ngb = np.array(g["NumberOfNeighbours"], dtype=np.int64)
        p.div_v = np.array(g["VelocityDivergence"], dtype=float)
        if "GradHFactor" in g:
            p.f_grad = np.array(g["GradHFactor"], dtype=float)
            p.balsara = np.array(g["BalsaraFactor"], dtype=float)
    if "WindDecoupledUntil" in g:
        p.wind_until = np.array(g["WindDecoupledUntil"], dtype=float)
    return p


DIAG_NAMES = (
    "mass",
    "momentum_x",
    "momentum_y",
    "momentum_z",
    "angular_momentum_x",
    "angular_momentum_y",
    "angular_momentum_z",
    "kinetic_energy",
    "thermal_energy",
    "total_energy",
)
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
) -> dict[str, float]:
    """One row of the diagnostics: conserved totals of gas and stars, the step, neighbour
    counts and, with subgrid physics, star formation and temperatures."""
    row = conserved(p, prm)
    if stars.n:
        m = stars.mass
        row["mass"] += float(m.sum())
        centre = 0.5 * prm.length
        mom = (m[:, None] * stars.vel).sum(axis=0)
        ang = (m[:, None] * np.cross(stars.pos - centre, stars.vel)).sum(axis=0)
        for k, ax in enumerate("xyz"):
            row[f"momentum_{ax}"] += float(mom[k])
            row[f"angular_momentum_{ax}"] += float(ang[k])
        kin = 0.5 * float(np.sum(m * (stars.vel**2).sum(axis=1)))
        row["kinetic_energy"] += kin
        row["total_energy"] += kin
    row.update(
        time=p.time,
        dt=dt,
        ngb_min=float(p.n_ngb.min()),
        ngb_mean=float(p.n_ngb.mean()),
        ngb_max=float(p.n_ngb.max()),
        particle_updates=float(updates),
    )
    if sub is not None:
        T = sub.temperatures(p, prm)
        multiphase = p.x_cold > 0 if p.x_cold is not None else np.zeros(p.n, dtype=bool)
        nH = sub.cfg.gas.hydrogen_fraction * p.rho * sub.units.density / M_PROTON
        row.update(
            mean_nH=float(np.average(nH, weights=p.mass)),
            sfr=float(p.sfr.sum()) if p.sfr is not None else 0.0,
            stellar_mass=float(stars.mass.sum()),
            n_star_particles=float(stars.n),
            mean_temperature=float(np.average(T, weights=p.mass)),
            median_temperature=float(np.median(T)),
            multiphase_mass=float(p.mass[multiphase].sum()),
            **totals,
        )
    return row


def _diag_dataset(rows: list[dict[str, float]], units: UnitSystem) -> xr.Dataset:
    """The diagnostics over time, with units derived from the run's unit system."""
    t = np.array([r["time"] for r in rows])
    U = units
    energy = f"{U.energy:.7g} erg"
    mass = f"{U.mass:.7g} g"
    unit_of = {
        "mass": mass,
        "kinetic_energy": energy,
        "thermal_energy": energy,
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
    long_name = {
        "mass": "total mass (gas and stars)",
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
    names = [n for n in rows[0] if n != "time"]
    data = {
        n: (
            "time",
            np.array([r[n] for r in rows]),
            {"long_name": long_name.get(n, n.replace("_", " ")), "units": unit_of[n]},
        )
        for n in names
    }
    return xr.Dataset(
        data,
        coords={"time": ("time", t, {"long_name": "simulation time", "units": f"{U.time:.7g} s"})},
        attrs={
            "UnitLength_in_cm": U.length,
            "UnitMass_in_g": U.mass,
            "UnitVelocity_in_cm_per_s": U.velocity,
        },
    )


def run(
    cfg: SPHRunConfig,
    out_dir: Path,
    resume: bool = False,
    progress: Callable[[int, float, float], None] | None = None,
) -> Particles:
    """Run the configured problem, writing snapshots and diagnostics into ``out_dir``."""
    prm = scheme_params(cfg)
    units = cfg.units.system()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    params = describe(cfg)
    times = snapshot_times(cfg)
    rows: list[dict[str, float]] = []
    stars = Stars()
    if resume:
        snaps = sorted(out_dir.glob("snapshot_*.hdf5"))
        if not snaps:
            raise DataFileError(f"--resume: no snapshot in {out_dir}")
        snap = read_snapshot(snaps[-1])
        p = particles_from_snapshot(snap)
        stars = Stars.from_snapshot(snap["stars"])
        diag = out_dir / "diagnostics.nc"
        if diag.exists():
            old = open_dataset(diag)
            old = old.sel(time=old["time"] <= p.time * (1 + 1e-14))
            rows = old.to_dataframe().reset_index().to_dict("records")
        k = len(snaps) - 1
        if k >= len(times) or not np.isclose(times[k], p.time, rtol=1e-12, atol=0.0):
            raise InputError(
                f"--resume: {snaps[-1].name} is at t = {p.time:g}, but the config puts "
                f"snapshot {k} at t = {times[k] if k < len(times) else float('nan'):g}; keep "
                "t_end / n_snapshots so that the earlier snapshot times stay the same"
            )
        next_snap = k + 1
    else:
        p = initial_conditions(cfg, prm)
        next_snap = 0
    p.check(prm)
    sub = None
    if cfg.physics.active:
        m0 = gas_particle_mass(cfg) if cfg.problem == "box" else float(np.mean(p.mass))
        sub = Subgrid(cfg.physics, units, m0)
    totals = {k: float(rows[-1].get(k, 0.0)) if rows else 0.0 for k in CUMULATIVE}
    next_id = int(max(p.ids.max(), stars.ids.max() if stars.n else 0)) + 1
    if p.acc is None:  # fresh start (or a snapshot without the force state)
        compute_forces(p, prm, grid=sort_by_cell(p, prm))
        if cfg.problem == "box" and not resume:
            # start at exactly T0: the energy of the SPH density, not of the nominal one
            _, u0 = box_state(cfg)
            g1 = prm.gamma - 1.0
            p.thermal = g1 * u0 / p.rho**g1 if prm.formulation == F.ENTROPY else np.full(p.n, u0)
            compute_forces(p, prm)
    if not rows:
        if sub is not None:  # a step of zero length: the rates and phases of the start
            _, next_id = sub.apply(p, stars, prm, 0.0, next_id)
        rows.append(_diag_row(p, prm, 0.0, stars, sub, totals, 0))
    steps = 0
    while next_snap < len(times):
        target = times[next_snap]
        if cfg.scheme.time_steps == "individual":

            def on_step(dt_sys: float, updated: int) -> None:
                rows.append(_diag_row(p, prm, dt_sys, stars, sub, totals, updated))
                if progress is not None:
                    progress(len(rows) - 1, p.time, dt_sys)

            steps += advance(p, prm, float(target), on_step, cfg.max_steps - steps)
            p.time = float(target)
            _write_outputs(out_dir, next_snap, p, prm, units, params, stars, sub, rows)
            next_snap += 1
            continue
        dt = courant_step(p, prm)
        if sub is not None:
            dt = min(dt, sub.time_step(p, prm))
        if not math.isfinite(dt) or dt < cfg.dt_min:
            raise ConvergenceError(
                f"the time step collapsed to {dt!r} (< dt_min = {cfg.dt_min!r}) at t = {p.time!r}"
            )
        hit = dt >= target - p.time
        if hit:
            dt = target - p.time
        kdk_step(p, prm, dt)
        if hit:
            p.time = float(target)
        stars.drift(dt, prm)
        if sub is not None:
            rep, next_id = sub.apply(p, stars, prm, dt, next_id)
            totals["radiated_energy"] += rep.radiated_energy
            totals["feedback_energy"] += rep.feedback_energy
            totals["expected_stellar_mass"] += rep.expected_star_mass
            totals["wind_mass"] += rep.wind_mass
            totals["n_wind_launches"] += rep.n_winds
            totals["n_off_table"] += rep.off_table
            if p.n == 0:
                raise ConvergenceError(f"every gas particle turned into stars by t = {p.time!r}")
            if rep.n_stars or rep.n_winds:
                # the accelerations were summed with the masses (and neighbours) before star
                # formation and wind launches; recompute them so that the next kick keeps the
                # pairwise antisymmetry, i.e. conserves momentum exactly
                compute_forces(p, prm)
        steps += 1
        if steps > cfg.max_steps:
            raise ConvergenceError(f"more than max_steps = {cfg.max_steps} steps")
        rows.append(_diag_row(p, prm, dt, stars, sub, totals, p.n))
        if progress is not None:
            progress(steps, p.time, dt)
        if hit:
            _write_outputs(out_dir, next_snap, p, prm, units, params, stars, sub, rows)
            next_snap += 1
    return p


def _write_outputs(out_dir, k, p, prm, units, params, stars, sub, rows) -> None:
    """Snapshot ``k`` and the diagnostics so far (both atomically)."""
    write_snapshot(
        out_dir / f"snapshot_{k:03d}.hdf5",
        time=p.time,
        box=prm.length,
        periodic=prm.periodic,
        dim=prm.dim,
        units=units.gadget_attributes(),
        gas=_gas(p, prm, units),
        parameters=params,
        stars=stars.snapshot() if sub is not None else None,
    )
    write_dataset(
        _diag_dataset(rows, units), out_dir / "diagnostics.nc", parameters=params, force=True
    )
