"""Friends-of-friends haloes and their spherical-overdensity masses: pure numba kernels.

Friends-of-friends (Davis, Efstathiou, Frenk & White 1985, ApJ 292, 371): two particles are
friends when they are closer than the linking length l = b (V / N)^(1/3) (b = 0.2 of the
mean interparticle spacing of the linked type, as GADGET-4's FOF_LINKLENGTH); a group is a
set of particles connected by friendships. The partition is unique, so any correct
union-find gives it; here

* the particles are sorted into a periodic cell grid of side >= l, of which only the
  occupied cells are kept (sorted cell keys; a neighbour cell is found by binary search), so
  the cells can be as small as l whatever the box; every pair closer than l lies in the same
  or adjacent cells, and a cell's particles are contiguous, ordered x-major;
* the x-layers of cells are cut into ``N_SLABS`` slabs (a fixed number, whatever the thread
  count): ``prange`` over slabs joins, with a union-find over a parent array with path
  halving, the pairs whose two particles lie in the slab (each slab writes only its own
  particles' entries: its index range); the pairs that cross a slab boundary are collected
  in parallel (read-only) and joined serially;
* a union links the larger root to the smaller, so each root is its group's first particle
  in cell order; groups of at least ``min_members`` are numbered by decreasing member count,
  ties broken by the lowest particle ID: the numbering depends on the particles only, not
  on the thread count or the order of the unions.

Particles of other types (gas, stars) join the group of their nearest linked particle when
it is closer than l (GADGET-4 attaches them to the nearest primary particle likewise).

Per group (:func:`group_properties`): member counts and masses per type, the periodic centre
of mass, the potential minimum (direct summation over the members), the mass-weighted mean
velocity, star formation rate; and :func:`spherical_overdensity` gives M_Delta / R_Delta
around the potential minimum from all particles. Lengths, masses and velocities are in
whatever consistent units the caller uses (the CLI: comoving kpc/h, 1e10 Msun/h, km/s).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: slabs of cell layers along x processed in parallel (fixed, so that the intermediate unions
#: do not depend on the thread count either)
N_SLABS = 32
#: most cells along one axis of the dense grids of :func:`attach` and the SO search
#: (memory of the cell table: 256^3 int64 = 128 MiB)
MAX_CELLS_PER_AXIS = 256
#: most cells along one axis of the linking grid (sparse: cell indices must fit int64)
MAX_LINK_CELLS_PER_AXIS = 1 << 20
#: groups of more members than this get their potential from every k-th member (k the
#: smallest integer bringing the sources down to this many), masses scaled by k
N_DIRECT_POTENTIAL = 20_000


# -- the cell grid ---------------------------------------------------------------------------


def cells_per_axis(box: np.ndarray, cell_min: float, n: int) -> np.ndarray:
    """Cells along each axis: as many as fit with side >= ``cell_min``, at most
    :data:`MAX_CELLS_PER_AXIS` and about 2 n^(1/3) (empty cells cost memory, not pairs)."""
    cap = min(MAX_CELLS_PER_AXIS, max(1, int(2 * round(max(n, 1) ** (1 / 3)))))
    return np.maximum(1, np.minimum(np.floor(box / cell_min).astype(np.int64), cap))


@njit(cache=True)
def _cell_index(x, box, nc):
    ix = min(int(x[0] / box[0] * nc[0]), nc[0] - 1)
    iy = min(int(x[1] / box[1] * nc[1]), nc[1] - 1)
    iz = min(int(x[2] / box[2] * nc[2]), nc[2] - 1)
    return (ix * nc[1] + iy) * nc[2] + iz


@njit(cache=True)
def build_grid(pos, box, nc):
    """Counting sort of particles into cells.

    Parameters
    ----------
    pos : ndarray, shape (n, 3)
        Positions in [0, box).
    box : ndarray, shape (3,)
    nc : ndarray of int64, shape (3,)
        Cells per axis.

    Returns
    -------
    order : ndarray of int64, shape (n,)
        Particle indices in cell order (x-major, then y, then z; stable within a cell).
    start : ndarray of int64, shape (nc.prod() + 1,)
        ``order[start[c]:start[c + 1]]`` are the particles of cell c.
    """
    n = pos.shape[0]
    ncell = nc[0] * nc[1] * nc[2]
    cell = np.empty(n, dtype=np.int64)
    start = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        c = _cell_index(pos[i], box, nc)
        cell[i] = c
        start[c + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    return order, start


@njit(cache=True)
def _axis_neighbours(c, n, periodic):
    """The distinct cells c-1, c, c+1 along one axis (wrapped if periodic), and how many."""
    out = np.empty(3, dtype=np.int64)
    k = 0
    for d in (-1, 0, 1):
        cc = c + d
        if periodic:
            cc = cc % n
        elif cc < 0 or cc >= n:
            continue
        seen = False
        for m in range(k):
            if out[m] == cc:
                seen = True
        if not seen:
            out[k] = cc
            k += 1
    return out, k


@njit(cache=True)
def _d2(a, b, box, periodic):
    s = 0.0
    for k in range(3):
        d = a[k] - b[k]
        if periodic:
            if d > 0.5 * box[k]:
                d -= box[k]
            elif d < -0.5 * box[k]:
                d += box[k]
        s += d * d
    return s


# -- union-find ------------------------------------------------------------------------------


@njit(cache=True)
def _find(parent, i):
    """Root of i with path halving (writes only entries of i's tree)."""
    r = np.int64(i)
    while parent[r] != r:
        parent[r] = parent[parent[r]]
        r = parent[r]
    return r


@njit(cache=True)
def _find_read(parent, i):
    """Root of i without writing (safe while other threads read)."""
    r = np.int64(i)
    while parent[r] != r:
        r = parent[r]
    return r


@njit(cache=True)
def _union(parent, i, j):
    ri = _find(parent, i)
    rj = _find(parent, j)
    if ri < rj:
        parent[rj] = ri
    elif rj < ri:
        parent[ri] = rj


def _slab_bounds(nx: int, nslab: int) -> tuple[np.ndarray, np.ndarray]:
    """First and one-past-last x-layer of each slab (slab of layer ix: ix nslab // nx)."""
    s = np.arange(nslab, dtype=np.int64)
    return (s * nx + nslab - 1) // nslab, ((s + 1) * nx + nslab - 1) // nslab


@njit(cache=True, parallel=True)
def _cell_keys(x, box, nc):
    keys = np.empty(x.shape[0], dtype=np.int64)
    for i in prange(x.shape[0]):
        keys[i] = _cell_index(x[i], box, nc)
    return keys


def sparse_grid(x: np.ndarray, box: np.ndarray, nc: np.ndarray):
    """The occupied cells of a grid of ``nc`` cells per axis, however fine (memory ~ the
    particles, not the cells).

    Returns
    -------
    order : ndarray of int64, shape (n,)
        Particle indices in cell order (x-major; stable within a cell).
    keys : ndarray of int64, shape (m,)
        The m occupied cells' indices (ix ny + iy) nz + iz, increasing.
    start : ndarray of int64, shape (m + 1,)
        ``order[start[u]:start[u + 1]]`` are the particles of occupied cell u.
    """
    keys = _cell_keys(x, box, nc)
    order = np.argsort(keys, kind="stable")
    ukeys, first = np.unique(keys[order], return_index=True)
    return order, ukeys, np.append(first, len(x)).astype(np.int64)


@njit(cache=True)
def _lookup(keys, key):
    """Index of ``key`` among the occupied cells, or -1."""
    u = np.searchsorted(keys, key)
    if u < keys.size and keys[u] == key:
        return u
    return -1


@njit(cache=True)
def _pairs(xs, box, start, u, v, ll2, periodic, parent):
    """Join the pairs of occupied cells u <= v closer than l (i < j within one cell)."""
    for i in range(start[u], start[u + 1]):
        j0 = i + 1 if u == v else start[v]
        for j in range(j0, start[v + 1]):
            if _d2(xs[i], xs[j], box, periodic) < ll2:
                _union(parent, i, j)


@njit(cache=True, parallel=True)
def _link_slabs(xs, box, nc, keys, start, ll2, periodic, lo, hi, ulo, uhi, parent):
    """Join the pairs whose two particles lie in one slab (prange over slabs; slab s holds
    the occupied cells ulo[s] .. uhi[s] - 1, x-layers lo[s] .. hi[s] - 1)."""
    nx, ny, nz = nc[0], nc[1], nc[2]
    for s in prange(lo.size):
        for u in range(ulo[s], uhi[s]):
            key = keys[u]
            iz = key % nz
            iy = (key // nz) % ny
            ix = key // (ny * nz)
            xn, kx = _axis_neighbours(ix, nx, periodic)
            yn, ky = _axis_neighbours(iy, ny, periodic)
            zn, kz = _axis_neighbours(iz, nz, periodic)
            for a in range(kx):
                jx = xn[a]
                if jx < lo[s] or jx >= hi[s]:
                    continue
                for b in range(ky):
                    for d in range(kz):
                        v = _lookup(keys, (jx * ny + yn[b]) * nz + zn[d])
                        if v >= u:
                            _pairs(xs, box, start, u, v, ll2, periodic, parent)


@njit(cache=True)
def _cross_pairs(xs, box, start, u, v, ll2, periodic, parent, edges, at, k):
    """Count (and, with ``at`` >= 0, record at edges[at:]) the pairs i < j of occupied cells
    u and v closer than l whose roots differ; returns k plus their number."""
    for i in range(start[u], start[u + 1]):
        for j in range(start[v], start[v + 1]):
            if j <= i or _d2(xs[i], xs[j], box, periodic) >= ll2:
                continue
            if _find_read(parent, i) == _find_read(parent, j):
                continue
            if at >= 0:
                edges[at, 0] = i
                edges[at, 1] = j
                at += 1
            k += 1
    return k


@njit(cache=True, parallel=True)
def _cross_slabs(
    xs, box, nc, keys, start, ll2, periodic, lo, hi, ulo, uhi, parent, edges, offs, fill
):
    """The pairs across slab boundaries whose roots differ: from the cells of the first and
    last layer of each slab to cells of other slabs, each pair once (from its lower index).
    Counts per slab; with ``fill``, records them at ``edges[offs[s]:]``. Reads ``parent``."""
    nx, ny, nz = nc[0], nc[1], nc[2]
    nslab = lo.size
    counts = np.zeros(nslab, dtype=np.int64)
    for s in prange(nslab):
        k = 0
        for u in range(ulo[s], uhi[s]):
            key = keys[u]
            ix = key // (ny * nz)
            if ix != lo[s] and ix != hi[s] - 1:
                continue
            iz = key % nz
            iy = (key // nz) % ny
            xn, kx = _axis_neighbours(ix, nx, periodic)
            yn, ky = _axis_neighbours(iy, ny, periodic)
            zn, kz = _axis_neighbours(iz, nz, periodic)
            for a in range(kx):
                jx = xn[a]
                if (jx * nslab) // nx == s:
                    continue
                for b in range(ky):
                    for d in range(kz):
                        v = _lookup(keys, (jx * ny + yn[b]) * nz + zn[d])
                        if v < 0:
                            continue
                        at = offs[s] + k if fill else -1
                        k = _cross_pairs(xs, box, start, u, v, ll2, periodic, parent, edges, at, k)
        counts[s] = k
    return counts


@njit(cache=True)
def _join_edges(parent, edges):
    for e in range(edges.shape[0]):
        _union(parent, edges[e, 0], edges[e, 1])


@njit(cache=True, parallel=True)
def _roots(parent):
    root = np.empty(parent.size, dtype=np.int64)
    for i in prange(parent.size):
        root[i] = _find_read(parent, i)
    return root


def _link(
    xs: np.ndarray,
    box: np.ndarray,
    nc: np.ndarray,
    keys: np.ndarray,
    start: np.ndarray,
    ll2: float,
    periodic: bool,
) -> np.ndarray:
    """Union-find over positions ``xs`` in cell order: the root (lowest index) of each."""
    nslab = int(min(N_SLABS, nc[0]))
    lo, hi = _slab_bounds(int(nc[0]), nslab)
    layer = int(nc[1] * nc[2])
    ulo, uhi = np.searchsorted(keys, lo * layer), np.searchsorted(keys, hi * layer)
    parent = np.arange(xs.shape[0], dtype=np.int64)
    args = (xs, box, nc, keys, start, ll2, periodic, lo, hi, ulo, uhi, parent)
    _link_slabs(*args)
    if nslab > 1:
        none = np.empty((0, 2), dtype=np.int64)
        offs = np.zeros(nslab + 1, dtype=np.int64)
        counts = _cross_slabs(*args, none, offs, False)
        offs[1:] = np.cumsum(counts)
        edges = np.empty((int(offs[-1]), 2), dtype=np.int64)
        _cross_slabs(*args, edges, offs, True)
        _join_edges(parent, edges)
    return _roots(parent)


def linking_length(box: np.ndarray, n: int, b: float = 0.2) -> float:
    """b times the mean interparticle spacing (V / n)^(1/3) of ``n`` particles in ``box``."""
    return float(b * (np.prod(box) / n) ** (1.0 / 3.0))


def friends_of_friends(
    pos: np.ndarray,
    box: np.ndarray,
    linking: float,
    ids: np.ndarray | None = None,
    min_members: int = 32,
    periodic: bool = True,
) -> np.ndarray:
    """Friends-of-friends groups of particles.

    Parameters
    ----------
    pos : ndarray, shape (n, 3)
        Positions (any length unit; wrapped into [0, box) if periodic).
    box : ndarray, shape (3,)
        Box sides (same unit). A non-periodic set is placed in its bounding box.
    linking : float
        Linking length l (same unit): particles closer than l are friends.
    ids : ndarray, shape (n,), optional
        Particle IDs for the tie-break of equal-size groups (default: the index).
    min_members : int
        Smallest group kept (GADGET-4's FOF_GROUP_MIN_LEN is 32).
    periodic : bool

    Returns
    -------
    ndarray of int64, shape (n,)
        Group number of each particle: 0 for the largest group, ... (equal sizes: the group
        holding the lowest ID first); -1 for particles in no group of ``min_members``.
    """
    pos = np.asarray(pos, dtype=np.float64)
    n = pos.shape[0]
    if n == 0:
        return np.empty(0, dtype=np.int64)
    root = link_roots(pos, box, linking, periodic)
    return number_groups(root, np.arange(n) if ids is None else np.asarray(ids), min_members)


def link_roots(
    pos: np.ndarray, box: np.ndarray, linking: float, periodic: bool = True
) -> np.ndarray:
    """The friends-of-friends partition of ``pos`` (:func:`friends_of_friends`'s
    arguments) as each particle's root: the index of one member of its group, the same for
    all its members.

    Returns
    -------
    ndarray of int64, shape (n,)
    """
    pos = np.asarray(pos, dtype=np.float64)
    n = pos.shape[0]
    box = np.asarray(box, dtype=np.float64).reshape(3)
    if n == 0:
        return np.empty(0, dtype=np.int64)
    if not linking > 0:
        raise ValueError(f"the linking length must be > 0, got {linking!r}")
    if periodic:
        x = np.mod(pos, box)
        x[x >= box] = 0.0  # np.mod can round up to box itself
    else:
        lo = pos.min(axis=0)
        x = pos - lo
        box = np.maximum(x.max(axis=0) * (1 + 1e-12), linking)
    if periodic and np.any(box < 2 * linking):
        raise ValueError(f"the linking length {linking!r} exceeds half the box {box.tolist()}")
    # cells of side >= l, as many as fit (occupied ones only are stored)
    nc = np.clip(np.floor(box / linking).astype(np.int64), 1, MAX_LINK_CELLS_PER_AXIS)
    order, keys, start = sparse_grid(x, box, nc)
    xs = np.ascontiguousarray(x[order])
    root_sorted = _link(xs, box, nc, keys, start, linking * linking, periodic)
    root = np.empty(n, dtype=np.int64)
    root[order] = order[root_sorted]  # roots as original indices
    return root


def number_groups(root: np.ndarray, ids: np.ndarray, min_members: int) -> np.ndarray:
    """Group numbers from each particle's root: groups of >= ``min_members`` by decreasing
    size, ties by the lowest ID in the group; -1 for the others."""
    n = root.size
    counts = np.bincount(root, minlength=n)
    big = np.flatnonzero(counts >= max(min_members, 1))
    if big.size == 0:
        return np.full(n, -1, dtype=np.int64)
    lowest = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(lowest, root, ids.astype(np.int64))
    rank = np.lexsort((lowest[big], -counts[big]))
    label_of_root = np.full(n, -1, dtype=np.int64)
    label_of_root[big[rank]] = np.arange(big.size)
    return label_of_root[root]


@njit(cache=True, parallel=True)
def _attach(xq, xs, label_sorted, box, nc, start, ll2, periodic):
    m = xq.shape[0]
    out = np.full(m, -1, dtype=np.int64)
    nx, ny, nz = nc[0], nc[1], nc[2]
    for q in prange(m):
        c = _cell_index(xq[q], box, nc)
        iz = c % nz
        iy = (c // nz) % ny
        ix = c // (ny * nz)
        xn, kx = _axis_neighbours(ix, nx, periodic)
        yn, ky = _axis_neighbours(iy, ny, periodic)
        zn, kz = _axis_neighbours(iz, nz, periodic)
        best = ll2
        best_j = -1
        for a in range(kx):
            for b in range(ky):
                for d in range(kz):
                    cj = (xn[a] * ny + yn[b]) * nz + zn[d]
                    for j in range(start[cj], start[cj + 1]):
                        r2 = _d2(xq[q], xs[j], box, periodic)
                        if r2 < best or (r2 == best and best_j >= 0 and j < best_j):
                            best = r2
                            best_j = j
        if best_j >= 0:
            out[q] = label_sorted[best_j]
    return out


def attach(
    pos: np.ndarray,
    linked_pos: np.ndarray,
    linked_label: np.ndarray,
    box: np.ndarray,
    linking: float,
    periodic: bool = True,
) -> np.ndarray:
    """Group number of each particle of ``pos``: that of its nearest linked particle closer
    than ``linking`` (-1 if none is, or if that one is in no group).

    Parameters
    ----------
    pos : ndarray, shape (m, 3)
    linked_pos : ndarray, shape (n, 3)
        The particles FoF linked, with their group numbers ``linked_label`` (n,).
    box, linking, periodic
        As for :func:`friends_of_friends` (periodic boxes only for now).

    Returns
    -------
    ndarray of int64, shape (m,)
    """
    box = np.asarray(box, dtype=np.float64).reshape(3)
    if len(pos) == 0 or len(linked_pos) == 0:
        return np.full(len(pos), -1, dtype=np.int64)
    xl = np.mod(np.asarray(linked_pos, dtype=np.float64), box)
    xl[xl >= box] = 0.0
    xq = np.mod(np.asarray(pos, dtype=np.float64), box)
    xq[xq >= box] = 0.0
    nc = cells_per_axis(box, linking, len(xl))
    order, start = build_grid(xl, box, nc)
    xs = np.ascontiguousarray(xl[order])
    return _attach(xq, xs, np.asarray(linked_label)[order], box, nc, start, linking**2, periodic)


# -- group properties ------------------------------------------------------------------------


@njit(cache=True)
def _group_one(x, m, v, ptype, sfr, a, b, box, eps2, n_direct, com, centre, vel, mt, nt):
    """One group's members x[a:b]: centre of mass, potential minimum, velocity, per-type
    masses and counts into the given rows; returns its SFR."""
    n = b - a
    d = np.empty((n, 3))
    total = 0.0
    s = np.zeros(3)
    sv = np.zeros(3)
    sfr_g = 0.0
    for k in range(n):
        i = a + k
        for ax in range(3):
            dd = x[i, ax] - x[a, ax]  # minimum-image offset from the first member
            if dd > 0.5 * box[ax]:
                dd -= box[ax]
            elif dd < -0.5 * box[ax]:
                dd += box[ax]
            d[k, ax] = dd
            s[ax] += m[i] * dd
            sv[ax] += m[i] * v[i, ax]
        total += m[i]
        mt[ptype[i]] += m[i]
        nt[ptype[i]] += 1
        sfr_g += sfr[i]
    for ax in range(3):
        c = x[a, ax] + s[ax] / total
        com[ax] = c - box[ax] * np.floor(c / box[ax])
        vel[ax] = sv[ax] / total
    # potential minimum: phi_k = -sum_j m_j / sqrt(r_kj^2 + eps^2) (G = 1: only the argmin)
    stride = (n + n_direct - 1) // n_direct
    best = np.inf
    k_best = 0
    for k in range(n):
        phi = 0.0
        for j in range(0, n, stride):
            if j == k:
                continue
            r2 = eps2
            for ax in range(3):
                dd = d[j, ax] - d[k, ax]
                r2 += dd * dd
            phi -= m[a + j] * stride / np.sqrt(r2)
        if phi < best:
            best = phi
            k_best = k
    for ax in range(3):
        centre[ax] = x[a + k_best, ax]
    return sfr_g


@njit(cache=True, parallel=True)
def _group_kernel(x, m, v, ptype, sfr, offs, box, eps2, n_direct):
    g_n = offs.size - 1
    com = np.empty((g_n, 3))
    centre = np.empty((g_n, 3))
    vel = np.empty((g_n, 3))
    mass_type = np.zeros((g_n, 6))
    n_type = np.zeros((g_n, 6), dtype=np.int64)
    sfr_g = np.zeros(g_n)
    for g in prange(g_n):
        sfr_g[g] = _group_one(
            x,
            m,
            v,
            ptype,
            sfr,
            offs[g],
            offs[g + 1],
            box,
            eps2,
            n_direct,
            com[g],
            centre[g],
            vel[g],
            mass_type[g],
            n_type[g],
        )
    return com, centre, vel, mass_type, n_type, sfr_g


def group_properties(
    pos: np.ndarray,
    mass: np.ndarray,
    vel: np.ndarray,
    ptype: np.ndarray,
    label: np.ndarray,
    box: np.ndarray,
    softening: float,
    sfr: np.ndarray | None = None,
    n_direct: int = N_DIRECT_POTENTIAL,
) -> dict[str, np.ndarray]:
    """Members, masses, centres and velocity of each group.

    Parameters
    ----------
    pos : ndarray, shape (n, 3)
        Positions in [0, box) (periodic box).
    mass : ndarray, shape (n,)
    vel : ndarray, shape (n, 3)
    ptype : ndarray of int, shape (n,)
        Particle type 0-5 (GADGET's numbering).
    label : ndarray of int, shape (n,)
        Group number (0 ... G-1) or -1, as :func:`friends_of_friends` gives.
    box : ndarray, shape (3,)
    softening : float
        Plummer softening of the potential whose minimum is the centre (length unit of pos).
    sfr : ndarray, shape (n,), optional
        Star formation rate of each particle (0 for non-gas), summed per group.
    n_direct : int
        Groups of more members take the potential from every k-th member as sources.

    Returns
    -------
    dict
        ``n_type`` (G, 6), ``mass_type`` (G, 6), ``centre_of_mass`` (G, 3) (periodic: the
        members' offsets from the group's first member by minimum image), ``centre`` (G, 3)
        (the member at the potential minimum), ``velocity`` (G, 3) (mass-weighted mean),
        ``sfr`` (G,), ``members`` (the particle indices sorted by group, then index) and
        ``offsets`` (G + 1,): ``members[offsets[g]:offsets[g + 1]]`` are group g's.
    """
    label = np.asarray(label)
    keep = np.flatnonzero(label >= 0)
    members = keep[np.argsort(label[keep], kind="stable")]
    n_groups = int(label.max()) + 1 if keep.size else 0
    offsets = np.zeros(n_groups + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(np.bincount(label[keep], minlength=n_groups))
    box = np.asarray(box, dtype=np.float64).reshape(3)
    sfr = np.zeros(len(mass)) if sfr is None else np.asarray(sfr, dtype=np.float64)
    out = _group_kernel(
        np.ascontiguousarray(np.asarray(pos, dtype=np.float64)[members]),
        np.asarray(mass, dtype=np.float64)[members],
        np.ascontiguousarray(np.asarray(vel, dtype=np.float64)[members]),
        np.asarray(ptype, dtype=np.int64)[members],
        sfr[members],
        offsets,
        box,
        float(softening) ** 2,
        int(n_direct),
    )
    names = ("centre_of_mass", "centre", "velocity", "mass_type", "n_type", "sfr")
    return {**dict(zip(names, out, strict=True)), "members": members, "offsets": offsets}


# -- spherical overdensity -------------------------------------------------------------------


@njit(cache=True)
def _so_one(xs, ms, box, nc, start, centre, r_start, targets, radius, mass):
    """R_Delta and M_Delta about one centre into ``radius``/``mass`` (T,)."""
    half = 0.5 * box.min()
    nx, ny, nz = nc[0], nc[1], nc[2]
    r_s = min(r_start, half)
    span = np.empty(3, dtype=np.int64)
    c0 = np.empty(3, dtype=np.int64)
    for ax in range(3):
        c0[ax] = min(int(centre[ax] / box[ax] * nc[ax]), nc[ax] - 1)
    while True:
        # every particle within r_s of the centre (the cells overlapping the sphere)
        for ax in range(3):
            span[ax] = min(int(np.ceil(r_s / (box[ax] / nc[ax]))), (nc[ax] - 1) // 2)
        k = 0
        for ox in range(-span[0], span[0] + 1):
            for oy in range(-span[1], span[1] + 1):
                for oz in range(-span[2], span[2] + 1):
                    c = (((c0[0] + ox) % nx) * ny + (c0[1] + oy) % ny) * nz + (c0[2] + oz) % nz
                    k += start[c + 1] - start[c]
        r2s = np.empty(k)
        mm = np.empty(k)
        k = 0
        for ox in range(-span[0], span[0] + 1):
            for oy in range(-span[1], span[1] + 1):
                for oz in range(-span[2], span[2] + 1):
                    c = (((c0[0] + ox) % nx) * ny + (c0[1] + oy) % ny) * nz + (c0[2] + oz) % nz
                    for j in range(start[c], start[c + 1]):
                        r2 = _d2(xs[j], centre, box, True)
                        if r2 <= r_s * r_s:
                            r2s[k] = r2
                            mm[k] = ms[j]
                            k += 1
        idx = np.argsort(r2s[:k])
        r = np.sqrt(r2s[:k][idx])
        cum = np.cumsum(mm[:k][idx])
        done = True
        for t in range(targets.size):
            # the outermost particle radius r_q where M(<= r_q) / (4/3 pi r_q^3) >= target
            q_out = -1
            for q in range(k - 1, -1, -1):
                if r[q] > 0 and cum[q] >= targets[t] * 4.0 / 3.0 * np.pi * r[q] ** 3:
                    q_out = q
                    break
            if q_out < 0:
                radius[t] = 0.0
                mass[t] = 0.0
                continue
            # M stays cum[q_out] up to the next particle: the mean density reaches the target
            # at R = (3 M / (4 pi target))^(1/3), r_q <= R < r_(q+1)
            R = (3.0 * cum[q_out] / (4.0 * np.pi * targets[t])) ** (1.0 / 3.0)
            if R >= r_s and r_s < half:
                done = False  # the sphere may reach beyond the search: widen it
            radius[t] = R
            mass[t] = cum[q_out]
        if done:
            return
        r_s = min(2.0 * r_s, half)


@njit(cache=True, parallel=True)
def _so_kernel(xs, ms, box, nc, start, centres, r_start, targets):
    g_n = centres.shape[0]
    radius = np.zeros((g_n, targets.size))
    mass = np.zeros((g_n, targets.size))
    for g in prange(g_n):
        _so_one(xs, ms, box, nc, start, centres[g], r_start[g], targets, radius[g], mass[g])
    return radius, mass


def spherical_overdensity(
    pos: np.ndarray,
    mass: np.ndarray,
    box: np.ndarray,
    centres: np.ndarray,
    densities: np.ndarray,
    r_start: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Radius and mass of the spheres about ``centres`` of mean density ``densities``.

    R_Delta is the outermost radius where the mean enclosed density M(< R) / (4/3 pi R^3)
    equals the target (Lacey & Cole 1994; as GADGET-4's SUBFIND M_Crit200 / M_Mean200): the
    enclosed mass is that out to the outermost particle radius r_k whose enclosed density is
    at least the target, and R = (3 M / (4 pi target))^(1/3) lies between r_k and the next
    particle. Spheres are searched out to ``r_start``, doubled until R falls inside (at most
    half the box).

    Parameters
    ----------
    pos : ndarray, shape (n, 3)
        All particles (every type) in the periodic box [0, box).
    mass : ndarray, shape (n,)
    box : ndarray, shape (3,)
    centres : ndarray, shape (G, 3)
    densities : ndarray, shape (T,)
        Target mean densities (mass / length^3 in the units of pos and mass), e.g. 200
        rho_crit(z) a^3 for comoving positions.
    r_start : ndarray, shape (G,)
        First search radius of each sphere.

    Returns
    -------
    radius, mass : ndarray, shape (G, T)
        R_Delta and M_Delta (0 where no sphere about the centre reaches the density).
    """
    box = np.asarray(box, dtype=np.float64).reshape(3)
    x = np.mod(np.asarray(pos, dtype=np.float64), box)
    x[x >= box] = 0.0
    cell = max(float(np.median(r_start)) if len(r_start) else box.min(), box.min() / 256)
    nc = cells_per_axis(box, cell, len(x))
    order, start = build_grid(x, box, nc)
    return _so_kernel(
        np.ascontiguousarray(x[order]),
        np.asarray(mass, dtype=np.float64)[order],
        box,
        nc,
        start,
        np.ascontiguousarray(np.mod(np.asarray(centres, dtype=np.float64), box)),
        np.asarray(r_start, dtype=np.float64),
        np.asarray(densities, dtype=np.float64),
    )
