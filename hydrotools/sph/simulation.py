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
)
from hydrotools.sph.kernels import KERNELS


def scheme_params(cfg: SPHRunConfig) -> SPHParams:
    """The SPHParams a config describes (box from the problem)."""
    box = {
        "sod": (2.0, 0.25, 0.25),
        "sedov": (1.0, 1.0, 1.0),
        "gresho": (1.0, 1.0, 1.0),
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
    if cfg.problem == "sod":
        cubes = None
        if cfg.glass_steps > 0 and cfg.dim == 3:
            unit = SPHParams(dim=3, n_ngb=prm.n_ngb, kernel=prm.kernel)
            n_right = round(cfg.cross_section * (0.125) ** (1 / 3))
            cubes = tuple(
                ics.make_glass(n, unit, steps=cfg.glass_steps).pos
                for n in (cfg.cross_section, n_right)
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


def snapshot_times(cfg: SPHRunConfig) -> np.ndarray:
    """Output times t_end k / n_snapshots, k = 1..n_snapshots."""
    return cfg.t_end * np.arange(1, cfg.n_snapshots + 1) / cfg.n_snapshots


def _gas(p: Particles, prm: SPHParams) -> dict[str, np.ndarray]:
    u = internal_energy(p, prm)
    A = p.thermal if prm.formulation == F.ENTROPY else p.P / p.rho**prm.gamma
    return {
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
    }


def write_glass(p: Particles, prm: SPHParams, path: Path, parameters: dict) -> Path:
    """Write a glass (or any particle set) as a snapshot usable as ``ic_file``."""
    units = {"UnitLength_in_cm": 1.0, "UnitMass_in_g": 1.0, "UnitVelocity_in_cm_per_s": 1.0}
    return write_snapshot(
        path,
        time=0.0,
        box=prm.length,
        periodic=prm.periodic,
        dim=prm.dim,
        units=units,
        gas=_gas(p, prm),
        parameters=parameters,
    )


def _units(cfg: SPHRunConfig) -> dict[str, float]:
    return {
        "UnitLength_in_cm": cfg.units.length,
        "UnitMass_in_g": cfg.units.mass,
        "UnitVelocity_in_cm_per_s": cfg.units.velocity,
    }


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


DIAG_FIELDS = (*DIAG_NAMES, "dt", "ngb_min", "ngb_mean", "ngb_max")


def _diag_row(p: Particles, prm: SPHParams, dt: float) -> dict[str, float]:
    row = conserved(p, prm)
    row.update(
        time=p.time,
        dt=dt,
        ngb_min=float(p.n_ngb.min()),
        ngb_mean=float(p.n_ngb.mean()),
        ngb_max=float(p.n_ngb.max()),
    )
    return row


def _diag_dataset(rows: list[dict[str, float]]) -> xr.Dataset:
    t = np.array([r["time"] for r in rows])
    units = {n: "internal" for n in DIAG_NAMES}
    units.update(dt="internal time", ngb_min="1", ngb_mean="1", ngb_max="1")
    data = {
        n: (
            "time",
            np.array([r[n] for r in rows]),
            {"long_name": n.replace("_", " "), "units": units[n]},
        )
        for n in DIAG_FIELDS
    }
    return xr.Dataset(
        data,
        coords={"time": ("time", t, {"long_name": "simulation time", "units": "internal time"})},
    )


def run(
    cfg: SPHRunConfig,
    out_dir: Path,
    resume: bool = False,
    progress: Callable[[int, float, float], None] | None = None,
) -> Particles:
    """Run the configured problem, writing snapshots and diagnostics into ``out_dir``."""
    prm = scheme_params(cfg)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    params = describe(cfg)
    times = snapshot_times(cfg)
    rows: list[dict[str, float]] = []
    if resume:
        snaps = sorted(out_dir.glob("snapshot_*.hdf5"))
        if not snaps:
            raise DataFileError(f"--resume: no snapshot in {out_dir}")
        p = particles_from_snapshot(read_snapshot(snaps[-1]))
        diag = out_dir / "diagnostics.nc"
        if diag.exists():
            old = open_dataset(diag)
            old = old.sel(time=old["time"] <= p.time * (1 + 1e-14))
            rows = old.to_dataframe().reset_index()[["time", *DIAG_FIELDS]].to_dict("records")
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
    if p.acc is None:  # fresh start (or a snapshot without the force state)
        compute_forces(p, prm)
    if not rows:
        rows.append(_diag_row(p, prm, 0.0))
    steps = 0
    while next_snap < len(times):
        target = times[next_snap]
        dt = courant_step(p, prm)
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
        steps += 1
        if steps > cfg.max_steps:
            raise ConvergenceError(f"more than max_steps = {cfg.max_steps} steps")
        rows.append(_diag_row(p, prm, dt))
        if progress is not None:
            progress(steps, p.time, dt)
        if hit:
            write_snapshot(
                out_dir / f"snapshot_{next_snap:03d}.hdf5",
                time=p.time,
                box=prm.length,
                periodic=prm.periodic,
                dim=prm.dim,
                units=_units(cfg),
                gas=_gas(p, prm),
                parameters=params,
            )
            write_dataset(
                _diag_dataset(rows), out_dir / "diagnostics.nc", parameters=params, force=True
            )
            next_snap += 1
    return p
