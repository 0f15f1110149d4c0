"""Barnes-Hut octree gravity: open boundaries, and the periodic short-range half of TreePM.

The tree (Barnes & Hut 1986; Hernquist & Katz 1989, section 2; Springel 2005, "GADGET-2",
sections 3.1-3.2) is built over particles sorted along a Morton (Z-order) curve, so that every
node's particles are one contiguous slice ``[start, end)`` of the sorted arrays:

* **Build** (:func:`build`): 63-bit Morton keys (21 bits per axis) of the positions in the
  root cube, one stable ``argsort``, then a top-down split of the sorted key range, the 3 bits of
  level L picking the child. A node with at most ``leaf_size`` particles (or at the deepest
  level) is a leaf. Nodes are numbered in depth-first pre-order, so a node's first child is the
  next node and ``next[n]`` — the node after n's subtree — threads the tree for a walk without a
  stack (GADGET's ``nextnode``). Why not GADGET-2's top-down insertion of particle after
  particle: the sort puts each leaf's particles next to each other in memory, so the walk reads
  them as one slice; the build touches each particle once per level with no pointer chasing; and
  the moments come from one reverse pass over the nodes (children are numbered after parents).
* **Moments**: mass M, centre of mass s, the traceless quadrupole
  ``Q_ij = sum m (3 d_i d_j - d^2 delta_ij)`` (d = x - s) and its trace part
  ``T = sum m d^2`` (Hernquist & Katz 1989, eq. 2.4-2.6), from the particles in a leaf and by
  the parallel-axis theorem from the children above; the node's cube (centre, side l) and the
  largest softening support inside, ``h_max``.
* **Walk** (:func:`_walk`), grouped (Barnes 1990, as GADGET-4 and pytreegrav do): the targets
  are split into groups, the largest nodes holding at most ``GROUP_SIZE`` particles
  (``SHORT_GROUP_SIZE`` for the periodic short range); each group walks the tree once from the
  root, against the box bounding its targets, and lists the nodes it accepts and the leaves it
  opens (:func:`_collect`); then each target sums those lists (contiguous columns, vector
  loops: numba's ``error_model="numpy"``, whose divisions carry no zero check, was what let
  LLVM vectorise them at all, 1.4-2x on the open walk). A node is *accepted* — its multipole
  used — unless one of these opens it, each tested for the nearest point of the group's box,
  so that it holds for every target in it (a single-target group is the classic per-particle
  walk):

  - geometric criterion (Barnes & Hut; Springel 2005, eq. 18 with theta = ErrTolTheta):
    ``l / r > theta``, r the distance to the centre of mass;
  - or relative criterion (Springel 2005, eq. 19, ErrTolForceAcc alpha): ``G M l^2 / r^4 >
    alpha |a_old|``, with the smallest previous-step acceleration in the group;
  - GADGET's box check: the target lies within ``0.6 l`` of the node's centre on every axis (a
    multipole expansion about a point inside, or at the edge of, the node does not converge);
  - softening: the target is closer to the node's cube than ``max(h_i, h_max)``. An accepted
    node therefore holds only Newtonian pairs, and the multipole expansion of 1/r is the one
    that applies; softened pairs are always summed particle by particle with
    :func:`hydrotools.gravity.kernel.softened`, exactly as the direct sum does.

  An accepted node adds the monopole and the quadrupole (Hernquist & Katz 1989, eq. 2.3):
  ``phi = -G [M / r + r.Q.r / (2 r^5)]``,
  ``a = -G M r / r^3 + G [Q r / r^5 - 5/2 (r.Q.r) r / r^7]`` (r from s to the target); an opened
  leaf adds its particles' softened pair terms.

* **Periodic short range** (:func:`short_range`, for TreePM, Springel 2005, section 3.1): every
  node and particle is taken at its nearest image (the one nearest the group's centre, shifted
  when the lists are gathered: a group is narrower than ``box - 2 r_cut``, so for every pair
  within r_cut that is each target's nearest image, and the sums need no rounding per pair),
  its erfc and exp from the polynomials of :func:`hydrotools.gravity.kernel.erfc_exp` (libm's
  calls kept the loops scalar: the walk ran 3-4.5x slower), a node whose cube lies farther than
  ``r_cut = RCUT r_s`` from the group's box is skipped, and pair terms carry the erfc factors
  of :func:`hydrotools.gravity.kernel.short_range`, each pair cut at r_cut as in GADGET, so that
  every particle sees the same pair set about it (a lattice then feels no force; summing a
  listed leaf's pairs whole halved the 50th percentile error on a 32^3 random set, but made
  the set depend on where the leaves' boundaries fall and broke the lattice's symmetry).
  Two changes to the opening
  test: the geometric criterion compares l with the distance from the target to the node's
  nearest point, not to its centre of mass (the truncated kernel varies on the scale r_s, so
  the expansion converges more slowly than Newton's: at theta = 0.5 this cuts the 99th
  percentile error of the short-range force on a 32^3 random set from 2.5e-2 to 5e-3, for
  1.5x the walk's time); and a node wider than ``box / 2 - r_cut`` is always opened (its
  particles' nearest images need not sit about its centre of mass's nearest image). A node's
  multipole expansion is that of the truncated kernel ``g(r) = erfc(r / 2 r_s) / r`` itself,
  to second order: with ``D1 = g'/r``, ``D2 = D1'/r``, ``D3 = D2'/r`` and the second moment
  ``S = (Q + T 1) / 3``, ``phi = -G [M g + (D1 tr S + D2 r.S.r) / 2]`` and
  ``a = G [M D1 r + D2 (S r + tr(S) r / 2) + D3 (r.S.r) r / 2]``. So the monopole carries the
  factors at the node's distance and the quadrupole the matching derivatives of the truncated
  kernel (the trace T, which drops out of Newton's 1/r, does not drop out here); the one
  approximation is, as in the open walk, the neglect of octupole and higher terms. For Newton's
  g = 1/r these reduce to the open walk's formulae.

The groups are walked in a ``prange``, each target writing only its own row: the sums of a
target do not depend on the thread count, so the result is bit-for-bit the same on any number
of threads.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hydrotools.errors import InputError
from hydrotools.gravity.kernel import ERFC_X_MAX, erfc_exp, softened

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}
# the walk may also reassociate its sums (vectorised loops); still the same bits on any number
# of threads, as every target's sums run in one fixed order
_FAST = {"contract", "arcp", "nsz", "reassoc"}
# and divide without numba's zero check (numpy's error model), which kept LLVM from
# vectorising every loop with a division in it
_VEC = {"cache": True, "nogil": True, "error_model": "numpy"}

#: most particles in a leaf (the octree's cells then hold ~3-8): with GROUP_SIZE, the
#: fastest of 8, 16, 32 x 32-256 measured at theta = 0.5 on 1e5 uniform and clustered sets
LEAF_SIZE = 8

#: most particles in a group of targets that share one walk (Barnes 1990): the largest
#: nodes holding at most this many; for the open walk (fastest or within 25% of the fastest
#: of 64-512 on 1e5 uniform and clustered sets, 1% and all of them targets)
GROUP_SIZE = 256

#: the same for TreePM's short-range walk, whose lists end at r_cut: a group's list grows
#: with its width, so smaller groups pay (benchmarks/bench_treepm.py: 16-256 on the 2 x 16^3
#: and 2 x 32^3 boxes at z = 49 and GADGET-4's at z = 1, 1% to all of them targets: 64 was
#: fastest or within 10% of it in every case, 256 up to 1.8x slower)
SHORT_GROUP_SIZE = 64

#: GADGET's box check: a node is opened when the target is within this many sides of its centre
BOX_FACTOR = 0.6

_LEVELS = 21  # Morton bits per axis: 3 x 21 = 63

# columns of the float node table, one 128-byte row per node (two cache lines)
_CX, _CY, _CZ, _SX, _SY, _SZ, _M, _L, _HMAX = 0, 1, 2, 3, 4, 5, 6, 7, 8
_QXX, _QYY, _QZZ, _QXY, _QXZ, _QYZ, _T = 9, 10, 11, 12, 13, 14, 15
_NF = 16
# columns of the integer node table
_NEXT, _START, _END, _LEAF = 0, 1, 2, 3

_SQRT_PI = math.sqrt(math.pi)


@numba.njit(inline="always", **_JIT)
def _spread(v: np.uint64) -> np.uint64:
    """The 21 low bits of v, moved to every third bit (bit k to bit 3k)."""
    v &= np.uint64(0x1FFFFF)
    v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
    return v


@numba.njit(parallel=True, **_JIT)
def _morton_keys(pos: np.ndarray, corner: np.ndarray, side: float) -> np.ndarray:
    """Morton keys of positions in the cube ``[corner, corner + side)`` (x bit above y above z)."""
    n = pos.shape[0]
    keys = np.empty(n, dtype=np.uint64)
    scale = (1 << _LEVELS) / side
    top = (1 << _LEVELS) - 1
    for i in numba.prange(n):
        ix = min(max(int((pos[i, 0] - corner[0]) * scale), 0), top)
        iy = min(max(int((pos[i, 1] - corner[1]) * scale), 0), top)
        iz = min(max(int((pos[i, 2] - corner[2]) * scale), 0), top)
        keys[i] = (
            (_spread(np.uint64(ix)) << np.uint64(2))
            | (_spread(np.uint64(iy)) << np.uint64(1))
            | _spread(np.uint64(iz))
        )
    return keys


@numba.njit(**_JIT)
def _grow(a: np.ndarray, n: int) -> np.ndarray:
    b = np.empty((n, *a.shape[1:]), dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@numba.njit(**_JIT)
def _split(keys, corner, side, leaf_size):
    """Nodes of the sorted keys: integer table (next, start, end, leaf), centres and sides."""
    n = keys.shape[0]
    cap = max(64, 4 * (n // max(leaf_size, 1)) + 64)
    itab = np.empty((cap, 4), dtype=np.int64)
    geo = np.empty((cap, 4))  # centre x, y, z, side
    parent = np.empty(cap, dtype=np.int64)
    # explicit stack of (start, end, level, parent) and the cube centre
    stack_i = np.empty((8 * (_LEVELS + 2), 4), dtype=np.int64)
    stack_c = np.empty((8 * (_LEVELS + 2), 3))
    top = 0
    stack_i[0, 0], stack_i[0, 1], stack_i[0, 2], stack_i[0, 3] = 0, n, 0, -1
    for d in range(3):
        stack_c[0, d] = corner[d] + 0.5 * side
    top = 1
    nn = 0
    while top > 0:
        top -= 1
        s, e, lev, par = stack_i[top, 0], stack_i[top, 1], stack_i[top, 2], stack_i[top, 3]
        cx, cy, cz = stack_c[top, 0], stack_c[top, 1], stack_c[top, 2]
        if nn == itab.shape[0]:
            itab = _grow(itab, 2 * nn)
            geo = _grow(geo, 2 * nn)
            parent = _grow(parent, 2 * nn)
        me = nn
        nn += 1
        l_side = side / (1 << lev)
        itab[me, _START] = s
        itab[me, _END] = e
        geo[me, 0], geo[me, 1], geo[me, 2], geo[me, 3] = cx, cy, cz, l_side
        parent[me] = par
        leaf = e - s <= leaf_size or lev == _LEVELS
        itab[me, _LEAF] = 1 if leaf else 0
        if leaf:
            continue
        shift = np.uint64(3 * (_LEVELS - 1 - lev))
        # children in key order: child c holds the keys whose level-lev bits equal c; push in
        # reverse so that child 0 is popped (numbered) first
        ends = np.empty(8, dtype=np.int64)
        j = s
        for c in range(8):
            while j < e and ((keys[j] >> shift) & np.uint64(7)) == np.uint64(c):
                j += 1
            ends[c] = j
        q = 0.25 * l_side
        for c in range(7, -1, -1):
            cs = s if c == 0 else ends[c - 1]
            ce = ends[c]
            if ce == cs:
                continue
            stack_i[top, 0], stack_i[top, 1], stack_i[top, 2], stack_i[top, 3] = cs, ce, lev + 1, me
            stack_c[top, 0] = cx + (q if (c >> 2) & 1 else -q)
            stack_c[top, 1] = cy + (q if (c >> 1) & 1 else -q)
            stack_c[top, 2] = cz + (q if c & 1 else -q)
            top += 1
    # subtree sizes from the leaves up (a child is numbered after its parent): next = n + size
    size = np.ones(nn, dtype=np.int64)
    for k in range(nn - 1, 0, -1):
        size[parent[k]] += size[k]
    for k in range(nn):
        itab[k, _NEXT] = k + size[k]
    return itab[:nn].copy(), geo[:nn].copy()


@numba.njit(**_JIT)
def _moments(itab, geo, x, m, h):
    """Float node table: centre, centre of mass, mass, side, h_max, Q (traceless) and T."""
    nn = itab.shape[0]
    node = np.zeros((nn, _NF))
    for k in range(nn - 1, -1, -1):
        row = node[k]
        row[_CX], row[_CY], row[_CZ], row[_L] = geo[k, 0], geo[k, 1], geo[k, 2], geo[k, 3]
        mt = 0.0
        sx = 0.0
        sy = 0.0
        sz = 0.0
        hmax = 0.0
        if itab[k, _LEAF]:
            for j in range(itab[k, _START], itab[k, _END]):
                mt += m[j]
                sx += m[j] * x[j, 0]
                sy += m[j] * x[j, 1]
                sz += m[j] * x[j, 2]
                hmax = max(hmax, h[j])
        else:
            c = k + 1
            while c < itab[k, _NEXT]:
                mc = node[c, _M]
                mt += mc
                sx += mc * node[c, _SX]
                sy += mc * node[c, _SY]
                sz += mc * node[c, _SZ]
                hmax = max(hmax, node[c, _HMAX])
                c = itab[c, _NEXT]
        sx /= mt
        sy /= mt
        sz /= mt
        # second moments about the centre of mass: S_ab = sum m d_a d_b
        sxx = 0.0
        syy = 0.0
        szz = 0.0
        sxy = 0.0
        sxz = 0.0
        syz = 0.0
        if itab[k, _LEAF]:
            for j in range(itab[k, _START], itab[k, _END]):
                dx = x[j, 0] - sx
                dy = x[j, 1] - sy
                dz = x[j, 2] - sz
                sxx += m[j] * dx * dx
                syy += m[j] * dy * dy
                szz += m[j] * dz * dz
                sxy += m[j] * dx * dy
                sxz += m[j] * dx * dz
                syz += m[j] * dy * dz
        else:
            # parallel-axis theorem: a child's S about s is its own S plus m_c d d
            c = k + 1
            while c < itab[k, _NEXT]:
                mc = node[c, _M]
                dx = node[c, _SX] - sx
                dy = node[c, _SY] - sy
                dz = node[c, _SZ] - sz
                tc = node[c, _T]
                # the child's own S from its (Q, T): S = (Q + T 1) / 3
                sxx += (node[c, _QXX] + tc) / 3.0 + mc * dx * dx
                syy += (node[c, _QYY] + tc) / 3.0 + mc * dy * dy
                szz += (node[c, _QZZ] + tc) / 3.0 + mc * dz * dz
                sxy += node[c, _QXY] / 3.0 + mc * dx * dy
                sxz += node[c, _QXZ] / 3.0 + mc * dx * dz
                syz += node[c, _QYZ] / 3.0 + mc * dy * dz
                c = itab[c, _NEXT]
        t = sxx + syy + szz
        row[_SX], row[_SY], row[_SZ], row[_M], row[_HMAX] = sx, sy, sz, mt, hmax
        row[_QXX] = 3.0 * sxx - t
        row[_QYY] = 3.0 * syy - t
        row[_QZZ] = 3.0 * szz - t
        row[_QXY] = 3.0 * sxy
        row[_QXZ] = 3.0 * sxz
        row[_QYZ] = 3.0 * syz
        row[_T] = t
    return node


class Tree:
    """An octree over a particle set (see the module docstring); built by :func:`build`.

    Attributes
    ----------
    order : ndarray of int64, shape (N,)
        Sorted slot -> particle index (``x = pos[order]``).
    rank : ndarray of int64, shape (N,)
        Particle index -> sorted slot.
    x, m, h : ndarray
        Positions (N, 3), masses (N,) and softening supports (N,) in tree order.
    itab : ndarray of int64, shape (n_nodes, 4)
        Per node: next node after its subtree, first and one-past-last sorted slot, leaf flag.
    node : ndarray, shape (n_nodes, 16)
        Per node: cube centre (3), centre of mass (3), mass, side, h_max, traceless Q
        (xx, yy, zz, xy, xz, yz) and T = sum m d^2.
    """

    __slots__ = ("h", "itab", "m", "node", "order", "rank", "x")

    def __init__(self, order, rank, x, m, h, itab, node):
        self.order, self.rank, self.x, self.m, self.h = order, rank, x, m, h
        self.itab, self.node = itab, node

    @property
    def nbytes(self) -> int:
        """Bytes held by the tree's arrays."""
        return sum(getattr(self, a).nbytes for a in self.__slots__)


