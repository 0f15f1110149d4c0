"""Piecewise-parabolic reconstruction (Colella & Woodward 1984, uniform mesh).

Face value between cells j and j+1 from the fourth-order interpolant with limited slopes
(CW84 eqs. 1.6 and 1.8, the latter the seed's limiter):

    a_{j+1/2} = (a_j + a_{j+1}) / 2 - (d_m a_{j+1} - d_m a_j) / 6,

then the monotonicity constraints of CW84 eq. 1.10: a cell that is a local extremum becomes
flat (a_L = a_R = a_j), and a parabola that would overshoot inside the cell has the far face
moved to a_L = 3 a_j - 2 a_R (or a_R = 3 a_j - 2 a_L). Only the reconstruction of CW84 is used
here; the time-centring comes from the MUSCL-Hancock predictor of the solver, not from CW84's
characteristic tracing.
"""

from __future__ import annotations

import numba
import numpy as np

from hydrotools.grid.reconstruct.plm import mc_slope

STENCIL = 2


@numba.njit(cache=True, error_model="numpy", inline="always")
def face(q_m: float, q_0: float, q_p: float, q_pp: float) -> float:
    """a_{j+1/2} from a_{j-1}, a_j, a_{j+1}, a_{j+2} (CW84 eq. 1.6 on a uniform mesh)."""
    return 0.5 * (q_0 + q_p) - (mc_slope(q_0, q_p, q_pp) - mc_slope(q_m, q_0, q_p)) / 6.0


@numba.njit(cache=True, error_model="numpy")
def reconstruct(w: np.ndarray, lo: int, hi: int, wm: np.ndarray, wp: np.ndarray) -> None:
    """Face values of cells ``lo..hi-1`` of a row of primitives ``w`` (nvar, n).

    ``wm[:, i]`` on the left face of cell i, ``wp[:, i]`` on its right face; reads cells
    lo-2..hi+1.
    """
    for k in range(w.shape[0]):
        for i in range(lo, hi):
            a = w[k, i]
            a_l = face(w[k, i - 2], w[k, i - 1], a, w[k, i + 1])
            a_r = face(w[k, i - 1], a, w[k, i + 1], w[k, i + 2])
            if (a_r - a) * (a - a_l) <= 0.0:  # local extremum: flat (CW84 eq. 1.10)
                a_l = a
                a_r = a
            else:
                d = a_r - a_l
                m = a - 0.5 * (a_l + a_r)
                if d * m > d * d / 6.0:
                    a_l = 3.0 * a - 2.0 * a_r
                elif -d * d / 6.0 > d * m:
                    a_r = 3.0 * a - 2.0 * a_l
            wm[k, i] = a_l
            wp[k, i] = a_r
