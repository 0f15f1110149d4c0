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

from typing import NamedTuple

import numba
import numpy as np

from hydrotools.errors import ConvergenceError
from hydrotools.sph.kernels import VOLUME, sigma, w_dw
from hydrotools.sph.neighbours import ROWS, CellGrid, gather, neighbour_ranges

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

#: relative tolerance on H (SWIFT uses 1e-4): the constraint then holds to ~3e-6 in mass
H_RTOL = 1e-6
MAX_ITER = 100
# status codes
OK, TOO_LARGE, NOT_CONVERGED = 0, 1, 2


#: particles per parallel task; each task owns one candidate buffer
CHUNK = 64
#: candidates are gathered once within SEARCH_MARGIN x H; the Newton iterations sum over that
#: list, and only an H beyond it triggers a new gather
SEARCH_MARGIN = 1.05


@numba.njit(inline="always", **_JIT)
def _mass_sums(h, m, cm, cr, kernel, dim):
    """rho(h) = sum_j m_j W(r_ij, h) and d rho/dh over the candidates (masses ``cm``,
    distances ``cr``; W vanishes beyond h)."""
    inv = 1.0 / h
    s_w = 0.0
    s_h = 0.0
    for k in range(m):
        q = cr[k] * inv
        w, dw = w_dw(kernel, dim, q)
        mj = cm[k]
        s_w += mj * w
        s_h += mj * (dim * w + q * dw)
    norm = sigma(kernel, dim) * inv**dim
    return norm * s_w, -norm * inv * s_h


class DensityPart(NamedTuple):
    """The particle fields of the density loop: ``pos``, ``vel`` (N, 3); ``mass`` (the
    constraint's m_i), ``m_src`` (the masses in the sums, zero for decoupled winds) and ``H``
    (the starting guess, overwritten by the result), (N,)."""

    pos: np.ndarray
    vel: np.ndarray
    mass: np.ndarray
    m_src: np.ndarray
    H: np.ndarray


class DensityConstants(NamedTuple):
    """``kernel`` and ``dim`` codes, ``n_ngb`` of the constraint and the largest H allowed
    (``H_max``: half a periodic box)."""

    kernel: int
    dim: int
    n_ngb: float
    H_max: float


class DensityOut(NamedTuple):
    """What the density loop writes per particle (N,): ``rho``, ``f_grad``, ``div_v``,
    ``curl_v`` (float), ``n_found`` (neighbours within H) and ``status`` (int)."""

    rho: np.ndarray
    f_grad: np.ndarray
    div_v: np.ndarray
    curl_v: np.ndarray
    n_found: np.ndarray
    status: np.ndarray


