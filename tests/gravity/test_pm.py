"""The particle mesh: assignment against numpy, momentum, no self-force, a lattice at rest.

Cost (wall, 2 cores at load 10-12, pytest's start included): 25 s from a cold numba cache
(assignment and interpolation compile per window), 5 s warm.
"""

import numba
import numpy as np
import pytest

from hydrotools.gravity.pm import ORDERS, assign, interpolate, long_range


def _numpy_assign(pos, mass, n, order):
    # the windows written out independently (Hockney & Eastwood 1988, eqs. 5-80 and 5-84)
    u = pos * n
    if order == 2:
        base = np.floor(u).astype(int)
        d = u - base
        w = [1.0 - d, d]
    else:
        near = np.floor(u + 0.5).astype(int)
        d = u - near
        base = near - 1
        w = [0.5 * (0.5 - d) ** 2, 0.75 - d**2, 0.5 * (0.5 + d) ** 2]
    rho = np.zeros((n, n, n))
    for a in range(order):
        for b in range(order):
            for c in range(order):
                idx = tuple(((base[:, k] + (a, b, c)[k]) % n) for k in range(3))
                np.add.at(rho, idx, mass * w[a][:, 0] * w[b][:, 1] * w[c][:, 2])
    return rho * n**3


@pytest.mark.parametrize("assignment", ["cic", "tsc"])
def test_assignment_is_the_window(assignment):
    rng = np.random.default_rng(8)
    pos = rng.uniform(size=(3000, 3))
    pos[:10] = rng.uniform(0.999, 1.0, (10, 3))  # windows that wrap around the box
    mass = rng.uniform(0.5, 2.0, 3000)
    n = 16
    rho = assign(pos, mass, n, 1.0, ORDERS[assignment])
    ref = _numpy_assign(pos, mass, n, ORDERS[assignment])
    # the same sums in another order: round-off, 1e-13 of the largest cell
    np.testing.assert_allclose(rho, ref, rtol=0, atol=1e-13 * ref.max())
    # the weights sum to one: the mesh holds the total mass to round-off
    assert rho.sum() / n**3 == pytest.approx(mass.sum(), rel=1e-13)


@pytest.mark.parametrize("assignment", ["cic", "tsc"])
def test_momentum_and_no_self_force(assignment):
    # the mesh force is an antisymmetric kernel between the assignment and its transpose, the
    # interpolation: sum_i m_i a_i = sum_xy rho(x) K(x - y) rho(y) = 0, exactly in exact
    # arithmetic; in floating point the residue is a few eps of sum |m a| (measured 4e-17)
    rng = np.random.default_rng(9)
    n = 4000
    pos = rng.uniform(size=(n, 3))
    mass = rng.uniform(0.5, 2.0, n)
    r_s = 1.25 / 32
    acc, _ = long_range(pos, mass, np.arange(n), 1.0, 32, r_s, assignment)
    total = (mass[:, None] * acc).sum(axis=0)
    assert np.abs(total).max() < 1e-14 * np.abs(mass[:, None] * acc).sum()
    # the same antisymmetry: a particle alone does not push itself (force scale m / r_s^2)
    for x in rng.uniform(size=(3, 3)):
        acc1, _ = long_range(x[None, :], np.ones(1), np.zeros(1, dtype=np.int64), 1.0, 32, r_s)
        assert np.abs(acc1).max() < 1e-14 / r_s**2


def test_offset_lattice_feels_no_mesh_force():
    # a lattice commensurate with the mesh (8 nodes per spacing), offset from the nodes: every
    # particle sits at the same place in the mesh's period, so all feel the same force, and it
    # sums to zero (above): zero to round-off of the force scale m / a^2
    k = 8
    g = (np.arange(k) + 0.37) / k
    pos = np.stack(np.meshgrid(g, g + 0.11 / k, g + 0.23 / k, indexing="ij"), -1).reshape(-1, 3)
    acc, pot = long_range(pos, np.ones(k**3), np.arange(k**3), 1.0, 64, 1.25 / 64)
    assert np.abs(acc).max() < 1e-12 * k**2
    assert np.ptp(pot) < 1e-12 * np.abs(pot).max()


@pytest.mark.parametrize("assignment", ["cic", "tsc"])
def test_interpolation_is_exact_for_a_linear_field(assignment):
    # both windows have unit weight and zero first moment about the particle (CIC: linear
    # interpolation; TSC: sum w_i x_i = x): a linear mesh is read exactly, to round-off,
    # away from the periodic wrap where the linear field jumps
    n = 16
    node = np.arange(n) / n
    x, y, z = np.meshgrid(node, node, node, indexing="ij")
    meshes = np.stack([1.0 + 2.0 * x - 3.0 * y + 0.5 * z, 4.0 * z])
    rng = np.random.default_rng(10)
    pos = rng.uniform(0.2, 0.8, (40, 3))
    out = interpolate(meshes, pos, np.arange(40), 1.0, ORDERS[assignment])
    np.testing.assert_allclose(out[:, 0], 1.0 + pos @ [2.0, -3.0, 0.5], rtol=1e-13)
    np.testing.assert_allclose(out[:, 1], 4.0 * pos[:, 2], rtol=1e-13)
    some = np.array([3, 17, 31])
    np.testing.assert_array_equal(
        interpolate(meshes, pos, some, 1.0, ORDERS[assignment]), out[some]
    )


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
def test_assignment_does_not_depend_on_the_thread_count():
    rng = np.random.default_rng(11)
    pos = rng.uniform(size=(5000, 3))
    mass = rng.uniform(0.5, 2.0, 5000)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = assign(pos, mass, 24, 1.0, 3)
        numba.set_num_threads(2)
        two = assign(pos, mass, 24, 1.0, 3)
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one, two)
