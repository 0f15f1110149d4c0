"""Benchmark of a TreePM call in a cosmological box: where the time goes, by active fraction.

For three particle sets, the cosmological boxes that issue 15's runs call gravity on:

* ``sfr16``: the 2 x 16^3 ICs of ``configs/cosmo/ics/sfr16.yaml`` at z = 49 (5 Mpc/h,
  ``gravity.solver.mesh`` 32 as ``configs/cosmo/sfr16.yaml``), made in memory;
* ``sfr32``: the 2 x 32^3 ICs of ``configs/cosmo/ics/sfr.yaml`` at z = 49 (10 Mpc/h, mesh 64);
* ``g4z1``: GADGET-4's 2 x 32^3 star-forming box at z = 1 (``../shared/data/
  gadget4_cosmo_box_z1.hdf5``: gas, dark matter and stars; clustered; mesh 64), if present;

all with the runs' comoving softening 10.4 kpc/h and TreePM's defaults otherwise, it times
(best of ``--repeat`` CPU times of the process, alternately, on ``--threads`` numba threads)
one call with 1%, 10% and 100% of the particles as targets (random), split into its parts:

1. the tree's build (Morton keys and sort, the node split, the multipoles), for all particles;
2. the short-range walk of the targets (``tree.SHORT_GROUP_SIZE``, and the group sizes of
   ``--groups`` beside it);
3. the PM mesh (two interlaced meshes: assignment, FFTs, interpolation at the targets);
4. ``accelerations(..., part=...)`` whole for ``both``, ``short`` and ``long``,

in microseconds per target (and ms per call). CPU time counts the work and not the waits for
a core on a shared machine (the load average is printed beside). Run
``.venv/bin/python benchmarks/bench_treepm.py [--sets sfr16 g4z1] [--threads 1 2]``.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numba
import numpy as np
import scipy.fft

import hydrotools
from hydrotools.gravity import Solver, accelerations, pm, tree
from hydrotools.gravity.kernel import SPLINE_PER_PLUMMER

ROOT = Path(hydrotools.__file__).resolve().parents[1]  # the checkout whose code is timed
SHARED = ROOT.parent / "shared" / "data" / "gadget4_cosmo_box_z1.hdf5"
SOFTENING = 10.4  # comoving kpc/h, configs/cosmo/sfr*.yaml and the GADGET-4 run
FRACTIONS = (0.01, 0.1, 1.0)


def load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def ics(name: str, mesh: int) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Positions, masses, box and mesh of a shipped IC config's particles (made in memory)."""
    from hydrotools.config import load_config
    from hydrotools.cosmology.ics import CosmoICConfig, make_cosmo_ics

    cfg = load_config(CosmoICConfig, ROOT / "configs" / "cosmo" / "ics" / f"{name}.yaml")
    ic, _ = make_cosmo_ics(cfg)
    sets = [s for s in (ic.gas, ic.dark_matter) if s]
    pos = np.concatenate([s["Coordinates"] for s in sets])
    mass = np.concatenate([s["Masses"] for s in sets])
    return np.mod(pos, ic.box), mass, float(ic.box), mesh


def gadget4() -> tuple[np.ndarray, np.ndarray, float, int]:
    import h5py

    with h5py.File(SHARED, "r") as f:
        box = float(f["Header"].attrs["BoxSize"])
        table = f["Header"].attrs["MassTable"]
        pos, mass = [], []
        for t in ("PartType0", "PartType1", "PartType4"):
            x = f[t]["Coordinates"][...]
            pos.append(x)
            m = f[t]["Masses"][...] if "Masses" in f[t] else np.full(len(x), table[int(t[-1])])
            mass.append(m)
    return np.mod(np.concatenate(pos), box), np.concatenate(mass).astype(np.float64), box, 64


SETS = {
    "sfr16": lambda: ics("sfr16", 32),
    "sfr32": lambda: ics("sfr", 64),
    "g4z1": gadget4,
}


def cpu(repeat: int, fn, *args, **kwargs) -> float:
    """Best process CPU time (all threads) of ``repeat`` calls."""
    best = np.inf
    for _ in range(repeat):
        c0 = time.process_time()
        fn(*args, **kwargs)
        best = min(best, time.process_time() - c0)
    return best


def pm_parts(pos, mass, targets, box, n, order, repeat) -> dict[str, float]:
    """CPU seconds of the PM call's stages: two meshes' assignment, FFTs and interpolation."""
    rho = pm.assign(pos, mass, n, box, order)
    workers = numba.get_num_threads()
    rho_k = scipy.fft.rfftn(rho, workers=workers)
    mesh = scipy.fft.irfftn(rho_k, s=rho.shape, workers=workers)
    t_assign = cpu(repeat, pm.assign, pos, mass, n, box, order)
    t_fft = cpu(repeat, scipy.fft.rfftn, rho, workers=workers)
    t_fft += 4 * cpu(repeat, scipy.fft.irfftn, rho_k, s=rho.shape, workers=workers)
    t_interp = cpu(repeat, pm.interpolate, np.stack([mesh] * 4), pos, targets, box, order)
    return {"assign": 2 * t_assign, "fft": 2 * t_fft, "interp": 2 * t_interp}


