"""The Ewald sum against known lattice sums, its own convergence, and Newton at short range.

Cost (wall, 2 cores at load 10-12, pytest's start included): 24 s from a cold numba cache
(the two kernels' compilation), 9 s warm.
"""

import numpy as np
import pytest

from hydrotools.gravity.ewald import ewald_sum
from hydrotools.gravity.kernel import softened

#: the potential of a simple cubic lattice of unit masses and spacing 1 at a lattice point,
#: with the mean density subtracted (Nijboer & De Wette 1957; the sc "jellium" Madelung
#: constant 2.837297479...), over -G: psi = -2.8372975, so the potential is +2.8372975 G m / a
SC_LATTICE = 2.8372974794806


@pytest.mark.parametrize(("box", "m"), [(1.0, 1.0), (2.5, 3.0)])
def test_single_particle_is_the_simple_cubic_lattice(box, m):
    # one particle in a periodic box is a simple cubic lattice: its images' potential with the
    # background is the lattice constant; Ewald is exact to 1e-10 (the module's tail bounds)
    acc, pot = ewald_sum(np.array([[0.3, 0.2, 0.1]]) * box, np.array([m]), 1e-4, [0], box)
    assert pot[0] == pytest.approx(SC_LATTICE * m / box, rel=1e-10)
    # by symmetry the images pull equally every way
    assert np.abs(acc).max() < 1e-12 * m / box**2


def test_lattice_of_many_particles():
    # 3^3 particles of mass m on a lattice of spacing a = L / 3: the same lattice sum, so the
    # potential is SC_LATTICE m / a at every site and the force zero
    k, m = 3, 0.7
    g = (np.arange(k) + 0.25) / k
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    acc, pot = ewald_sum(pos, np.full(k**3, m), 1e-4, np.arange(k**3), 1.0)
    np.testing.assert_allclose(pot, SC_LATTICE * m * k, rtol=1e-10)
    assert np.abs(acc).max() < 1e-11 * m * k**2


def test_independent_of_the_splitting_parameter():
    # the real-space and Fourier parts trade places as alpha changes; their sum must not move
    # beyond the truncation error (1e-10 relative by the module's bounds)
    rng = np.random.default_rng(4)
    n = 60
    pos = rng.uniform(size=(n, 3))
    mass = rng.uniform(0.5, 2.0, n)
    h = rng.uniform(0.01, 0.05, n)
    ref_acc, ref_pot = ewald_sum(pos, mass, h, np.arange(n), 1.0, alpha_l=5.6)
    for alpha_l in (3.0, 4.0, 8.0):
        acc, pot = ewald_sum(pos, mass, h, np.arange(n), 1.0, alpha_l=alpha_l)
        scale = np.linalg.norm(ref_acc, axis=1)
        assert (np.linalg.norm(acc - ref_acc, axis=1) / scale).max() < 1e-10
        np.testing.assert_allclose(pot, ref_pot, rtol=1e-10, atol=1e-10 * np.abs(ref_pot).max())


@pytest.mark.parametrize("direction", [(1, 0, 0), (1, 1, 0), (1, 1, 1), (0.3, -0.8, 0.52)])
def test_close_pair_is_newton_plus_the_background(direction):
    # at d << L the images' potential about a particle is psi_0 + (2 pi / 3 L^3) d^2 (its
    # Laplacian is the background's 4 pi / L^3, isotropic by cubic symmetry) + a cubic
    # harmonic ~ d^4 / L^5: a = -m d / |d|^3 + (4 pi / 3) m d / L^3 + O(d^3 / L^5).
    # At |d| = 0.004 L the omitted term is ~ 12 (d / L)^5 = 1e-11 of the force: tolerance 1e-10
    e = np.asarray(direction, dtype=float)
    e /= np.linalg.norm(e)
    d = 0.004
    x0 = np.array([0.41, 0.52, 0.63])
    pos = np.array([x0, x0 + d * e])
    acc, _ = ewald_sum(pos, np.array([1.0, 2.0]), 1e-6, [0, 1], 1.0)
    expected = 2.0 * e / d**2 - (4.0 * np.pi / 3.0) * 2.0 * d * e
    np.testing.assert_allclose(acc[0], expected, rtol=0, atol=1e-10 * np.linalg.norm(expected))
    np.testing.assert_allclose(
        acc[1], -expected / 2.0, rtol=0, atol=1e-10 * np.linalg.norm(expected)
    )


def test_softened_pair_uses_the_spline():
    # within the spline support the nearest image's 1/r is GADGET's softened potential:
    # a = -m f(d) d + (4 pi / 3) m d, the same O(d^3) remainder as above
    d, h = 0.004, 0.01
    pos = np.array([[0.5, 0.5, 0.5], [0.5 + d, 0.5, 0.5]])
    acc, pot = ewald_sum(pos, np.ones(2), h, [0], 1.0)
    f, _ = softened(d * d, h)
    expected = f * d - 4.0 * np.pi / 3.0 * d
    assert acc[0, 0] == pytest.approx(expected, rel=1e-10)
    # the potential: the softened pair's, and both particles' images with the background,
    # -m psi_reg(d) with psi_reg(d) = -SC_LATTICE + (2 pi / 3) d^2 + O(d^4) (1e-8 absolute)
    _, w = softened(d * d, h)
    expected_pot = -w + SC_LATTICE * 2.0 - 2.0 * np.pi / 3.0 * d * d
    assert pot[0] == pytest.approx(expected_pot, rel=1e-9)
