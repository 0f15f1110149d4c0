"""Cooling and heating channels, Lambda_net, mean molecular weight and u <-> T.

Channels are Katz96 Table 1 (erg s^-1 cm^-3): collisional excitation of H0 and He+,
collisional ionisation of H0, He0, He+, recombination of H+, He+, He++, dielectronic
recombination of He+, free-free, plus

* Compton exchange with the CMB (Ikeuchi & Ostriker 1986, as used by Katz96):
  ``Lambda_C = 5.41e-36 n_e (T - T_CMB(z)) (1+z)^4``. **T_CMB is subtracted**, as GADGET does,
  so the CMB is a heat bath: gas colder than T_CMB is Compton *heated*. Positive values count
  as cooling, negative ones as heating.
* photo-heating ``n_H0 eps_HI + n_He0 eps_HeI + n_He+ eps_HeII``.

``Lambda_net = cooling - heating``, and ``du/dt = -Lambda_net / rho`` (the seed's energy
equation). Gas density and hydrogen density are tied by ``rho = n_H m_p / X`` (helium counted
as 4 m_p, as in Katz96 and GADGET), so that

    mu = (1 + 4y) / (1 + y + x_e),      u = k T / ((gamma - 1) mu m_p).

``temperature_from_u`` inverts the second relation with mu iterated self-consistently: it
solves ``T (1 + y + x_e(T)) = U`` (monotonic in T) by regula falsi with the Anderson-Bjorck
modification on ln T inside the bracket ``[U / (2 + 3y), U / (1 + y)]`` that the bounds on x_e give.
"""

import numba
import numpy as np

from hydrotools.constants import GAMMA, K_BOLTZMANN, M_PROTON
from hydrotools.cooling.equilibrium import (
    P_COMPTON,
    P_E_HEI,
    P_E_HEII,
    P_E_HI,
    P_INV_DLOGT,
    P_LOGT0,
    P_NT,
    P_TCMB,
    P_Y,
    rate,
    shielding_factor,
    solve_equilibrium_at,
    table_index,
    table_index_ln,
)
from hydrotools.cooling.rates import (
    C_DIEL_HEII,
    C_EXC_HEII,
    C_EXC_HI,
    C_FF,
    C_ION_HEI,
    C_ION_HEII,
    C_ION_HI,
    C_REC_HEII,
    C_REC_HEIII,
    C_REC_HII,
    RATE_NAMES,
)
from hydrotools.cooling.roots import regula_falsi

_JIT = {"cache": True, "nogil": True, "fastmath": {"contract", "arcp", "nsz"}}

#: Names of the channels returned by :func:`channels`, in order [erg s^-1 cm^-3]: the cooling
#: rates of Katz96 Table 1 (the rate table's columns from C_EXC_HI on), Compton, photo-heating.
CHANNEL_NAMES: tuple[str, ...] = (
    *RATE_NAMES[C_EXC_HI:],
    "compton",
    "photoheating_HI",
    "photoheating_HeI",
    "photoheating_HeII",
)
N_CHANNELS = len(CHANNEL_NAMES)
N_COOLING_CHANNELS = 11  # the first 11 cool (Compton may be negative), the last 3 heat

#: k / ((gamma - 1) m_p): u = U_PER_T * T / mu  [erg g^-1 K^-1]
U_PER_T = K_BOLTZMANN / ((GAMMA - 1.0) * M_PROTON)
T_RTOL = 1e-12
MAX_ITER_T = 100


