"""Cell-linked lists for neighbour search in periodic and open boxes, 1-3 D (numba).

Positions are always stored as (N, 3) arrays; in 1-D and 2-D the unused coordinates are zero
and those axes get a single cell, so one code path serves every dimension. Particles are
counting-sorted by cell (``order``, ``cell_start``); a query of radius R visits the cells
within R, row by row (:func:`neighbour_ranges`: each row of cells along the last axis is one
contiguous range of the sort, cut to the cells the sphere reaches), so cells can be sized by
the typical smoothing length and the few particles with a much larger one still find all
their neighbours. Periodic separations come from each range's image shift, or from the
minimum image where a search spans a whole axis; both need every search radius below half
the box. Along an axis with fewer than three cells the particles share one cell.
"""

from typing import NamedTuple

import numba
import numpy as np

_JIT = {"cache": True, "nogil": True}


class Cells(NamedTuple):
    """A cell grid's arrays as the numba loops take them (:meth:`CellGrid.cells`).

    ``pos`` (M, 3): the positions in the cells' order; ``order`` (M,): their particle indices;
    ``start`` (C + 1,): where each cell's run of ``order`` begins; ``lo``, ``cell_len``,
    ``ncell``, ``length`` (3,): origin, cell side, cells and length per axis.
    """

    pos: np.ndarray
    order: np.ndarray
    start: np.ndarray
    lo: np.ndarray
    cell_len: np.ndarray
    ncell: np.ndarray
    length: np.ndarray
    periodic: bool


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
        self.lo = np.asarray(lo, dtype=np.float64)
        self.length = np.asarray(length, dtype=np.float64)
        self.periodic = bool(periodic)
        self.dim = dim
        self.order, self.cell_start = _bin(pos, self.lo, self.cell_len, ncell)
        #: whether the particles are stored in cell order (``order`` is 0, 1, ..., N-1)
        self.sorted = False

    def cell_positions(self, pos: np.ndarray) -> np.ndarray:
        """The positions (N, 3) in the order of the cells (``pos`` itself when sorted)."""
        return pos if self.sorted else pos[self.order]

    def cells(self, pos: np.ndarray, order: np.ndarray | None = None) -> Cells:
        """The :class:`Cells` of this grid for the positions ``pos`` (N, 3) it was built from;
        ``order``: the particle indices of the cells' order when they are not those of
        ``pos`` (a grid of a subset: ``pos[order]`` are then the positions in cell order)."""
        if order is None:
            order, cell_pos = self.order, self.cell_positions(pos)
        else:
            cell_pos = pos[order]
        return Cells(
            cell_pos,
            order,
            self.cell_start,
            self.lo,
            self.cell_len,
            self.ncell,
            self.length,
            self.periodic,
        )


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
def _nearest_image(d, L):
    """The periodic image of a coordinate difference d (|d| < L) nearest to zero."""
    if d > 0.5 * L:
        return d - L
    if d < -0.5 * L:
        return d + L
    return d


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


#: rows in a fresh range buffer (enough for a search across 8 x 8 cells)
ROWS = 128


@numba.njit(inline="always", **_JIT)
def _gap(x, lo, cell_len, k):
    """Distance from x to the interval of (unwrapped) cell k along one axis (0 inside)."""
    left = lo + k * cell_len
    return max(left - x, x - (left + cell_len), 0.0)


@numba.njit(inline="always", **_JIT)
def _fill_ranges(x, radius, lo, cell_len, ncell, length, periodic, start, rows, shifts):
    """The particles of the cells within ``radius`` of ``x`` as ranges of the cell order.

    Cells adjacent along the last axis are adjacent in the counting sort, so the cells of one
    row (fixed first two cell indices) are one range of ``order``, two where a periodic row
    wraps. Each row is cut to the cells that the sphere of ``radius`` reaches, and rows it
    misses are left out: a search of 1.05 H through cells of side H/2 then visits ~150
    particles instead of the ~210 of the full 5^3 cells. Fills ``rows[:K]`` with the [begin,
    end) positions of the K ranges and ``shifts[:K]`` with the periodic image offset of each
    range's particles, so that (x - x_j) - shift is the separation to the image of j inside
    the searched cells. Returns ``(K, count, exact)``: ``count`` particles in all; ``exact``
    is False where the search covers a whole periodic axis, and only the minimum image
    (:func:`separation`) is then right. K < 0 (nothing written) when ``rows`` holds fewer
    than -K rows: :func:`neighbour_ranges` then makes room.
    """
    a0, na = _axis_range(x[0], lo[0], cell_len[0], ncell[0], radius, periodic)
    b0, nb = _axis_range(x[1], lo[1], cell_len[1], ncell[1], radius, periodic)
    e0, ne = _axis_range(x[2], lo[2], cell_len[2], ncell[2], radius, periodic)
    nx, ny, nz = ncell[0], ncell[1], ncell[2]
    if na * nb * 2 > rows.shape[0]:
        return -na * nb * 2, 0, True
    # a search spanning a whole periodic axis needs the minimum image and no cut along it
    full_x = periodic and na >= nx
    full_y = periodic and nb >= ny
    full_z = periodic and ne >= nz
    exact = not (full_x or full_y or full_z)
    R2 = radius * radius
    m = 0
    count = 0
    for a in range(a0, a0 + na):
        # periodic rows: a0 >= -nx and a0 + na <= 2 nx, so one shift at most (no division)
        ia = a + nx if a < 0 else (a - nx if a >= nx else a)
        sx = (length[0] if a >= nx else (-length[0] if a < 0 else 0.0)) if periodic else 0.0
        gx = 0.0 if full_x else _gap(x[0], lo[0], cell_len[0], a)
        for b in range(b0, b0 + nb):
            ib = b + ny if b < 0 else (b - ny if b >= ny else b)
            sy = (length[1] if b >= ny else (-length[1] if b < 0 else 0.0)) if periodic else 0.0
            gy = 0.0 if full_y else _gap(x[1], lo[1], cell_len[1], b)
            d2 = gx * gx + gy * gy
            if d2 >= R2:
                continue  # the sphere misses this row
            if full_z:
                f0, nf = e0, ne
            else:
                f0, nf = _axis_range(x[2], lo[2], cell_len[2], nz, np.sqrt(R2 - d2), periodic)
            ef = f0 + nz if f0 < 0 else (f0 - nz if f0 >= nz else f0)
            sz = (length[2] if f0 >= nz else (-length[2] if f0 < 0 else 0.0)) if periodic else 0.0
            row = (ia * ny + ib) * nz
            rows[m, 0] = start[row + ef]
            shifts[m, 0] = sx
            shifts[m, 1] = sy
            shifts[m, 2] = sz
            if ef + nf > nz:  # the row wraps: its cells from ef to the end, then from 0
                rows[m, 1] = start[row + nz]
                m += 1
                rows[m, 0] = start[row]
                rows[m, 1] = start[row + ef + nf - nz]
                shifts[m, 0] = sx
                shifts[m, 1] = sy
                shifts[m, 2] = sz + length[2]
            else:
                rows[m, 1] = start[row + ef + nf]
            m += 1
    for k in range(m):
        count += rows[k, 1] - rows[k, 0]
    return m, count, exact


