"""Cell-linked lists for neighbour search in periodic and open boxes, 1-3 D (numba).

Positions are always stored as (N, 3) arrays; in 1-D and 2-D the unused coordinates are zero
and those axes get a single cell, so one code path serves every dimension. Particles are
counting-sorted by cell (``order``, ``cell_start``); a query of radius R visits the cells
within R (the 3^d around its own when R is at most a cell), so cells can be sized by the
typical smoothing length and the few particles with a much larger one still find all their
neighbours. Periodic separations use the minimum image, which needs every search
radius below half the box; along an axis with fewer than three cells the particles share one
cell (the minimum image then covers the wrap).
"""

import numba
import numpy as np

_JIT = {"cache": True, "nogil": True}


class CellGrid:
    """Particles binned into cubic cells of side >= ``cell_size``.

    Parameters
    ----------
    pos : numpy.ndarray, shape (N, 3)
    dim : int
        1, 2 or 3 (axes beyond ``dim`` must hold zeros).
    lo, length : numpy.ndarray, shape (3,)
        Box origin and size; for open boxes, anything enclosing the particles.
    periodic : bool
    cell_size : float
        Target cell side (a typical search radius; larger radii visit more cells).
    """

    def __init__(
        self,
        pos: np.ndarray,
        dim: int,
        lo: np.ndarray,
        length: np.ndarray,
        periodic: bool,
        cell_size: float,
    ):
        ncell = np.ones(3, dtype=np.int64)
        for d in range(dim):
            n = int(length[d] // cell_size)
            ncell[d] = n if n >= 3 else 1
        self.ncell = ncell
        self.cell_len = np.where(ncell > 1, length / ncell, length)
        self.cell_size = float(cell_size)
        self.lo = np.asarray(lo, dtype=np.float64)
        self.length = np.asarray(length, dtype=np.float64)
        self.periodic = bool(periodic)
        self.dim = dim
        self.order, self.cell_start = _bin(pos, self.lo, self.cell_len, ncell)


@numba.njit(inline="always", **_JIT)
def _cell_of(x, lo, cell_len, ncell):
    """Flat index of the cell holding position x (clamped into the grid)."""
    c = 0
    for d in range(3):
        k = min(max(int((x[d] - lo[d]) / cell_len[d]), 0), ncell[d] - 1)
        c = c * ncell[d] + k
    return c


@numba.njit(**_JIT)
def _bin(pos, lo, cell_len, ncell):
    n = pos.shape[0]
    total = ncell[0] * ncell[1] * ncell[2]
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        cell[i] = _cell_of(pos[i], lo, cell_len, ncell)
        count[cell[i] + 1] += 1
    for c in range(total):
        count[c + 1] += count[c]
    start = count.copy()
    order = np.empty(n, dtype=np.int64)
    fill = count[:-1].copy()
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start


@numba.njit(inline="always", **_JIT)
def separation(xi, xj, length, periodic):
    """x_i - x_j (minimum image when periodic) and its squared norm."""
    dx = xi[0] - xj[0]
    dy = xi[1] - xj[1]
    dz = xi[2] - xj[2]
    if periodic:  # positions lie in the box, so one shift at most per axis
        if dx > 0.5 * length[0]:
            dx -= length[0]
        elif dx < -0.5 * length[0]:
            dx += length[0]
        if dy > 0.5 * length[1]:
            dy -= length[1]
        elif dy < -0.5 * length[1]:
            dy += length[1]
        if dz > 0.5 * length[2]:
            dz -= length[2]
        elif dz < -0.5 * length[2]:
            dz += length[2]
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


@numba.njit(inline="always", **_JIT)
def _axis_range(x, lo, cell_len, n, radius, periodic):
    """First cell and number of cells along one axis covering [x - radius, x + radius]."""
    if n == 1:
        return 0, 1
    first = int(np.floor((x - radius - lo) / cell_len))
    last = int(np.floor((x + radius - lo) / cell_len))
    if periodic:
        return first, min(last - first + 1, n)
    first = max(first, 0)
    last = min(last, n - 1)
    return first, max(last - first + 1, 0)


@numba.njit(inline="always", **_JIT)
def neighbour_cells(x, radius, lo, cell_len, ncell, periodic):
    """Indices of every cell within ``radius`` of ``x`` (3^d cells when radius <= cell size).

    With periodic wrapping each cell appears once even when the radius spans the whole axis.
    """
    a0, na = _axis_range(x[0], lo[0], cell_len[0], ncell[0], radius, periodic)
    b0, nb = _axis_range(x[1], lo[1], cell_len[1], ncell[1], radius, periodic)
    e0, ne = _axis_range(x[2], lo[2], cell_len[2], ncell[2], radius, periodic)
    out = np.empty(na * nb * ne, dtype=np.int64)
    m = 0
    for a in range(a0, a0 + na):
        ia = a % ncell[0]
        for b in range(b0, b0 + nb):
            ib = b % ncell[1]
            for e in range(e0, e0 + ne):
                out[m] = (ia * ncell[1] + ib) * ncell[2] + e % ncell[2]
                m += 1
    return out


@numba.njit(inline="always", **_JIT)
def neighbour_ranges(x, radius, lo, cell_len, ncell, periodic, start):
    """The particles of every cell within ``radius`` of ``x`` as ranges of the cell order.

    Cells adjacent along the last axis are adjacent in the counting sort, so the cells of one
    row are one range of ``order`` (two where a periodic row wraps). Returns ``(ranges,
    count)``: an (K, 2) array of [begin, end) positions in ``order`` and the number of
    particles they hold.
    """
    a0, na = _axis_range(x[0], lo[0], cell_len[0], ncell[0], radius, periodic)
    b0, nb = _axis_range(x[1], lo[1], cell_len[1], ncell[1], radius, periodic)
    e0, ne = _axis_range(x[2], lo[2], cell_len[2], ncell[2], radius, periodic)
    nz = ncell[2]
    e_first = e0 % nz
    wrap = e_first + ne > nz
    out = np.empty((na * nb * (2 if wrap else 1), 2), dtype=np.int64)
    m = 0
    count = 0
    for a in range(a0, a0 + na):
        ia = a % ncell[0]
        for b in range(b0, b0 + nb):
            row = (ia * ncell[1] + b % ncell[1]) * nz
            if wrap:
                out[m, 0] = start[row + e_first]
                out[m, 1] = start[row + nz]
                out[m + 1, 0] = start[row]
                out[m + 1, 1] = start[row + e_first + ne - nz]
                m += 2
            else:
                out[m, 0] = start[row + e_first]
                out[m, 1] = start[row + e_first + ne]
                m += 1
    for k in range(m):
        count += out[k, 1] - out[k, 0]
    return out, count


@numba.njit(parallel=True, **_JIT)
def count_neighbours(pos, radius, lo, cell_len, ncell, length, periodic, order, start, out):
    """Number of particles j (including i) with |x_i - x_j| < radius[i] (for tests)."""
    for i in numba.prange(pos.shape[0]):
        cells = neighbour_cells(pos[i], radius[i], lo, cell_len, ncell, periodic)
        r2max = radius[i] * radius[i]
        k = 0
        for c in cells:
            for s in range(start[c], start[c + 1]):
                j = order[s]
                _, _, _, r2 = separation(pos[i], pos[j], length, periodic)
                if r2 < r2max:
                    k += 1
        out[i] = k
