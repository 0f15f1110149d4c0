"""The 3-D Sod tube: on lattices the star state is wrong (the rarefaction stretches the lattice
along x only); from glass cubes, as SWIFT's example builds it, it is right (small CI version)."""

import numpy as np
import pytest

from hydrotools.config import load_config
from hydrotools.exact import solve_riemann
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import initial_conditions, scheme_params
from hydrotools.sph.step import compute_forces, courant_step, kdk_step


def run_3d(glass_steps):
    cfg = load_config(
        SPHRunConfig,
        None,
        [
            "dim=3",
            "resolution=48",
            "cross_section=12",
            f"glass_steps={glass_steps}",
            "scheme.n_ngb=48",
        ],
    )
    prm = scheme_params(cfg)
    p = initial_conditions(cfg, prm)
    compute_forces(p, prm)
    while p.time < 0.2 - 1e-12:
        kdk_step(p, prm, min(courant_step(p, prm), 0.2 - p.time))
    return p


def star_left(p):
    s = solve_riemann((1, 0, 1), (0.125, 0, 0.1), 5 / 3)
    ws = s.wave_speeds()
    x = p.pos[:, 0]
    c, tail = 1 + 0.2 * s.u_star, 1 + 0.2 * ws["tail_L"]
    sel = (x > tail + 0.2 * (c - tail)) & (x < tail + 0.6 * (c - tail))
    inner = (x > 0.5) & (x < 1.5)
    rho_exact, _, _ = s.sample((x[inner] - 1.0) / 0.2)
    return (
        s,
        float(p.P[sel].mean()),
        float(p.vel[sel, 0].mean()),
        float(np.mean(np.abs(p.rho[inner] - rho_exact))),
    )


def test_sod_3d_from_glass_cubes():
    s, P, u, l1 = star_left(run_3d(glass_steps=100))
    # measured: P 0.291, u 0.855 (exact 0.294, 0.841), L1(rho) 0.018 at this low resolution.
    # The star state is held to the exact solution within 5% (the plateau's post-shock
    # ringing at 48 particles across the tube, a few per cent); 0.025 is a regression
    # ceiling, ~1.4x the measured L1(rho).
    assert P == pytest.approx(s.p_star, rel=0.05)
    assert u == pytest.approx(s.u_star, rel=0.05)
    assert l1 < 0.025


@pytest.fixture(scope="module")
def lattice_star():
    """The star state of the run from lattices (no glass relaxation)."""
    return star_left(run_3d(glass_steps=0))


@pytest.mark.xfail(
    strict=True,
    reason="known artefact: from lattices the rarefaction stretches the lattice along x only "
    "and the star pressure comes out ~30% high (measured P* 0.38 against 0.294, at every "
    "resolution); glass cubes cure it (test_sod_3d_from_glass_cubes)",
)
def test_lattice_start_gives_the_exact_star_pressure(lattice_star):
    s, P, _, _ = lattice_star
    assert P == pytest.approx(s.p_star, rel=0.05)


def test_lattice_artefact_regression_guard(lattice_star):
    """Not a physics check: a guard that the lattice run still shows the documented
    artefact (P* > 1.15 p*, measured 1.3 p*). The day it is fixed, this fails together with
    the strict xfail above turning XPASS: delete this guard and the xfail marker then."""
    s, P, _, _ = lattice_star
    assert P > 1.15 * s.p_star


def test_glass_cubes_are_relaxed_once_and_reused(glass_cache):
    """The Sod tube's glass cubes come from the cache on a second run: the same positions
    as a fresh relaxation (the relaxation is deterministic), read back bit for bit."""
    from hydrotools.sph.config import SchemeConfig
    from hydrotools.sph.ics import cached_glass, make_glass
    from hydrotools.sph.particles import SPHParams

    unit = SPHParams(dim=3, scheme=SchemeConfig(n_ngb=48.0))
    first = cached_glass(8, unit, steps=5)
    assert len(list(glass_cache.glob("glass_3d_n8_*_s5_seed1.npy"))) == 1
    second = cached_glass(8, unit, steps=5)
    np.testing.assert_array_equal(first, second)
    fresh = make_glass(8, unit, steps=5).pos
    np.testing.assert_allclose(first, fresh, rtol=0, atol=1e-12)
