"""Threads on a shared machine: numba threading layers, and the SPH serial threshold.

1. Wall time of one whole ``hydrotools sph run CONFIG`` (fresh processes, the numba cache
   warm) with each threading set-up, in turns, best of ``--repeat``: one thread; GNU OpenMP
   with its default wait policy (numba's default layer on Linux here, which spins); OpenMP
   with ``OMP_WAIT_POLICY=passive``; the workqueue layer; and hydrotools' default (no
   threading variable set: what ``hydrotools.threads`` chooses). ``--load K`` runs K busy
   processes meanwhile, to see a loaded machine on a quiet one.
2. ms per KDK step of the Gresho vortex on n^2 lattices (N particles) on one thread and on
   all, with
   hydrotools' default layer: where sharing the particles out starts to pay
   (``hydrotools.sph.simulation.PARALLEL_MIN_PARTICLES``).

The 1-minute load average is printed beside every figure: on a machine that other jobs
share, the figures are those of that load, not of a quiet machine.

Run with ``.venv/bin/python benchmarks/bench_threads.py [--config C] [--set K=V] [--load K]``.
"""

import argparse
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HYDROTOOLS = [sys.executable, "-m", "hydrotools"]
THREADING_VARIABLES = ("NUMBA_THREADING_LAYER", "OMP_WAIT_POLICY", "NUMBA_NUM_THREADS")
SETUPS = {  # name -> environment variables of the run (others of THREADING_VARIABLES unset)
    "1 thread": {"NUMBA_NUM_THREADS": "1"},
    "omp, default wait (spins)": {"NUMBA_THREADING_LAYER": "omp"},
    "omp, OMP_WAIT_POLICY=passive": {"NUMBA_THREADING_LAYER": "omp", "OMP_WAIT_POLICY": "passive"},
    "workqueue": {"NUMBA_THREADING_LAYER": "workqueue"},
    "hydrotools default": {},
}


def load_average() -> str:
    """The 1-minute load average and the CPU count, as printed beside every figure."""
    return f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs"


def busy() -> None:
    """Spin forever (a process loading one core)."""
    while True:
        pass


def run_once(config: Path, sets: list[str], env_vars: dict[str, str], out: Path) -> float:
    """Wall time [s] of one ``hydrotools sph run`` with the given threading variables."""
    env = {k: v for k, v in os.environ.items() if k not in THREADING_VARIABLES} | env_vars
    cmd = [*HYDROTOOLS, "sph", "run", str(config), "-o", str(out), "--force"]
    cmd += [a for s in sets for a in ("--set", s)]
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t0


def bench_runs(config: Path, sets: list[str], repeat: int) -> None:
    """Print the best wall time of ``sph run`` with each set-up (set-ups in turns)."""
    print(f"sph run {config.name} {' '.join('--set ' + s for s in sets)}: wall s, best of {repeat}")
    with tempfile.TemporaryDirectory() as tmp:
        run_once(config, sets, SETUPS["1 thread"], Path(tmp) / "warm")  # the numba cache
        best = dict.fromkeys(SETUPS, float("inf"))
        loads: dict[str, list[str]] = {k: [] for k in SETUPS}
        for _ in range(repeat):
            for name, env_vars in SETUPS.items():
                loads[name].append(f"{os.getloadavg()[0]:.1f}")
                best[name] = min(best[name], run_once(config, sets, env_vars, Path(tmp) / "r"))
    for name in SETUPS:
        print(f"  {name:<30}{best[name]:8.2f} s   (load before each: {', '.join(loads[name])})")


def bench_threshold(sides: list[int], repeat: int) -> None:
    """Print ms per KDK step of 2-D lattices on one thread and on all of numba's."""
    import numba
    import numpy as np

    from hydrotools.sph.config import SchemeConfig
    from hydrotools.sph.ics import gresho
    from hydrotools.sph.particles import SPHParams
    from hydrotools.sph.step import compute_forces, courant_step, kdk_step

    prm = SPHParams(dim=2, box=(1.0, 1.0), scheme=SchemeConfig(n_ngb=20.0))
    most = numba.config.NUMBA_NUM_THREADS
    print(f"KDK step, 2-D Gresho vortex: ms, best of {repeat} ({load_average()} at the start)")
    print(f"{'N':>8}{'1 thread':>10}{f'{most} threads':>12}{'ratio':>8}   load")
    for n in sides:
        N = n * n
        p = gresho(n, prm)
        compute_forces(p, prm)
        ms = {}
        for k in (1, most, 1, most):  # in turns, best of both rounds
            numba.set_num_threads(k)
            for _ in range(repeat):
                t0 = time.perf_counter()
                kdk_step(p, prm, 0.1 * courant_step(p, prm))
                ms[k] = min(ms.get(k, np.inf), 1e3 * (time.perf_counter() - t0))
        print(f"{N:>8}{ms[1]:>10.2f}{ms[most]:>12.2f}{ms[1] / ms[most]:>8.2f}   {load_average()}")
    print(f"threading layer {numba.threading_layer()}")
    numba.set_num_threads(most)


def main(argv: list[str] | None = None) -> None:
    """Run both benchmarks and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=ROOT / "configs/sph/gresho_small.yaml")
    ap.add_argument("--set", dest="sets", action="append", default=[], help="sph run --set")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions (the best is kept)")
    ap.add_argument("--load", type=int, default=0, help="busy processes to run meanwhile")
    ap.add_argument("--sides", default="8,16,24,32,48,64", help="lattice sides of part 2")
    ap.add_argument("--skip-runs", action="store_true", help="only part 2")
    args = ap.parse_args(argv)
    hogs = [multiprocessing.Process(target=busy, daemon=True) for _ in range(args.load)]
    for h in hogs:
        h.start()
    try:
        print(f"{len(hogs)} busy processes added; {load_average()}")
        if not args.skip_runs:
            bench_runs(args.config, args.sets, args.repeat)
        import hydrotools.threads  # noqa: F401  (the default layer, before numba loads)

        bench_threshold([int(s) for s in args.sides.split(",")], args.repeat)
    finally:
        for h in hogs:
            h.terminate()


if __name__ == "__main__":
    main()
