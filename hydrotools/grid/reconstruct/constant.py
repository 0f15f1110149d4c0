"""Piecewise-constant reconstruction: the cell average on both faces (Godunov 1959).

With it the update of the seed, q^{n+1} = q^n - dt/dx (F_{l+1/2} - F_{l-1/2}), is Godunov's
first-order method ("N shocks per cell").
"""

from __future__ import annotations

import numba
import numpy as np

#: cells either side of a cell that its face values read
STENCIL = 0


@numba.njit(cache=True, error_model="numpy")
def reconstruct(w: np.ndarray, lo: int, hi: int, wm: np.ndarray, wp: np.ndarray) -> None:
    """Face values of cells ``lo..hi-1`` of a row of primitives ``w`` (nvar, n).

    ``wm[:, i]`` is the value on the left face x_{i-1/2} of cell i, ``wp[:, i]`` on its right
    face x_{i+1/2}: here both are w[:, i].
    """
    for k in range(w.shape[0]):
        for i in range(lo, hi):
            wm[k, i] = w[k, i]
            wp[k, i] = w[k, i]
