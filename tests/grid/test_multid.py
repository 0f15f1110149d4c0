"""The 2-D and 3-D sweeps against the 1-D solver: a planar problem along any axis."""

import numpy as np
import pytest

from hydrotools.exact import solve_riemann
from hydrotools.grid.solver import Counters, Mesh, Scheme, evolve, from_primitive, primitive_fields

# Toro's test 5 (two colliding shocks, gamma = 1.4): both velocities non-zero, so a swapped
# velocity component or a misplaced ghost shows at once
LEFT, RIGHT, T = (5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 0.035


def planar(axis, dim, boundary, splitting="strang"):
    """Test 5 along ``axis`` of a dim-D mesh (64 cells along it, 4 across)."""
    cells = tuple(64 if d == axis else 4 for d in range(dim))
    bounds = tuple(boundary if d == axis else "periodic" for d in range(dim))
    cfl = 0.8 if splitting == "strang" else 0.8 / dim
    sch = Scheme(gamma=1.4, boundaries=bounds, splitting=splitting, cfl=cfl)
    mesh = Mesh(cells=cells, box=tuple(1.0 for _ in cells), ng=sch.n_ghost)
    shape = [1] * dim
    shape[axis] = 64
    x = mesh.centres(axis).reshape(shape) * np.ones(cells)
    left = x < 0.5
    rho = np.where(left, LEFT[0], RIGHT[0])
    vel = [np.zeros(cells) for _ in range(dim)]
    vel[axis] = np.where(left, LEFT[1], RIGHT[1])
    U = from_primitive(mesh, rho, tuple(vel), np.where(left, LEFT[2], RIGHT[2]), 1.4)
    evolve(U, mesh, sch, 0.0, T, Counters())
    f = primitive_fields(U, mesh, 1.4)
    return f, mesh


@pytest.mark.parametrize("boundary", ["outflow", "reflecting"])
@pytest.mark.parametrize(("dim", "axis"), [(2, 0), (2, 1), (3, 0), (3, 1), (3, 2)])
def test_planar_problem_matches_1d_on_every_axis(dim, axis, boundary):
    """A planar state stays planar (every transverse difference is zero, so the transverse
    sweeps change nothing but by round-off), and the split step's CFL rate, the largest
    one-directional one, is the 1-D rate (across, v = 0 and c is the same): each row must
    equal the 1-D run to round-off, 1e-12 relative."""
    ref, _ = planar(0, 1, boundary)
    f, _ = planar(axis, dim, boundary)
    names = {0: "vx", 1: "vy", 2: "vz"}
    rho = np.moveaxis(f["rho"], axis, 0).reshape(64, -1)
    v = np.moveaxis(f[names[axis]], axis, 0).reshape(64, -1)
    for k in range(rho.shape[1]):
        assert rho[:, k] == pytest.approx(ref["rho"], rel=1e-12)
        assert v[:, k] == pytest.approx(ref["vx"], rel=1e-12, abs=1e-10)
    for d in range(dim):
        if d != axis:  # no transverse motion appears
            assert np.abs(f[names[d]]).max() < 1e-12


@pytest.mark.parametrize("axis", [0, 1])
def test_unsplit_planar_problem_is_planar_and_accurate(axis):
    """The unsplit step on a planar problem: rows identical, no transverse motion, and the
    L1 error of the density within the bound of the Toro tests (1.6 TV dx: waves smeared over
    at most ~6 cells)."""
    f, mesh = planar(axis, 2, "outflow", "unsplit")
    rho = np.moveaxis(f["rho"], axis, 0).reshape(64, -1)
    assert np.all(np.abs(rho - rho[:, :1]) <= 1e-12 * rho)
    assert np.abs(f["vy" if axis == 0 else "vx"]).max() < 1e-12
    sol = solve_riemann(LEFT, RIGHT, 1.4)
    x = mesh.centres(axis)
    exact = sol.sample((x - 0.5) / T)[0]
    xf = np.linspace(0, 1, 200_001)
    tv = np.abs(np.diff(sol.sample((xf - 0.5) / T)[0])).sum()
    assert np.mean(np.abs(rho[:, 0] - exact)) <= 1.6 * tv * mesh.dx[axis]
