"""Benchmark of one SPH kick-drift-kick step on a uniform periodic 3-D box.

Measures, on an n^3 lattice displaced at random by up to 0.1 spacing (velocities up to 0.01,
rho = 1, A = 1, N_ngb = 48), best of ``--repeat`` after warm-ups on a small box:

1. µs per particle-update of one full ``kdk_step`` (drift, densities with the h iteration,
   forces, kicks; dt from ``courant_step``) on 1 and 2 numba threads, and the neighbour counts;
2. where the time goes (most threads): ``CellGrid`` builds, ``compute_density`` (its own grid
   build included) from converged H and from the last step's H, ``force_loop``;
3. bytes per particle: the slope of the peak RSS of fresh subprocesses (this script with
   ``--memory-probe N``) that build an N^3 box and step it once, at N = n/2 and n.

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_sph.py [--n N] [--repeat R]``.
"""

import argparse
import functools
import os
import platform
import resource
import subprocess
import sys
import time
from collections.abc import Callable

import numba
import numpy as np

from hydrotools.sph import forces as F
from hydrotools.sph.density import compute_density
from hydrotools.sph.ics import cubic_lattice
from hydrotools.sph.integrate import Particles, SPHParams, compute_forces, courant_step, kdk_step
from hydrotools.sph.neighbours import CellGrid

PRM = SPHParams(dim=3, box=(1.0, 1.0, 1.0), n_ngb=48.0)
REFERENCE = "SWIFT (GADGET-2 scheme, C + SIMD): 3.4 µs per particle-update per core"
TARGETS = "targets: <= 3.5 µs/particle-update per core, <= 600 bytes/particle"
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
    H = np.full(N, (PRM.n_ngb * mass[0] / (4.0 / 3.0 * np.pi)) ** (1.0 / 3.0))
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
    base = None
    for k in threads:
        numba.set_num_threads(k)
        us = best_time(step(p), repeat) / p.n * 1e6
        base = us if base is None else base
        print(f"{k:>8}{us:>18.2f}{us * k:>19.2f}{base / us:>9.2f}x")


def bench_parts(p: Particles, repeat: int) -> None:
    """Print µs per particle of the pieces of one step on the current thread count."""
    H_prev = p.H.copy()
    step(p)()
    pos, vel, mass, A = p.pos, p.vel, p.mass, p.thermal
    args = (PRM.n_ngb, PRM.kernel, 3, PRM.lo, PRM.length, PRM.periodic)
    dens = compute_density(pos, vel, mass, H_prev, *args)
    rho, H = dens["rho"], dens["H"]
    P = A * rho**PRM.gamma
    c = np.sqrt(PRM.gamma * P / rho)
    a = np.abs(dens["div_v"])
    bal = a / (a + dens["curl_v"] + 1e-4 * c / H)
    lo, L, per, hm = PRM.lo, PRM.length, PRM.periodic, float(H.max())
    g = CellGrid(pos, 3, lo, L, per, hm)
    out = (np.zeros((p.n, 3)), np.zeros(p.n), np.zeros(p.n))
    den = functools.partial(compute_density, pos, vel, mass)

    def forces() -> None:  # as in compute_forces
        F.force_loop(
            *(pos, vel, mass, H, rho, P, c, dens["f_grad"], bal, PRM.kernel, 3, g.lo),
            *(g.cell_len, g.ncell, g.length, per, g.order, g.cell_start, PRM.viscosity),
            *(PRM.alpha, PRM.beta, PRM.eps, PRM.gamma, PRM.formulation, *out),
        )

    parts = [
        ("(a) CellGrid, density cells (1.5 H_max)", lambda: CellGrid(pos, 3, lo, L, per, 1.5 * hm)),
        ("(a) CellGrid, force cells (H_max)", lambda: CellGrid(pos, 3, lo, L, per, hm)),
        ("(b) compute_density from converged H", lambda: den(H, *args)),
        ("(b) compute_density from last step's H", lambda: den(H_prev, *args)),
        ("(c) force_loop", forces),
        ("full kdk_step", step(p)),
    ]
    us = [best_time(call, repeat) / p.n * 1e6 for _, call in parts]
    parts.append(("rest: full - (a) force - (b) last H - (c)", None))
    us.append(us[5] - us[1] - us[3] - us[4])
    print(f"breakdown on {numba.get_num_threads()} threads, best of {repeat}")
    print(f"{'part':<44}{'µs/particle':>12}{'of step':>9}")
    for (name, _), x in zip(parts, us, strict=True):
        print(f"{name:<44}{x:>12.3f}{x / us[5]:>9.0%}")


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
    print(f"numba threading layer: {numba.threading_layer()}")
    numba.set_num_threads(max_threads)


if __name__ == "__main__":
    main()
