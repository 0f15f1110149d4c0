"""Benchmark of the SH03 quasi-static effective model per density point.

Measures

1. ns per point of the parallel kernel ``hydrotools.sfr.sh03.effective_grid`` on log-spaced
   densities, n_H = 1e-3..1e4 cm^-3 (rho = n_H m_p / 0.76), and n_H = 0.2..1e4 cm^-3 (all above
   the threshold, below which the kernel returns at once), without a UV background and with
   treecool at z = 0, on 1 and 2 numba threads (best of ``--repeat`` after a warm-up call),
   with the number of failed cooling solves (status != 0);
2. ns per point of one ``SH03Model.evaluate`` call (input checks and output arrays included)
   on the all-above-threshold grid, after a warm-up, on 2 threads; 3. the peak RSS.

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_sh03.py [--n N] [--repeat R]``.
"""

import argparse
import os
import platform
import resource
import time
from collections.abc import Callable

import numba
import numpy as np

from hydrotools.constants import M_PROTON
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.errors import ConvergenceError
from hydrotools.sfr import SH03Model
from hydrotools.sfr.sh03 import SH03Params, effective_grid

GRIDS: tuple[tuple[str, float, float], ...] = (("all n_H", 1e-3, 1e4), ("above th", 0.2, 1e4))
TARGET = "target: under 1 µs per point (issue 3)"


def models() -> dict[str, SH03Model]:
    """The benchmarked models: defaults (no UVB) and treecool at z = 0."""
    treecool = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    return {"no UVB": SH03Model(), "treecool z=0": SH03Model(SH03Params(), treecool)}


def density_grid(n: int, lo: float, hi: float) -> np.ndarray:
    """n log-spaced densities [g cm^-3] for n_H = lo..hi cm^-3."""
    return np.geomspace(lo, hi, n) * M_PROTON / 0.76


def best_time(call: Callable[[], object], repeat: int) -> float:
    """Best wall time [s] of ``repeat`` calls."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_kernel(cases: dict[str, SH03Model], n: int, repeat: int, thr: tuple[int, ...]) -> None:
    """Print ns/point of ``effective_grid`` for every model, grid and thread count."""
    out, status = np.empty((n, 5)), np.empty(n, dtype=np.int64)
    cols = "".join(f"{f'{k} thr ns/pt':>15}" for k in thr)
    print(f"effective_grid: {n:,} points, best of {repeat}")
    print(f"{'case':<14}{'grid':<10}{'above':>8}{cols}{'speed-up':>10}{'failures':>10}")
    for label, m in cases.items():
        for name, lo, hi in GRIDS:
            rho = density_grid(n, lo, hi)
            above = np.count_nonzero(rho > m.rho_th) / n
            args = (rho, m.vector, m.cooling.table, m.cooling.params, out, status)
            effective_grid(*args)  # warm-up: compile or load the numba cache
            ns = []
            for k in thr:
                numba.set_num_threads(k)
                ns.append(best_time(lambda args=args: effective_grid(*args), repeat) / n * 1e9)
            fails = int(np.count_nonzero(status != 0))
            row = "".join(f"{x:>15.1f}" for x in ns)
            print(f"{label:<14}{name:<10}{above:>7.0%} {row}{ns[0] / ns[-1]:>9.2f}x{fails:>10d}")


def bench_evaluate(cases: dict[str, SH03Model], n: int, k: int) -> None:
    """Print ns/point of one ``SH03Model.evaluate`` call on the all-above-threshold grid."""
    numba.set_num_threads(k)
    name, lo, hi = GRIDS[1]
    rho = density_grid(n, lo, hi)
    print(f"SH03Model.evaluate: {n:,} points ({name} grid), single call after warm-up, {k} thr")
    for label, m in cases.items():
        m.evaluate(rho[:1000])  # warm-up
        t0 = time.perf_counter()
        try:
            m.evaluate(rho)
            note = ""
        except ConvergenceError as exc:
            note = f"  (raised: {exc})"
        dt = time.perf_counter() - t0
        print(f"{label:<14}{dt / n * 1e9:>10.1f} ns/pt{dt:>10.3f} s{note}")


def main(argv: list[str] | None = None) -> None:
    """Run the benchmarks and print the figures."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=1_000_000, help="number of density points")
    p.add_argument("--repeat", type=int, default=5, help="repetitions per timing (best is kept)")
    args = p.parse_args(argv)
    max_threads = numba.config.NUMBA_NUM_THREADS
    threads = tuple(sorted({1, min(2, max_threads)}))
    print(f"hydrotools SH03 benchmark: numba {numba.__version__}, {platform.python_version()}")
    print(f"{platform.machine()}, {os.cpu_count()} CPUs, numba threads available {max_threads}")
    print(TARGET)
    cases = models()
    for label, m in cases.items():
        print(f"{label}: n_H threshold {m.nH_th:.4g} cm^-3 (rho_th {m.rho_th:.4g} g/cm^3)")
    print()
    bench_kernel(cases, args.n, args.repeat, threads)
    print(f"numba threading layer: {numba.threading_layer()}")
    print()
    bench_evaluate(cases, args.n, threads[-1])
    numba.set_num_threads(max_threads)
    print()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak RSS: benchmark process {rss:.0f} MiB at the end")


if __name__ == "__main__":
    main()