@numba.njit(inline="always", **_JIT)
def channels(nH, T, i, w, xHI, xHII, xHeI, xHeII, xHeIII, xe, table, params):
    """Every channel of Katz96 Table 1 plus Compton and photo-heating [erg s^-1 cm^-3].

    ``i, w`` locate T in the rate table (:func:`table_index`). Returns a tuple in the order of
    :data:`CHANNEL_NAMES`; the ``x_*`` are number densities over n_H from
    :func:`~hydrotools.cooling.equilibrium.solve_equilibrium`.
    """
    n2 = nH * nH * xe  # n_e n_H
    fs = shielding_factor(nH, params)
    return (
        rate(table, i, w, C_EXC_HI) * n2 * xHI,
        rate(table, i, w, C_EXC_HEII) * n2 * xHeII,
        rate(table, i, w, C_ION_HI) * n2 * xHI,
        rate(table, i, w, C_ION_HEI) * n2 * xHeI,
        rate(table, i, w, C_ION_HEII) * n2 * xHeII,
        rate(table, i, w, C_REC_HII) * n2 * xHII,
        rate(table, i, w, C_REC_HEII) * n2 * xHeII,
        rate(table, i, w, C_REC_HEIII) * n2 * xHeIII,
        rate(table, i, w, C_DIEL_HEII) * n2 * xHeII,
        rate(table, i, w, C_FF) * n2 * (xHII + xHeII + 4.0 * xHeIII),
        params[P_COMPTON] * nH * xe * (T - params[P_TCMB]),
        nH * xHI * params[P_E_HI] * fs,
        nH * xHeI * params[P_E_HEI] * fs,
        nH * xHeII * params[P_E_HEII],
    )


@numba.njit(inline="always", **_JIT)
def net_cooling_at_T(nH, T, x_guess, table, params):
    """Lambda_net [erg s^-1 cm^-3] of equilibrium gas, with x_e and the iteration count.

    Returns ``(Lambda_net, x_e, n_iter)``; ``n_iter < 0`` flags a failed equilibrium solve.
    """
    i, w = table_index(T, params)
    return _net_cooling_at(nH, T, i, w, x_guess, table, params)


@numba.njit(inline="always", **_JIT)
def _net_cooling_at(nH, T, i, w, x_guess, table, params):
    """:func:`net_cooling_at_T` with the rate-table row ``i`` and weight ``w`` of T given."""
    r = solve_equilibrium_at(nH, i, w, x_guess, table, params)
    c = channels(nH, T, i, w, r[0], r[1], r[2], r[3], r[4], r[5], table, params)
    net = 0.0
    for k in range(N_COOLING_CHANNELS):
        net += c[k]
    for k in range(N_COOLING_CHANNELS, N_CHANNELS):
        net -= c[k]
    return net, r[5], r[6]


@numba.njit(inline="always", **_JIT)
def _cool_heat_at(nH, T, i, w, x_guess, table, params):
    """(cooling, heating, x_e, n_iter): the channels of :func:`_net_cooling_at` summed apart,
    the first 11 (cooling; Compton below T_CMB counts negative) and the photo-heating."""
    r = solve_equilibrium_at(nH, i, w, x_guess, table, params)
    c = channels(nH, T, i, w, r[0], r[1], r[2], r[3], r[4], r[5], table, params)
    cool = 0.0
    for k in range(N_COOLING_CHANNELS):
        cool += c[k]
    heat = 0.0
    for k in range(N_COOLING_CHANNELS, N_CHANNELS):
        heat += c[k]
    return cool, heat, r[5], r[6]


@numba.njit(inline="always", **_JIT)
def mu_of(xe: float, params: np.ndarray) -> float:
    """Mean molecular weight (1 + 4y) / (1 + y + x_e)."""
    y = params[P_Y]
    return (1.0 + 4.0 * y) / (1.0 + y + xe)


@numba.njit(inline="always", **_JIT)
def u_of(T: float, xe: float, params: np.ndarray) -> float:
    """Specific internal energy [erg g^-1] of gas at T [K] with x_e = n_e/n_H."""
    return U_PER_T * T / mu_of(xe, params)


@numba.njit(inline="always", **_JIT)
def table_T_range(params: np.ndarray) -> tuple[float, float]:
    """Lowest and highest temperature [K] of the rate table."""
    lo = params[P_LOGT0]
    hi = lo + (params[P_NT] - 1.0) / params[P_INV_DLOGT]
    return 10.0**lo, 10.0**hi


# -- an interpolated cooling table as one flat array (hydrotools.cooling.tables packs it) -------
# header: log10 n_H of the first row, 1 / step [dex^-1], rows; the same for log10 T; then the
# (n_H, T) grids of log10(cooling / n_H^2), log10(heating / n_H^2) and x_e, row-major
L_X0, L_INVDX, L_NX, L_Y0, L_INVDY, L_NY, L_HEADER = range(7)
#: an empty lookup: the kernels taking ``lookup`` then evaluate the equilibrium directly
NO_LOOKUP = np.zeros(0)


