"""Particle sets for gravity tests and benchmarks: uniform random, and clustered Plummer spheres.

The issue's accuracy targets are stated on these two (a 32^3 uniform random set, and a few
Plummer spheres with a 100:1 density contrast).
"""

from __future__ import annotations

import numpy as np

#: centres of the clustered set's spheres, in units of the box (or of the unit cube)
_CENTRES = np.array([[0.3, 0.3, 0.3], [0.7, 0.6, 0.4], [0.4, 0.7, 0.7]])
#: their Plummer scale radii: equal masses, central densities M / a^3 in the ratio 1 : 10 : 100
_RADII = 0.06 * np.array([1.0, 10.0 ** (-1.0 / 3.0), 10.0 ** (-2.0 / 3.0)])


def uniform(n: int, rng: np.random.Generator, box: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` particles of equal mass (total 1) uniformly at random in ``[0, box)^3``.

    Returns
    -------
    pos : ndarray, shape (n, 3)
    mass : ndarray, shape (n,)
    """
    return rng.uniform(0.0, box, (n, 3)), np.full(n, 1.0 / n)


def plummer(n: int, a: float, rng: np.random.Generator, r_max: float = 10.0) -> np.ndarray:
    """Positions of ``n`` particles of a Plummer sphere of scale radius ``a`` about the origin.

    The enclosed mass fraction is ``r^3 / (r^2 + a^2)^{3/2}`` (Plummer 1911), inverted:
    ``r = a / sqrt(X^{-2/3} - 1)`` for X uniform in (0, 1), truncated at ``r_max a`` (the
    few beyond are redrawn); directions isotropic.
    """
    r = np.empty(0)
    x_max = r_max**3 / (r_max**2 + 1.0) ** 1.5
    while r.size < n:
        x = rng.uniform(0.0, x_max, n - r.size)
        x = x[x > 0.0]
        r = np.concatenate([r, a / np.sqrt(x ** (-2.0 / 3.0) - 1.0)])
    mu = rng.uniform(-1.0, 1.0, n)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    s = np.sqrt(1.0 - mu * mu)
    return r[:, None] * np.column_stack([s * np.cos(phi), s * np.sin(phi), mu])


def clustered(n: int, rng: np.random.Generator, box: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Three Plummer spheres of equal mass (total 1) whose central densities span 100:1.

    Scale radii 0.06, 0.028 and 0.013 box, truncated at 10 scale radii; positions wrapped
    into ``[0, box)^3``, so the set serves periodic boxes too.

    Returns
    -------
    pos : ndarray, shape (n, 3)
    mass : ndarray, shape (n,)
    """
    counts = np.full(3, n // 3)
    counts[: n - counts.sum()] += 1
    parts = [
        box * (c + plummer(k, a, rng)) for c, a, k in zip(_CENTRES, _RADII, counts, strict=True)
    ]
    pos = np.mod(np.concatenate(parts), box)
    pos[pos >= box] = 0.0  # mod can round up to box itself
    return pos, np.full(n, 1.0 / n)
