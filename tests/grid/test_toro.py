"""Toro's tests 1-5 (Table 4.1, 100 cells) against the exact solution, for every pair."""

from pathlib import Path

import numpy as np
import pytest

from hydrotools.config import load_config
from hydrotools.exact import solve_riemann
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.flux import FLUXES
from hydrotools.grid.reconstruct import RECONSTRUCTIONS
from hydrotools.grid.simulation import run

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "grid"
PAIRS = [(r, f) for r in RECONSTRUCTIONS for f in FLUXES]


def toro(k, *overrides):
    """L1(rho) of test k and the exact solution's total variation times dx."""
    cfg = load_config(GridRunConfig, CONFIGS / f"toro{k}.yaml", overrides)
    r = run(cfg)
    x = r.mesh.centres(0)
    sol = solve_riemann(cfg.riemann.left, cfg.riemann.right, cfg.scheme.gamma)
    rho_e = sol.sample((x - cfg.riemann.x0) / r.time)[0]
    # total variation of the exact density, sampled finely enough to see every wave
    xf = np.linspace(0.0, 1.0, 200_001)
    tv = np.abs(np.diff(sol.sample((xf - cfg.riemann.x0) / r.time)[0])).sum()
    return float(np.mean(np.abs(r.fields()["rho"] - rho_e))), tv * r.mesh.dx[0], r


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5])
@pytest.mark.parametrize(("recon", "flux"), PAIRS)
def test_l1_within_a_few_cells_of_smearing(k, recon, flux):
    """A jump of height D smeared linearly over w cells costs D w dx / 4 in L1, so the L1 of
    a profile whose exact total variation is TV is about TV dx w / 4. Second-order schemes
    capture shocks in 2-3 cells and contacts in 4-6 at 100 cells (w <= 6.4: L1 <= 1.6 TV dx);
    the first-order scheme spreads contacts as sqrt(steps) ~ 8-10 cells (w <= 10: 2.5 TV dx).
    The largest measured ratios are 1.35 (minmod, test 3) and 2.03 (constant, test 3)."""
    l1, tv_dx, r = toro(k, f"scheme.reconstruction={recon}", f"scheme.flux={flux}")
    factor = 2.5 if recon == "constant" else 1.6
    assert l1 <= factor * tv_dx
    assert r.counters.density_floor == 0 and r.counters.pressure_floor == 0


@pytest.mark.parametrize("k", [1, 3, 4, 5])
@pytest.mark.parametrize("flux", list(FLUXES))
@pytest.mark.parametrize("recon", [r for r in RECONSTRUCTIONS if r != "constant"])
def test_second_order_beats_first_order(k, recon, flux):
    """Every limited reconstruction narrows the captured waves. Test 2 is left out: its error
    sits in the near-vacuum trough between the rarefactions, where all schemes smear alike
    (there PPM's L1 is within 10% of the first-order one)."""
    high, _, _ = toro(k, f"scheme.reconstruction={recon}", f"scheme.flux={flux}")
    low, _, _ = toro(k, "scheme.reconstruction=constant", f"scheme.flux={flux}")
    assert high < 0.8 * low


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5])
def test_l1_falls_with_resolution(k):
    """Discontinuities make L1 fall at least as N^(-1/2) (first-order contacts) and nearer N^-1
    for shocks: 4x the cells must at least halve it."""
    coarse, _, _ = toro(k, "cells=[100]")
    fine, _, _ = toro(k, "cells=[400]")
    assert fine < 0.5 * coarse


def test_sod_star_states_and_shock_position():
    """Plateaus of the 400-cell Sod run match Toro's Table 4.2 star values to 1% (the plateaus
    are wide enough that the smeared edges do not reach their midpoints)."""
    _, _, r = toro(1, "cells=[400]")
    f = r.fields()
    x = r.mesh.centres(0)
    t = r.time
    sol = solve_riemann((1, 0, 1), (0.125, 0, 0.1), 1.4)
    speeds = sol.wave_speeds()
    mid_l = 0.5 + t * 0.5 * (speeds["tail_L"] + speeds["contact"])
    mid_r = 0.5 + t * 0.5 * (speeds["contact"] + speeds["shock_R"])
    i_l, i_r = np.argmin(np.abs(x - mid_l)), np.argmin(np.abs(x - mid_r))
    assert f["p"][i_l] == pytest.approx(0.30313, rel=0.01)
    assert f["vx"][i_r] == pytest.approx(0.92745, rel=0.01)
    assert f["rho"][i_l] == pytest.approx(0.42632, rel=0.01)
    assert f["rho"][i_r] == pytest.approx(0.26557, rel=0.01)
    # the shock: where rho crosses halfway between rho*_R and rho_R, within one cell
    half = 0.5 * (0.26557 + 0.125)
    right = x > 0.5 + t * speeds["contact"] + 0.05
    crossing = x[right][np.argmax(f["rho"][right] < half)]
    assert crossing == pytest.approx(0.5 + t * speeds["shock_R"], abs=r.mesh.dx[0])
