"""Benchmark of one SPH kick-drift-kick step on a uniform periodic 3-D box.

Measures, on an n^3 lattice displaced at random by up to 0.1 spacing (velocities up to 0.01,
rho = 1, A = 1, N_ngb = 48), best of ``--repeat`` after warm-ups on a small box:

1. µs per particle-update of one full ``kdk_step`` (drift, densities with the h iteration,
   forces, kicks; dt from ``courant_step``) on 1 and 2 numba threads, and the neighbour counts;
2. where the time goes (most threads): the ``CellGrid`` build of the cell sort,
   ``compute_density`` and ``force_loop`` inside ``kdk_step`` (timed by wrapping them for a
   few steps), a separate ``compute_density`` started from converged H, and the neighbour
   search alone (the cell ranges and candidate gather that both loops run per particle);
3. bytes per particle: the slope of the peak RSS of fresh subprocesses (this script with
   ``--memory-probe N``) that build an N^3 box and step it once, at N = n/2 and n.

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_sph.py [--n N] [--repeat R]``.
"""

import argparse
import contextlib
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from unittest import mock

import numba
import numpy as np

from hydrotools.cooling import uvb_from_name
from hydrotools.cooling.tables import build_table, log_grid
from hydrotools.io.datasets import write_dataset
from hydrotools.sph import forces, step
from hydrotools.sph.config import SchemeConfig
from hydrotools.sph.density import cell_size_for, compute_density, density_grid
from hydrotools.sph.ics import cubic_lattice
from hydrotools.sph.neighbours import ROWS, CellGrid, gather, neighbour_ranges
from hydrotools.sph.particles import Particles, SPHParams
from hydrotools.sph.step import compute_forces, courant_step, kdk_step

PRM = SPHParams(dim=3, box=(1.0, 1.0, 1.0), scheme=SchemeConfig(n_ngb=48.0))
REFERENCE = "SWIFT (GADGET-2 scheme, C + SIMD): 3.4 µs per particle-update per core"
TARGETS = "targets: <= 3.5 µs/particle-update per core, <= 600 bytes/particle"
PARTS = (  # (module, attribute, label) of the calls timed inside kdk_step
    (step, "CellGrid", "(a) CellGrid (cell sort after the drift)"),
    (step, "compute_density", "(b) compute_density (h iteration)"),
    (forces, "force_loop", "(c) force_loop"),
)
RSS_UNIT = 1 if sys.platform == "darwin" else 1024  # ru_maxrss is in bytes on macOS, else KiB


