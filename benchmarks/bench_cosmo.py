"""Where the time of a star-forming cosmological box goes (issue 15's speed figures).

Makes the initial conditions of ``--ics`` (default ``configs/cosmo/ics/sfr16.yaml``), then
runs ``--config`` (default ``configs/cosmo/sfr16.yaml``) from them in memory to
``--z-end`` with the time steps of ``--time-steps`` (global or individual), or, with
``--from SNAPSHOT``, from a snapshot of such a run for ``--dlna`` in ln a. The wall time of
each part is summed by wrapping it (as ``bench_subgrid.py`` does):

* gravity: ``Gravity.forces`` (TreePM: tree build and walk, PM mesh);
* SPH: ``compute_forces`` (densities, smoothing lengths, hydro forces);
* subgrid: ``Subgrid.apply`` and its time-step limits (cooling, SH03, star formation);
* diag: the diagnostics row written after every (system) step, its temperatures included;
* the rest: drifts, kicks, bins and the limiter, the cell grids.

It prints the wall time, the (system) steps, the particle updates (force evaluations), the
wall time per update and each part's share. GADGET-4 runs the 2 x 32^3 box of
``configs/cosmo/sfr.yaml`` (PMGRID 64, SH03, TREECOOL) to z = 0 on this machine's 2 cores in
27.5 min (issue 15): ~20 us per gravity and ~24 us per SPH update.

Run: ``.venv/bin/python benchmarks/bench_cosmo.py --z-end 5 [--time-steps global]``.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path
from unittest import mock

from hydrotools.config import load_config
from hydrotools.cosmology.ics import CosmoICConfig, make_cosmo_ics
from hydrotools.io import read_snapshot
from hydrotools.io.writers.gadget_ic import write_ic
from hydrotools.sph import simulation, step, timebins
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.gravity import Gravity
from hydrotools.sph.subgrid import Subgrid

PARTS = ("gravity", "sph", "subgrid", "diag")


def _wrapped(f, acc: dict[str, float], key: str):
    def g(*args, **kwargs):
        t0 = time.perf_counter()
        try:
            return f(*args, **kwargs)
        finally:
            acc[key] += time.perf_counter() - t0

    return g


def timed_advance(sim: simulation.SPHSimulation, a_end: float) -> dict[str, float]:
    """Advance ``sim`` to the scale factor ``a_end``; the wall time of each part, the total,
    the (system) steps and the particle updates."""
    acc = dict.fromkeys(PARTS, 0.0)
    rows: list[dict] = []
    forces = _wrapped(step.compute_forces, acc, "sph")
    with (
        mock.patch.object(Gravity, "forces", _wrapped(Gravity.forces, acc, "gravity")),
        mock.patch.object(step, "compute_forces", forces),
        mock.patch.object(timebins, "compute_forces", forces),
        mock.patch.object(simulation, "compute_forces", forces),
        mock.patch.object(Subgrid, "apply", _wrapped(Subgrid.apply, acc, "subgrid")),
        mock.patch.object(Subgrid, "time_steps", _wrapped(Subgrid.time_steps, acc, "subgrid")),
        mock.patch.object(simulation, "_diag_row", _wrapped(simulation._diag_row, acc, "diag")),
    ):
        t0 = time.perf_counter()
        sim.advance(a_end, rows.append)
        acc["total"] = time.perf_counter() - t0
    acc["steps"] = len(rows)
    acc["updates"] = sum(r["particle_updates"] for r in rows)
    return acc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/cosmo/sfr16.yaml")
    ap.add_argument("--ics", default="configs/cosmo/ics/sfr16.yaml")
    ap.add_argument("--time-steps", choices=("global", "individual"), default="individual")
    ap.add_argument("--z-end", type=float, default=5.0)
    ap.add_argument("--from", dest="start", type=Path, help="start from this snapshot")
    ap.add_argument("--dlna", type=float, default=0.05, help="with --from: the stretch in ln a")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ic_file = Path(tmp) / "ics.hdf5"
        sets = [f"ic_file={ic_file}", f"scheme.time_steps={args.time_steps}"]
        # from a snapshot: the background tabulated to z = 0 (the stretch ends where it ends)
        sets.append(f"cosmology.z_end={0.0 if args.start else args.z_end!r}")
        cfg = load_config(SPHRunConfig, args.config, sets)
        if args.start is None:
            ics, _ = make_cosmo_ics(load_config(CosmoICConfig, args.ics, []))
            write_ic(ic_file, ics)
            sim = simulation.SPHSimulation(cfg)
            a_end = 1.0 / (1.0 + args.z_end)
        else:
            sim = simulation.SPHSimulation(cfg, read_snapshot(args.start))
            a_end = sim.time * math.exp(args.dlna)
        a0, n = sim.time, sim.particles.n + sim.dm.n
        t = timed_advance(sim, a_end)
    rest = t["total"] - sum(t[k] for k in PARTS)
    print(
        f"{args.config} ({n} particles), {args.time_steps} steps, z = {1 / a0 - 1:.4g} -> "
        f"{1 / a_end - 1:.4g}: {t['total']:.1f} s wall, {t['steps']} steps, "
        f"{t['updates']:.4g} particle updates, {1e6 * t['total'] / t['updates']:.1f} us/update"
    )
    for k in (*PARTS, "rest"):
        v = rest if k == "rest" else t[k]
        print(f"  {k:12s} {v:8.1f} s  {100 * v / t['total']:5.1f}%")


if __name__ == "__main__":
    main()
