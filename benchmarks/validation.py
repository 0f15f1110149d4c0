"""Write docs/VALIDATION.md: the long measurement tables, from runs made by this script.

Every number in docs/VALIDATION.md is measured here when the script runs; nothing is typed
by hand, so the tables cannot drift from the code. ``make validation`` (a few minutes on two
cores) writes the default tables; ``--full`` adds the rows that need the large runs (SPH
Kelvin-Helmholtz at 128^2, Sedov 64^3, Gresho 64^2 to t = 1; several more minutes). Each
table names the command that produced it, and rows of ``--full`` are marked.

Run with ``make validation`` or ``.venv/bin/python benchmarks/validation.py [--full] [-o PATH]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from hydrotools._version import __version__
from hydrotools.compare import kh_grid, kh_sph
from hydrotools.config import load_config
from hydrotools.exact.kelvin_helmholtz import linear_growth_rate
from hydrotools.grid.flux import FLUXES
from hydrotools.grid.reconstruct import RECONSTRUCTIONS
from hydrotools.io import open_dataset, read_snapshot
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.diagnostics import compare
from hydrotools.sph.simulation import run

ROOT = Path(__file__).resolve().parent.parent
FULL = " (`--full`)"


def sph_run(
    overrides: list[str], problem: str, config: Path | None = None
) -> tuple[dict, float, float]:
    """One SPH run (``config`` with ``overrides``) in a temporary folder: its comparison with
    the exact solution, the largest relative total-energy change and the wall time."""
    cfg = load_config(SPHRunConfig, config, [*overrides, "n_snapshots=1"])
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run(cfg, Path(tmp))
        seconds = time.perf_counter() - start
        res = compare(read_snapshot(Path(tmp) / "snapshot_000.hdf5"), problem)
        with open_dataset(Path(tmp) / "diagnostics.nc") as diag:
            E = diag["total_energy"].values
    return res, float(np.max(np.abs(E / E[0] - 1))), seconds


def toro_table() -> list[str]:
    """Toro's tests 1-5, every reconstruction and flux (benchmarks/grid_l1_table.py)."""
    from grid_l1_table import l1_rho

    lines = [
        "| reconstruction + flux | test 1 | test 2 | test 3 | test 4 | test 5 |",
        "|---|---|---|---|---|---|",
    ]
    for rec in RECONSTRUCTIONS:
        for flux in FLUXES:
            cells = []
            for k in range(1, 6):
                l1, events = l1_rho(k, rec, flux)
                cells.append(f"{l1:.4f}" + (f" [{events}]" if events else ""))
            lines.append(f"| {rec} + {flux} | " + " | ".join(cells) + " |")
    return lines


def kh_table(full: bool) -> list[str]:
    """Growth rate of the seeded KH mode against linear theory, grid and SPH."""
    sigma = linear_growth_rate()
    lines = [
        f"Linear theory (compressible, smooth profiles): sigma = {sigma:.3f}.",
        "",
        "| method | resolution | sigma | vs linear theory | wall time to t = 1.2 |",
        "|---|---|---|---|---|",
    ]
    rows = [("grid PLM + HLLC", kh_grid, n, "") for n in (32, 64, 128)]
    rows.append(("SPH, cubic, N_ngb = 20, alpha = 1 + Balsara", kh_sph, 64, ""))
    if full:
        rows.append(("grid PLM + HLLC", kh_grid, 256, FULL))
        rows.append(("SPH, same", kh_sph, 128, FULL))
    for name, fn, n, mark in rows:
        r = fn(n)
        rate = r["growth_rate"]
        vs = f"{rate / sigma - 1:+.1%}" if rate > 0 else "no growth"
        lines.append(f"| {name}{mark} | {n}^2 | {rate:.2f} | {vs} | {r['seconds']:.1f} s |")
    return lines


def sod_table() -> list[str]:
    """SPH Sod 1-D (configs/sph/sod1d.yaml) at three resolutions: L1 norms and the order."""
    lines = [
        "| left particles per unit length | L1(rho) | L1(v) | L1(P) | max abs(dE/E) | wall |",
        "|---|---|---|---|---|---|",
    ]
    ns, errs = (100, 200, 400), []
    for n in ns:
        res, dE, s = sph_run([f"resolution={n}"], "sod", ROOT / "configs" / "sph" / "sod1d.yaml")
        L1 = res["L1"]
        errs.append(L1["rho"])
        lines.append(
            f"| {n} | {L1['rho']:.4f} | {L1['v']:.4f} | {L1['P']:.4f} | {dE:.1e} | {s:.1f} s |"
        )
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    lines += ["", f"Fitted order of L1(rho): {order:.2f}."]
    return lines


