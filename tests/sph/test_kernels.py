"""Kernels: normalisation in 1-3 D, derivatives, compact support, the seed's spline."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from hydrotools.sph.kernels import CUBIC, KERNELS, WENDLAND_C2, evaluate

SHELL = {1: lambda r: 2.0, 2: lambda r: 2 * math.pi * r, 3: lambda r: 4 * math.pi * r * r}


@pytest.mark.parametrize("kernel", KERNELS.values())
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_normalised(kernel, dim):
    H = 0.7
    f = lambda r: evaluate(kernel, dim, np.array([r]), H)[0][0] * SHELL[dim](r)
    total = quad(f, 0, H, points=[H / 2], epsabs=0, epsrel=1e-13)[0]
    assert total == pytest.approx(1.0, rel=1e-11)  # quad on a piecewise polynomial


@pytest.mark.parametrize("kernel", KERNELS.values())
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_derivatives_match_finite_differences(kernel, dim):
    H, eps = 1.3, 1e-6
    r = np.linspace(0.01, 1.29, 97)
    _, dWdr, dWdH = evaluate(kernel, dim, r, H)
    fd_r = (evaluate(kernel, dim, r + eps, H)[0] - evaluate(kernel, dim, r - eps, H)[0]) / (2 * eps)
    fd_H = (evaluate(kernel, dim, r, H + eps)[0] - evaluate(kernel, dim, r, H - eps)[0]) / (2 * eps)
    # central differences: error ~ eps^2 W''' ~ 1e-12 (and ~1e-10 at the kinks of the spline)
    np.testing.assert_allclose(dWdr, fd_r, atol=1e-8)
    np.testing.assert_allclose(dWdH, fd_H, atol=1e-8)


@pytest.mark.parametrize("kernel", KERNELS.values())
def test_compact_support(kernel):
    W, dWdr, dWdH = evaluate(kernel, 3, np.array([1.0, 1.5, 10.0]), 1.0)
    assert np.all(W == 0) and np.all(dWdr == 0) and np.all(dWdH == 0)


def test_cubic_spline_is_the_seeds_with_h_half_the_support():
    # the seed: W = 1/(pi h^3) [1 - 3/2 q^2 + 3/4 q^3 (q < 1); 1/4 (2 - q)^3 (1 <= q < 2)], q = r/h
    h = 0.4
    for r in (0.0, 0.1, 0.39, 0.41, 0.7, 0.79):
        q = r / h
        seed = (1 - 1.5 * q * q + 0.75 * q**3) if q < 1 else 0.25 * (2 - q) ** 3
        seed /= math.pi * h**3
        assert evaluate(CUBIC, 3, np.array([r]), 2 * h)[0][0] == pytest.approx(seed, rel=1e-13)


def test_wendland_positive_and_monotonic():
    W, dWdr, _ = evaluate(WENDLAND_C2, 3, np.linspace(0, 0.999, 200), 1.0)
    assert np.all(W > 0) and np.all(dWdr <= 0)