@numba.njit(parallel=True, **_JIT)
def density_loop(cells, part, const, targets, out):
    """Solve the smoothing-length constraint V_d H_i^d rho_i = N_ngb m_i for the particles
    ``targets`` (indices; in parallel), the sums taken over all neighbours of mass
    ``part.m_src`` in the grid ``cells`` (:class:`~hydrotools.sph.neighbours.Cells`);
    ``part``: :class:`DensityPart`, ``const``: :class:`DensityConstants`, ``out``:
    :class:`DensityOut`.

    ``part.H`` is both the starting guess and the result. The neighbours within SEARCH_MARGIN
    x H are gathered once into a per-task buffer and every Newton iteration sums over it, so
    the cell search runs once per particle unless H grows past the gathered radius. A particle
    whose H would exceed ``const.H_max`` (half a periodic box) stops with status TOO_LARGE;
    NOT_CONVERGED after ``MAX_ITER`` iterations.
    """
    pos, vel, mass, m_src, H = part
    kernel, dim, n_ngb, H_max = const
    rho, f_grad, div_v, curl_v, n_found, status = out
    cell_pos, order, start, lo, cell_len, ncell, length, periodic = cells
    V = VOLUME[dim - 1]
    n = targets.size
    for chunk in numba.prange((n + CHUNK - 1) // CHUNK):
        cj = np.empty(512, dtype=np.int64)
        cr = np.empty(512)
        cm = np.empty(512)
        sep = np.empty((512, 3))
        rows = np.empty((ROWS, 2), dtype=np.int64)
        shifts = np.empty((ROWS, 3))
        for t in range(chunk * CHUNK, min(n, (chunk + 1) * CHUNK)):
            i = targets[t]
            xi = (pos[i, 0], pos[i, 1], pos[i, 2])  # a tuple: no shared reference count
            target = n_ngb * mass[i]
            h = H[i]
            lo_h = 0.0
            hi_h = np.inf
            st = NOT_CONVERGED
            R = 0.0  # radius of the gathered candidates
            m = 0
            r = dr = 0.0
            for _ in range(MAX_ITER):
                if h > R:
                    R = min(SEARCH_MARGIN * h, max(H_max, h))
                    rows, shifts, k_rows, need, exact = neighbour_ranges(
                        xi, R, lo, cell_len, ncell, length, periodic, start, rows, shifts
                    )
                    if need > cj.shape[0]:
                        cj = np.empty(2 * need, dtype=np.int64)
                        cr = np.empty(2 * need)
                        cm = np.empty(2 * need)
                        sep = np.empty((2 * need, 3))
                    m = gather(
                        xi, R, rows, shifts, k_rows, exact, cell_pos, order, length, cj, cr, sep
                    )
                    for k in range(m):  # distances, and the masses side by side for the sums
                        cr[k] = np.sqrt(cr[k])
                        cm[k] = m_src[cj[k]]
                r, dr = _mass_sums(h, m, cm, cr, kernel, dim)
                g = V * h**dim * r - target
                dg = V * (dim * h ** (dim - 1) * r + h**dim * dr)
                if g < 0.0:
                    lo_h = h
                else:
                    hi_h = h
                h_new = h - g / dg if dg > 0.0 else 2.0 * h
                if abs(h_new - h) <= H_RTOL * h:
                    st = OK  # accept h: the sums above were taken at it
                    break
                if not (lo_h < h_new < hi_h):
                    h_new = 1.26 * h if hi_h == np.inf else 0.5 * (lo_h + hi_h)
                if h_new > H_max:
                    if h >= H_max:  # even half the box holds too little mass
                        # a decoupled wind (no source mass) may sit where the coupled gas
                        # is thin: it keeps half the box and the density found there
                        st = OK if m_src[i] == 0.0 else TOO_LARGE
                        break
                    h_new = H_max
                h = h_new
            H[i] = h
            status[i] = st
            if st != OK:
                continue
            # velocity divergence and curl at the accepted h, without a branch: w'(q) is
            # exactly zero at q = 0 and beyond q = 1, so those candidates add zeros
            inv = 1.0 / h
            dv = cx = cy = cz = 0.0
            k_in = 0
            for k in range(m):
                rr = cr[k]
                k_in += rr < h
                _, dw = w_dw(kernel, dim, rr * inv)
                j = cj[k]
                gfac = cm[k] * dw / max(rr, 1e-300)  # grad_i W = dW/dr (x_i - x_j) / r
                vx = vel[i, 0] - vel[j, 0]
                vy = vel[i, 1] - vel[j, 1]
                vz = vel[i, 2] - vel[j, 2]
                dx = sep[k, 0]
                dy = sep[k, 1]
                dz = sep[k, 2]
                dv += gfac * (vx * dx + vy * dy + vz * dz)
                cx += gfac * (vy * dz - vz * dy)
                cy += gfac * (vz * dx - vx * dz)
                cz += gfac * (vx * dy - vy * dx)
            dnorm = sigma(kernel, dim) * inv ** (dim + 1)  # dW/dr = dnorm w'(q)
            rho[i] = r
            f_grad[i] = 1.0 / (1.0 + h * dr / (dim * r))
            div_v[i] = -dnorm * dv / r
            curl_v[i] = dnorm * np.sqrt(cx * cx + cy * cy + cz * cz) / r
            n_found[i] = k_in


def large_H(H: np.ndarray) -> float:
    """The 99th percentile of the support radii (of every k-th particle, k such that at most
    65,536 are sorted: the value only sizes cells and sets which H take the coarse grid, so
    it need not be exact): cells are sized from it, and the rare particles above it are
    searched through a coarser grid in the force loop."""
    return float(np.quantile(H[:: max(1, -(-H.size // 65536))], 0.99))


def cell_size_for(H: np.ndarray) -> float:
    """Cell side for a set of support radii: half of :func:`large_H`. A search then visits
    5^d cells (fewer candidates than 3^d cells of side H); on the 64^3 benchmark box this is
    ~15% faster than cells of side H, and smaller cells gain nothing more."""
    return 0.5 * large_H(H)


def density_grid(
    pos: np.ndarray,
    H: np.ndarray,
    dim: int,
    lo: np.ndarray,
    length: np.ndarray,
    periodic: bool,
) -> CellGrid:
    """The cells a density solve of the support radii ``H`` (N,) searches: of side
    :func:`cell_size_for`, at most half a periodic box."""
    half = 0.5 * float(np.min(length[:dim])) * (1 - 1e-12) if periodic else np.inf
    return CellGrid(pos, dim, lo, length, periodic, min(cell_size_for(H), half))


def compute_density(
    pos: np.ndarray,
    vel: np.ndarray,
    mass: np.ndarray,
    H: np.ndarray,
    n_ngb: float,
    kernel: int,
    grid: CellGrid,
    source_mass: np.ndarray | None = None,
    targets: np.ndarray | None = None,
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
    kernel : int
    grid : CellGrid
        The cells of ``pos`` to search (e.g. :func:`density_grid`); its box and dimension are
        the solve's.
    source_mass : numpy.ndarray, shape (N,), optional
        The masses in the sums (default ``mass``): zero for particles that must not count as
        neighbours (decoupled winds), which still get a density of the gas around them from
        the constraint with their own ``mass``.
    targets : numpy.ndarray of int, optional
        Only these particles are solved for (default: all); the others keep the ``H`` given
        and get zeros (individual time steps: the active particles).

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
    dim, length = grid.dim, grid.length
    H = np.array(H, dtype=np.float64)
    out = DensityOut(
        *(np.zeros(n) for _ in range(4)), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    )
    half_box = 0.5 * float(np.min(length[:dim])) * (1 - 1e-12) if grid.periodic else np.inf
    density_loop(
        grid.cells(pos),
        DensityPart(pos, vel, mass, mass if source_mass is None else source_mass, H),
        DensityConstants(kernel, dim, n_ngb, half_box),
        np.arange(n) if targets is None else np.asarray(targets, dtype=np.int64),
        out,
    )
    status = out.status
    if np.any(status == TOO_LARGE):
        k = int(np.argmax(status == TOO_LARGE))
        raise ConvergenceError(
            f"particle {k} needs a smoothing length above half the periodic box "
            f"({half_box:.6g}); use more particles or fewer neighbours"
        )
    if np.any(status == NOT_CONVERGED):
        k = int(np.argmax(status == NOT_CONVERGED))
        raise ConvergenceError(f"smoothing length of particle {k} did not converge (H = {H[k]!r})")
    return {
        "H": H,
        "rho": out.rho,
        "f_grad": out.f_grad,
        "div_v": out.div_v,
        "curl_v": out.curl_v,
        "n_ngb": out.n_found,
    }
