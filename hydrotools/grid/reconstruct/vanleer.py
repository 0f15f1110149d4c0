"""Piecewise-linear reconstruction with van Leer's harmonic limiter (van Leer 1974).

d_m Q_l = 2 a b / (a + b) for a = Q_l - Q_{l-1}, b = Q_{l+1} - Q_l when a b > 0, else 0;
the face values are Q_l -/+ d_m Q_l / 2.
"""

from __future__ import annotations

import numba
import numpy as np

STENCIL = 1


@numba.njit(cache=True, error_model="numpy", inline="always")
def slope(q_m: float, q_0: float, q_p: float) -> float:
    """The harmonic mean 2 a b / (a + b) of the one-sided differences (0 at extrema)."""
    a = q_0 - q_m
    b = q_p - q_0
    if a * b <= 0.0:
        return 0.0
    return 2.0 * a * b / (a + b)


@numba.njit(cache=True, error_model="numpy")
def reconstruct(w: np.ndarray, lo: int, hi: int, wm: np.ndarray, wp: np.ndarray) -> None:
    """Face values of cells ``lo..hi-1`` of a row of primitives ``w`` (nvar, n).

    ``wm[:, i]`` on the left face of cell i, ``wp[:, i]`` on its right face; reads cells
    lo-1..hi.
    """
    for k in range(w.shape[0]):
        for i in range(lo, hi):
            d = slope(w[k, i - 1], w[k, i], w[k, i + 1])
            wm[k, i] = w[k, i] - 0.5 * d
            wp[k, i] = w[k, i] + 0.5 * d
