"""The force loop against a direct O(N^2) evaluation of the same equations."""

import numpy as np
import pytest

from hydrotools.sph.config import SchemeConfig
from hydrotools.sph.kernels import CUBIC, kernel_values
from hydrotools.sph.particles import Particles, SPHParams
from hydrotools.sph.schemes.gadget2.hydro import MONAGHAN_EPS
from hydrotools.sph.step import compute_forces


def direct(p, prm, f_grad, balsara):
    """The momentum and entropy equations of hydrotools.sph.forces, pair by pair in Python."""
    n = p.n
    s = prm.scheme
    acc = np.zeros((n, 3))
    dA = np.zeros(n)
    du = np.zeros(n)
    box = prm.length[: prm.dim]
    for i in range(n):
        # the candidates j: every pair closer than max(H_i, H_j), found with numpy (with a
        # 1e-9 margin over the pair's own test below, which decides); the others add nothing,
        # and skipping them in Python takes the sum from O(N^2) to O(N N_ngb) iterations
        sep = p.pos[i] - p.pos
        sep[:, : prm.dim] -= box * np.rint(sep[:, : prm.dim] / box)
        near = np.sqrt((sep * sep).sum(axis=1)) < (1.0 + 1e-9) * np.maximum(p.H[i], p.H)
        for j in np.flatnonzero(near):
            if i == j:
                continue
            d = p.pos[i] - p.pos[j]
            d[: prm.dim] -= prm.length[: prm.dim] * np.rint(d[: prm.dim] / prm.length[: prm.dim])
            r = np.sqrt(d @ d)
            if r >= max(p.H[i], p.H[j]):
                continue
            dWi = kernel_values(CUBIC, prm.dim, r, p.H[i])[1]
            dWj = kernel_values(CUBIC, prm.dim, r, p.H[j])[1]
            v = p.vel[i] - p.vel[j]
            w = v @ d / r
            Pi = 0.0
            if w < 0:
                rb = 0.5 * (p.rho[i] + p.rho[j])
                if s.viscosity == "signal":
                    Pi = -0.5 * s.alpha * (p.c[i] + p.c[j] - 3 * w) * w / rb
                else:
                    hb = 0.25 * (p.H[i] + p.H[j])
                    mu = hb * w * r / (r * r + MONAGHAN_EPS * hb * hb)
                    Pi = (-s.alpha * 0.5 * (p.c[i] + p.c[j]) * mu + s.beta * mu * mu) / rb
                Pi *= 0.5 * (balsara[i] + balsara[j])
            dWb = 0.5 * (dWi + dWj)
            ti = f_grad[i] * p.P[i] / p.rho[i] ** 2
            tj = f_grad[j] * p.P[j] / p.rho[j] ** 2
            acc[i] -= p.mass[j] * (ti * dWi + tj * dWj + Pi * dWb) * d / r
            dA[i] += 0.5 * (prm.gamma - 1) / p.rho[i] ** (prm.gamma - 1) * p.mass[j] * Pi * w * dWb
            du[i] += ti * p.mass[j] * w * dWi + 0.5 * p.mass[j] * Pi * w * dWb
    return acc, dA, du


@pytest.mark.parametrize("viscosity", ["signal", "monaghan"])
@pytest.mark.parametrize("formulation", ["entropy", "energy"])
def test_force_loop_matches_direct_sum(viscosity, formulation):
    rng = np.random.default_rng(3)
    n = 400
    pos = np.zeros((n, 3))
    # a density gradient and a dense clump, so H varies by ~3x and some pairs exist only
    # through the larger of the two smoothing lengths
    pos[:, :3] = rng.random((n, 3)) ** np.array([1.0, 1.6, 1.0])
    pos[:40] = 0.5 + 0.05 * rng.standard_normal((40, 3))
    pos %= 1.0
    scheme = SchemeConfig(n_ngb=32.0, viscosity=viscosity, formulation=formulation, balsara=True)
    prm = SPHParams(dim=3, scheme=scheme)
    vel = rng.standard_normal((n, 3))
    p = Particles(
        pos,
        vel,
        rng.uniform(0.5, 1.5, n) / n,
        rng.uniform(0.5, 2.0, n),
        np.full(n, 0.15),
        np.arange(1, n + 1),
    )
    compute_forces(p, prm)
    assert p.H.max() / p.H.min() > 2.5
    acc, dA, du = direct(p, prm, p.f_grad, p.balsara)
    # same sums in a different order: agreement to ~1e-12 of the largest term
    scale = np.abs(acc).max()
    np.testing.assert_allclose(p.acc, acc, atol=1e-10 * scale)
    want = dA if formulation == "entropy" else du
    np.testing.assert_allclose(p.dthermal, want, atol=1e-10 * np.abs(want).max())
    # pairwise antisymmetry: total momentum change vanishes to round-off
    assert (
        np.abs((p.mass[:, None] * p.acc).sum(axis=0)).max()
        < 1e-12 * (p.mass[:, None] * np.abs(p.acc)).sum()
    )


def test_force_loop_with_a_few_very_large_smoothing_lengths():
    """Four particles in an otherwise empty slab get H > 2x the 99th percentile: their pairs
    come from the coarse grid of compute_forces, each exactly once (direct sum)."""
    rng = np.random.default_rng(3)
    n = 1200
    pos = rng.random((n, 3)) * np.array([1.0, 0.5, 1.0])
    pos[:4, 1] = 0.7 + 0.1 * rng.random(4)
    prm = SPHParams(dim=3, scheme=SchemeConfig(n_ngb=32.0))
    p = Particles(
        pos,
        rng.standard_normal((n, 3)),
        np.full(n, 1.0 / n),
        np.ones(n),
        np.full(n, 0.15),
        np.arange(1, n + 1),
    )
    compute_forces(p, prm)
    assert np.count_nonzero(p.H > 2.0 * np.quantile(p.H, 0.99)) == 4
    acc, dA, _ = direct(p, prm, p.f_grad, p.balsara)
    np.testing.assert_allclose(p.acc, acc, atol=1e-10 * np.abs(acc).max())
    np.testing.assert_allclose(p.dthermal, dA, atol=1e-10 * np.abs(dA).max())