def build(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    box: float = 0.0,
    leaf_size: int = LEAF_SIZE,
) -> Tree:
    """Build the octree of a particle set.

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions (length); inside ``[0, box)`` when ``box > 0``.
    mass : ndarray, shape (N,)
        Masses (mass).
    h : ndarray, shape (N,)
        Spline softening supports (length).
    box : float
        Periodic box side (length): the root is the box; <= 0: the root is the smallest cube
        holding every particle (open boundaries).
    leaf_size : int
        Most particles in a leaf.

    Returns
    -------
    Tree
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    if box > 0.0:
        corner = np.zeros(3)
        side = float(box)
    else:
        lo = pos.min(axis=0)
        hi = pos.max(axis=0)
        side = float((hi - lo).max())
        side = side * (1.0 + 1e-9) if side > 0.0 else 1.0
        corner = lo - 0.5 * (side - (hi - lo))  # the cube centred on the particles' extent
    keys = _morton_keys(pos, corner, side)
    order = np.argsort(keys, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    keys = keys[order]
    x = np.ascontiguousarray(pos[order])
    m = np.ascontiguousarray(mass[order], dtype=np.float64)
    hs = np.ascontiguousarray(h[order], dtype=np.float64)
    itab, geo = _split(keys, corner, side, leaf_size)
    node = _moments(itab, geo, x, m, hs)
    return Tree(order, rank, x, m, hs, itab, node)


@numba.njit(inline="always", fastmath=_FAST, **_VEC)
def _erfc_derivatives(r: float, r_s: float) -> tuple[float, float, float, float]:
    """g = erfc(r / 2 r_s) / r and D1 = g'/r, D2 = D1'/r, D3 = D2'/r (see module docstring).

    With a = 1 / (2 r_s), F = erfc(a r) + t and t = 2 a r exp(-a^2 r^2) / sqrt(pi) (F is the
    force factor of kernel.short_range): D1 = -F / r^3, D2 = (3 F + 2 a^2 r^2 t) / r^5,
    D3 = -(15 F + 10 a^2 r^2 t + 4 a^4 r^4 t) / r^7. erfc and exp from
    :func:`hydrotools.gravity.kernel.erfc_exp` (3e-13), all four zero beyond a r = 6.5.
    """
    a = 0.5 / r_s
    ar = a * r
    inside = 1.0 if ar < ERFC_X_MAX else 0.0
    arc = min(ar, ERFC_X_MAX)
    e, gauss = erfc_exp(arc)
    e *= inside
    t = 2.0 * arc / _SQRT_PI * gauss * inside
    f = e + t
    inv_r = 1.0 / r
    inv_r2 = inv_r * inv_r
    a2r2 = arc * arc
    d1 = -f * inv_r2 * inv_r
    d2 = (3.0 * f + 2.0 * a2r2 * t) * inv_r2 * inv_r2 * inv_r
    d3 = -(15.0 * f + a2r2 * t * (10.0 + 4.0 * a2r2)) * inv_r2 * inv_r2 * inv_r2 * inv_r
    return e * inv_r, d1, d2, d3


@numba.njit(**_JIT)
def _group_ranges(
    itab: np.ndarray, node: np.ndarray, group_size: int, max_side: float
) -> tuple[np.ndarray, np.ndarray]:
    """Sorted-slot ranges ``[start, end)`` of the groups: the largest nodes holding at most
    ``group_size`` particles and narrower than ``max_side``; a leaf wider than that gives one
    group per particle."""
    nn = itab.shape[0]
    lo = np.empty(itab[0, _END], dtype=np.int64)
    hi = np.empty(itab[0, _END], dtype=np.int64)
    k = 0
    n = 0
    while n < nn:
        small = itab[n, _END] - itab[n, _START] <= group_size and node[n, _L] < max_side
        if small or itab[n, _LEAF]:
            if small:
                lo[k] = itab[n, _START]
                hi[k] = itab[n, _END]
                k += 1
            else:
                for j in range(itab[n, _START], itab[n, _END]):
                    lo[k] = j
                    hi[k] = j + 1
                    k += 1
            n = itab[n, _NEXT]
        else:
            n += 1
    return lo[:k].copy(), hi[:k].copy()


@numba.njit(inline="always", **_JIT)
def _wrap(d: float, box: float, half: float) -> float:
    if d > half:
        return d - box
    if d < -half:
        return d + box
    return d


@numba.njit(inline="always", **_JIT)
def _image(v: float, c: float, box: float, half: float) -> float:
    """The periodic image of coordinate v nearest to c."""
    d = v - c
    if d > half:
        return v - box
    if d < -half:
        return v + box
    return v


@numba.njit(inline="always", **_JIT)
def _push(a: np.ndarray, n: int, v: int) -> np.ndarray:
    if n == a.shape[0]:
        a = _grow(a, 2 * n)
    a[n] = v
    return a


@numba.njit(inline="always", fastmath=_FAST, **_VEC)
def _nodes_newton(xi, yi, zi, sx, sy, sz, mm, q):
    """Monopole + quadrupole of the listed nodes at (xi, yi, zi): a / G and phi / G."""
    ax = 0.0
    ay = 0.0
    az = 0.0
    phi = 0.0
    for b in range(sx.shape[0]):
        dx = xi - sx[b]
        dy = yi - sy[b]
        dz = zi - sz[b]
        r2 = dx * dx + dy * dy + dz * dz
        qrx = q[0, b] * dx + q[3, b] * dy + q[4, b] * dz
        qry = q[3, b] * dx + q[1, b] * dy + q[5, b] * dz
        qrz = q[4, b] * dx + q[5, b] * dy + q[2, b] * dz
        rqr = dx * qrx + dy * qry + dz * qrz
        inv_r2 = 1.0 / r2
        inv_r = math.sqrt(inv_r2)
        inv_r3 = inv_r * inv_r2
        inv_r5 = inv_r3 * inv_r2
        c = -mm[b] * inv_r3 - 2.5 * rqr * inv_r5 * inv_r2
        ax += c * dx + qrx * inv_r5
        ay += c * dy + qry * inv_r5
        az += c * dz + qrz * inv_r5
        phi -= mm[b] * inv_r + 0.5 * rqr * inv_r5
    return ax, ay, az, phi


@numba.njit(inline="always", fastmath=_FAST, **_VEC)
def _nodes_short(xi, yi, zi, sx, sy, sz, mm, q, tt, r_s):
    """The same for the truncated kernel erfc(r / 2 r_s) / r; the nodes' centres of mass at
    the target's nearest images already (the group's lists are shifted)."""
    ax = 0.0
    ay = 0.0
    az = 0.0
    phi = 0.0
    for b in range(sx.shape[0]):
        dx = xi - sx[b]
        dy = yi - sy[b]
        dz = zi - sz[b]
        r2 = dx * dx + dy * dy + dz * dz
        qrx = q[0, b] * dx + q[3, b] * dy + q[4, b] * dz
        qry = q[3, b] * dx + q[1, b] * dy + q[5, b] * dz
        qrz = q[4, b] * dx + q[5, b] * dy + q[2, b] * dz
        rqr = dx * qrx + dy * qry + dz * qrz
        g, d1, d2, d3 = _erfc_derivatives(math.sqrt(r2), r_s)
        t = tt[b]
        # S = (Q + T 1) / 3: S r, r.S.r and tr S = T
        rsr = (rqr + t * r2) / 3.0
        c = mm[b] * d1 + 0.5 * d2 * t + 0.5 * d3 * rsr
        c2 = d2 / 3.0
        ax += c * dx + c2 * (qrx + t * dx)
        ay += c * dy + c2 * (qry + t * dy)
        az += c * dz + c2 * (qrz + t * dz)
        phi -= mm[b] * g + 0.5 * (d1 * t + d2 * rsr)
    return ax, ay, az, phi


@numba.njit(inline="always", fastmath=_FAST, **_VEC)
def _pairs_newton(xi, yi, zi, px, py, pz, pm):
    """Newtonian pair terms of the listed particles at (xi, yi, zi) (none closer than h)."""
    ax = 0.0
    ay = 0.0
    az = 0.0
    phi = 0.0
    for j in range(px.shape[0]):
        dx = xi - px[j]
        dy = yi - py[j]
        dz = zi - pz[j]
        inv_r2 = 1.0 / (dx * dx + dy * dy + dz * dz)
        inv_r = math.sqrt(inv_r2)
        mr = pm[j] * inv_r
        mr3 = mr * inv_r2
        ax -= mr3 * dx
        ay -= mr3 * dy
        az -= mr3 * dz
        phi -= mr
    return ax, ay, az, phi


@numba.njit(inline="always", fastmath=_FAST, **_VEC)
def _pairs_softened(xi, yi, zi, hi, i, px, py, pz, pm, ph, pj):
    """Softened pair terms of the listed particles (slots pj) at target slot i.

    One vector pass with Newton's 1/r at max(r, h) (finite for the target itself), then a
    scalar pass that swaps in the spline for the few pairs closer than h and drops i itself.
    """
    ax = 0.0
    ay = 0.0
    az = 0.0
    phi = 0.0
    n_soft = 0
    for j in range(px.shape[0]):
        dx = xi - px[j]
        dy = yi - py[j]
        dz = zi - pz[j]
        r2 = dx * dx + dy * dy + dz * dz
        hh = max(hi, ph[j])
        hh2 = hh * hh
        n_soft += r2 < hh2
        inv_r2 = 1.0 / max(r2, hh2)
        inv_r = math.sqrt(inv_r2)
        mr = pm[j] * inv_r
        mr3 = mr * inv_r2
        ax -= mr3 * dx
        ay -= mr3 * dy
        az -= mr3 * dz
        phi -= mr
    if n_soft:
        for j in range(px.shape[0]):
            dx = xi - px[j]
            dy = yi - py[j]
            dz = zi - pz[j]
            r2 = dx * dx + dy * dy + dz * dz
            hh = max(hi, ph[j])
            if r2 >= hh * hh:
                continue
            mr = pm[j] / hh
            mr3 = mr / (hh * hh)
            ax += mr3 * dx
            ay += mr3 * dy
            az += mr3 * dz
            phi += mr
            if pj[j] == i:
                continue
            f, w = softened(r2, hh)
            ax -= pm[j] * f * dx
            ay -= pm[j] * f * dy
            az -= pm[j] * f * dz
            phi -= pm[j] * w
    return ax, ay, az, phi


@numba.njit(inline="always", fastmath=_FAST, **_VEC)
def _pairs_short(xi, yi, zi, hi, i, px, py, pz, pm, ph, pj, r_s, r_cut2):
    """Short-range pair terms of the listed particles (slots pj, at the target's nearest
    images) at target slot i, each pair cut at ``r_cut`` (GADGET's per-pair cut).

    One vector pass over the Newtonian pairs (r >= h; the others masked out), then a scalar
    pass over the few pairs closer than h, with the spline, that drops i itself.
    """
    a = 0.5 / r_s
    ax = 0.0
    ay = 0.0
    az = 0.0
    phi = 0.0
    n_soft = 0
    for j in range(px.shape[0]):
        dx = xi - px[j]
        dy = yi - py[j]
        dz = zi - pz[j]
        r2 = dx * dx + dy * dy + dz * dz
        hh = max(hi, ph[j])
        hh2 = hh * hh
        n_soft += r2 < hh2
        keep = 1.0 if (r2 >= hh2 and r2 <= r_cut2) else 0.0
        rr = max(r2, hh2)
        inv_r = 1.0 / math.sqrt(rr)
        x = min(a * rr * inv_r, ERFC_X_MAX)
        e, gauss = erfc_exp(x)
        ff = e + 2.0 / _SQRT_PI * x * gauss
        mr = keep * pm[j] * inv_r
        mr3 = mr * inv_r * inv_r * ff
        ax -= mr3 * dx
        ay -= mr3 * dy
        az -= mr3 * dz
        phi -= mr * e
    if n_soft:
        for j in range(px.shape[0]):
            dx = xi - px[j]
            dy = yi - py[j]
            dz = zi - pz[j]
            r2 = dx * dx + dy * dy + dz * dz
            hh = max(hi, ph[j])
            if r2 >= hh * hh or r2 > r_cut2 or pj[j] == i:
                continue
            f, w = softened(r2, hh)
            x = a * math.sqrt(r2)
            e, gauss = erfc_exp(min(x, ERFC_X_MAX))
            ff = e + 2.0 / _SQRT_PI * x * gauss
            ax -= pm[j] * f * ff * dx
            ay -= pm[j] * f * ff * dy
            az -= pm[j] * f * ff * dz
            phi -= pm[j] * w * e
    return ax, ay, az, phi


@numba.njit(**_JIT)
def _collect(
    itab, node, c, w, hg, theta2, relative, limit, box, r_cut, nodes, far, near
) -> tuple[int, int, int]:
    """One group's walk: the accepted nodes, the leaves of Newtonian pairs only and the
    other leaves into ``nodes``, ``far``, ``near``; their counts, or -1s if one overflowed.

    ``c``, ``w``: the group's box (centre and half-widths), ``hg`` its largest softening,
    ``limit`` alpha times its smallest |a_old| (the relative criterion's, if ``relative``;
    else the geometric one with ``theta2``), ``box > 0``:
    periodic short range cut at ``r_cut``. (A function of its own, writing into arrays it
    does not resize: growing the lists in the walk's loop cost reference counting per node.)
    """
    nn = itab.shape[0]
    periodic = box > 0.0
    half = 0.5 * box
    r_cut2 = r_cut * r_cut
    cx, cy, cz = c
    wx, wy, wz = w
    big = half - r_cut - 2.0 * max(wx, wy, wz)
    n_nodes = 0
    n_far = 0
    n_near = 0
    n = 0
    while n < nn:
        side = node[n, _L]
        ex = node[n, _CX] - cx
        ey = node[n, _CY] - cy
        ez = node[n, _CZ] - cz
        if periodic:
            ex = _wrap(ex, box, half)
            ey = _wrap(ey, box, half)
            ez = _wrap(ez, box, half)
        # per-axis gaps between the group's box and the node's cube
        ex = abs(ex) - wx
        ey = abs(ey) - wy
        ez = abs(ez) - wz
        gx = max(ex - 0.5 * side, 0.0)
        gy = max(ey - 0.5 * side, 0.0)
        gz = max(ez - 0.5 * side, 0.0)
        gap2 = gx * gx + gy * gy + gz * gz
        if periodic and gap2 > r_cut2:
            n = itab[n, _NEXT]  # wholly beyond the short-range cut-off
            continue
        if relative or not periodic:
            # the least distance from the group's box to the node's centre of mass
            dx = node[n, _SX] - cx
            dy = node[n, _SY] - cy
            dz = node[n, _SZ] - cz
            if periodic:
                dx = _wrap(dx, box, half)
                dy = _wrap(dy, box, half)
                dz = _wrap(dz, box, half)
            dx = max(abs(dx) - wx, 0.0)
            dy = max(abs(dy) - wy, 0.0)
            dz = max(abs(dz) - wz, 0.0)
            r2 = dx * dx + dy * dy + dz * dz
            if relative:
                opened = node[n, _M] * side * side > limit * r2 * r2
            else:
                opened = side * side > theta2 * r2
        else:
            opened = side * side > theta2 * gap2
        if not opened:
            lim = BOX_FACTOR * side
            opened = ex < lim and ey < lim and ez < lim
        hh = max(hg, node[n, _HMAX])
        soft = gap2 < hh * hh
        opened = opened or soft or (periodic and side > big)
        if not opened:
            if n_nodes == nodes.shape[0]:
                return -1, -1, -1
            nodes[n_nodes] = n
            n_nodes += 1
            n = itab[n, _NEXT]
        elif itab[n, _LEAF]:
            if soft or periodic:
                if n_near == near.shape[0]:
                    return -1, -1, -1
                near[n_near] = n
                n_near += 1
            else:
                if n_far == far.shape[0]:
                    return -1, -1, -1
                far[n_far] = n
                n_far += 1
            n = itab[n, _NEXT]
        else:
            n += 1  # opened: descend to the first child
    return n_nodes, n_far, n_near


@numba.njit(parallel=True, fastmath=_FAST, **_VEC)
def _walk(
    x,
    m,
    h,
    itab,
    node,
    slots,
    g_lo,
    g_hi,
    theta2,
    alpha,
    a_old,
    box,
    r_s,
    r_cut,
    acc,
    pot,
):
    """Walk the tree once per group of targets, then sum the lists for each target in it.

    Group g holds the targets ``slots[g_lo[g]:g_hi[g]]`` (sorted slots); rows k of acc/pot
    are for slots[k]. ``alpha > 0`` selects the relative criterion with ``a_old[k]`` (|a|
    over G of slots[k]'s particle), else the geometric one with ``theta2 = theta^2``.
    ``box > 0``: periodic short range with split ``r_s`` and cut-off ``r_cut``; every group's
    box is then narrower than ``box - 2 r_cut`` (:func:`_group_ranges`), so that the image of
    a listed node or particle nearest to the group's centre is the nearest image for each of
    its targets wherever a pair lies within r_cut (and beyond half the box, so cut, where not).
    """
    periodic = box > 0.0
    half = 0.5 * box
    r_cut2 = r_cut * r_cut
    relative = alpha > 0.0
    for g in numba.prange(g_lo.shape[0]):
        lo = g_lo[g]
        hi = g_hi[g]
        # the group's box (centre c, half-widths w), its largest softening, smallest |a_old|
        x0, y0, z0 = np.inf, np.inf, np.inf
        x1, y1, z1 = -np.inf, -np.inf, -np.inf
        hg = 0.0
        a_min = np.inf
        for k in range(lo, hi):
            i = slots[k]
            x0 = min(x0, x[i, 0])
            y0 = min(y0, x[i, 1])
            z0 = min(z0, x[i, 2])
            x1 = max(x1, x[i, 0])
            y1 = max(y1, x[i, 1])
            z1 = max(z1, x[i, 2])
            hg = max(hg, h[i])
            a_min = min(a_min, a_old[k])
        cx, cy, cz = 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (z0 + z1)
        wx, wy, wz = 0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * (z1 - z0)
        # interaction lists: accepted nodes; leaves of Newtonian pairs only; other leaves
        cap = 1024
        while True:
            nodes = np.empty(cap, dtype=np.int64)
            far = np.empty(cap, dtype=np.int64)
            near = np.empty(cap, dtype=np.int64)
            n_nodes, n_far, n_near = _collect(
                itab,
                node,
                (cx, cy, cz),
                (wx, wy, wz),
                hg,
                theta2,
                relative,
                alpha * a_min,
                box,
                r_cut,
                nodes,
                far,
                near,
            )
            if n_nodes >= 0:
                break
            cap *= 4
        # the lists as contiguous columns, so that the sums below run as vector loops; in a
        # periodic box at the images nearest to the group's centre
        ns = n_nodes
        nsx = np.empty(ns)
        nsy = np.empty(ns)
        nsz = np.empty(ns)
        nm = np.empty(ns)
        nq = np.empty((6, ns))
        nt = np.empty(ns)
        for q in range(ns):
            b = nodes[q]
            if periodic:
                nsx[q] = _image(node[b, _SX], cx, box, half)
                nsy[q] = _image(node[b, _SY], cy, box, half)
                nsz[q] = _image(node[b, _SZ], cz, box, half)
            else:
                nsx[q] = node[b, _SX]
                nsy[q] = node[b, _SY]
                nsz[q] = node[b, _SZ]
            nm[q] = node[b, _M]
            for c in range(6):
                nq[c, q] = node[b, _QXX + c]
            nt[q] = node[b, _T]
        nf = 0
        for q in range(n_far):
            nf += itab[far[q], _END] - itab[far[q], _START]
        fx = np.empty(nf)
        fy = np.empty(nf)
        fz = np.empty(nf)
        fm = np.empty(nf)
        c = 0
        for q in range(n_far):
            for j in range(itab[far[q], _START], itab[far[q], _END]):
                fx[c] = x[j, 0]
                fy[c] = x[j, 1]
                fz[c] = x[j, 2]
                fm[c] = m[j]
                c += 1
        nu = 0
        for q in range(n_near):
            nu += itab[near[q], _END] - itab[near[q], _START]
        ux = np.empty(nu)
        uy = np.empty(nu)
        uz = np.empty(nu)
        um = np.empty(nu)
        uh = np.empty(nu)
        uj = np.empty(nu, dtype=np.int64)
        c = 0
        for q in range(n_near):
            for j in range(itab[near[q], _START], itab[near[q], _END]):
                if periodic:
                    ux[c] = _image(x[j, 0], cx, box, half)
                    uy[c] = _image(x[j, 1], cy, box, half)
                    uz[c] = _image(x[j, 2], cz, box, half)
                else:
                    ux[c] = x[j, 0]
                    uy[c] = x[j, 1]
                    uz[c] = x[j, 2]
                um[c] = m[j]
                uh[c] = h[j]
                uj[c] = j
                c += 1
        for k in range(lo, hi):
            i = slots[k]
            xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
            hi_ = h[i]
            if periodic:
                # the other leaves: softened pairs with the short range's factors, each cut at
                # r_cut (GADGET's per-pair cut: the same pair set around every particle, so a
                # lattice feels no force; summing whole leaves made it depend on the leaf
                # boundaries)
                ax, ay, az, phi = _nodes_short(xi, yi, zi, nsx, nsy, nsz, nm, nq, nt, r_s)
                bx, by, bz, bphi = _pairs_short(
                    xi, yi, zi, hi_, i, ux, uy, uz, um, uh, uj, r_s, r_cut2
                )
            else:
                ax, ay, az, phi = _nodes_newton(xi, yi, zi, nsx, nsy, nsz, nm, nq)
                bx, by, bz, bphi = _pairs_newton(xi, yi, zi, fx, fy, fz, fm)
                ax += bx
                ay += by
                az += bz
                phi += bphi
                bx, by, bz, bphi = _pairs_softened(xi, yi, zi, hi_, i, ux, uy, uz, um, uh, uj)
            acc[k, 0] = ax + bx
            acc[k, 1] = ay + by
            acc[k, 2] = az + bz
            pot[k] = phi + bphi


def _evaluate(
    tree: Tree,
    targets: np.ndarray,
    theta: float,
    err_tol_force: float,
    old_acc: np.ndarray | None,
    box: float,
    r_s: float,
    r_cut: float,
    group_size: int,
) -> tuple[np.ndarray, np.ndarray]:
    targets = np.asarray(targets, dtype=np.int64)
    slots = tree.rank[targets]
    walk_order = np.argsort(slots, kind="stable")  # walk in tree order: neighbours share nodes
    s = np.ascontiguousarray(slots[walk_order])
    # periodic: groups narrower than box - 2 r_cut (see _walk)
    max_side = box - 2.0 * r_cut if box > 0.0 else np.inf
    lo, hi = _group_ranges(tree.itab, tree.node, group_size, max_side)
    g_lo = np.searchsorted(s, lo)
    g_hi = np.searchsorted(s, hi)
    keep = g_hi > g_lo
    g_lo = np.ascontiguousarray(g_lo[keep])
    g_hi = np.ascontiguousarray(g_hi[keep])
    if old_acc is not None:
        a_old = np.sqrt((old_acc[targets[walk_order]] ** 2).sum(axis=1))
        alpha = float(err_tol_force)
    else:
        a_old = np.zeros(s.size)
        alpha = 0.0
    acc_w = np.empty((s.size, 3))
    pot_w = np.empty(s.size)
    # groups differ in cost (clustered sets): hand them to the threads a few at a time
    chunk = numba.get_parallel_chunksize()
    numba.set_parallel_chunksize(4)
    try:
        _walk(
            tree.x,
            tree.m,
            tree.h,
            tree.itab,
            tree.node,
            s,
            g_lo,
            g_hi,
            float(theta) ** 2,
            alpha,
            a_old,
            float(box),
            float(r_s),
            float(r_cut),
            acc_w,
            pot_w,
        )
    finally:
        numba.set_parallel_chunksize(chunk)
    acc = np.empty_like(acc_w)
    pot = np.empty_like(pot_w)
    acc[walk_order] = acc_w
    pot[walk_order] = pot_w
    return acc, pot


def tree_forces(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    *,
    theta: float = 0.5,
    err_tol_force: float = 0.005,
    old_acc: np.ndarray | None = None,
    leaf_size: int = LEAF_SIZE,
    group_size: int = GROUP_SIZE,
) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations and potentials over G of ``targets``, open boundaries (Barnes-Hut).

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions (length).
    mass : ndarray, shape (N,)
        Masses (mass).
    h : ndarray, shape (N,)
        Spline softening supports ``2.8 epsilon`` (length); a pair uses the larger.
    targets : ndarray of int, shape (K,)
        Particles whose forces are wanted; every particle is a source.
    theta : float
        Geometric opening angle (ErrTolTheta), used when ``old_acc`` is None.
    err_tol_force : float
        Relative criterion's alpha (ErrTolForceAcc), used when ``old_acc`` is given.
    old_acc : ndarray, shape (N, 3), optional
        Previous accelerations over G of all particles (mass length^-2): selects the relative
        criterion.
    leaf_size : int
        Most particles in a leaf.
    group_size : int
        Most particles in a group of targets sharing one walk.

    Returns
    -------
    acc : ndarray, shape (K, 3)
        Accelerations over G (mass length^-2).
    pot : ndarray, shape (K,)
        Potentials over G (mass length^-1), the particle itself excluded.
    """
    tree = build(pos, mass, h, 0.0, leaf_size)
    return _evaluate(tree, targets, theta, err_tol_force, old_acc, 0.0, 0.0, 0.0, group_size)


def short_range(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    box: float,
    r_s: float,
    r_cut: float,
    *,
    theta: float = 0.5,
    err_tol_force: float = 0.005,
    old_acc: np.ndarray | None = None,
    leaf_size: int = LEAF_SIZE,
    group_size: int = SHORT_GROUP_SIZE,
) -> tuple[np.ndarray, np.ndarray]:
    """TreePM's short-range accelerations and potentials over G in a periodic box.

    The tree walk of :func:`tree_forces` with every node and particle at its nearest image,
    TreePM's erfc factors on pairs and the truncated kernel's multipole expansion on nodes,
    and no node beyond ``r_cut`` (Springel 2005, section 3.1; module docstring).

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions in ``[0, box)`` (length).
    mass, h, targets, theta, err_tol_force, old_acc, leaf_size, group_size
        As in :func:`tree_forces`.
    box : float
        Periodic box side (length).
    r_s : float
        Split scale (length): ``ASMTH x box / PMGRID``.
    r_cut : float
        Short-range cut-off (length): ``RCUT x r_s``, below ``box / 2``.

    Returns
    -------
    acc : ndarray, shape (K, 3)
        Short-range accelerations over G (mass length^-2).
    pot : ndarray, shape (K,)
        Short-range potentials over G (mass length^-1), the particle itself excluded.
    """
    if not (box > 0.0 and r_s > 0.0 and 0.0 < r_cut <= 0.5 * box):
        raise ValueError(f"need box > 0, r_s > 0 and 0 < r_cut <= box/2, got {box}, {r_s}, {r_cut}")
    tree = build(pos, mass, h, box, leaf_size)
    return _evaluate(tree, targets, theta, err_tol_force, old_acc, box, r_s, r_cut, group_size)


def tree_method(pos, mass, h, targets, box, solver, old_acc):
    """The ``tree`` entry of :data:`hydrotools.gravity.solver.METHODS` (open boundaries)."""
    if box > 0.0:
        raise InputError("method tree has open boundaries; a periodic box needs treepm")
    if solver.opening == "geometric":
        old_acc = None
    return tree_forces(
        pos,
        mass,
        h,
        targets,
        theta=solver.theta,
        err_tol_force=solver.err_tol_force,
        old_acc=old_acc,
    )
