"""Print the L1 table of docs/VALIDATION.md: Toro's tests 1-5 for every reconstruction/flux pair.

Each configs/grid/toro{k}.yaml is run as it stands (100 cells, CFL 0.9, MUSCL-Hancock) with
the reconstruction and flux swapped; L1(rho) is the mean |rho - rho_exact| over the cells.
Cells where the floors or the first-order fallback acted are counted in brackets.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from hydrotools.config import load_config
from hydrotools.exact import solve_riemann
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.flux import FLUXES
from hydrotools.grid.reconstruct import RECONSTRUCTIONS
from hydrotools.grid.simulation import run

CONFIGS = Path(__file__).resolve().parent.parent / "configs" / "grid"


def l1_rho(k: int, reconstruction: str, flux: str, cells: int | None = None) -> tuple[float, int]:
    """L1(rho) of Toro test ``k`` and the number of floor/fallback events."""
    extra = [f"scheme.reconstruction={reconstruction}", f"scheme.flux={flux}"]
    if cells is not None:
        extra.append(f"cells=[{cells}]")
    cfg = load_config(GridRunConfig, CONFIGS / f"toro{k}.yaml", extra)
    r = run(cfg)
    x = r.mesh.centres(0)
    rho_e, _, _ = solve_riemann(cfg.riemann.left, cfg.riemann.right, cfg.scheme.gamma).sample(
        (x - cfg.riemann.x0) / r.time
    )
    events = sum(r.counters.as_dict().values())
    return float(np.mean(np.abs(r.fields()["rho"] - rho_e))), events


def main() -> None:
    """Print the markdown table."""
    cells = int(sys.argv[1]) if len(sys.argv) > 1 else None
    start = time.perf_counter()
    print("| reconstruction + flux | test 1 | test 2 | test 3 | test 4 | test 5 |")
    print("|---|---|---|---|---|---|")
    for rec in RECONSTRUCTIONS:
        for flux in FLUXES:
            cells_txt = []
            for k in range(1, 6):
                l1, events = l1_rho(k, rec, flux, cells)
                cells_txt.append(f"{l1:.4f}" + (f" [{events}]" if events else ""))
            print(f"| {rec} + {flux} | " + " | ".join(cells_txt) + " |")
    print(f"\n({time.perf_counter() - start:.1f} s)")


if __name__ == "__main__":
    main()
