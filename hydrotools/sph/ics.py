"""Initial conditions: lattices and the standard test problems."""

from __future__ import annotations

import numpy as np

from hydrotools.sph.forces import ENTROPY
from hydrotools.sph.integrate import Particles, SPHParams


def cubic_lattice(n: tuple[int, ...], lo: tuple[float, ...], hi: tuple[float, ...]) -> np.ndarray:
    """Cell-centred cubic lattice with n[d] points along each axis of [lo, hi), as (N, 3)."""
    axes = [lo[d] + (np.arange(n[d]) + 0.5) * (hi[d] - lo[d]) / n[d] for d in range(len(n))]
    grids = np.meshgrid(*axes, indexing="ij")
    pos = np.zeros((grids[0].size, 3))
    for d, g in enumerate(grids):
        pos[:, d] = g.ravel()
    return pos


def sod(
    n_left: int,
    params: SPHParams,
    rho_l: float = 1.0,
    p_l: float = 1.0,
    rho_r: float = 0.125,
    p_r: float = 0.1,
    n_cross: int = 0,
) -> Particles:
    """Periodic Sod tube in [0, 2] x box[1] x box[2]: left state in [0, 1), right in [1, 2).

    Equal-mass particles; the density ratio comes from the spacing (``n_left`` per unit length
    on the left, ``n_left (rho_r/rho_l)^(1/dim)`` on the right; ``n_cross`` particles across
    the transverse box on the left in 2-D/3-D). The periodic image of the interface sits at x = 0.
    """
    dim = params.dim
    ratio = (rho_r / rho_l) ** (1.0 / dim)
    n_right = round(n_left * ratio)
    if dim == 1:
        left = cubic_lattice((n_left,), (0.0,), (1.0,))
        right = cubic_lattice((n_right,), (1.0,), (2.0,))
    else:
        t = params.box[1:dim]
        nc_r = round(n_cross * ratio)
        left = cubic_lattice(
            (n_left, *([n_cross] * (dim - 1))), (0.0, *([0.0] * (dim - 1))), (1.0, *t)
        )
        right = cubic_lattice(
            (n_right, *([nc_r] * (dim - 1))), (1.0, *([0.0] * (dim - 1))), (2.0, *t)
        )
    pos = np.concatenate([left, right])
    vol = float(np.prod(params.box[:dim])) / 2.0  # each half
    m = rho_l * vol / len(left)
    n = len(pos)
    is_left = np.arange(n) < len(left)
    rho = np.where(is_left, rho_l, rho_r)
    P = np.where(is_left, p_l, p_r)
    thermal = (
        P / rho**params.gamma if params.formulation == ENTROPY else P / ((params.gamma - 1) * rho)
    )
    V = {1: 2.0, 2: np.pi, 3: 4 * np.pi / 3}[dim]
    H = (params.n_ngb * m / (V * rho)) ** (1.0 / dim)
    return Particles(pos, np.zeros((n, 3)), np.full(n, m), thermal, H, np.arange(1, n + 1))
