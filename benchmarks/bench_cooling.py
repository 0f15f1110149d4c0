"""Benchmark of the numba cooling kernels and of the default table build.

Measures

1. ns per (n_H, T) point of ``net_cooling_T_grid`` (Lambda_net at given T) and
   ``net_cooling_u_grid`` (Lambda_net at given u, with the mu/T iteration) on a flattened
   log-spaced grid (n_H = 1e-6..1e2 cm^-3, T = 1e2..1e8 K), without a UV background and with
   two, on 1 and 2 numba threads (best of ``--repeat`` after a warm-up call), with the number
   of failed solves;
2. the wall time of ``hydrotools cooling table`` (default grid) as a fresh subprocess, twice;
3. the peak resident memory of this process and of the table subprocess.

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_cooling.py [--n N] [--repeat R]``.
"""

import argparse
import math
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np

from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.cooling import net_cooling_T_grid, net_cooling_u_grid

CASES: tuple[tuple[str, str, float], ...] = (
    ("no UVB", "none", 0.0),
    ("treecool z=0", "treecool", 0.0),
    ("katz96 z=3", "katz96", 3.0),
)
REFERENCE = (
    "reference, a compiled C implementation: ~40 ns/point at given T without UVB, "
    "~340 ns with UVB, 600-950 ns at given u, per core"
)


def grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Flattened isqrt(n) x isqrt(n) log-spaced (n_H, T) grid."""
    side = max(math.isqrt(n), 2)
    nH, T = np.meshgrid(np.logspace(-6.0, 2.0, side), np.logspace(2.0, 8.0, side), indexing="ij")
    return np.ascontiguousarray(nH.ravel()), np.ascontiguousarray(T.ravel())


def best_time(call: Callable[[], None], repeat: int) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_kernels(n: int, repeat: int, threads: tuple[int, ...]) -> None:
    """Print ns/point of both kernels for every case and thread count."""
    nH, T = grid(n)
    size = nH.size
    out, xe, T_out = np.empty(size), np.empty(size), np.empty(size)
    iters, status = np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64)
    cols = "".join(f"{f'{k} thr ns/pt':>15}" for k in threads)
    print(f"grid: {size:,} points, best of {repeat}")
    print(f"{'case':<14}{'kernel':<10}{cols}{'speed-up':>10}{'failures':>10}")
    for label, uvb, z in CASES:
        m = CoolingModel(hydrogen_fraction=0.76, uvb=uvb_from_name(uvb), redshift=z)
        u = np.ascontiguousarray(m.internal_energy(nH, T), dtype=np.float64)
        kernels: dict[str, tuple[Callable[[], None], Callable[[], int]]] = {
            "at T": (
                lambda m=m: net_cooling_T_grid(nH, T, m.table, m.params, out, xe, iters),
                lambda: int(np.count_nonzero(iters < 0)),
            ),
            "at u": (
                lambda m=m, u=u: net_cooling_u_grid(nH, u, m.table, m.params, out, T_out, status),
                lambda: int(np.count_nonzero(status != 0)),
            ),
        }
        for name, (call, failures) in kernels.items():
            call()  # warm-up: compile or load the numba cache
            ns = []
            for k in threads:
                numba.set_num_threads(k)
                ns.append(best_time(call, repeat) / size * 1e9)
            fails = failures()
            row = "".join(f"{x:>15.1f}" for x in ns)
            print(f"{label:<14}{name:<10}{row}{ns[0] / ns[-1]:>9.2f}x{fails:>10d}")
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def max_rss_mib(who: int) -> float:
    """Peak resident set size [MiB] of this process or (the largest of) its children."""
    return resource.getrusage(who).ru_maxrss / 1024


def bench_table(runs: int = 2) -> None:
    """Print the wall time of the default table build in a fresh subprocess."""
    exe = Path(sys.executable).with_name("hydrotools")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.nc"
        for k in range(1, runs + 1):
            cmd = [str(exe), "cooling", "table", "-o", str(path), "--force"]
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True)
            dt = time.perf_counter() - t0
            size = path.stat().st_size / 2**20
            print(f"table build run {k}: {dt:8.2f} s wall ({size:.1f} MiB written)")


def main(argv: list[str] | None = None) -> None:
    """Run the benchmarks and print the figures."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1_000_000, help="number of grid points")
    p.add_argument("--repeat", type=int, default=5, help="repetitions per timing (best is kept)")
    args = p.parse_args(argv)
    max_threads = numba.config.NUMBA_NUM_THREADS
    threads = tuple(sorted({1, min(2, max_threads)}))
    print(f"hydrotools cooling benchmark: numba {numba.__version__}, {platform.python_version()}")
    print(f"{platform.machine()}, {os.cpu_count()} CPUs, numba threads available {max_threads}")
    print(REFERENCE)
    print()
    # Tables first: on Linux a child's ru_maxrss starts at the parent's peak RSS at spawn,
    # so the child figure is only its own while this process is still small.
    at_spawn = max_rss_mib(resource.RUSAGE_SELF)
    bench_table()
    child = max_rss_mib(resource.RUSAGE_CHILDREN)
    print()
    bench_kernels(args.n, args.repeat, threads)
    print(f"numba threading layer: {numba.threading_layer()}")
    print()
    note = "" if child > at_spawn else " (not above this process's RSS at spawn: may be inherited)"
    print(f"peak RSS: table subprocess {child:.0f} MiB{note}")
    print(f"peak RSS: benchmark process {max_rss_mib(resource.RUSAGE_SELF):.0f} MiB at the end")


if __name__ == "__main__":
    main()