@numba.njit(inline="always", **_JIT)
def _bilinear_at(lk, off, i, j, ny, wx, wy):
    a = off + i * ny + j
    return (1.0 - wx) * ((1.0 - wy) * lk[a] + wy * lk[a + 1]) + wx * (
        (1.0 - wy) * lk[a + ny] + wy * lk[a + ny + 1]
    )


@numba.njit(inline="always", **_JIT)
def lookup_T_range(lookup: np.ndarray) -> tuple[float, float]:
    """Lowest and highest temperature [K] of a packed cooling table."""
    lo = lookup[L_Y0]
    return 10.0**lo, 10.0 ** (lo + (lookup[L_NY] - 1.0) / lookup[L_INVDY])


@numba.njit(inline="always", **_JIT)
def lookup_state(nH, T, lookup):
    """(Lambda_net [erg s^-1 cm^-3], x_e) from a packed table by bilinear interpolation in
    (log10 n_H, log10 T) of log10(cooling / n_H^2), log10(heating / n_H^2) and x_e; points
    off the grid take the values at its edge."""
    return lookup_state_log10(nH, np.log10(T), lookup)


@numba.njit(inline="always", **_JIT)
def _lookup_logs(nH, log10T, lookup):
    """log10(cooling / n_H^2), log10(heating / n_H^2) and x_e interpolated bilinearly from a
    packed table at (log10 n_H, log10 T), points off the grid at its edge."""
    nx = int(lookup[L_NX])
    ny = int(lookup[L_NY])
    sx = min(max((np.log10(nH) - lookup[L_X0]) * lookup[L_INVDX], 0.0), nx - 1.0)
    sy = min(max((log10T - lookup[L_Y0]) * lookup[L_INVDY], 0.0), ny - 1.0)
    i = min(int(sx), nx - 2)
    j = min(int(sy), ny - 2)
    wx = sx - i
    wy = sy - j
    n = nx * ny
    log_cool = _bilinear_at(lookup, L_HEADER, i, j, ny, wx, wy)
    log_heat = _bilinear_at(lookup, L_HEADER + n, i, j, ny, wx, wy)
    return log_cool, log_heat, _bilinear_at(lookup, L_HEADER + 2 * n, i, j, ny, wx, wy)


@numba.njit(inline="always", **_JIT)
def lookup_state_log10(nH, log10T, lookup):
    """:func:`lookup_state` at log10 T."""
    log_cool, log_heat, xe = _lookup_logs(nH, log10T, lookup)
    return nH * nH * (10.0**log_cool - 10.0**log_heat), xe


@numba.njit(inline="always", **_JIT)
def lookup_cool_heat_log10(nH, log10T, lookup):
    """(cooling, heating [erg s^-1 cm^-3], x_e) from a packed table at log10 T, interpolated
    as in :func:`lookup_state_log10` (whose Lambda_net is their difference)."""
    log_cool, log_heat, xe = _lookup_logs(nH, log10T, lookup)
    n2 = nH * nH
    return n2 * 10.0**log_cool, n2 * 10.0**log_heat, xe


@numba.njit(inline="always", **_JIT)
def cool_heat_state_ln(nH, T, lnT, x_guess, table, params, lookup):
    """(cooling, heating [erg s^-1 cm^-3], x_e, n_iter) of equilibrium gas at T = exp(lnT):
    :func:`net_cooling_state_ln` with Lambda_net's two signs apart (the implicit step bounds
    each by its own slope)."""
    if lookup.size == 0:
        i, w = table_index_ln(lnT, params)
        return _cool_heat_at(nH, T, i, w, x_guess, table, params)
    cool, heat, xe = lookup_cool_heat_log10(nH, lnT * _INV_LN10, lookup)
    return cool, heat, xe, 0


@numba.njit(inline="always", **_JIT)
def net_cooling_state(nH, T, x_guess, table, params, lookup):
    """(Lambda_net, x_e, n_iter) of equilibrium gas: solved (:func:`net_cooling_at_T`) when
    ``lookup`` is empty, else interpolated from it (:func:`lookup_state`, n_iter = 0)."""
    if lookup.size == 0:
        return net_cooling_at_T(nH, T, x_guess, table, params)
    net, xe = lookup_state(nH, T, lookup)
    return net, xe, 0


