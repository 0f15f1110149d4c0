"""Scale benchmark of ``hydrotools post`` (issue 20): peak memory and throughput of the streamed
commands on a synthetic multi-file GADGET-4-format snapshot, beside yt's projection.

Writes a periodic box of ``--particles`` gas particles (default 5e7, the issue's size) in
``--files`` files (default 16), file by file (the script's own memory stays at one file):
uniform random positions in a (10 Mpc)^3 box, n_H ~ 0.1 cm^-3 at random within a factor 10,
T from 1e4 to 1e7 K, H holding 48 neighbours at the mean density. Then each command runs in a
fresh process (so that its peak RSS, ``ru_maxrss`` of it and of its children, is its own):

* ``post map`` (1024^2 projection), ``post phase``, ``post cooling``, ``post sfr`` and
  ``post powerspectrum`` (256^3 mesh, TSC, interlaced), on 1 and 2 workers
  (``--scheduler threads --workers W`` with ``--memory-limit``);
* yt's projection of the same files to a 1024^2 buffer (``yt.load`` + ``proj`` +
  ``to_frb``), when yt is installed (an optional peer, not a dependency), in the same run.

It prints particles per second and peak RSS per command, and with ``--slope`` repeats the
map at a quarter of the particles to give the RSS slope (MB per 1e6 particles).

Run: ``.venv/bin/python benchmarks/bench_post_scale.py [--particles N] [--files F]
[--memory-limit 1GB] [--commands map,phase,...] [--keep DIR] [--no-yt] [--slope]``.
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from hydrotools.constants import M_PROTON
from hydrotools.io import write_snapshot

KPC = 3.085678e21
UNITS = {"UnitLength_in_cm": KPC, "UnitMass_in_g": 1.989e43, "UnitVelocity_in_cm_per_s": 1e5}
BOX_KPC = 1e4
COMMANDS = {
    "map": ["map", "--npix", "1024"],
    "phase": ["phase"],
    "cooling": ["cooling"],
    "sfr": ["sfr"],
    "powerspectrum": ["powerspectrum", "--mesh", "256"],
}


def write_box(base: Path, n: int, n_files: int, seed: int = 1) -> Path:
    """The synthetic snapshot ``base.K.hdf5`` (K < n_files); returns the first file."""
    rng = np.random.default_rng(seed)
    edges = np.linspace(0, n, n_files + 1).astype(np.int64)
    rho_unit = UNITS["UnitMass_in_g"] / KPC**3
    rho_mean = 0.1 * M_PROTON / 0.76 / rho_unit  # n_H = 0.1 cm^-3 in file units
    mass = rho_mean * BOX_KPC**3 / n
    H = (48 * 3 / (4 * np.pi)) ** (1 / 3) * BOX_KPC / n ** (1 / 3)
    for k in range(n_files):
        m = int(edges[k + 1] - edges[k])
        T = 10 ** rng.uniform(4, 7, m)
        gas = {
            "Coordinates": rng.uniform(0, BOX_KPC, (m, 3)),
            "Velocities": np.zeros((m, 3), dtype=np.float32),
            "Masses": np.full(m, mass),
            "ParticleIDs": np.arange(edges[k] + 1, edges[k + 1] + 1, dtype=np.uint64),
            "Density": rho_mean * 10 ** rng.uniform(-0.5, 0.5, m),
            "SmoothingLength": np.full(m, H),
            "InternalEnergy": 1.5 * 1.380649e-16 * T / (0.6 * M_PROTON) / 1e10,
        }
        path = base.with_name(f"{base.name}.{k}.hdf5")
        write_snapshot(
            path,
            time=0.0,
            box=np.full(3, BOX_KPC),
            periodic=True,
            dim=3,
            units=UNITS,
            gas=gas,
            parameters={"kernel": "cubic"},
        )
        with h5py.File(path, "a") as f:
            h = f["Header"].attrs
            total = np.zeros(6, dtype=np.uint64)
            total[0] = n
            h["NumPart_Total"] = total.astype(h["NumPart_Total"].dtype)
            h["NumFilesPerSnapshot"] = np.int32(n_files)
        del gas
    return base.with_name(f"{base.name}.0.hdf5")


MEASURE = """
import json, resource, sys, time
t0 = time.perf_counter()
{body}
wall = time.perf_counter() - t0
own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print("MEASURED " + json.dumps({{"wall_s": wall, "rss_mb": max(own, kids) / 1024}}))
"""

OURS = """
from hydrotools.cli import main
main({args!r}, standalone_mode=False)
"""

YT = """
import numpy as np, yt
yt.set_log_level(40)
ds = yt.load({path!r}, unit_base={units!r})
frb = ds.proj(("gas", "density"), "z").to_frb(ds.domain_width[0], (1024, 1024))
np.save({out!r}, np.asarray(frb["gas", "density"].to("g/cm**2").value).T)
"""


def measure(body: str) -> dict:
    """Run ``body`` in a fresh Python; its wall time and peak RSS (itself or a child)."""
    env = dict(os.environ)
    r = subprocess.run(
        [sys.executable, "-c", MEASURE.format(body=body)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    for line in r.stdout.splitlines():
        if line.startswith("MEASURED "):
            return json.loads(line.removeprefix("MEASURED "))
    raise RuntimeError(f"the measured run failed:\n{r.stdout[-2000:]}\n{r.stderr[-4000:]}")


def ours(first: Path, command: str, workers: int, limit: str, out: Path) -> dict:
    args = ["post", *COMMANDS[command][:1], str(first), *COMMANDS[command][1:]]
    args += ["--scheduler", "threads", "--workers", str(workers), "--memory-limit", limit]
    args += ["-o", str(out), "--force"]
    return measure(OURS.format(args=args))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=float, default=5e7)
    ap.add_argument("--files", type=int, default=16)
    ap.add_argument("--memory-limit", default="2GB")
    ap.add_argument("--workers", default="1,2", help="worker counts to run (default 1,2)")
    ap.add_argument("--commands", default=",".join(COMMANDS))
    ap.add_argument("--keep", type=Path, default=None, help="write (or reuse) the files here")
    ap.add_argument("--no-yt", action="store_true")
    ap.add_argument("--slope", action="store_true", help="also the map at N / 4 (RSS slope)")
    a = ap.parse_args()
    n = int(a.particles)
    where = a.keep or Path(tempfile.mkdtemp(prefix="bench_post_scale_"))
    where.mkdir(parents=True, exist_ok=True)
    print(
        f"# {platform.node()}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; "
        f"NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'all')}"
    )

    def snapshot(count: int) -> Path:
        base = where / f"box{count}"
        first = base.with_name(f"{base.name}.0.hdf5")
        if not first.exists():
            t0 = time.perf_counter()
            write_box(base, count, a.files)
            size = sum(p.stat().st_size for p in where.glob(f"box{count}.*.hdf5")) / 2**30
            print(
                f"# wrote {count:.3g} particles in {a.files} files, {size:.2f} GiB, "
                f"{time.perf_counter() - t0:.0f} s"
            )
        return first

    first = snapshot(n)
    print(f"{'command':<14} {'workers':>7} {'wall s':>8} {'1e6 part/s':>10} {'peak RSS MB':>12}")
    rows = []
    for command in a.commands.split(","):
        for w in (int(x) for x in a.workers.split(",")):
            r = ours(first, command, w, a.memory_limit, where / f"{command}.nc")
            rate = n / r["wall_s"] / 1e6 * (2 if command == "phase" else 1)
            rows.append({"command": command, "workers": w, **r})
            print(f"{command:<14} {w:>7} {r['wall_s']:>8.1f} {rate:>10.3f} {r['rss_mb']:>12.0f}")
    if a.slope:
        small = snapshot(n // 4)
        r = ours(small, "map", 1, a.memory_limit, where / "map_small.nc")
        big = next(x for x in rows if x["command"] == "map" and x["workers"] == 1)
        slope = (big["rss_mb"] - r["rss_mb"]) / ((n - n // 4) / 1e6)
        print(
            f"map at N/4: {r['wall_s']:.1f} s, {r['rss_mb']:.0f} MB; RSS slope "
            f"{slope:.2f} MB per 1e6 particles"
        )
    if not a.no_yt:
        try:
            import yt  # noqa: F401
        except ImportError:
            print("yt is not installed: no comparison")
            return
        out = where / "yt_map.npy"
        r = measure(YT.format(path=str(first), units=UNITS, out=str(out)))
        ours_map = next((x for x in rows if x["command"] == "map"), None)
        print(
            f"{'yt proj 1024^2':<14} {'':>7} {r['wall_s']:>8.1f} "
            f"{n / r['wall_s'] / 1e6:>10.3f} {r['rss_mb']:>12.0f}"
        )
        if ours_map is not None:
            from hydrotools.io import open_dataset

            mine = open_dataset(where / "map.nc")["column_density"].values
            theirs = np.load(out)
            ratio = float(np.median(theirs / mine))
            print(
                f"yt / ours wall time: {r['wall_s'] / ours_map['wall_s']:.2f} "
                f"(map on {ours_map['workers']} worker(s)); median pixel ratio yt/ours "
                f"{ratio:.4f}"
            )


if __name__ == "__main__":
    main()
