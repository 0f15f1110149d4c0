"""Benchmark of the gravity solvers: the Barnes-Hut tree (open), TreePM (periodic), pytreegrav.

Measures, for the issue's two particle sets (``hydrotools.gravity.samples``: uniform random,
and three Plummer spheres with central densities 1:10:100) at each ``--n``:

1. microseconds per particle per force evaluation (every particle a target, tree build
   included; best of ``--repeat`` wall times after a warm-up) on 1 and 2 numba threads, for
   ``method="tree"`` at the default theta 0.5, and for ``method="treepm"`` (unit periodic box,
   default mesh) when it is registered;
2. the tree's accuracy: 50th / 99th percentiles of |a - a_direct| / |a_direct| on
   ``--targets`` random particles against ``direct_sum``;
3. pytreegrav (if installed; it is not a dependency: ``pip install pytreegrav``), run in the
   same process alternately with ours, on the same particles and softening (its ``softening``
   is the spline support, our ``h``), at the same opening angle, and ours at the largest
   theta of 0.5..0.8 whose two error percentiles are no worse than pytreegrav's at 0.5 (the
   same measured accuracy);
4. the tree's memory per particle: the arrays it holds, and the peak resident-set growth of
   a fresh process that builds it and walks every particle, at the largest ``--n``.

The machine's load average is printed beside every figure: on a shared machine they are not
quiet-machine numbers. Run ``.venv/bin/python benchmarks/bench_gravity.py [--n 100000 1000000]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time

import numba
import numpy as np

from hydrotools.gravity import METHODS, accelerations, samples, tree
from hydrotools.gravity.direct import direct_sum
from hydrotools.gravity.kernel import SPLINE_PER_PLUMMER

try:
    import pytreegrav
except ImportError:  # the comparison is optional
    pytreegrav = None


def load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def force(pos, mass, h, name: str, theta: float, threads: int) -> np.ndarray:
    """One force evaluation of every particle by ``name`` (tree | pytreegrav)."""
    if name == "tree":
        return tree.tree_forces(pos, mass, h, np.arange(pos.shape[0]), theta=theta)[0]
    return pytreegrav.Accel(pos, mass, h, theta=theta, method="tree", parallel=threads > 1)


def treepm(pos, mass, eps) -> np.ndarray:
    return accelerations(pos, mass, eps, box=1.0, method="treepm").acc


def softening(n: int) -> float:
    """Plummer-equivalent softening: 1/30 of the mean spacing of n particles in a unit cube."""
    return 1.0 / (30.0 * n ** (1.0 / 3.0))


def best_of(repeat: int, fn, *args) -> tuple[float, float]:
    """Best wall time and the process CPU time of that run (all threads) of ``repeat`` calls.

    On a loaded machine the wall time counts the waits for a core; the CPU time does not.
    """
    best = (np.inf, np.inf)
    for _ in range(repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def percentiles(acc: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    err = np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(ref, axis=1)
    p50, p99 = np.percentile(err, [50, 99])
    return float(p50), float(p99)


def _status(field: str) -> int:
    """A field of /proc/self/status in bytes (Linux)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"no {field} in /proc/self/status")


