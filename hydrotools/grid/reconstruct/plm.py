"""Piecewise-linear reconstruction (PLM), the limited slope chosen by name.

The face values of cell l are Q_l -/+ d_m Q_l / 2, with the limited slope d_m Q_l computed
from the one-sided differences a = Q_l - Q_{l-1}, b = Q_{l+1} - Q_l and 0 at extrema
(a b <= 0) by one of

- ``mc``, the monotonised-central limiter of the seed, "Limiter" (van Leer 1977): with the
  centred difference dQ_l = (Q_{l+1} - Q_{l-1}) / 2,
  d_m Q_l = min(|dQ_l|, 2 |a|, 2 |b|) sgn(dQ_l);
- ``minmod`` (Roe 1986): the smaller one-sided difference, minmod(a, b);
- ``vanleer``, van Leer's harmonic limiter (van Leer 1974): 2 a b / (a + b).

The limiter is an integer code (:data:`LIMITERS`) of the one kernel rather than a function
argument: numba caches a kernel to disk only when its arguments are plain values. The kernel
is inlined into the row dispatch (:mod:`hydrotools.grid.kernels`), whose branches pass the
code as a constant, so each branch compiles to the loop of its own slope, as fast as one
module per limiter (``benchmarks/bench_grid.py``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

#: cells either side of a cell that its face values read
STENCIL = 1

MC = 0
MINMOD = 1
VANLEER = 2
#: limiter name -> code of :func:`reconstruct`
LIMITERS = {"mc": MC, "minmod": MINMOD, "vanleer": VANLEER}


@numba.njit(cache=True, error_model="numpy", inline="always")
def mc_slope(q_m: float, q_0: float, q_p: float) -> float:
    """The seed's monotonised-central slope d_m Q_l from Q_{l-1}, Q_l, Q_{l+1}."""
    d_l = q_0 - q_m
    d_r = q_p - q_0
    if d_l * d_r <= 0.0:
        return 0.0
    d_c = 0.5 * (q_p - q_m)
    return math.copysign(min(abs(d_c), 2.0 * abs(d_l), 2.0 * abs(d_r)), d_c)


@numba.njit(cache=True, error_model="numpy", inline="always")
def minmod_slope(q_m: float, q_0: float, q_p: float) -> float:
    """minmod(Q_l - Q_{l-1}, Q_{l+1} - Q_l)."""
    d_l = q_0 - q_m
    d_r = q_p - q_0
    if d_l * d_r <= 0.0:
        return 0.0
    return math.copysign(min(abs(d_l), abs(d_r)), d_l)


@numba.njit(cache=True, error_model="numpy", inline="always")
def vanleer_slope(q_m: float, q_0: float, q_p: float) -> float:
    """The harmonic mean 2 a b / (a + b) of the one-sided differences (0 at extrema)."""
    a = q_0 - q_m
    b = q_p - q_0
    if a * b <= 0.0:
        return 0.0
    return 2.0 * a * b / (a + b)


@numba.njit(cache=True, error_model="numpy", inline="always")
def slope(limiter: int, q_m: float, q_0: float, q_p: float) -> float:
    """The limited slope d_m Q_l of limiter code ``limiter`` (:data:`LIMITERS`)."""
    if limiter == MC:
        return mc_slope(q_m, q_0, q_p)
    if limiter == MINMOD:
        return minmod_slope(q_m, q_0, q_p)
    return vanleer_slope(q_m, q_0, q_p)


@numba.njit(cache=True, error_model="numpy", inline="always")
def reconstruct(
    w: np.ndarray, lo: int, hi: int, wm: np.ndarray, wp: np.ndarray, limiter: int
) -> None:
    """Face values of cells ``lo..hi-1`` of a row of primitives ``w`` (nvar, n).

    ``wm[:, i]`` on the left face of cell i, ``wp[:, i]`` on its right face; reads cells
    lo-1..hi. ``limiter`` is a code of :data:`LIMITERS`.
    """
    for k in range(w.shape[0]):
        for i in range(lo, hi):
            d = slope(limiter, w[k, i - 1], w[k, i], w[k, i + 1])
            wm[k, i] = w[k, i] - 0.5 * d
            wp[k, i] = w[k, i] + 0.5 * d
