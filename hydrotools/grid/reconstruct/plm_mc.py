"""Piecewise-linear reconstruction with the monotonised-central limiter of the seed.

Seed, "Limiter" (van Leer 1977): with the centred difference dQ_l = (Q_{l+1} - Q_{l-1}) / 2,

    d_m Q_l = min(|dQ_l|, 2 |Q_l - Q_{l-1}|, 2 |Q_l - Q_{l+1}|) sgn(dQ_l)
              if (Q_{l+1} - Q_l)(Q_l - Q_{l-1}) > 0, else 0,

and the face values are Q_l -/+ d_m Q_l / 2.
"""

from __future__ import annotations

import math

import numba
import numpy as np

STENCIL = 1


@numba.njit(cache=True, error_model="numpy", inline="always")
def slope(q_m: float, q_0: float, q_p: float) -> float:
    """The seed's limited slope d_m Q_l from Q_{l-1}, Q_l, Q_{l+1}."""
    d_l = q_0 - q_m
    d_r = q_p - q_0
    if d_l * d_r <= 0.0:
        return 0.0
    d_c = 0.5 * (q_p - q_m)
    return math.copysign(min(abs(d_c), 2.0 * abs(d_l), 2.0 * abs(d_r)), d_c)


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