@numba.njit(inline="always", **_JIT)
def net_cooling_state_ln(nH, T, lnT, x_guess, table, params, lookup):
    """:func:`net_cooling_state` at T = exp(lnT), both given (the root finders' variable is
    ln T: this saves the logarithm the table index would take)."""
    if lookup.size == 0:
        i, w = table_index_ln(lnT, params)
        return _net_cooling_at(nH, T, i, w, x_guess, table, params)
    net, xe = lookup_state_log10(nH, lnT * _INV_LN10, lookup)
    return net, xe, 0


@numba.njit(inline="always", **_JIT)
def T_range(params, lookup):
    """Temperature range [K] of the rates in use: the rate table, or the packed lookup."""
    if lookup.size == 0:
        return table_T_range(params)
    return lookup_T_range(lookup)


_LN10 = np.log(10.0)
_INV_LN10 = 1.0 / _LN10


@numba.njit(inline="always", **_JIT)
def lnT_range(params, lookup):
    """:func:`T_range` as natural logarithms (products only: no pow or log on the hot path)."""
    if lookup.size == 0:
        lo, inv, n = params[P_LOGT0], params[P_INV_DLOGT], params[P_NT]
    else:
        lo, inv, n = lookup[L_Y0], lookup[L_INVDY], lookup[L_NY]
    return lo * _LN10, (lo + (n - 1.0) / inv) * _LN10


@numba.njit(**_JIT)
def temperature_from_u(nH, u, x_guess, table, params):
    """Temperature of equilibrium gas with specific energy ``u`` [erg g^-1] at ``nH`` [cm^-3].

    ``x_guess`` > 0 (the gas's x_e of its previous step) warm-starts the solve at
    T = U / (1 + y + x_guess) (see :func:`temperature_from_u_with`); <= 0: from scratch.
    Returns ``(T, x_e, status)``: status 0 on success, 1 if T lies below the rate table,
    2 above it, -1 if the iteration bound was hit (or the equilibrium solve failed).
    """
    return temperature_from_u_with(nH, u, x_guess, table, params, NO_LOOKUP)


@numba.njit(**_JIT)
def temperature_from_u_with(nH, u, x_guess, table, params, lookup):
    """:func:`temperature_from_u` with x_e from ``lookup`` when it is not empty (and the
    temperature range of the lookup).

    The root of G(ln T) = ln T + ln(1 + y + x_e(T)) - ln U is bracketed either from scratch,
    by the bounds 0 <= x_e <= 1 + 2y, or, warm, from w = ln U - ln(1 + y + x_guess) (GADGET's
    start from the particle's stored ``Ne``): since dG/dlnT >= 1, G(w) and G(w - G(w)) have
    opposite signs, so the fixed-point step w - G(w) closes a bracket of width |G(w)|, and
    one evaluation suffices when x_guess is the equilibrium x_e at that T.
    """
    y = params[P_Y]
    lnU = np.log(u * (1.0 + 4.0 * y) / U_PER_T)  # U = T (1 + y + x_e)
    lnT_min, lnT_max = lnT_range(params, lookup)
    a = max(lnU - np.log(2.0 + 3.0 * y), lnT_min)
    b = min(lnU - np.log(1.0 + y), lnT_max)
    if lnU - np.log(1.0 + y) < lnT_min - 1e-12:
        return np.exp(lnT_min), 0.0, 1
    if lnU - np.log(2.0 + 3.0 * y) > lnT_max + 1e-12:
        return np.exp(lnT_max), 0.0, 2
    args = (nH, lnU, y, table, params, lookup)
    # dG/dlnT >= 1: a residual below 0.1 T_RTOL pins ln T as well
    f_tol = 0.1 * T_RTOL
    if x_guess > 0.0:
        w = lnU - np.log(1.0 + y + x_guess)
        if a <= w <= b:
            fw, xw, _ = _residual_lnT(w, x_guess, args)
            if abs(fw) <= f_tol:
                return np.exp(w), xw, 0
            v = min(max(w - fw, a), b)
            fv, xv, _ = _residual_lnT(v, xw, args)
            if abs(fv) <= f_tol:
                return np.exp(v), xv, 0
            if (fv > 0.0) != (fw > 0.0):
                lnT, xe, status = regula_falsi(
                    _residual_lnT, args, w, fw, v, fv, xv, f_tol, T_RTOL, MAX_ITER_T
                )
                return np.exp(lnT), xe, status
            # v was clamped to the table's edge without a sign change: the cold path decides
    fa, xa, _ = _residual_lnT(a, x_guess, args)
    if fa >= 0.0:
        if fa > 1e-12:
            return np.exp(lnT_min), xa, 1
        return np.exp(a), xa, 0
    fb, xb, _ = _residual_lnT(b, xa, args)
    if fb <= 0.0:
        if fb < -1e-12:
            return np.exp(lnT_max), xb, 2
        return np.exp(b), xb, 0
    lnT, xe, status = regula_falsi(_residual_lnT, args, a, fa, b, fb, xb, f_tol, T_RTOL, MAX_ITER_T)
    return np.exp(lnT), xe, status


