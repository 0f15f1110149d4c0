"""Kelvin-Helmholtz (McNally et al. 2012): linear theory, the grid and SPH against it."""

import numpy as np
import pytest

from hydrotools.compare import KH_FIT_WINDOW, growth_rate, kh_grid, kh_sph
from hydrotools.config import load_config
from hydrotools.exact.kelvin_helmholtz import (
    incompressible_growth_rate,
    linear_growth_rate,
    mode_amplitude,
    profiles,
)
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import initial_conditions, scheme_params
from hydrotools.sph.step import compute_forces

SIGMA = linear_growth_rate()


def test_linear_theory_tends_to_the_sharp_incompressible_rate():
    """For L -> 0 and Mach -> 0 the rate must tend to Chandrasekhar's
    k dU sqrt(rho1 rho2)/(rho1 + rho2). The finite width lowers it by O(kL), so the
    Richardson extrapolation of L = 1/80 and 1/160 (P = 1e4, Mach ~ 0.01) to L = 0 must land
    within the O((kL)^2) remainder, (kL)^2 ~ 2.5% at L = 1/80, plus the 1.5% by which 128
    collocation points under-resolve L = 1/160 (the extrapolation gives 0.955 of the limit
    with 128 points, 0.965 with 192): 6%."""
    s1 = linear_growth_rate(L=0.0125, pressure=1e4, n=128)
    s2 = linear_growth_rate(L=0.00625, pressure=1e4, n=128)
    assert s1 < s2 < incompressible_growth_rate()
    assert 2 * s2 - s1 == pytest.approx(incompressible_growth_rate(), rel=0.06)


def test_compressibility_slows_the_mode():
    """At the McNally pressure (shear Mach number ~0.5 in the denser stream) the rate lies
    below its incompressible value for the same profile (Miles 1958)."""
    assert SIGMA < linear_growth_rate(pressure=1e4, n=128)
    assert 2.0 < SIGMA < 3.5


def test_linear_theory_is_resolved():
    """n = 128 and 256 collocation points agree to 0.2%: 256 is converged to well below the
    tolerances of the growth-rate tests."""
    assert linear_growth_rate(n=128) == pytest.approx(SIGMA, rel=2e-3)


def test_mode_amplitude_of_the_seed():
    """v_y = A sin(4 pi x) everywhere projects onto M = A exactly (the weights cancel)."""
    n = 64
    x, y = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n, indexing="ij")
    vy = 0.01 * np.sin(4 * np.pi * x)
    assert mode_amplitude(x, y, vy, np.full(x.shape, 1.0 / n**2)) == pytest.approx(0.01, rel=1e-12)


def test_grid_64_growth_rate():
    """At 64^2 cells PLM + HLLC resolves the interface (L = 0.025) with 1.6 cells, and the
    numerical viscosity lowers the rate: measured -8.5% (128^2: -0.5%, 256^2: +0.9%);
    the bound 12% separates 'converging on linear theory' from a broken solver."""
    r = kh_grid(cells=64)
    assert r["growth_rate"] == pytest.approx(SIGMA, rel=0.12)
    assert r["amplitude"][0] == pytest.approx(0.01, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("cells", [128, 256])
def test_grid_growth_rate_converged(cells):
    """At 128^2 and 256^2 the fitted rate is within 3% of linear theory (the rest is the
    projection of the non-modal seed onto other modes inside the fit window)."""
    r = kh_grid(cells=cells)
    assert r["growth_rate"] == pytest.approx(SIGMA, rel=0.03)


def test_sph_initial_density_follows_the_profile():
    """Masses m_i = rho(y_i) / n^2 on a lattice: the SPH density estimate reproduces rho(y)
    to 0.5% away from the interfaces, and to the kernel smoothing of the exponential tails
    (a few per cent) at them."""
    cfg = load_config(
        SPHRunConfig, None, ["problem=kh", "dim=2", "resolution=32", "scheme.n_ngb=20"]
    )
    prm = scheme_params(cfg)
    p = initial_conditions(cfg, prm)
    compute_forces(p, prm)
    y = p.pos[:, 1]
    rho_e, vx_e = profiles(y)
    err = np.abs(p.rho / rho_e - 1)
    far = (np.abs(y - 0.25) > 0.1) & (np.abs(y - 0.75) > 0.1)
    assert err[far].max() < 5e-3
    assert err.max() < 0.05
    assert p.vel[:, 0] == pytest.approx(vx_e, abs=1e-15)
    assert mode_amplitude(p.pos[:, 0], y, p.vel[:, 1], p.mass / p.rho) == pytest.approx(
        0.01, rel=0.02
    )


def test_growth_rate_fit_recovers_an_exponential():
    t = np.linspace(0, 1.5, 300)
    assert growth_rate(t, 0.01 * np.exp(2.5 * t)) == pytest.approx(2.5, rel=1e-12)
    assert KH_FIT_WINDOW[0] < KH_FIT_WINDOW[1] <= 1.2


@pytest.fixture(scope="module")
def sph_64():
    """The SPH engine (GADGET-2 entropy SPH, signal viscosity with Balsara, 64^2 particles)
    on the grid's set-up."""
    return kh_sph(resolution=64)


@pytest.mark.slow
def test_sph_64_growth_is_bounded_by_theory(sph_64):
    """A physical bound only: no numerical scheme may grow the mode faster than linear
    theory (beyond the fit's few per cent, 5%); this alone would pass a run that suppresses
    the instability, which is what the strict xfail below documents."""
    assert np.all(np.isfinite(sph_64["amplitude"]))
    assert sph_64["growth_rate"] < 1.05 * SIGMA


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="known failure of GADGET-2 SPH (the seed's 'difficulties with hydro "
    "instabilities'): the mode does not grow at 64^2 (measured rate -0.61 against linear "
    "theory's 2.83, docs/VALIDATION.md) and reaches only 0.36, -87%, at 128^2; the grid at "
    "64^2 is within 12%",
)
def test_sph_64_grows_the_mode_at_the_linear_rate(sph_64):
    """What a scheme that captures the instability does at this resolution: the grid's own
    tolerance at 64^2 (test_grid_64_growth_rate)."""
    assert sph_64["growth_rate"] == pytest.approx(SIGMA, rel=0.12)
