"""Numba kernels of the finite-volume update: one sweep over rows of cells, ``prange`` on rows.

A state is the conserved array ``U`` of shape (5, n0, n1, n2) (density, three momenta, total
energy) including ``ng`` ghost cells on each side of every active axis; an unused axis has
length 1 and no ghosts. A sweep along ``axis`` gathers each row of cells along it into
primitive variables with the velocity component along the axis first, reconstructs face values
(:mod:`hydrotools.grid.reconstruct`), optionally evolves them half a step (MUSCL-Hancock),
solves the interface Riemann problems (:mod:`hydrotools.grid.flux`) and applies the
conservative update of the seed ("Equations in conservative form"),

    q_l^{n+1} = q_l^n - dt/dx [F(l + 1/2) - F(l - 1/2)],

or accumulates dt/dx [F(l + 1/2) - F(l - 1/2)] for an unsplit step. Reconstructions and fluxes
are selected by their index in :data:`~hydrotools.grid.reconstruct.RECONSTRUCTIONS` and
:data:`~hydrotools.grid.flux.FLUXES`: numba can cache a kernel to disk only when its arguments
are plain values, not functions, so the choice is an integer and the dispatch is the two small
functions below. Every kernel is compiled with ``error_model="numpy"``: a division by zero
gives inf or nan instead of raising, which spares a test per division (about half the time of
a sweep); :func:`hydrotools.grid.solver.evolve` stops on a state that is no longer finite.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hydrotools.grid.eos import conserved, physical_flux, primitive
from hydrotools.grid.flux import exact, hllc, hlle
from hydrotools.grid.reconstruct import constant, plm, ppm

NVAR = 5
#: counters returned by the kernels: density floor, pressure floor, first-order fallbacks
N_COUNTERS = 3


@numba.njit(cache=True, error_model="numpy")
def _reconstruct(code: int, w: np.ndarray, lo: int, hi: int, wm: np.ndarray, wp: np.ndarray):
    """Face values of one row by the reconstruction of index ``code`` in RECONSTRUCTIONS."""
    if code == 0:
        constant.reconstruct(w, lo, hi, wm, wp)
    elif code == 1:
        plm.reconstruct(w, lo, hi, wm, wp, plm.MC)
    elif code == 2:
        plm.reconstruct(w, lo, hi, wm, wp, plm.MINMOD)
    elif code == 3:
        plm.reconstruct(w, lo, hi, wm, wp, plm.VANLEER)
    else:
        ppm.reconstruct(w, lo, hi, wm, wp)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _flux(code: int, wl: np.ndarray, wr: np.ndarray, i_l: int, i_r: int, g: float):
    """The flux of index ``code`` in FLUXES between face states ``wl[:, i_l]``, ``wr[:, i_r]``."""
    a = (wl[0, i_l], wl[1, i_l], wl[2, i_l], wl[3, i_l], wl[4, i_l])
    b = (wr[0, i_r], wr[1, i_r], wr[2, i_r], wr[3, i_r], wr[4, i_r])
    if code == 0:
        return exact.flux(a[0], a[1], a[2], a[3], a[4], b[0], b[1], b[2], b[3], b[4], g)
    if code == 1:
        return hllc.flux(a[0], a[1], a[2], a[3], a[4], b[0], b[1], b[2], b[3], b[4], g)
    return hlle.flux(a[0], a[1], a[2], a[3], a[4], b[0], b[1], b[2], b[3], b[4], g)


@numba.njit(cache=True, error_model="numpy")
def row_fluxes(
    w: np.ndarray,
    ng: int,
    dt_dx: float,
    gamma: float,
    recon: int,
    flux_code: int,
    hancock: bool,
    wm: np.ndarray,
    wp: np.ndarray,
    F: np.ndarray,
) -> int:
    """Interface fluxes of one row of primitives ``w`` (5, n), ``ng`` ghosts each side.

    ``F[:, i]`` is the flux through the face between cells i-1 and i, for i = ng..n-ng. With
    ``hancock`` the face values of each cell are first evolved by half a step with the flux
    difference of the cell's own face states (MUSCL-Hancock, Toro 2009 §14.4.2):
    U^{L,R} += dt/(2 dx) [F(U^L) - F(U^R)]. A cell whose face values come out with rho <= 0
    or p <= 0 falls back to its cell-average values (first order there); the count of such
    cells is returned.
    """
    n = w.shape[1]
    lo = ng - 1
    hi = n - ng + 1
    _reconstruct(recon, w, lo, hi, wm, wp)
    fallbacks = 0
    half = 0.5 * dt_dx
    for i in range(lo, hi):
        if hancock:
            qm = conserved(wm[0, i], wm[1, i], wm[2, i], wm[3, i], wm[4, i], gamma)
            qp = conserved(wp[0, i], wp[1, i], wp[2, i], wp[3, i], wp[4, i], gamma)
            fm = physical_flux(wm[0, i], wm[1, i], wm[2, i], wm[3, i], wm[4, i], gamma)
            fp = physical_flux(wp[0, i], wp[1, i], wp[2, i], wp[3, i], wp[4, i], gamma)
            # the half-step change of the cell, the same on both faces
            d0 = half * (fm[0] - fp[0])
            d1 = half * (fm[1] - fp[1])
            d2 = half * (fm[2] - fp[2])
            d3 = half * (fm[3] - fp[3])
            d4 = half * (fm[4] - fp[4])
            am = primitive(qm[0] + d0, qm[1] + d1, qm[2] + d2, qm[3] + d3, qm[4] + d4, gamma)
            ap = primitive(qp[0] + d0, qp[1] + d1, qp[2] + d2, qp[3] + d3, qp[4] + d4, gamma)
            for k in range(NVAR):
                wm[k, i] = am[k]
                wp[k, i] = ap[k]
        if not (wm[0, i] > 0.0 and wm[4, i] > 0.0 and wp[0, i] > 0.0 and wp[4, i] > 0.0):
            for k in range(NVAR):
                wm[k, i] = w[k, i]
                wp[k, i] = w[k, i]
            fallbacks += 1
    for i in range(ng, n - ng + 1):
        f = _flux(flux_code, wp, wm, i - 1, i, gamma)
        for k in range(NVAR):
            F[k, i] = f[k]
    return fallbacks


@numba.njit(cache=True, error_model="numpy", inline="always")
def _index(axis: int, i: int, ja: int, jb: int) -> tuple[int, int, int]:
    if axis == 0:
        return i, ja, jb
    if axis == 1:
        return ja, i, jb
    return ja, jb, i


@numba.njit(cache=True, error_model="numpy", inline="always")
def _interior(n: int, ng: int) -> tuple[int, int]:
    return (ng, n - ng) if n > 1 else (0, 1)


@numba.njit(cache=True, error_model="numpy", inline="always")
def _floored(rho, m_a, m_b, m_c, E, gamma, rho_floor, p_floor):
    """(rho, E, density floor hit, pressure floor hit) of an updated cell: rho raised to
    ``rho_floor``, then E to the pressure ``p_floor`` at the cell's kinetic energy."""
    hit_rho = rho < rho_floor
    if hit_rho:
        rho = rho_floor
    kinetic = 0.5 * (m_a * m_a + m_b * m_b + m_c * m_c) / rho
    hit_p = (gamma - 1.0) * (E - kinetic) < p_floor
    if hit_p:
        E = p_floor / (gamma - 1.0) + kinetic
    return rho, E, hit_rho, hit_p


