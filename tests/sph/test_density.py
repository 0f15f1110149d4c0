"""Neighbour search against brute force; densities and smoothing lengths on lattices."""

import numpy as np
import pytest

from hydrotools.errors import ConvergenceError
from hydrotools.sph.density import compute_density, density_grid
from hydrotools.sph.kernels import CUBIC, WENDLAND_C2, kernel_values
from hydrotools.sph.neighbours import CellGrid, count_neighbours

VOLUME = {1: 2.0, 2: np.pi, 3: 4 * np.pi / 3}


def lattice(n, dim, L=1.0):
    x = (np.arange(n) + 0.5) * L / n
    grids = np.meshgrid(*([x] * dim), indexing="ij")
    pos = np.zeros((n**dim, 3))
    for d in range(dim):
        pos[:, d] = grids[d].ravel()
    return pos


def brute_density(pos, mass, H, kernel, dim, L, periodic):
    rho = np.zeros(len(pos))
    for i in range(len(pos)):
        d = pos - pos[i]
        if periodic:
            d[:, :dim] -= L * np.rint(d[:, :dim] / L)
        r = np.sqrt((d * d).sum(1))
        for j in np.nonzero(r < H[i])[0]:
            rho[i] += mass[j] * kernel_values(kernel, dim, r[j], H[i])[0]
    return rho


@pytest.mark.parametrize("cells", ["radius", "small"])
@pytest.mark.parametrize("periodic", [True, False])
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_cell_search_matches_brute_force(dim, periodic, cells):
    """Every neighbour found once, with its minimum-image separation: cells as large as the
    largest radius, and cells of a quarter of the median radius (rows cut to the sphere), with
    a few radii near half the box (searches that span a whole periodic axis)."""
    rng = np.random.default_rng(dim)
    n = {1: 200, 2: 600, 3: 1500}[dim]
    length = np.array([1.0, 0.8, 0.6]) if dim == 3 else np.ones(3)
    pos = np.zeros((n, 3))
    pos[:, :dim] = rng.random((n, dim)) * length[:dim]
    radius = rng.uniform(0.05, 0.2, n) if dim > 1 else rng.uniform(0.01, 0.05, n)
    radius[:5] = 0.49 * length[:dim].min()
    lo = np.zeros(3)
    cell = radius.max() if cells == "radius" else 0.25 * np.median(radius)
    grid = CellGrid(pos, dim, lo, length, periodic, cell)
    got = np.empty(n, dtype=np.int64)
    got_sep = np.empty((n, 3))
    count_neighbours(
        pos,
        radius,
        grid.lo,
        grid.cell_len,
        grid.ncell,
        grid.length,
        periodic,
        grid.order,
        grid.cell_start,
        got,
        got_sep,
    )
    want = np.empty(n, dtype=np.int64)
    want_sep = np.zeros((n, 3))
    for i in range(n):
        d = pos[i, :dim] - pos[:, :dim]
        if periodic:
            d -= length[:dim] * np.rint(d / length[:dim])
        near = (d * d).sum(1) < radius[i] ** 2
        want[i] = np.count_nonzero(near)
        want_sep[i, :dim] = d[near].sum(axis=0)
    np.testing.assert_array_equal(got, want)
    # sums of ~50 separations of size <= 0.5: round-off only
    np.testing.assert_allclose(got_sep, want_sep, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kernel", [CUBIC, WENDLAND_C2])
@pytest.mark.parametrize(("dim", "n", "n_ngb"), [(1, 64, 5.0), (2, 32, 20.0), (3, 16, 48.0)])
def test_uniform_lattice(kernel, dim, n, n_ngb):
    pos = lattice(n, dim)
    N = len(pos)
    mass = np.full(N, 1.0 / N)  # rho = 1 in the unit box
    H0 = np.full(N, 0.8 * (n_ngb / (VOLUME[dim] * N)) ** (1 / dim))  # start off the answer
    grid = density_grid(pos, H0, dim, np.zeros(3), np.ones(3), True)
    out = compute_density(pos, np.zeros((N, 3)), mass, H0, n_ngb, kernel, grid)
    # constraint holds to the Newton tolerance
    # H is accepted when the Newton step is below 1e-6 H, so the constraint holds to ~1e-5
    np.testing.assert_allclose(VOLUME[dim] * out["H"] ** dim * out["rho"], n_ngb * mass, rtol=1e-5)
    # SPH density of a perfect lattice: exact up to the kernel's discretisation error; the
    # cubic spline is within 1%, Wendland C2 overestimates by its known self-contribution bias
    # at these low neighbour numbers (Dehnen & Aly 2012): 1.4% (2-D, 20) and 2.3% (3-D, 48)
    np.testing.assert_allclose(out["rho"], 1.0, rtol=1e-2 if kernel == CUBIC else 3e-2)
    # every particle of a lattice sees the same neighbourhood
    assert np.ptp(out["rho"]) < 1e-8 and np.ptp(out["H"]) < 1e-8
    assert np.all((out["f_grad"] > 0.5) & (out["f_grad"] < 2.0))
    assert np.all(out["div_v"] == 0.0)


def test_against_brute_force_random_positions():
    rng = np.random.default_rng(7)
    N = 800
    pos = np.zeros((N, 3))
    pos[:] = rng.random((N, 3))
    mass = rng.uniform(0.5, 1.5, N) / N
    H0 = np.full(N, 0.1)
    grid = density_grid(pos, H0, 3, np.zeros(3), np.ones(3), True)
    out = compute_density(pos, np.zeros((N, 3)), mass, H0, 48.0, CUBIC, grid)
    want = brute_density(pos, mass, out["H"], CUBIC, 3, 1.0, True)
    np.testing.assert_allclose(out["rho"], want, rtol=1e-12)


def test_divergence_of_a_linear_flow():
    """v = a x: div v = 3a exactly for the SPH estimator on a periodic... open lattice interior."""
    pos = lattice(16, 3)
    N = len(pos)
    vel = 0.3 * (pos - 0.5)
    H0 = np.full(N, 0.15)
    grid = density_grid(pos, H0, 3, np.zeros(3), np.ones(3), False)
    out = compute_density(pos, vel, np.full(N, 1.0 / N), H0, 48.0, CUBIC, grid)
    inner = np.all(np.abs(pos - 0.5) < 0.2, axis=1)
    # SPH reproduces linear fields exactly where the kernel is not truncated by the edge, up to
    # the lattice's sum rule error (< 2%)
    np.testing.assert_allclose(out["div_v"][inner], 0.9, rtol=2e-2)
    np.testing.assert_allclose(out["curl_v"][inner], 0.0, atol=1e-10)


def test_h_larger_than_half_the_box_is_an_error():
    pos = lattice(4, 3)
    N = len(pos)
    with pytest.raises(ConvergenceError, match="half the periodic box"):
        H0 = np.full(N, 0.3)
        grid = density_grid(pos, H0, 3, np.zeros(3), np.ones(3), True)
        compute_density(pos, np.zeros((N, 3)), np.full(N, 1.0 / N), H0, 200.0, CUBIC, grid)
