"""Mass, momentum and energy to round-off with periodic (and reflecting) boundaries."""

import numpy as np
import pytest

from hydrotools.grid.flux import FLUXES
from hydrotools.grid.reconstruct import RECONSTRUCTIONS
from hydrotools.grid.solver import Counters, Mesh, Scheme, evolve, from_primitive, totals


def random_state(cells, seed=3):
    """A rough random state: density and pressure in [0.5, 1.5], velocities in [-0.5, 0.5]."""
    rng = np.random.default_rng(seed)
    rho = 0.5 + rng.random(cells)
    vel = tuple(rng.random(cells) - 0.5 for _ in range(3))
    p = 0.5 + rng.random(cells)
    return rho, vel, p


def evolved(cells, scheme, t_end=0.05):
    mesh = Mesh(cells=cells, box=tuple(1.0 for _ in cells), ng=scheme.n_ghost)
    rho, vel, p = random_state(cells)
    U = from_primitive(mesh, rho, vel, p, scheme.gamma)
    before = totals(U, mesh)
    counters = Counters()
    evolve(U, mesh, scheme, 0.0, t_end, counters)
    # the floors alter the state by design and would void the test: none may act
    assert counters.density_floor == counters.pressure_floor == 0
    return before, totals(U, mesh), U, mesh


def scale(before, U, mesh):
    """The round-off scale of each total: sum |q| dV (momenta can sum to nearly zero)."""
    q = np.abs(U[mesh.interior]).reshape(5, -1).sum(axis=1) * mesh.cell_volume
    return np.maximum(q, np.abs(before))


@pytest.mark.parametrize("splitting", ["strang", "unsplit"])
@pytest.mark.parametrize("flux", list(FLUXES))
@pytest.mark.parametrize("recon", list(RECONSTRUCTIONS))
def test_periodic_2d_conserves_to_round_off(recon, flux, splitting):
    """A flux leaves one cell and enters its neighbour with the same floating-point value, so
    the totals change only by the round-off of the updates and of the final sum: a worst case
    of ~ cells x eps ~ 576 x 1.1e-16 ~ 6e-14 relative to sum |q| dV (measured: <= 4e-17; with
    outflow boundaries instead the change is ~1e-2)."""
    cfl = 0.4 if splitting == "unsplit" else 0.8
    sch = Scheme(
        gamma=1.4,
        reconstruction=recon,
        flux=flux,
        splitting=splitting,
        cfl=cfl,
        boundaries=("periodic", "periodic"),
    )
    before, after, U, mesh = evolved((24, 24), sch)
    assert np.all(np.abs(after - before) <= 1e-13 * scale(before, U, mesh))


@pytest.mark.parametrize("splitting", ["strang", "unsplit"])
def test_periodic_3d_conserves_to_round_off(splitting):
    sch = Scheme(
        gamma=5 / 3,
        splitting=splitting,
        cfl=0.3 if splitting == "unsplit" else 0.8,
        boundaries=("periodic",) * 3,
    )
    before, after, U, mesh = evolved((12, 10, 8), sch)
    assert np.all(np.abs(after - before) <= 1e-13 * scale(before, U, mesh))


def test_reflecting_walls_conserve_mass_and_energy():
    """Walls pass no mass or energy (the mirrored normal velocity makes the wall flux a pure
    pressure flux), so mass and energy keep to round-off; momentum does not (walls push)."""
    sch = Scheme(gamma=1.4, boundaries=("reflecting", "periodic"))
    before, after, U, mesh = evolved((20, 16), sch)
    s = scale(before, U, mesh)
    for k in (0, 4):
        assert abs(after[k] - before[k]) <= 1e-13 * s[k]