def sedov_table(full: bool) -> list[str]:
    """Sedov 3-D from lattices to t = 0.05: the density peak against the exact shock."""
    lines = [
        "| lattice | peak radius (exact 0.34747) | error | peak density | L1(rho) | "
        "max abs(dE/E) | wall |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in (16, 32, 64) if full else (16, 32):
        res, dE, s = sph_run(["problem=sedov", "dim=3", f"resolution={n}", "t_end=0.05"], "sedov")
        err = res["peak_radius"] / res["shock_radius_exact"] - 1
        lines.append(
            f"| {n}^3{FULL if n == 64 else ''} | {res['peak_radius']:.4f} | {err:+.1%} | "
            f"{res['peak_density']:.2f} | {res['L1']['rho']:.3f} | {dE:.2%} | {s:.0f} s |"
        )
    return lines


def gresho_table(full: bool) -> list[str]:
    """Gresho-Chan vortex: L1(v_phi) with and without the Balsara switch."""
    lines = [
        "| lattice, t | L1(v_phi), Balsara | L1(v_phi), no switch |",
        "|---|---|---|",
    ]
    cases = [(32, 0.5, "")] + ([(64, 1.0, FULL)] if full else [])
    for n, t_end, mark in cases:
        l1 = []
        for balsara in (True, False):
            res, _, _ = sph_run(
                [
                    "problem=gresho",
                    "dim=2",
                    f"resolution={n}",
                    f"t_end={t_end}",
                    "scheme.n_ngb=20",
                    f"scheme.balsara={balsara}",
                ],
                "gresho",
            )
            l1.append(res["L1"]["v_phi"])
        lines.append(f"| {n}^2, t = {t_end:g}{mark} | {l1[0]:.3f} | {l1[1]:.3f} |")
    return lines


def main() -> None:
    """Run every table and write the markdown file."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="add the rows of the large runs")
    ap.add_argument("-o", "--output", type=Path, default=ROOT / "docs" / "VALIDATION.md")
    args = ap.parse_args()
    start = time.perf_counter()
    command = "make validation" + (" (--full)" if args.full else "")
    sections = [
        (
            "Grid: Toro's Riemann problems",
            "Toro (2009) tests 1-5 (Table 4.1 states, `configs/grid/toro1..5.yaml`: 100 cells, "
            "CFL 0.9, MUSCL-Hancock), L1(rho) = mean abs(rho - rho_exact) over the cells; [n]: "
            "cells where a floor or the first-order fallback acted. `tests/grid/test_toro.py` "
            "bounds each entry.",
            toro_table(),
        ),
        (
            "Kelvin-Helmholtz: grid and SPH against linear theory",
            "McNally, Lyra & Passy (2012) smooth interfaces; the growth rate of the seeded "
            "k = 4 pi mode fitted to ln M(t) over 0.7 <= t <= 1.1 (`hydrotools.compare`). "
            "`tests/grid/test_kh.py` holds the grid to linear theory and documents SPH's "
            "failure as a strict xfail.",
            kh_table(args.full),
        ),
        (
            "SPH: Sod shock tube (1-D)",
            "gamma = 5/3, t = 0.2, L1 over 0.5 < x < 1.5 (`hydrotools sph compare`); "
            "`tests/sph/test_sod.py`.",
            sod_table(),
        ),
        (
            "SPH: Sedov-Taylor blast (3-D)",
            "Lattice starts, t = 0.05; the density peak of the smoothed shell lies a fixed "
            "fraction of H inside the shock, so its offset halves as the resolution doubles. "
            "`tests/sph/test_sedov.py`.",
            sedov_table(args.full),
        ),
        (
            "SPH: Gresho-Chan vortex (2-D)",
            "N_ngb = 20; `tests/sph/test_gresho.py`.",
            gresho_table(args.full),
        ),
    ]
    seconds = time.perf_counter() - start
    out = [
        "# Validation measurements",
        "",
        "<!-- Generated by benchmarks/validation.py; do not edit by hand: run "
        "`make validation` (add --full for the large runs) and commit the result. -->",
        "",
        f"Written by `{command}` with hydrotools {__version__} on "
        f"{platform.machine()}, {os.cpu_count()} CPUs (load average "
        f"{os.getloadavg()[0]:.1f} at the end; wall times depend on it), in {seconds:.0f} s. "
        "Rows marked `--full` come only from `python benchmarks/validation.py --full`.",
    ]
    for title, intro, lines in sections:
        out += ["", f"## {title}", "", intro, "", *lines]
    args.output.write_text("\n".join(out) + "\n")
    print(f"wrote {args.output} in {seconds:.0f} s")


if __name__ == "__main__":
    main()