def memory_child(n: int) -> None:
    """In a fresh process: peak RSS growth of building the tree of n particles and walking it."""
    pos, mass = samples.clustered(n, np.random.default_rng(1))
    h = np.full(n, SPLINE_PER_PLUMMER * softening(n))
    small = slice(0, 2000)
    tree.tree_forces(pos[small], mass[small], h[small], np.arange(2000))  # compile / load
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # reset the peak (VmHWM) to the current RSS
    before = _status("VmRSS")
    t = tree.build(pos, mass, h)
    held = t.nbytes
    del t
    tree.tree_forces(pos, mass, h, np.arange(n))
    after = _status("VmHWM")
    # the inputs (pos, mass, h: 40 B) are the caller's; the outputs (acc, pot: 32 B) count
    print(f"{held / n:.0f} {(after - before) / n:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[100_000, 1_000_000])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--targets", type=int, default=400, help="targets of the accuracy check")
    ap.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.memory_child:
        memory_child(args.memory_child)
        return
    threads = [t for t in args.threads if t <= numba.config.NUMBA_NUM_THREADS]
    print(
        f"# bench_gravity: {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, numba threads {threads}, {load()}"
    )
    print(
        "# us/particle = wall time of one force evaluation of every particle / N (build "
        "included); cpu: the process CPU time of that run, all threads, / N"
    )
    have_pm = "treepm" in METHODS
    for n in args.n:
        for kind in ("uniform", "clustered"):
            rng = np.random.default_rng(14)
            pos, mass = getattr(samples, kind)(n, rng)
            eps = softening(n)
            h = np.full(n, SPLINE_PER_PLUMMER * eps)
            tg = np.sort(rng.choice(n, args.targets, replace=False))
            ref = np.empty((tg.size, 3))
            pot = np.empty(tg.size)
            direct_sum(pos, mass, h, tg, 0.0, 0.0, ref, pot)
            tree.tree_forces(pos[:2000], mass[:2000], h[:2000], np.arange(2000))  # compile
            err = {}
            for theta in (0.5, 0.6, 0.7, 0.8):
                # every particle a target, as timed (the grouped walk: a few targets alone
                # would each walk by themselves, with larger errors)
                err[theta] = percentiles(force(pos, mass, h, "tree", theta, 1)[tg], ref)
            print(f"\n## N = {n:.0e} {kind}, softening {eps:.2e} (unit cube)")
            if pytreegrav is not None:
                for par in (False, True):  # compile both of its variants
                    pytreegrav.Accel(pos[:2000], mass[:2000], h[:2000], method="tree", parallel=par)
                ptg_err = {}
                for theta in (0.5, 0.7):
                    a = pytreegrav.Accel(pos, mass, h, theta=theta, method="tree")
                    ptg_err[theta] = percentiles(a[tg], ref)
                fine = [
                    t for t in err if err[t][0] <= ptg_err[0.5][0] and err[t][1] <= ptg_err[0.5][1]
                ]
                matched = max(fine) if fine else 0.5
            for nt in threads:
                numba.set_num_threads(nt)
                cases = [("tree", 0.5)]
                if pytreegrav is not None:
                    cases.append(("pytreegrav", 0.5))
                    if matched != 0.5:
                        cases.append(("tree", matched))
                    cases.append(("pytreegrav", 0.7))
                # alternate the codes, repeat times over, and keep each one's best
                best = {}
                for _ in range(args.repeat):
                    for name, theta in cases:
                        t = best_of(1, force, pos, mass, h, name, theta, nt)
                        key = (name, theta)
                        best[key] = min(best.get(key, (np.inf, np.inf)), t)
                for (name, theta), (t, cpu) in best.items():
                    e = err[theta] if name == "tree" else ptg_err[theta]
                    print(
                        f"{name:10s} theta {theta:.1f} {nt} thr: {1e6 * t / n:7.2f} us/particle"
                        f" (cpu {1e6 * cpu / n:6.2f})"
                        f"   errors p50 {e[0]:.1e} p99 {e[1]:.1e}   ({load()})"
                    )
                if pytreegrav is not None:
                    ratio_same = best[("pytreegrav", 0.5)][0] / best[("tree", 0.5)][0]
                    ratio_acc = best[("pytreegrav", 0.5)][0] / best[("tree", matched)][0]
                    print(
                        f"  pytreegrav / tree, {nt} thr: {ratio_same:.2f}x at theta 0.5; "
                        f"{ratio_acc:.2f}x at the same accuracy (tree theta {matched:.1f} vs "
                        f"pytreegrav 0.5)"
                    )
                if have_pm:
                    pm, cpu = best_of(args.repeat, treepm, pos, mass, eps)
                    print(
                        f"treepm     (periodic, defaults) {nt} thr: {1e6 * pm / n:7.2f} "
                        f"us/particle (cpu {1e6 * cpu / n:6.2f})   ({load()})"
                    )
            numba.set_num_threads(max(threads))
    n = max(args.n)
    out = subprocess.run(
        [sys.executable, __file__, "--memory-child", str(n)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    print(
        f"\n## memory, N = {n:.0e} clustered: tree arrays {out[0]} B/particle, peak RSS growth "
        f"of build + walk {out[1]} B/particle ({load()})"
    )


if __name__ == "__main__":
    main()