@numba.njit(cache=True, error_model="numpy", parallel=True)
def sweep(
    U: np.ndarray,
    axis: int,
    ng: int,
    dt_dx: float,
    gamma: float,
    recon: int,
    flux_code: int,
    hancock: bool,
    rho_floor: float,
    p_floor: float,
    dU: np.ndarray,
    accumulate: bool,
) -> np.ndarray:
    """One sweep along ``axis`` over every interior row of ``U`` (5, n0, n1, n2).

    Without ``accumulate``: U <- U - dt/dx [F(l + 1/2) - F(l - 1/2)] in place, then the
    floors: rho < rho_floor is raised to rho_floor, and a pressure below p_floor raises E to
    p_floor / (gamma - 1) plus the kinetic energy. With ``accumulate``: dU += dt/dx [F(l + 1/2)
    - F(l - 1/2)] and U is left alone (no floors). Ghosts along ``axis`` must be filled.

    Returns
    -------
    numpy.ndarray
        int64 (3,): cells floored in density, floored in pressure, first-order fallbacks.
    """
    shape = (U.shape[1], U.shape[2], U.shape[3])
    n = shape[axis]
    a_ax = 1 if axis == 0 else 0
    b_ax = 1 if axis == 2 else 2
    a_lo, a_hi = _interior(shape[a_ax], ng)
    b_lo, b_hi = _interior(shape[b_ax], ng)
    n_b = b_hi - b_lo
    n_rows = (a_hi - a_lo) * n_b
    normal = 1 + axis
    t1 = 1 + (axis + 1) % 3
    t2 = 1 + (axis + 2) % 3
    counts = np.zeros((n_rows, N_COUNTERS), dtype=np.int64)
    for r in numba.prange(n_rows):
        ja = a_lo + r // n_b
        jb = b_lo + r % n_b
        w = np.empty((NVAR, n))
        wm = np.empty((NVAR, n))
        wp = np.empty((NVAR, n))
        F = np.empty((NVAR, n + 1))
        for i in range(n):
            c0, c1, c2 = _index(axis, i, ja, jb)
            q = primitive(
                U[0, c0, c1, c2],
                U[normal, c0, c1, c2],
                U[t1, c0, c1, c2],
                U[t2, c0, c1, c2],
                U[4, c0, c1, c2],
                gamma,
            )
            for k in range(NVAR):
                w[k, i] = q[k]
        counts[r, 2] = row_fluxes(w, ng, dt_dx, gamma, recon, flux_code, hancock, wm, wp, F)
        for i in range(ng, n - ng):
            c0, c1, c2 = _index(axis, i, ja, jb)
            d0 = dt_dx * (F[0, i + 1] - F[0, i])
            d1 = dt_dx * (F[1, i + 1] - F[1, i])
            d2 = dt_dx * (F[2, i + 1] - F[2, i])
            d3 = dt_dx * (F[3, i + 1] - F[3, i])
            d4 = dt_dx * (F[4, i + 1] - F[4, i])
            if accumulate:
                dU[0, c0, c1, c2] += d0
                dU[normal, c0, c1, c2] += d1
                dU[t1, c0, c1, c2] += d2
                dU[t2, c0, c1, c2] += d3
                dU[4, c0, c1, c2] += d4
            else:
                rho = U[0, c0, c1, c2] - d0
                m_n = U[normal, c0, c1, c2] - d1
                m_1 = U[t1, c0, c1, c2] - d2
                m_2 = U[t2, c0, c1, c2] - d3
                E = U[4, c0, c1, c2] - d4
                rho, E, hit_rho, hit_p = _floored(rho, m_n, m_1, m_2, E, gamma, rho_floor, p_floor)
                counts[r, 0] += hit_rho
                counts[r, 1] += hit_p
                U[0, c0, c1, c2] = rho
                U[normal, c0, c1, c2] = m_n
                U[t1, c0, c1, c2] = m_1
                U[t2, c0, c1, c2] = m_2
                U[4, c0, c1, c2] = E
    return counts.sum(axis=0)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def apply_update(
    U0: np.ndarray,
    dU: np.ndarray,
    scale: float,
    ng: int,
    gamma: float,
    rho_floor: float,
    p_floor: float,
    out: np.ndarray,
) -> np.ndarray:
    """out = U0 - scale dU on the interior cells, with the floors of :func:`sweep`.

    Returns the int64 (3,) counters (density floor, pressure floor, 0).
    """
    n0, n1, n2 = U0.shape[1], U0.shape[2], U0.shape[3]
    lo0, hi0 = _interior(n0, ng)
    lo1, hi1 = _interior(n1, ng)
    lo2, hi2 = _interior(n2, ng)
    counts = np.zeros((hi0 - lo0, N_COUNTERS), dtype=np.int64)
    for r in numba.prange(hi0 - lo0):
        i = lo0 + r
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                rho = U0[0, i, j, k] - scale * dU[0, i, j, k]
                m0 = U0[1, i, j, k] - scale * dU[1, i, j, k]
                m1 = U0[2, i, j, k] - scale * dU[2, i, j, k]
                m2 = U0[3, i, j, k] - scale * dU[3, i, j, k]
                E = U0[4, i, j, k] - scale * dU[4, i, j, k]
                rho, E, hit_rho, hit_p = _floored(rho, m0, m1, m2, E, gamma, rho_floor, p_floor)
                counts[r, 0] += hit_rho
                counts[r, 1] += hit_p
                out[0, i, j, k] = rho
                out[1, i, j, k] = m0
                out[2, i, j, k] = m1
                out[3, i, j, k] = m2
                out[4, i, j, k] = E
    return counts.sum(axis=0)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def signal_rate(U: np.ndarray, ng: int, gamma: float, inv_dx: np.ndarray, unsplit: bool) -> float:
    """max over interior cells of sum_d (|v_d| + c) / dx_d (``unsplit``) or max_d of it.

    The CFL-limited step is dt = C / rate (Courant, Friedrichs & Lewy 1928): the largest
    one-directional rate for a split step, whose sweeps are each one-dimensional, and the sum
    over directions for an unsplit step. ``inv_dx`` (3,) is 0 on unused axes.
    """
    n0, n1, n2 = U.shape[1], U.shape[2], U.shape[3]
    lo0, hi0 = _interior(n0, ng)
    lo1, hi1 = _interior(n1, ng)
    lo2, hi2 = _interior(n2, ng)
    best = np.zeros(hi0 - lo0)
    for r in numba.prange(hi0 - lo0):
        i = lo0 + r
        m = 0.0
        for j in range(lo1, hi1):
            for k in range(lo2, hi2):
                rho, u, v, w, p = primitive(
                    U[0, i, j, k], U[1, i, j, k], U[2, i, j, k], U[3, i, j, k], U[4, i, j, k], gamma
                )
                c = math.sqrt(gamma * max(p, 0.0) / rho)
                a0 = (abs(u) + c) * inv_dx[0]
                a1 = (abs(v) + c) * inv_dx[1]
                a2 = (abs(w) + c) * inv_dx[2]
                s = a0 + a1 + a2 if unsplit else max(a0, a1, a2)
                if s > m:
                    m = s
        best[r] = m
    return best.max()
