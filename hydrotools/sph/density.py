"""Densities and smoothing lengths: rho_i = sum_j m_j W(r_ij, H_i) with the fixed-mass
constraint of the seed's "Entropy formulation and Lagrangian constraints" section,

    V_d H_i^d rho_i = N_ngb m_i,     V_1 = 2, V_2 = pi, V_3 = 4 pi / 3,

(Springel & Hernquist 2002; GADGET-2), solved per particle by Newton-Raphson on
g(H) = V_d H^d rho(H) - N_ngb m_i, safeguarded by bisection (g increases with H, so the root
is unique and the bracket only shrinks). With the converged H the same gather gives the
grad-h factor

    f_i = (1 + H_i / (d rho_i) d rho_i / d H_i)^(-1)

(the seed's f_i with h -> H in d dimensions), the velocity divergence and curl used by the
Balsara switch, (div v)_i = -(1/rho_i) sum_j m_j v_ij . grad_i W_ij(H_i) and
(curl v)_i = -(1/rho_i) sum_j m_j v_ij x grad_i W_ij(H_i), and the neighbour count.
"""

import numba
import numpy as np

from hydrotools.errors import ConvergenceError
from hydrotools.sph.kernels import VOLUME, kernel_values
from hydrotools.sph.neighbours import CellGrid, neighbour_cells, separation

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

#: relative tolerance on H (SWIFT uses 1e-4): the constraint then holds to ~3e-6 in mass
H_RTOL = 1e-6
MAX_ITER = 100
# status codes
OK, TOO_LARGE, NOT_CONVERGED = 0, 1, 2


@numba.njit(inline="always", **_JIT)
def _gather(i, H, pos, vel, mass, kernel, dim, lo, cell_len, ncell, length, periodic, order, start):
    """Sums over the neighbours within H of particle i: rho, d rho/dH, the div v and curl v
    sums (before the 1/rho factor) and the neighbour count."""
    cells = neighbour_cells(pos[i], H, lo, cell_len, ncell, periodic)
    H2 = H * H
    rho = 0.0
    drho = 0.0
    dv = 0.0
    cx = 0.0
    cy = 0.0
    cz = 0.0
    k = 0
    for c in cells:
        for s in range(start[c], start[c + 1]):
            j = order[s]
            dx, dy, dz, r2 = separation(pos[i], pos[j], length, periodic)
            if r2 < H2:
                rr = np.sqrt(r2)
                W, dWdr, dWdH = kernel_values(kernel, dim, rr, H)
                rho += mass[j] * W
                drho += mass[j] * dWdH
                k += 1
                if rr > 0.0:
                    gfac = mass[j] * dWdr / rr  # grad_i W = dWdr * (x_i - x_j) / r
                    vx = vel[i, 0] - vel[j, 0]
                    vy = vel[i, 1] - vel[j, 1]
                    vz = vel[i, 2] - vel[j, 2]
                    dv += gfac * (vx * dx + vy * dy + vz * dz)
                    cx += gfac * (vy * dz - vz * dy)
                    cy += gfac * (vz * dx - vx * dz)
                    cz += gfac * (vx * dy - vy * dx)
    return rho, drho, dv, cx, cy, cz, k