@numba.njit(inline="always", **_JIT)
def neighbour_ranges(x, radius, lo, cell_len, ncell, length, periodic, start, rows, shifts):
    """The cell ranges of a search of ``radius`` around ``x`` (:func:`_fill_ranges`) in the
    buffers ``rows`` (K, 2) and ``shifts`` (K, 3), which are replaced by larger ones when they
    are too small. Returns ``(rows, shifts, K, count, exact)``."""
    k, count, exact = _fill_ranges(
        x, radius, lo, cell_len, ncell, length, periodic, start, rows, shifts
    )
    if k < 0:
        rows = np.empty((-k, 2), dtype=np.int64)
        shifts = np.empty((-k, 3))
        k, count, exact = _fill_ranges(
            x, radius, lo, cell_len, ncell, length, periodic, start, rows, shifts
        )
    return rows, shifts, k, count, exact


@numba.njit(inline="always", **_JIT)
def gather(xi, R, rows, shifts, k_rows, exact, cell_pos, order, length, cj, cr2, sep, pairs=None):
    """Pack the particles j with r_ij < R of the ranges ``rows[:k_rows]`` (from
    :func:`neighbour_ranges`) at the front of the buffers: index ``cj``, squared distance
    ``cr2`` and x_i - x_j in ``sep``; returns their number. Written without a branch on r (every
    particle of the ranges is stored, the accepted ones advance the count), so the buffers
    must hold all of them; ``cell_pos`` holds the positions in cell order.

    With ``pairs = (r2_min, H2_i, cell_H2)`` only the pairs of the force loop are kept:
    r2_min <= r_ij^2 (and r_ij > 0) and r_ij < max(H_i, H_j), ``cell_H2`` holding H_j^2 in
    cell order.
    """
    R2 = R * R
    m = 0
    for k in range(k_rows):
        sx = shifts[k, 0]
        sy = shifts[k, 1]
        sz = shifts[k, 2]
        for s in range(rows[k, 0], rows[k, 1]):
            if exact:
                dx = (xi[0] - cell_pos[s, 0]) - sx
                dy = (xi[1] - cell_pos[s, 1]) - sy
                dz = (xi[2] - cell_pos[s, 2]) - sz
            else:
                dx = _nearest_image(xi[0] - cell_pos[s, 0], length[0])
                dy = _nearest_image(xi[1] - cell_pos[s, 1], length[1])
                dz = _nearest_image(xi[2] - cell_pos[s, 2], length[2])
            r2 = dx * dx + dy * dy + dz * dz
            cj[m] = order[s]
            cr2[m] = r2
            sep[m, 0] = dx
            sep[m, 1] = dy
            sep[m, 2] = dz
            if pairs is None:
                m += r2 < R2
            else:
                reach2 = max(pairs[1], pairs[2][s])
                m += (r2 < R2) & (r2 < reach2) & (r2 >= pairs[0]) & (r2 > 0.0)
    return m


@numba.njit(parallel=True, **_JIT)
def count_neighbours(
    pos, radius, lo, cell_len, ncell, length, periodic, order, start, out, sep_sum
):
    """Number of particles j (including i) with |x_i - x_j| < radius[i] into ``out``, and the
    sum of their separations x_i - x_j into ``sep_sum`` (N, 3), found the way the SPH loops
    find them (:func:`neighbour_ranges`, :func:`gather`; for tests)."""
    cell_pos = pos[order]
    for i in numba.prange(pos.shape[0]):
        xi = (pos[i, 0], pos[i, 1], pos[i, 2])
        rows = np.empty((ROWS, 2), dtype=np.int64)
        shifts = np.empty((ROWS, 3))
        rows, shifts, k, need, exact = neighbour_ranges(
            xi, radius[i], lo, cell_len, ncell, length, periodic, start, rows, shifts
        )
        cj = np.empty(need, dtype=np.int64)
        cr2 = np.empty(need)
        sep = np.empty((need, 3))
        m = gather(xi, radius[i], rows, shifts, k, exact, cell_pos, order, length, cj, cr2, sep)
        out[i] = m
        for d in range(3):
            sep_sum[i, d] = sep[:m, d].sum()