def make_box(n: int, seed: int = 1) -> Particles:
    """Perturbed n^3 lattice in the unit box, rho = 1, with forces computed."""
    rng = np.random.default_rng(seed)
    N = n**3
    pos = cubic_lattice((n, n, n), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    pos = (pos + rng.uniform(-0.1, 0.1, (N, 3)) / n) % 1.0
    pos[pos >= 1.0] = 0.0
    vel = rng.uniform(-0.01, 0.01, (N, 3))
    mass = np.full(N, 1.0 / N)
    H = np.full(N, (PRM.scheme.n_ngb * mass[0] / (4.0 / 3.0 * np.pi)) ** (1.0 / 3.0))
    p = Particles(pos, vel, mass, np.ones(N), H, np.arange(1, N + 1))
    compute_forces(p, PRM)
    return p


def best_time(call: Callable[[], None], repeat: int) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def step(p: Particles) -> Callable[[], None]:
    """A call doing one KDK step with the current Courant dt."""
    return lambda: kdk_step(p, PRM, courant_step(p, PRM))


def bench_step(p: Particles, repeat: int, threads: tuple[int, ...]) -> None:
    """Print µs per particle-update of one full step on each thread count."""
    k = p.n_ngb
    print(f"box: {p.n:,} particles, neighbours mean {k.mean():.1f} min {k.min()} max {k.max()}")
    print(f"{'threads':>8}{'µs/update (wall)':>18}{'µs/update x cores':>19}{'speed-up':>10}")
    us = {}
    for k in threads:
        numba.set_num_threads(k)
        us[k] = best_time(step(p), repeat) / p.n * 1e6
        print(f"{k:>8}{us[k]:>18.2f}{us[k] * k:>19.2f}{us[threads[0]] / us[k]:>9.2f}x")


@contextlib.contextmanager
def timed_parts(log: dict[str, float]) -> Iterator[None]:
    """Add the wall time of every call of the step's parts (``PARTS``) to ``log`` while active."""

    def wrap(fn: Callable, key: str) -> Callable:
        def call(*args: object, **kwargs: object) -> object:
            t0 = time.perf_counter()
            out = fn(*args, **kwargs)
            log[key] = log.get(key, 0.0) + time.perf_counter() - t0
            return out

        return call

    with contextlib.ExitStack() as stack:
        for mod, name, key in PARTS:
            stack.enter_context(mock.patch.object(mod, name, wrap(getattr(mod, name), key)))
        yield


def bench_parts(p: Particles, repeat: int) -> None:
    """Print µs per particle of the parts of one step (the fastest of ``repeat`` instrumented
    steps) and of ``compute_density`` started from converged H, on the current threads."""
    best: dict[str, float] = {"full kdk_step": np.inf}
    for _ in range(repeat):
        log: dict[str, float] = {}
        with timed_parts(log):
            log["full kdk_step"] = best_time(step(p), 1)
        best = min(best, log, key=lambda d: d["full kdk_step"])
    best = dict(sorted(best.items()))
    best["rest (full - (a) - (b) - (c))"] = best["full kdk_step"] - sum(
        x for k, x in best.items() if k.startswith(("(a)", "(b)", "(c)"))
    )

    def density() -> None:  # the cell grid built in the call, as compute_forces does
        grid = density_grid(p.pos, p.H, 3, PRM.lo, PRM.length, PRM.periodic)
        compute_density(p.pos, p.vel, p.mass, p.H, PRM.scheme.n_ngb, PRM.scheme.kernel_code, grid)

    best["(b') compute_density from converged H"] = best_time(density, repeat)
    grid = CellGrid(p.pos, 3, PRM.lo, PRM.length, PRM.periodic, cell_size_for(p.H))
    cell_pos = p.pos[grid.order]
    found = np.zeros(p.n, dtype=np.int64)

    def search() -> None:
        search_only(
            p.pos,
            cell_pos,
            p.H,
            grid.lo,
            grid.cell_len,
            grid.ncell,
            grid.length,
            grid.order,
            grid.cell_start,
            found,
        )

    search()
    best["(d) neighbour search alone, within 1.05 H"] = best_time(search, repeat)
    print(f"breakdown on {numba.get_num_threads()} threads, best of {repeat} steps")
    print(f"{'part':<44}{'µs/particle':>12}{'of step':>9}")
    for name, t in best.items():
        print(f"{name:<44}{t / p.n * 1e6:>12.3f}{t / best['full kdk_step']:>9.0%}")


@numba.njit(parallel=True, cache=True)
def search_only(pos, cell_pos, H, lo, cell_len, ncell, length, order, start, found):
    """The neighbour search of the density loop alone: cell ranges and candidate gather
    within 1.05 H for every particle (``found``: the neighbours kept)."""
    n = pos.shape[0]
    for chunk in numba.prange((n + 63) // 64):
        cj = np.empty(1024, dtype=np.int64)
        cr2 = np.empty(1024)
        sep = np.empty((1024, 3))
        rows = np.empty((ROWS, 2), dtype=np.int64)
        shifts = np.empty((ROWS, 3))
        for i in range(chunk * 64, min(n, chunk * 64 + 64)):
            xi = (pos[i, 0], pos[i, 1], pos[i, 2])
            R = 1.05 * H[i]
            rows, shifts, k, need, exact = neighbour_ranges(
                xi, R, lo, cell_len, ncell, length, True, start, rows, shifts
            )
            if need > cj.shape[0]:
                cj = np.empty(2 * need, dtype=np.int64)
                cr2 = np.empty(2 * need)
                sep = np.empty((2 * need, 3))
            found[i] = gather(xi, R, rows, shifts, k, exact, cell_pos, order, length, cj, cr2, sep)


def bench_physics(n: int, repeat: int, table: Path) -> None:
    """Print the cost of the subgrid physics per step against the hydro step, on an n^3 box
    of the ``box`` problem: cooling gas (n_H = 0.1 cm^-3, 1e6 K; direct and table path) and
    SH03 star-forming gas (10 rho_th, table path for the single-phase gas)."""
    from hydrotools.config import build
    from hydrotools.sph.config import SPHRunConfig
    from hydrotools.sph.simulation import gas_particle_mass, initial_conditions, scheme_params
    from hydrotools.sph.subgrid import Stars, Subgrid

    cases = (
        ("cooling, direct", {"cooling": "direct"}, 0.1, 1e6),
        ("cooling, table", {"cooling": "table", "cooling_table": str(table)}, 0.1, 1e6),
        (
            "SH03 + cooling, table",
            {"cooling": "table", "cooling_table": str(table), "star_formation": "sh03"},
            1.3,
            1e5,
        ),
    )
    print(
        f"subgrid physics on a {n}^3 box, {numba.get_num_threads()} threads "
        "(target: at most +30% on the hydro step, table path)"
    )
    print(f"{'physics':<24}{'hydro µs/part':>14}{'subgrid µs/part':>16}{'overhead':>10}")
    for label, physics, nH, T in cases:
        spec = {
            "problem": "box",
            "dim": 3,
            "resolution": n,
            "box_nH": nH,
            "box_T": T,
            "physics": physics,
        }
        cfg = build(SPHRunConfig, spec)
        prm = scheme_params(cfg)
        p = initial_conditions(cfg, prm)
        compute_forces(p, prm)
        sub = Subgrid(cfg.physics, cfg.units.system(), gas_particle_mass(cfg))
        dt = 0.1 * courant_step(p, prm)
        sub.apply(p, Stars(), prm, dt, 10**9)  # compile
        hydro = best_time(lambda p=p, prm=prm, dt=dt: kdk_step(p, prm, dt), repeat)

        def physics_step(p=p, prm=prm, sub=sub, dt=dt) -> None:
            sub.apply(p, Stars(), prm, dt, 10**9)

        phys = best_time(physics_step, repeat)
        print(f"{label:<24}{hydro / p.n * 1e6:>14.2f}{phys / p.n * 1e6:>16.2f}{phys / hydro:>9.0%}")


def probe(n: int) -> None:
    """Build and step an n^3 box once, print the peak RSS in bytes (``--memory-probe``)."""
    p = make_box(n)
    step(p)()
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * RSS_UNIT)


def bench_memory(sizes: tuple[int, int]) -> None:
    """Print the peak RSS of fresh probe subprocesses and the bytes per particle."""
    at_spawn = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * RSS_UNIT
    rss = []
    for n in (12, *sizes):
        cmd = [sys.executable, __file__, "--memory-probe", str(n)]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        rss.append(int(out.split()[-1]))
        note = "" if rss[-1] > at_spawn else " (not above this process's RSS: may be inherited)"
        print(f"peak RSS, {n}^3 = {n**3:,} particles: {rss[-1] / 2**20:8.1f} MiB{note}")
    slope = (rss[2] - rss[1]) / (sizes[1] ** 3 - sizes[0] ** 3)
    print(f"memory per particle (slope): {slope:.0f} bytes")


def main(argv: list[str] | None = None) -> None:
    """Run the benchmarks and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=64, help="particles per axis (n^3 in all)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions per timing (best is kept)")
    ap.add_argument("--memory-probe", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.memory_probe:
        probe(args.memory_probe)
        return
    max_threads = numba.config.NUMBA_NUM_THREADS
    threads = tuple(sorted({1, min(2, max_threads)}))
    print(f"hydrotools SPH benchmark: numba {numba.__version__}, {platform.python_version()}")
    print(f"{platform.machine()}, {os.cpu_count()} CPUs, numba threads available {max_threads}")
    print(REFERENCE)
    print(TARGETS)
    print()
    # Memory first, while this process is small: a child's ru_maxrss starts at its parent's
    # peak RSS at spawn. A first probe on a small box compiles or loads the numba cache.
    bench_memory((max(args.n // 2, 12), args.n))
    print()
    for k in threads:  # warm-up: compile or load the numba cache on a small box
        numba.set_num_threads(k)
        step(make_box(12))()
    p = make_box(args.n)
    step(p)()
    bench_step(p, args.repeat, threads)
    print()
    bench_parts(p, args.repeat)
    print()
    with tempfile.TemporaryDirectory() as tmp:
        table = Path(tmp) / "table.nc"
        nH = log_grid(1e-6, 1e4, 0.1, "n_H", "cm^-3")
        T = log_grid(10.0, 1e9, 0.01, "T", "K")
        write_dataset(build_table(0.76, uvb_from_name("none"), [0.0], nH, T), table, parameters={})
        bench_physics(args.n, args.repeat, table)
    print(f"numba threading layer: {numba.threading_layer()}")
    numba.set_num_threads(max_threads)


if __name__ == "__main__":
    main()