@numba.njit(parallel=True, **_JIT)
def density_loop(
    pos,
    vel,
    mass,
    H,
    n_ngb,
    kernel,
    dim,
    lo,
    cell_len,
    ncell,
    length,
    periodic,
    order,
    start,
    H_max,
    rho,
    f_grad,
    div_v,
    curl_v,
    n_found,
    status,
):
    """Solve the smoothing-length constraint for every particle (in parallel).

    ``H`` is both the starting guess and the result. Every Newton iteration gathers all the
    sums, so the one at the accepted H is also the final one (no extra pass). A particle whose
    H would exceed ``H_max`` (half a periodic box) stops with status TOO_LARGE;
    NOT_CONVERGED after ``MAX_ITER`` iterations.
    """
    V = VOLUME[dim - 1]
    for i in numba.prange(pos.shape[0]):
        target = n_ngb * mass[i]
        h = H[i]
        lo_h = 0.0
        hi_h = np.inf
        st = NOT_CONVERGED
        r = dr = dv = cx = cy = cz = 0.0
        k = 0
        for _ in range(MAX_ITER):
            r, dr, dv, cx, cy, cz, k = _gather(
                i,
                h,
                pos,
                vel,
                mass,
                kernel,
                dim,
                lo,
                cell_len,
                ncell,
                length,
                periodic,
                order,
                start,
            )
            g = V * h**dim * r - target
            dg = V * (dim * h ** (dim - 1) * r + h**dim * dr)
            if g < 0.0:
                lo_h = h
            else:
                hi_h = h
            h_new = h - g / dg if dg > 0.0 else 2.0 * h
            if abs(h_new - h) <= H_RTOL * h:
                st = OK  # accept h: the sums above were gathered at it
                break
            if not (lo_h < h_new < hi_h):
                h_new = 1.26 * h if hi_h == np.inf else 0.5 * (lo_h + hi_h)
            if h_new > H_max:
                if h >= H_max:  # even half the box holds too little mass
                    st = TOO_LARGE
                    break
                h_new = H_max
            h = h_new
        H[i] = h
        status[i] = st
        if st != OK:
            continue
        rho[i] = r
        f_grad[i] = 1.0 / (1.0 + h * dr / (dim * r))
        div_v[i] = -dv / r
        curl_v[i] = np.sqrt(cx * cx + cy * cy + cz * cz) / r
        n_found[i] = k


def cell_size_for(H: np.ndarray) -> float:
    """Cell side for a set of smoothing lengths: the 99th percentile, so that cells fit the
    bulk and the rare large-H particles visit more cells instead of enlarging all of them."""
    return float(np.quantile(H, 0.99))


def compute_density(
    pos: np.ndarray,
    vel: np.ndarray,
    mass: np.ndarray,
    H: np.ndarray,
    n_ngb: float,
    kernel: int,
    dim: int,
    lo: np.ndarray,
    length: np.ndarray,
    periodic: bool,
) -> dict[str, np.ndarray]:
    """Densities, smoothing lengths and grad-h factors of all particles.

    Parameters
    ----------
    pos, vel : numpy.ndarray, shape (N, 3)
    mass : numpy.ndarray, shape (N,)
    H : numpy.ndarray, shape (N,)
        Starting support radii (e.g. the previous step's); not modified.
    n_ngb : float
        N_ngb of the constraint V_d H^d rho = N_ngb m.
    kernel, dim : int
    lo, length : numpy.ndarray, shape (3,)
        Box origin and size.
    periodic : bool

    Returns
    -------
    dict
        ``H``, ``rho``, ``f_grad``, ``div_v``, ``curl_v`` (float arrays) and ``n_ngb`` (int).

    Raises
    ------
    ConvergenceError
        If some H does not converge, or needs more than half a periodic box.
    """
    n = pos.shape[0]
    H = np.array(H, dtype=np.float64)
    rho, f, div, curl = (np.zeros(n) for _ in range(4))
    n_found = np.zeros(n, dtype=np.int64)
    status = np.zeros(n, dtype=np.int64)
    half_box = 0.5 * float(np.min(length[:dim])) * (1 - 1e-12) if periodic else np.inf
    grid = CellGrid(pos, dim, lo, length, periodic, min(cell_size_for(H), half_box))
    density_loop(
        pos,
        vel,
        mass,
        H,
        n_ngb,
        kernel,
        dim,
        grid.lo,
        grid.cell_len,
        grid.ncell,
        grid.length,
        grid.periodic,
        grid.order,
        grid.cell_start,
        half_box,
        rho,
        f,
        div,
        curl,
        n_found,
        status,
    )
    if np.any(status == TOO_LARGE):
        k = int(np.argmax(status == TOO_LARGE))
        raise ConvergenceError(
            f"particle {k} needs a smoothing length above half the periodic box "
            f"({half_box:.6g}); use more particles or fewer neighbours"
        )
    if np.any(status == NOT_CONVERGED):
        k = int(np.argmax(status == NOT_CONVERGED))
        raise ConvergenceError(f"smoothing length of particle {k} did not converge (H = {H[k]!r})")
    return {"H": H, "rho": rho, "f_grad": f, "div_v": div, "curl_v": curl, "n_ngb": n_found}