def build_parts(pos, mass, h, box, repeat) -> dict[str, float]:
    """CPU seconds of the tree build and its stages."""
    corner = np.zeros(3)

    def sort():
        keys = tree._morton_keys(pos, corner, box)
        order = np.argsort(keys, kind="stable")
        return keys[order], order

    keys, order = sort()
    x, m, hs = pos[order], mass[order], h[order]
    itab, geo = tree._split(keys, corner, box, tree.LEAF_SIZE)
    return {
        "build": cpu(repeat, tree.build, pos, mass, h, box),
        "sort": cpu(repeat, sort),
        "split": cpu(repeat, tree._split, keys, corner, box, tree.LEAF_SIZE),
        "moments": cpu(repeat, tree._moments, itab, geo, x, m, hs),
    }


def run_set(name: str, args) -> None:
    pos, mass, box, mesh = SETS[name]()
    n = mass.size
    h = np.full(n, SPLINE_PER_PLUMMER * SOFTENING)
    solver = Solver(method="treepm", mesh=mesh)
    r_s = solver.split_scale(box)
    r_cut = solver.rcut * r_s
    order = pm.ORDERS[solver.assignment]
    default = getattr(tree, "SHORT_GROUP_SIZE", tree.GROUP_SIZE)
    groups = sorted(set(args.groups) | {default})
    kw = {"box": box, "method": "treepm", "mesh": mesh}
    try:
        accelerations(pos[:64], mass[:64], SOFTENING, part="long", **kw)
        parts = ("both", "short", "long")
    except TypeError:  # an older hydrotools without part=
        parts = ("both",)
    accelerations(pos, mass, SOFTENING, targets=np.arange(100), **kw)  # compile / load
    print(
        f"\n## {name}: {n} particles, box {box:g}, mesh {mesh}, r_s {r_s:.1f}, r_cut "
        f"{r_cut:.1f}, softening {SOFTENING} ({numba.get_num_threads()} thr, {load()})"
    )
    b = build_parts(pos, mass, h, box, args.repeat)
    t = tree.build(pos, mass, h, box)
    print(
        f"tree build (all {n}): {1e3 * b['build']:.1f} ms = sort {1e3 * b['sort']:.1f} + split "
        f"{1e3 * b['split']:.1f} + multipoles {1e3 * b['moments']:.1f} + gathers; "
        f"{t.itab.shape[0]} nodes"
    )
    rng = np.random.default_rng(1)
    for frac in FRACTIONS:
        k = max(1, round(frac * n))
        targets = np.sort(rng.choice(n, k, replace=False))
        p = pm_parts(pos, mass, targets, box, mesh, order, args.repeat)
        walk = {}
        for _ in range(args.repeat):  # group sizes alternately
            for g in groups:
                c = cpu(1, tree._evaluate, t, targets, 0.5, 0.005, None, box, r_s, r_cut, g)
                walk[g] = min(walk.get(g, np.inf), c)
        calls = {}
        for _ in range(args.repeat):
            for part in parts:
                extra = {"part": part} if part != "both" else {}
                c = cpu(1, accelerations, pos, mass, SOFTENING, targets=targets, **kw, **extra)
                calls[part] = min(calls.get(part, np.inf), c)

        def us(v: float, k: int = k) -> str:
            return f"{1e6 * v / k:.2f}"

        print(
            f"{100 * frac:5.1f}% targets ({k}): whole call "
            + ", ".join(f"{q} {us(v)} us ({1e3 * v:.1f} ms)" for q, v in calls.items())
            + f"   [{load()}]"
        )
        print(
            f"        per target: build {us(b['build'])}, walk {us(walk[default])} (group "
            f"{default}), PM {us(sum(p.values()))} = assign {us(p['assign'])} + FFT "
            f"{us(p['fft'])} + interp {us(p['interp'])}"
        )
        print("        walk by group size: " + ", ".join(f"{g}: {us(v)}" for g, v in walk.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sets", nargs="+", default=list(SETS), choices=list(SETS))
    ap.add_argument("--threads", type=int, nargs="+", default=[1])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--groups", type=int, nargs="*", default=[16, 32, 64, 128, 256])
    args = ap.parse_args()
    sets = [s for s in args.sets if s != "g4z1" or SHARED.exists()]
    print(
        f"# bench_treepm: {os.cpu_count()} cores, {load()}; CPU time per target per call "
        "(all threads), best of "
        f"{args.repeat}"
    )
    for nt in args.threads:
        numba.set_num_threads(min(nt, numba.config.NUMBA_NUM_THREADS))
        for name in sets:
            run_set(name, args)


if __name__ == "__main__":
    main()
