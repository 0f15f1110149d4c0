"""Reconstructions and interface fluxes against exact values."""

import numpy as np
import pytest

from hydrotools.exact import solve_riemann
from hydrotools.grid.eos import physical_flux
from hydrotools.grid.flux import FLUXES
from hydrotools.grid.flux.exact import sample_at_zero
from hydrotools.grid.kernels import _flux, _reconstruct
from hydrotools.grid.reconstruct import PLM_LIMITERS, RECONSTRUCTIONS

# Toro (2009) Table 4.1 tests 1-5 and their mirror images, plus a state pair whose x/t = 0
# falls inside the left rarefaction fan (a transonic rarefaction)
STATES = [
    ((1, 0, 1), (0.125, 0, 0.1)),
    ((1, -2, 0.4), (1, 2, 0.4)),
    ((1, 0, 1000), (1, 0, 0.01)),
    ((1, 0, 0.01), (1, 0, 100)),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950)),
    ((1, 0.75, 1), (0.125, 0, 0.1)),
    ((0.125, 0, 0.1), (1, 0, 1)),
    ((1, -19.59745, 1000), (1, -19.59745, 0.01)),
]


@pytest.mark.parametrize(("left", "right"), STATES)
def test_godunov_state_is_the_exact_solution_at_x_over_t_zero(left, right):
    rho, u, p = (q[0] for q in solve_riemann(left, right, 1.4).sample(np.array([0.0])))
    got = sample_at_zero(*map(float, left), *map(float, right), 1.4)[:3]
    # both sample the same star region; the fan formulas agree to round-off
    assert got == pytest.approx((rho, u, p), rel=1e-12, abs=1e-12)


def row(values):
    """A (5, n) primitive row: rho = values, u = v = w = 0, p = 1."""
    w = np.zeros((5, len(values)))
    w[0] = values
    w[4] = 1.0
    return w


def direct_reconstruct(name, w, lo, hi, wm, wp):
    """The registry's kernel of ``name`` called directly (not through the kernels' dispatch)."""
    mod = RECONSTRUCTIONS[name]
    if name in PLM_LIMITERS:
        mod.reconstruct(w, lo, hi, wm, wp, PLM_LIMITERS[name])
    else:
        mod.reconstruct(w, lo, hi, wm, wp)


@pytest.mark.parametrize("name", list(RECONSTRUCTIONS))
def test_linear_profile_is_reconstructed_exactly(name):
    stencil = RECONSTRUCTIONS[name].STENCIL
    n = 12
    rho = 1.0 + 0.1 * np.arange(n)  # a linear profile of cell averages
    w = row(rho)
    wm, wp = np.zeros_like(w), np.zeros_like(w)
    lo, hi = stencil, n - stencil
    direct_reconstruct(name, w, lo, hi, wm, wp)
    if name == "constant":
        expect_m = expect_p = rho[lo:hi]
    else:  # the face values of a linear function are the averages of its neighbours
        expect_m = rho[lo:hi] - 0.05
        expect_p = rho[lo:hi] + 0.05
    assert wm[0, lo:hi] == pytest.approx(expect_m, abs=1e-14)
    assert wp[0, lo:hi] == pytest.approx(expect_p, abs=1e-14)


@pytest.mark.parametrize("name", list(RECONSTRUCTIONS))
def test_no_new_extrema_at_a_step_or_a_peak(name):
    """Limited face values stay inside the range of the neighbouring averages (seed, "Limiter")."""
    stencil = RECONSTRUCTIONS[name].STENCIL
    rho = np.array([1.0, 1.0, 1.0, 1.0, 4.0, 4.0, 2.0, 1.0, 1.0, 3.0, 1.0, 1.0, 1.0])
    w = row(rho)
    wm, wp = np.zeros_like(w), np.zeros_like(w)
    lo, hi = stencil, len(rho) - stencil
    direct_reconstruct(name, w, lo, hi, wm, wp)
    for i in range(max(lo, 1), min(hi, len(rho) - 1)):
        lo_i, hi_i = rho[i - 1 : i + 2].min(), rho[i - 1 : i + 2].max()
        for face in (wm[0, i], wp[0, i]):
            assert lo_i - 1e-14 <= face <= hi_i + 1e-14, (name, i, face)
    peak = 9  # a cell-sized spike: every limiter flattens a local extremum
    assert wm[0, peak] == wp[0, peak] == rho[peak]


