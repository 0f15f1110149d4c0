"""The particle-mesh long-range force of TreePM (Springel 2005, section 3.1).

The masses are assigned to a periodic mesh of ``n^3`` nodes ``x = (i, j, k) L / n`` with the
cloud-in-cell (CIC) or triangular-shaped-cloud (TSC) window (Hockney & Eastwood 1988, ch. 5),
the mesh transformed with an FFT, multiplied by the long-range Green's function

    G(k) = -4 pi exp(-k^2 r_s^2) / (k^2 W(k)^2),   W(k) = prod_axes sinc(k_a L / 2n)^p

(Springel 2005, section 3.1, with the window deconvolved: once for the assignment, once for the
interpolation; p = 2 for CIC, 3 for TSC), and the accelerations obtained spectrally,
``a_k = -i k phi_k``, one inverse FFT per axis, then interpolated back to the particles with the
same window as the assignment. The ``k = 0`` mode is dropped: the potential is that of the
density contrast (the mean density, a uniform background, subtracted), as in every periodic code.

Why spectral differences and not GADGET-2's four-point finite differences of the potential mesh:
``i k`` is exact for every mode the Gaussian lets through, where the four-point stencil's error,
``(k dx)^4 / 30``, is 1% of a mode at ``k dx = 0.75`` — that is, it adds to the anisotropy of the
force near the split scale. It costs three more inverse FFTs of the mesh, a few milliseconds at
64^3. The operator stays antisymmetric (the Nyquist plane of each derivative is set to zero, so
that the derivative of a real field is real), and with the interpolation the transpose of the
assignment the mesh force conserves momentum: the forces of all particles sum to round-off, and
no particle feels its own mass.

Interlacing (Hockney & Eastwood 1988, section 7-8): the forces and potentials are the mean of
two meshes, the second shifted by half a cell along each axis. The shift flips the sign of the
aliases of odd order, so their error cancels in the mean: for a pair at 2-4 r_s (where the
mesh's anisotropy peaks) the largest error of 40 random pairs fell from 3.6e-3 to 3.7e-4 with
TSC, and from 2.7e-2 to 7e-3 with CIC, for twice the mesh work. (The optimal influence
function of Hockney & Eastwood, the alias sums in the Green's function, changed these by under
10%: the error left is the part that depends on where a particle sits in its cell, which no
Green's function can remove.)

The assignment is deterministic and race-free: particles are bucketed by the mesh plane their
window starts on (a stable counting sort), and a ``prange`` over planes lets each plane gather
the contributions of the buckets that reach it, in particle order; the result does not depend on
the thread count. FFTs are scipy's with one worker per numba thread, for any mesh size (powers
of two and other products of small primes are fastest; odd sizes have no Nyquist plane).
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np
import scipy.fft

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

#: window name -> its number of nodes per axis (and the power of sinc in its transform)
ORDERS = {"cic": 2, "tsc": 3}


@numba.njit(inline="always", **_JIT)
def _window(u: float, order: int) -> tuple[int, float, float, float]:
    """First node and the weights of the (up to) three nodes a particle at ``u`` (in mesh
    cells) is spread over: CIC (``order`` 2) or TSC (3; the third weight 0 for CIC)."""
    if order == 2:
        i = math.floor(u)
        d = u - i
        return int(i), 1.0 - d, d, 0.0
    i = math.floor(u + 0.5)
    d = u - i
    return int(i) - 1, 0.5 * (0.5 - d) ** 2, 0.75 - d * d, 0.5 * (0.5 + d) ** 2


@numba.njit(cache=True, nogil=True)
def _buckets(pos: np.ndarray, n: int, cell: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """The particles in order of the first x plane of their window (stable counting sort):
    ``order_[start[p]:start[p + 1]]`` start on plane ``p``."""
    m = pos.shape[0]
    first = np.empty(m, dtype=np.int64)
    count = np.zeros(n + 1, dtype=np.int64)
    for j in range(m):
        i0 = _window(pos[j, 0] / cell, order)[0] % n
        first[j] = i0
        count[i0 + 1] += 1
    for p in range(n):
        count[p + 1] += count[p]
    start = count.copy()
    fill = count[:n].copy()
    order_ = np.empty(m, dtype=np.int64)
    for j in range(m):
        order_[fill[first[j]]] = j
        fill[first[j]] += 1
    return order_, start


@numba.njit(parallel=True, **_JIT)
def _stencils(
    pos: np.ndarray, targets: np.ndarray, n: int, cell: float, order: int
) -> tuple[np.ndarray, np.ndarray]:
    """The window of each listed particle: mesh indices (wrapped) and weights per axis.

    Returns ``idx`` (K, 3, order) int64 and ``w`` (K, 3, order): particle ``targets[k]``
    reaches the nodes ``idx[k, a, :]`` along axis a with the weights ``w[k, a, :]``. (Once
    per particle: the assignment and interpolation loops had recomputed them, with an
    integer modulo per node, for 2/3 of their time.)
    """
    m = targets.shape[0]
    idx = np.empty((m, 3, order), dtype=np.int64)
    w = np.empty((m, 3, order))
    for k in numba.prange(m):
        j = targets[k]
        for a in range(3):
            i0, w0, w1, w2 = _window(pos[j, a] / cell, order)
            ws = (w0, w1, w2)
            for c in range(order):
                idx[k, a, c] = (i0 + c) % n
                w[k, a, c] = ws[c]
    return idx, w


@numba.njit(parallel=True, **_JIT)
def assign(pos: np.ndarray, mass: np.ndarray, n: int, box: float, order: int) -> np.ndarray:
    """Mass density on the periodic mesh (mass / length^3), CIC or TSC.

    Parameters
    ----------
    pos : ndarray, shape (M, 3)
        Positions in ``[0, box)`` (length).
    mass : ndarray, shape (M,)
        Masses (mass).
    n : int
        Mesh nodes per side.
    box : float
        Box side (length).
    order : int
        Nodes per axis of the window: 2 (CIC) or 3 (TSC).

    Returns
    -------
    ndarray, shape (n, n, n)
        The density at the nodes ``(i, j, k) box / n``; its sum times the cell volume is the
        total mass.
    """
    cell = box / n
    inv_vol = 1.0 / (cell * cell * cell)
    order_, start = _buckets(pos, n, cell, order)
    idx, w = _stencils(pos, order_, n, cell, order)  # in bucket order
    rho = np.zeros((n, n, n))
    for p in numba.prange(n):
        for t in range(order):
            b = (p - t) % n
            for q in range(start[b], start[b + 1]):
                j = order_[q]
                mx = mass[j] * inv_vol * w[q, 0, t]
                for a in range(order):
                    y = idx[q, 1, a]
                    my = mx * w[q, 1, a]
                    for c in range(order):
                        rho[p, y, idx[q, 2, c]] += my * w[q, 2, c]
    return rho


@numba.njit(parallel=True, **_JIT)
def _gather(mesh: np.ndarray, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Values of one mesh (n, n, n) at the particles of the stencils ``idx``, ``w``."""
    order = idx.shape[2]
    out = np.zeros(idx.shape[0])
    for k in numba.prange(idx.shape[0]):
        v = 0.0
        for a in range(order):
            x = idx[k, 0, a]
            for b in range(order):
                y = idx[k, 1, b]
                wab = w[k, 0, a] * w[k, 1, b]
                for c in range(order):
                    v += wab * w[k, 2, c] * mesh[x, y, idx[k, 2, c]]
        out[k] = v
    return out


