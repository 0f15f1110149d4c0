"""SPH on the Sod shock tube (1-D): exact solution, convergence, conservation."""

import numpy as np
import pytest

from hydrotools.exact import solve_riemann
from hydrotools.sph.config import SchemeConfig
from hydrotools.sph.ics import sod
from hydrotools.sph.particles import SPHParams
from hydrotools.sph.step import compute_forces, conserved, courant_step, kdk_step

T_END = 0.2


def run(n_left, **kw):
    prm = SPHParams(dim=1, box=(2.0, 1.0, 1.0), gamma=5 / 3, scheme=SchemeConfig(n_ngb=5.0, **kw))
    p = sod(n_left, prm)
    p.check(prm)
    compute_forces(p, prm)
    c0 = conserved(p, prm)
    while p.time < T_END - 1e-12:
        kdk_step(p, prm, min(courant_step(p, prm), T_END - p.time))
    return p, prm, c0, conserved(p, prm)


def l1_density(p):
    s = solve_riemann((1, 0, 1), (0.125, 0, 0.1), 5 / 3)
    x = p.pos[:, 0]
    sel = (x > 0.5) & (x < 1.5)
    rho_exact, _, _ = s.sample((x[sel] - 1.0) / T_END)
    return float(np.mean(np.abs(p.rho[sel] - rho_exact)))


@pytest.fixture(scope="module")
def sweep():
    return {n: run(n) for n in (100, 200, 400)}


def test_l1_converges(sweep):
    errs = [l1_density(sweep[n][0]) for n in (100, 200, 400)]
    order = -np.polyfit(np.log([100, 200, 400]), np.log(errs), 1)[0]
    # measured: 0.0176, 0.0096, 0.0054 -> order 0.85. Regression ceiling: 0.008 is ~1.5x the
    # measured L1 at 400. The order's window is physical: shocks and contacts cap any
    # scheme's L1 convergence at first order (the smooth rarefaction alone would give 2), and
    # SPH's kernel smoothing of the contact keeps it a little below 1.
    assert errs[-1] < 0.008
    assert 0.7 < order < 1.2, (errs, order)


def test_momentum_to_round_off_and_energy_to_the_integrator_error(sweep):
    """Pair forces are antisymmetric, so momentum is exact to round-off (measured 2e-16 of
    sum m|v|); total energy is conserved only up to the time-integration error of the
    leapfrog (the semi-discrete equations conserve it exactly, the steps do not): measured
    |dE/E| 1.0e-6, 4.4e-6, 3.5e-6 at 100, 200, 400; the ceiling 1e-5 is ~2x the largest (a
    regression ceiling, not a physical bound)."""
    for p, _, c0, c1 in sweep.values():
        scale = np.sum(p.mass * np.abs(p.vel[:, 0]))
        assert abs(c1["momentum_x"] - c0["momentum_x"]) < 1e-12 * scale
        assert abs(c1["total_energy"] / c0["total_energy"] - 1) < 1e-5
        assert c1["mass"] == c0["mass"]


def test_shock_position(sweep):
    p = sweep[400][0]
    x = p.pos[:, 0]
    # the shock is where density first climbs above the mean of the post-shock and right states
    right = (x > 1.2) & (x < 1.6)
    order = np.argsort(x[right])
    xs, rs = x[right][order], p.rho[right][order]
    x_shock = xs[np.argmax(rs < 0.5 * (0.22981 + 0.125))]
    assert x_shock == pytest.approx(1.36889, abs=2.0 / 50)  # within one right-state spacing


@pytest.mark.parametrize(
    "kw", [{"formulation": "energy"}, {"viscosity": "monaghan"}, {"balsara": False}]
)
def test_other_scheme_choices_solve_sod(kw):
    """Regression ceilings: measured L1(rho) 0.0098 (energy), 0.0096 (Monaghan), 0.0096
    (no Balsara) against 0.015 (~1.5x); |dE/E| 2.7e-5 (energy formulation), 5.2e-6, 4.4e-6
    against 5e-5 (~2x the largest)."""
    p, _, c0, c1 = run(200, **kw)
    assert l1_density(p) < 0.015
    assert abs(c1["total_energy"] / c0["total_energy"] - 1) < 5e-5


def test_angular_momentum_to_round_off_in_an_open_box():
    """Pair forces are central, so L is exact without periodic images (which exert torques)."""
    from hydrotools.sph.ics import gresho

    prm = SPHParams(dim=2, box=(1.0, 1.0, 1.0), periodic=False, scheme=SchemeConfig(n_ngb=20.0))
    p = gresho(24, prm)
    compute_forces(p, prm)
    L0 = conserved(p, prm)["angular_momentum_z"]
    P0 = conserved(p, prm)
    for _ in range(20):
        kdk_step(p, prm, courant_step(p, prm))
    c = conserved(p, prm)
    assert abs(c["angular_momentum_z"] / L0 - 1) < 1e-10
    scale = np.sum(p.mass * np.abs(p.vel).sum(axis=1))
    assert abs(c["momentum_x"] - P0["momentum_x"]) < 1e-12 * scale
    assert abs(c["momentum_y"] - P0["momentum_y"]) < 1e-12 * scale