@pytest.mark.parametrize("name", list(FLUXES))
def test_flux_of_equal_states_is_the_physical_flux(name):
    state = (1.3, 0.4, -0.2, 0.7, 2.1)
    got = FLUXES[name].flux(*state, *state, 1.4)
    assert got == pytest.approx(physical_flux(*state, 1.4), rel=1e-13)


@pytest.mark.parametrize("name", ["exact", "hllc"])
def test_stationary_contact_is_held_exactly(name):
    """A contact at rest (equal p, u = 0, different rho, shear in v) passes no mass or energy:
    F = (0, p, 0, 0, 0) exactly for the exact and HLLC fluxes (Toro 2009 §10.4)."""
    got = FLUXES[name].flux(1.0, 0.0, 0.3, 0.0, 1.0, 0.1, 0.0, -0.5, 0.0, 1.0, 1.4)
    assert got == pytest.approx((0.0, 1.0, 0.0, 0.0, 0.0), abs=1e-15)


def test_hlle_diffuses_a_stationary_contact():
    """HLLE has no contact wave: the same contact leaks mass (why HLLC was introduced)."""
    got = FLUXES["hlle"].flux(1.0, 0.0, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0, 0.0, 1.0, 1.4)
    assert got[0] > 0.05


@pytest.mark.parametrize("name", list(FLUXES))
def test_supersonic_flow_takes_the_upwind_flux(name):
    left = (1.0, 5.0, 0.1, 0.2, 1.0)  # u - c = 5 - 1.18 > 0 on both sides
    right = (0.5, 4.0, 0.0, 0.0, 0.8)
    assert FLUXES[name].flux(*left, *right, 1.4) == pytest.approx(
        physical_flux(*left, 1.4), rel=1e-13
    )


def test_the_kernel_dispatch_follows_the_registries():
    """The row kernel picks a reconstruction and a flux by its index in RECONSTRUCTIONS and
    FLUXES: each index must run the kernel its name stands for. On a row and a Riemann
    problem where every choice gives a different answer, a registry entry without its branch,
    or branches in another order than the registry, fails here."""
    rng = np.random.default_rng(4)
    n = 16
    w = row(1.0 + 0.5 * np.sin(np.linspace(0.0, 5.0, n)) + 0.1 * rng.random(n))
    lo, hi = 2, n - 2
    faces = []
    for code, name in enumerate(RECONSTRUCTIONS):
        wm, wp = np.zeros_like(w), np.zeros_like(w)
        direct_reconstruct(name, w, lo, hi, wm, wp)
        dm, dp = np.zeros_like(w), np.zeros_like(w)
        _reconstruct(code, w, lo, hi, dm, dp)
        np.testing.assert_array_equal(dm, wm, err_msg=name)
        np.testing.assert_array_equal(dp, wp, err_msg=name)
        faces.append(wp[0, lo:hi])
    for i in range(len(faces)):
        for j in range(i):
            assert not np.allclose(faces[i], faces[j], rtol=1e-6, atol=0), (i, j)
    left = np.array([[1.0], [0.3], [0.1], [0.0], [1.0]])
    right = np.array([[0.125], [0.0], [-0.2], [0.0], [0.1]])
    fluxes = []
    for code, name in enumerate(FLUXES):
        got = _flux(code, left, right, 0, 0, 1.4)
        assert got == FLUXES[name].flux(*left[:, 0], *right[:, 0], 1.4), name
        fluxes.append(np.array(got))
    for i in range(len(fluxes)):
        for j in range(i):
            assert not np.allclose(fluxes[i], fluxes[j], rtol=1e-6, atol=0), (i, j)