def interpolate(
    meshes: np.ndarray, pos: np.ndarray, targets: np.ndarray, box: float, order: int
) -> np.ndarray:
    """Values of ``meshes`` (shape (F, n, n, n)) at the targets' positions, with the
    assignment's window (so that the interpolation is the assignment's transpose).

    Returns
    -------
    ndarray, shape (len(targets), F)
    """
    n = meshes.shape[1]
    idx, w = _stencils(pos, np.asarray(targets, dtype=np.int64), n, box / n, order)
    return np.stack([_gather(np.ascontiguousarray(f), idx, w) for f in meshes], axis=1)


def _wavenumbers(n: int, box: float, half: bool) -> tuple[np.ndarray, np.ndarray]:
    """Wavenumbers of one axis of an n-point transform (rfft's half axis if ``half``) and the
    same with the Nyquist mode zeroed, for the derivative."""
    k = 2.0 * np.pi / box * (np.fft.rfftfreq(n) if half else np.fft.fftfreq(n)) * n
    kd = k.copy()
    if n % 2 == 0:
        kd[n // 2] = 0.0
    return k, kd


@functools.lru_cache(maxsize=4)
def green(n: int, box: float, r_s: float, order: int) -> np.ndarray:
    """The long-range Green's function over G on the rfft half of the mesh's wavevectors:
    ``-4 pi exp(-k^2 r_s^2) / (k^2 W(k)^2)``, 0 at ``k = 0`` (Springel 2005, section 3.1, the
    window deconvolved for the assignment and the interpolation)."""
    kx, _ = _wavenumbers(n, box, half=False)
    kz, _ = _wavenumbers(n, box, half=True)
    cell = box / n
    # np.sinc(x) = sin(pi x) / (pi x): W per axis is sinc(k cell / 2)^order
    wx = np.sinc(kx * cell / (2.0 * np.pi)) ** order
    wz = np.sinc(kz * cell / (2.0 * np.pi)) ** order
    k2 = kx[:, None, None] ** 2 + kx[None, :, None] ** 2 + kz[None, None, :] ** 2
    window = wx[:, None, None] * wx[None, :, None] * wz[None, None, :]
    k2[0, 0, 0] = 1.0
    g = -4.0 * np.pi * np.exp(-k2 * r_s * r_s) / (k2 * window * window)
    g[0, 0, 0] = 0.0
    return g


def _one_mesh(
    pos: np.ndarray,
    mass: np.ndarray,
    targets: np.ndarray,
    box: float,
    n: int,
    r_s: float,
    order: int,
) -> np.ndarray:
    """Potential and acceleration (over G) at the targets from one mesh: (N, 4)."""
    workers = numba.get_num_threads()
    rho_k = scipy.fft.rfftn(assign(pos, mass, n, box, order), workers=workers)
    phi_k = green(n, box, r_s, order) * rho_k
    del rho_k
    _, dx = _wavenumbers(n, box, half=False)
    _, dz = _wavenumbers(n, box, half=True)
    shape = (n, n, n)
    out = np.empty((targets.size, 4))
    idx, w = _stencils(pos, targets, n, box / n, order)
    # one real mesh at a time (the potential, then a = -grad phi: a_k = -i k phi_k, the
    # Nyquist planes zeroed so that the derivative stays real), each read at the targets
    for f, kd in enumerate((None, dx[:, None, None], dx[None, :, None], dz[None, None, :])):
        spectrum = phi_k if kd is None else -1j * kd * phi_k
        out[:, f] = _gather(scipy.fft.irfftn(spectrum, s=shape, workers=workers), idx, w)
    return out


def long_range(
    pos: np.ndarray,
    mass: np.ndarray,
    targets: np.ndarray,
    box: float,
    n: int,
    r_s: float,
    assignment: str = "cic",
) -> tuple[np.ndarray, np.ndarray]:
    """Long-range accelerations and potentials over G of ``targets`` from all particles.

    Parameters
    ----------
    pos : ndarray, shape (M, 3)
        Positions in ``[0, box)`` (length).
    mass : ndarray, shape (M,)
        Masses (mass).
    targets : ndarray of int64, shape (N,)
        Indices of the particles whose forces are wanted.
    box : float
        Periodic box side (length).
    n : int
        Mesh nodes per side (PMGRID).
    r_s : float
        Split scale (length): the mesh carries ``erf(r / 2 r_s) / r`` of each mass.
    assignment : str
        ``cic`` or ``tsc``.

    Returns
    -------
    acc : ndarray, shape (N, 3)
        Long-range acceleration over G (mass length^-2).
    pot : ndarray, shape (N,)
        Long-range potential over G (mass length^-1) of the density contrast, the target's own
        long-range self-potential included (TreePM removes it).
    """
    order = ORDERS[assignment]
    values = _one_mesh(pos, mass, targets, box, n, r_s, order)
    # interlacing: the same on a mesh shifted by half a cell along each axis, averaged
    shifted = pos + 0.5 * box / n
    shifted[shifted >= box] -= box
    values += _one_mesh(shifted, mass, targets, box, n, r_s, order)
    values *= 0.5
    return np.ascontiguousarray(values[:, 1:]), np.ascontiguousarray(values[:, 0])