@numba.njit(inline="always", **_JIT)
def _residual_lnT(lnT, x_guess, args):
    """G(ln T) = ln T + ln(1 + y + x_e(T)) - ln U (zero at the temperature of u), with x_e
    and the equilibrium's iteration count; ``args = (nH, ln U, y, table, params, lookup)``."""
    nH, lnU, y, table, params, lookup = args
    xe, it = _xe_state(nH, lnT, x_guess, table, params, lookup)
    return lnT + np.log(1.0 + y + xe) - lnU, xe, it


@numba.njit(inline="always", **_JIT)
def _xe_state(nH, lnT, x_guess, table, params, lookup):
    """(x_e, n_iter) at ln T: the equilibrium electron fraction alone (no cooling channels)."""
    if lookup.size == 0:
        i, w = table_index_ln(lnT, params)
        r = solve_equilibrium_at(nH, i, w, x_guess, table, params)
        return r[5], r[6]
    return lookup_state_log10(nH, lnT * _INV_LN10, lookup)[1], 0


@numba.njit(parallel=True, **_JIT)
def channels_grid(nH, T, table, params, abund, chan, iters):
    """Abundances (n, 6) and channels (n, N_CHANNELS) for pairs (nH[k], T[k]), in parallel."""
    for k in numba.prange(nH.size):
        i, w = table_index(T[k], params)
        r = solve_equilibrium_at(nH[k], i, w, -1.0, table, params)
        abund[k, 0], abund[k, 1], abund[k, 2] = r[0], r[1], r[2]
        abund[k, 3], abund[k, 4], abund[k, 5] = r[3], r[4], r[5]
        iters[k] = r[6]
        c = channels(nH[k], T[k], i, w, r[0], r[1], r[2], r[3], r[4], r[5], table, params)
        for j in range(N_CHANNELS):
            chan[k, j] = c[j]


@numba.njit(parallel=True, **_JIT)
def net_cooling_T_grid(nH, T, table, params, out, xe, iters):
    """Lambda_net [erg s^-1 cm^-3] and x_e for pairs (nH[k], T[k]), in parallel."""
    for k in numba.prange(nH.size):
        r = net_cooling_at_T(nH[k], T[k], -1.0, table, params)
        out[k] = r[0]
        xe[k] = r[1]
        iters[k] = r[2]


@numba.njit(parallel=True, **_JIT)
def net_cooling_u_grid(nH, u, table, params, out, T, status):
    """Lambda_net [erg s^-1 cm^-3] and T [K] for pairs (nH[k], u[k]) with the mu iteration."""
    for k in numba.prange(nH.size):
        t, xe, st = temperature_from_u(nH[k], u[k], -1.0, table, params)
        T[k] = t
        status[k] = st
        r = net_cooling_at_T(nH[k], t, xe, table, params)
        out[k] = r[0]
        if r[2] < 0:
            status[k] = -1


@numba.njit(parallel=True, **_JIT)
def temperature_grid(nH, u, table, params, T, xe, status):
    """:func:`temperature_from_u` for pairs (nH[k], u[k]) in parallel."""
    for k in numba.prange(nH.size):
        r = temperature_from_u(nH[k], u[k], -1.0, table, params)
        T[k] = r[0]
        xe[k] = r[1]
        status[k] = r[2]
