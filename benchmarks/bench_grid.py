"""Benchmark of the finite-volume solver: zone-updates per second per core, PLM + HLLC.

A zone-update is one cell advanced by one full step (every sweep of the Strang-split
MUSCL-Hancock step, and the CFL time step), the figure compiled codes quote (Athena++ reaches
several million per second per core on 3-D hydrodynamics). Timed on a 2-D 512^2 mesh (the
McNally et al. Kelvin-Helmholtz state) and a 3-D 64^3 mesh (a moving density wave along the
diagonal), on 1 and 2 numba threads, best of ``--repeat`` runs of ``--steps`` steps after a
warm-up step (the kernels are cached on disk after the first run).

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_grid.py [--steps S]``.
"""

import argparse
import os
import platform
import time

import numba
import numpy as np

from hydrotools.config import load_config
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.problems import initial_state, mesh_from_config
from hydrotools.grid.solver import step, time_step

CASES = {
    "2-D 512^2": [
        "problem=kh",
        "dim=2",
        "cells=[512,512]",
        "box=[1,1]",
        "scheme.boundaries=[periodic,periodic]",
        "scheme.gamma=1.6666666666666667",
    ],
    "3-D 64^3": [
        "problem=advection",
        "dim=3",
        "cells=[64,64,64]",
        "box=[1,1,1]",
        "scheme.boundaries=[periodic,periodic,periodic]",
    ],
}
TARGET = 2.0e6


def zone_updates_per_second(overrides: list[str], threads: int, steps: int, repeat: int) -> float:
    """Best zone-updates per second of ``steps`` PLM + HLLC steps on ``threads`` threads."""
    cfg = load_config(
        GridRunConfig,
        None,
        [*overrides, "scheme.reconstruction=plm_mc", "scheme.flux=hllc", "scheme.cfl=0.8"],
    )
    scheme = cfg.scheme
    mesh = mesh_from_config(cfg, scheme)
    U = initial_state(cfg, mesh)
    numba.set_num_threads(threads)
    step(U, mesh, scheme, time_step(U, mesh, scheme), 0)  # warm-up (loads the cached kernels)
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        for k in range(steps):
            step(U, mesh, scheme, time_step(U, mesh, scheme), k)
        best = min(best, time.perf_counter() - start)
    return int(np.prod(mesh.cells)) * steps / best


def main() -> None:
    """Print the table of zone-updates per second (total and per core)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(
        f"grid benchmark: PLM (MC limiter) + HLLC, MUSCL-Hancock, Strang splitting; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    print(f"{'mesh':<12} {'threads':>7} {'Mzone-updates/s':>16} {'per core':>10}")
    for name, overrides in CASES.items():
        for threads in (1, 2):
            if threads > numba.config.NUMBA_NUM_THREADS:
                continue
            rate = zone_updates_per_second(overrides, threads, args.steps, args.repeat)
            print(f"{name:<12} {threads:>7} {rate / 1e6:>16.2f} {rate / threads / 1e6:>10.2f}")
    print(f"target: >= {TARGET / 1e6:.0f} million zone-updates per second per core")


if __name__ == "__main__":
    main()
