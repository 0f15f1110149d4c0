"""Benchmark of post-processing on a 1e6-particle GADGET-4-format snapshot, against yt.

Writes a 100^3 periodic box (a lattice displaced at random by up to 0.3 spacing, rho = 1
in kpc / 1e10 Msun units scaled to n_H ~ 0.1 cm^-3, T from 1e4 to 1e7 K, H for 48
neighbours) to a temporary folder and times, best of ``--repeat``, on 1 and 2 numba threads:

1. a 512^2 column-density projection along z from the file (open, read, project);
2. SPH gradient estimates of the internal energy at all particles (cell grid, the sums:
   interpolant, density, plain and both difference-form gradients, Laplacian);
3. ``post cooling`` (Katz96 equilibrium, T from u, Lambda_net, cooling time; TREECOOL z = 0);

and yt's projection of the same file to a 512^2 buffer (``yt.load`` + ``proj`` +
``to_frb``, after one untimed run that builds yt's particle index), with the ratio yt / ours
and the agreement of the two maps.

Run with ``make bench`` or ``.venv/bin/python benchmarks/bench_post.py [--n N] [--repeat R]``.
"""

import argparse
import os
import platform
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numba
import numpy as np

from hydrotools.constants import M_PROTON
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.io import open_snapshot, write_snapshot
from hydrotools.post.estimates import SPHField
from hydrotools.post.maps import sph_map
from hydrotools.post.physics import cooling_per_particle
from hydrotools.sph.ics import cubic_lattice

KPC = 3.085678e21
UNITS = {"UnitLength_in_cm": KPC, "UnitMass_in_g": 1.989e43, "UnitVelocity_in_cm_per_s": 1e5}
NPIX = 512


def make_snapshot(path: Path, n: int, seed: int = 1) -> Path:
    """A jittered n^3 lattice of gas with a spread of temperatures, as a GADGET-4 snapshot."""
    rng = np.random.default_rng(seed)
    N = n**3
    pos = cubic_lattice((n, n, n), (0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    pos = (pos + rng.uniform(-0.3, 0.3, (N, 3)) / n) % 1.0
    rho_cgs = 0.1 * M_PROTON / 0.76  # n_H = 0.1 cm^-3
    rho = rho_cgs / (UNITS["UnitMass_in_g"] / KPC**3)
    mass = np.full(N, rho / N)
    T = 10.0 ** rng.uniform(4.0, 7.0, N)
    u = 1.5 * 1.380649e-16 * T / (0.6 * M_PROTON) / 1e10  # (km/s)^2
    gas = {
        "Coordinates": pos,
        "Velocities": np.zeros((N, 3)),
        "Masses": mass,
        "ParticleIDs": np.arange(1, N + 1, dtype=np.uint64),
        "Density": np.full(N, rho),
        "SmoothingLength": np.full(N, (48 * 3 / (4 * np.pi)) ** (1 / 3) / n),
        "InternalEnergy": u,
    }
    return write_snapshot(
        path,
        time=0.0,
        box=np.ones(3),
        periodic=True,
        dim=3,
        units=UNITS,
        gas=gas,
        parameters={"kernel": "cubic"},
    )


def best(func: Callable[[], object], repeat: int) -> tuple[float, object]:
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = func()
        times.append(time.perf_counter() - t0)
    return min(times), result


def ours_projection(path: Path) -> np.ndarray:
    gas = open_snapshot(path).particles(0, ["Coordinates", "Masses", "SmoothingLength"])
    return sph_map(gas, npix=NPIX)["column_density"].values


def gradients(path: Path) -> np.ndarray:
    gas = open_snapshot(path).particles(0).load()
    field = SPHField.from_particles(gas)
    return field.sums(gas["InternalEnergy"].values)["gradient_phirho"]


def cooling(path: Path, model: CoolingModel) -> object:
    gas = open_snapshot(path).particles(0, ["ParticleIDs", "Density", "InternalEnergy"])
    return cooling_per_particle(gas, model)


def yt_projection(path: Path) -> np.ndarray:
    import yt

    ds = yt.load(str(path), unit_base=UNITS)
    frb = ds.proj(("gas", "density"), "z").to_frb(ds.domain_width[0], (NPIX, NPIX))
    return np.asarray(frb["gas", "density"].to("g/cm**2").value).T


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="particles per side (default 100: 1e6)")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    print(
        f"bench_post: {args.n}^3 = {args.n**3:.3g} particles, {NPIX}^2 map; "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs"
    )
    model = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = make_snapshot(Path(tmp) / "box.hdf5", args.n)
        print(f"  snapshot written in {time.perf_counter() - t0:.1f} s")
        warm = make_snapshot(Path(tmp) / "warm.hdf5", 12)  # compile and cache everything
        ours_projection(warm), gradients(warm), cooling(warm, model)
        timings: dict[str, dict[int, float]] = {}
        ours_map = None
        for threads in (1, 2):
            if threads > numba.config.NUMBA_NUM_THREADS:
                continue
            numba.set_num_threads(threads)
            for label, func in (
                ("projection 512^2", lambda: ours_projection(path)),
                ("gradients", lambda: gradients(path)),
                ("post cooling", lambda: cooling(path, model)),
            ):
                seconds, result = best(func, args.repeat)
                timings.setdefault(label, {})[threads] = seconds
                if label.startswith("projection"):
                    ours_map = result
        for label, by_threads in timings.items():
            cells = ", ".join(
                f"{s:.2f} s on {k} thread{'s' * (k > 1)}" for k, s in by_threads.items()
            )
            print(f"  {label:18s} {cells}")
        try:
            import yt
        except ImportError:
            print("  yt not installed: no comparison")
            return
        yt.set_log_level(40)
        t0 = time.perf_counter()
        yt_projection(path)  # builds yt's particle index beside the file
        first = time.perf_counter() - t0
        seconds, yt_map = best(lambda: yt_projection(path), args.repeat)
        ours_best = min(timings["projection 512^2"].values())
        print(
            f"  yt projection      {seconds:.2f} s (first call, index build incl.: {first:.2f} s)"
        )
        print(f"  yt / ours (projection, our fastest): {seconds / ours_best:.2f}")
        resolved = yt_map > 0
        rel = ours_map[resolved] / yt_map[resolved] - 1
        print(
            f"  maps agree: mean {ours_map.mean() / yt_map.mean() - 1:+.2e}, "
            f"per pixel max |rel| {np.abs(rel).max():.2e}"
        )


if __name__ == "__main__":
    main()
