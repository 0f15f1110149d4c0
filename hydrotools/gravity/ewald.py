"""Exact periodic forces and potentials by Ewald summation: the reference of the TreePM tests.

The potential of a unit mass and all its periodic images in a cube of side L, with a uniform
negative background of the same total mass (the mean density subtracted, as a periodic code's
``k = 0`` mode is), is ``-G psi(d)`` at separation ``d`` (Ewald 1921; Hernquist, Bouchet &
Suto 1991, section 2):

    psi(d) = sum_n erfc(alpha |d - n L|) / |d - n L|
             + (4 pi / L^3) sum_{k != 0} exp(-k^2 / 4 alpha^2) / k^2 cos(k . d)
             - pi / (alpha^2 L^3)

over the image vectors n and the wavevectors k = 2 pi m / L. The constant makes psi independent
of alpha and of zero mean over the box: the potential convention of this module and of TreePM
(``hydrotools.gravity.treepm``) is that every mass's potential averages to zero over the box.
A particle feels its own images: its own term is ``psi(d) - 1/|d|`` at ``d -> 0``, that is,
the n = 0 real-space term is replaced by ``-2 alpha / sqrt(pi)``. The potential of a simple
cubic lattice at a lattice point, with this convention, is ``+2.8372975 G m / L`` (the
lattice's Madelung-type constant; the background dominates).

Softened pairs: within the spline support of the pair, the nearest image's Newtonian
``1 / r`` is replaced by the spline's (:func:`hydrotools.gravity.kernel.softened`), so the
sum is the exact periodic interaction of the same softened particles the solvers use.

Precision. Both sums are cut where their terms fall below ``exp(-x^2)``, ``x = 5.6``
(``exp(-31.4) = 2.4e-14``): the real-space sum at ``alpha r = 5.6`` (each omitted image's force
is below ``(erfc(x) + 2 x / sqrt(pi) exp(-x^2)) alpha^2 / x^2 < 2e-13 G m / L^2`` for
``alpha L = 5.6``), the Fourier sum at ``k^2 / 4 alpha^2 = x^2`` (``|m| <= 10`` for
``alpha L = 5.6``, terms below ``(2 / L^2) exp(-31.4) / 10 = 5e-15 G m / L^2``); summed over the
omitted shells both tails stay below 1e-11 G m / L^2 per source, so forces and potentials are
exact to 1e-10 relative, which ``tests/gravity/test_ewald.py`` checks by changing alpha.
``alpha L = 5.6`` puts the real-space cut at one box length, so the 27 nearest images of each
source suffice; the Fourier sum (about 2100 wavevectors in a half space) goes through the
sources' structure factors once and then costs O(1) per target, so the whole sum is
O(N_t M 27 + (N_t + M) 2100) for N_t targets and M sources.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hydrotools.gravity.kernel import softened

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

#: both sums stop where their terms fall below exp(-CUT^2)
CUT = 5.6
#: the default splitting parameter alpha, times the box side
ALPHA_L = 5.6

_SQRT_PI = math.sqrt(math.pi)


def wavevectors(alpha_l: float) -> np.ndarray:
    """Integer wavevectors m (k = 2 pi m / L) of a half space with k^2 / 4 alpha^2 <= CUT^2:
    one of each pair +-m (the sum doubles them). Shape (K, 3), int64."""
    m_max = CUT * alpha_l / math.pi
    r = math.floor(m_max)
    g = np.arange(-r, r + 1)
    m = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    m = m[(m**2).sum(axis=1) <= m_max**2]
    half = (m[:, 0] > 0) | ((m[:, 0] == 0) & ((m[:, 1] > 0) | ((m[:, 1] == 0) & (m[:, 2] > 0))))
    return np.ascontiguousarray(m[half])


@numba.njit(parallel=True, **_JIT)
def _structure_factors(
    pos: np.ndarray, mass: np.ndarray, m: np.ndarray, box: float
) -> tuple[np.ndarray, np.ndarray]:
    """C_k = sum_j m_j cos(k . x_j) and S_k = sum_j m_j sin(k . x_j) for each wavevector,
    from per-axis tables of exp(2 pi i m x / L) (one complex product per term, no trig)."""
    nk = m.shape[0]
    r = 0
    for q in range(nk):
        for a in range(3):
            r = max(r, abs(m[q, a]))
    npart = pos.shape[0]
    table = np.empty((3, 2 * r + 1, npart), dtype=np.complex128)
    two_pi_l = 2.0 * math.pi / box
    for j in numba.prange(npart):
        for a in range(3):
            for p in range(-r, r + 1):
                ph = two_pi_l * p * pos[j, a]
                table[a, p + r, j] = complex(math.cos(ph), math.sin(ph))
    c = np.zeros(nk)
    s = np.zeros(nk)
    for q in numba.prange(nk):
        tx = table[0, m[q, 0] + r]
        ty = table[1, m[q, 1] + r]
        tz = table[2, m[q, 2] + r]
        acc = 0.0j
        for j in range(npart):
            acc += mass[j] * (tx[j] * ty[j] * tz[j])
        c[q] = acc.real
        s[q] = acc.imag
    return c, s


@numba.njit(parallel=True, **_JIT)
def _ewald_targets(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    box: float,
    alpha: float,
    m: np.ndarray,
    c: np.ndarray,
    s: np.ndarray,
    acc: np.ndarray,
    pot: np.ndarray,
) -> None:
    two_pi_l = 2.0 * math.pi / box
    r_cut = CUT / alpha
    vol = box * box * box
    # Fourier coefficients of the pairs +-m: 2 x (4 pi / L^3) exp(-k^2 / 4 alpha^2) / k^2
    nk = m.shape[0]
    coef = np.empty(nk)
    for q in range(nk):
        k2 = two_pi_l * two_pi_l * (m[q, 0] ** 2 + m[q, 1] ** 2 + m[q, 2] ** 2)
        coef[q] = 8.0 * math.pi / vol * math.exp(-0.25 * k2 / (alpha * alpha)) / k2
    m_tot = 0.0
    for j in range(mass.shape[0]):
        m_tot += mass[j]
    background = math.pi / (alpha * alpha * vol)
    for t in numba.prange(targets.shape[0]):
        i = targets[t]
        xi, yi, zi = pos[i, 0], pos[i, 1], pos[i, 2]
        ax = 0.0
        ay = 0.0
        az = 0.0
        psi = 0.0
        for j in range(pos.shape[0]):
            dx0 = xi - pos[j, 0]
            dy0 = yi - pos[j, 1]
            dz0 = zi - pos[j, 2]
            dx0 -= box * np.rint(dx0 / box)
            dy0 -= box * np.rint(dy0 / box)
            dz0 -= box * np.rint(dz0 / box)
            hij = max(h[i], h[j])
            mj = mass[j]
            # only the images within r_cut along each axis (about 2 of 3 per axis)
            for a in range(math.ceil((-r_cut - dx0) / box), math.floor((r_cut - dx0) / box) + 1):
                dx = dx0 + a * box
                for b in range(
                    math.ceil((-r_cut - dy0) / box), math.floor((r_cut - dy0) / box) + 1
                ):
                    dy = dy0 + b * box
                    for e in range(
                        math.ceil((-r_cut - dz0) / box), math.floor((r_cut - dz0) / box) + 1
                    ):
                        dz = dz0 + e * box
                        r2 = dx * dx + dy * dy + dz * dz
                        nearest = a == 0 and b == 0 and e == 0
                        if nearest and j == i:
                            continue
                        r = math.sqrt(r2)
                        if r >= r_cut:
                            continue
                        ar = alpha * r
                        erfc_ar = math.erfc(ar)
                        g = erfc_ar + 2.0 * ar / _SQRT_PI * math.exp(-ar * ar)
                        inv_r = 1.0 / r
                        f = g * inv_r * inv_r * inv_r
                        w = erfc_ar * inv_r
                        if nearest and r < hij:
                            fs, ws = softened(r2, hij)
                            f += fs - inv_r * inv_r * inv_r
                            w += ws - inv_r
                        ax -= mj * f * dx
                        ay -= mj * f * dy
                        az -= mj * f * dz
                        psi += mj * w
        # the Fourier sum through the structure factors: sum_j m_j cos(k . (x_i - x_j))
        for q in range(nk):
            ph = two_pi_l * (m[q, 0] * xi + m[q, 1] * yi + m[q, 2] * zi)
            cp = math.cos(ph)
            sp = math.sin(ph)
            psi += coef[q] * (cp * c[q] + sp * s[q])
            # grad_i of cos(k . (x_i - x_j)) summed: -k (sin(k x_i) C - cos(k x_i) S)
            g = coef[q] * (sp * c[q] - cp * s[q]) * two_pi_l
            ax -= g * m[q, 0]
            ay -= g * m[q, 1]
            az -= g * m[q, 2]
        psi -= m_tot * background + mass[i] * 2.0 * alpha / _SQRT_PI
        acc[t, 0] = ax
        acc[t, 1] = ay
        acc[t, 2] = az
        pot[t] = -psi


def ewald_sum(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    box: float,
    alpha_l: float = ALPHA_L,
) -> tuple[np.ndarray, np.ndarray]:
    """Periodic accelerations and potentials over G of ``targets`` from all particles.

    Parameters
    ----------
    pos : ndarray, shape (M, 3)
        Positions (length), any (they are taken modulo the box).
    mass : ndarray, shape (M,)
        Masses (mass).
    h : ndarray, shape (M,)
        Spline softening support ``2.8 epsilon`` (length), below half the box; a pair uses
        the larger.
    targets : ndarray of int64, shape (N,)
        Indices of the particles whose forces are wanted.
    box : float
        Periodic box side L (length).
    alpha_l : float
        Splitting parameter alpha times L (the result does not depend on it to 1e-10; the
        default 5.6 needs only the 27 nearest images).

    Returns
    -------
    acc : ndarray, shape (N, 3)
        Acceleration over G (mass length^-2).
    pot : ndarray, shape (N,)
        Potential over G (mass length^-1): every mass's potential has zero mean over the box
        (the mean density subtracted), the particle's own images included, itself excluded.
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    h = np.ascontiguousarray(np.broadcast_to(h, mass.shape), dtype=np.float64)
    targets = np.ascontiguousarray(targets, dtype=np.int64)
    m = wavevectors(alpha_l)
    c, s = _structure_factors(pos, mass, m, box)
    acc = np.empty((targets.size, 3))
    pot = np.empty(targets.size)
    _ewald_targets(pos, mass, h, targets, box, alpha_l / box, m, c, s, acc, pot)
    return acc, pot
