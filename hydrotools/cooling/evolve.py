"""Implicit isochoric cooling: du/dt = -Lambda_net(u, rho) / rho over an arbitrary step.

Backward Euler (first order, unconditionally stable):

    u_new = u_old - dt Lambda_net(u_new, rho) / rho .

Because u is a monotonic function of T for equilibrium gas (u = k T / ((gamma-1) mu(T) m_p)),
the equation is solved for T instead of u, which avoids nesting the mu iteration inside the
root finder:

    g(T) = u(T) - u_old + dt Lambda_net(T) / rho = 0 .

The root is bracketed by stepping from T_old in factors of 1.1 in the direction the net rate
points (downward when cooling, upward when heating), the way GADGET brackets its implicit
cooling step, so the root found is the first one the gas meets. Longer steps are taken only
where they cannot skip a root: where bounds on the slopes of the cooling and heating rates
(:data:`K_COOL`, :data:`K_HEAT`) prove that g keeps its sign over them, and down the
Boltzmann cliff below the H0 peak, where g rises monotonically with T and the walk jumps to
the root of a fitted exp(-E/T) model (:func:`_cliff_root`). Regula falsi with the
Anderson-Bjorck modification (Anderson & Bjorck 1973: the retained end's value is scaled by
1 - f_new / f_prev instead of Illinois' 1/2; 15% faster here) then converges to
``|d ln T| <= 1e-12``. The answer is never below ``u(T_min)`` of the rate
table (a floor, reached only by steps that would cool through it) and never above
``u(T_max)`` (a ceiling), so u stays positive. For ``dt`` much longer than the cooling time
the solution lands on the equilibrium temperature where Lambda_net = 0.
"""

import numba
import numpy as np

from hydrotools.constants import M_PROTON
from hydrotools.cooling.cooling import (
    NO_LOOKUP,
    U_PER_T,
    cool_heat_state_ln,
    lnT_range,
    net_cooling_state,
    temperature_from_u_with,
    u_of,
)
from hydrotools.cooling.equilibrium import P_TCMB, P_X, P_Y
from hydrotools.cooling.roots import regula_falsi

_JIT = {"cache": True, "nogil": True}
_INV_LN10 = 1.0 / np.log(10.0)
_BRACKET = 1.1
T_RTOL = 1e-12
MAX_ITER = 200
#: Bounds on the slopes of the equilibrium cooling rate C and heating rate H in T, per 0.25 dex
#: of T from 10 K (the rate table's range; :func:`_slope_bounds`): d ln C / d ln T and
#: -d ln H / d ln T on [T, 10^9 K]. They are 1.3x the largest slopes measured between
#: neighbours 0.002 dex apart, T = 10..10^9 K, n_H = 10^-7..10^4 cm^-3 every 0.25 dex, with
#: no UVB, TREECOOL at z = 0..6 with and without Rahmati self-shielding and Katz96 at z = 0, 3,
#: taken as the running maximum from above, so each bounds every T above its bin: C rises
#: no faster than T^1 above 10^5.25 K, and below 10^4.25 K as steeply as H0 excitation's
#: Boltzmann factor makes it; H falls no faster than T^-7 (the He+ flank). Compton's
#: T / (T - T_CMB) is not in them: they are used at T >= 10 T_CMB only.
#: tests/cooling/test_evolve.py checks them on another scan.
K_COOL = np.array([
    668.3, 668.3, 668.3, 668.3, 668.3, 668.3, 650.1, 366.9, 207.5, 117.9, 112.7, 65.1, 37.1,
    6.7, 3.5, 3.5, 1.7, 1.4, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3, 1.3,
])  # fmt: skip
K_HEAT = np.array([
    8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.9, 8.0, 8.0, 6.0,
    4.1, 3.0, 2.4, 2.1, 1.9, 1.9, 1.9, 1.9, 1.9, 1.9, 1.9, 1.9, 1.9, 1.9,
])  # fmt: skip
#: log10 T [K] of the first bin of K_COOL and K_HEAT, and their width [dex]
K_LOG_T0 = 1.0
K_DLOG_T = 0.25
#: d ln Lambda_net / d ln T above which the walk takes the model step of :func:`_cliff_step`:
#: 2x the steepest rise of Lambda above the H0 peak (2.7, at the He+ peak's flank)
S_CLIFF = 5.0
#: how far below the model's root [ln T] the cliff step aims, to bracket the root
CLIFF_MARGIN = 0.003
#: the longest step in ln T the slope bounds may certify at once
_SKIP_MAX = np.log(4.0)


@numba.njit(inline="always", **_JIT)
def _state_lnT(lnT, xe, args):
    """g(T) = u(T) - u_old + dt Lambda_net(T) / rho at T = exp(lnT), the variable the root is
    bracketed and found in, with x_e, the equilibrium's iteration count, the two halves of
    dt Lambda_net / rho, cooling and heating [erg g^-1], and T;
    ``args = (nH, rho, u_old, dt, table, params, lookup)``."""
    nH, rho, u_old, dt, table, params, lookup = args
    T = np.exp(lnT)
    cool, heat, xe_new, it = cool_heat_state_ln(nH, T, lnT, xe, table, params, lookup)
    s = dt / rho
    g = u_of(T, xe_new, params) - u_old + (s * cool - s * heat)
    return g, xe_new, it, s * cool, s * heat, T


@numba.njit(inline="always", **_JIT)
def _residual_lnT(lnT, xe, args):
    """:func:`_state_lnT`'s (g, x_e, n_iter), the residual the root finder takes."""
    r = _state_lnT(lnT, xe, args)
    return r[0], r[1], r[2]


@numba.njit(inline="always", **_JIT)
def _cliff_root(lnTa, lam_a, lnTb, f_b, lam_b, u_old):
    """ln T of the root of the local model of g below a cliff of the rate: from two points
    T_a > T_b where dt Lambda_net / rho = ``lam_a`` > ``lam_b`` > 0, Lambda_net falls as
    exp(-E / T) (E fitted to both: the Boltzmann factors of H0 excitation and ionisation,
    which make the cliff) and u as T (x_e held at T_b's), so
    G(T) = u_b T / T_b - u_old + lam_b exp(E (1/T_b - 1/T)) with u_b = f_b - lam_b + u_old,
    increasing in T; Newton in x = ln(T / T_b) from the upper end."""
    Tb = np.exp(lnTb)
    E = np.log(lam_a / lam_b) / (1.0 / Tb - np.exp(-lnTa))
    u = f_b - lam_b + u_old
    x = 0.0 if f_b > 0.0 else lnTa - lnTb
    for _ in range(3):  # a model: three steps suffice
        ex = np.exp(x)
        q = E / Tb * (1.0 - 1.0 / ex)  # E (1/T_b - 1/T)
        el = lam_b * np.exp(q)
        g = u * ex - u_old + el
        dg = u * ex + el * E / (Tb * ex)
        x -= g / dg
    return lnTb + x


@numba.njit(inline="always", **_JIT)
def _slope_bounds(lnT):
    """(K_C, K_H) of :data:`K_COOL` and :data:`K_HEAT` at T = exp(lnT): bounds on
    d ln C / d ln T and -d ln H / d ln T everywhere above T."""
    i = int((lnT * _INV_LN10 - K_LOG_T0) / K_DLOG_T)
    i = min(max(i, 0), K_COOL.size - 1)
    return K_COOL[i], K_HEAT[i]


@numba.njit(inline="always", **_JIT)
def _exp_lo(x):
    """(2 - x) / (2 + x) <= e^{-x} for x >= 0 (its error e^{-x} (2 + x) - (2 - x) starts at
    0 and grows): a lower bound without a transcendental."""
    return (2.0 - x) / (2.0 + x)


@numba.njit(inline="always", **_JIT)
def _keeps_sign(lnT, T, s, c, h, u_old, down, lnT_lo, u_per_T):
    """Whether the slope bounds (:data:`K_COOL`, :data:`K_HEAT`) prove that g keeps its sign
    over the step ``s`` > 0 from T = exp(lnT) (down when cooling, up when heating), given
    there dt cooling / rho = ``c`` and dt heating / rho = ``h`` [erg g^-1]; ``u_per_T``
    bounds u / T (from below when cooling: x_e = 0; from above when heating: x_e = 1 + 2y).

    Cooling: below T_a, C(T) >= C_a (T / T_a)^K_C and H(T) <= H_a (T_a / T)^K_H with the K
    of the step's lower end T_b (they bound every T above it), so on all of [T_b, T_a]
    g(T) = u(T) - u_old + dt (C - H) / rho >= u_per_T T_a e^{-s} - u_old + c e^{-K_C s}
    - h e^{K_H s}, and g > 0 there when that is. Heating: above T_a, g(T) <= u_per_T T_a e^s
    - u_old + c e^{K_C s} - h e^{-K_H s} with the K of T_a, and g < 0 there when that is.
    The exponentials are replaced by the rational bounds of :func:`_exp_lo` on the safe side.
    Nothing is proven below ``lnT_lo`` (ln 10 T_CMB: Compton's slope T / (T - T_CMB) is not
    in the bounds)."""
    lo = lnT - s if down else lnT
    if lo < lnT_lo:
        return False
    kc, kh = _slope_bounds(lo)
    if down:
        if kh * s >= 2.0 and h > 0.0:
            return False
        g = u_per_T * T * _exp_lo(s) - u_old + c * _exp_lo(kc * s)
        return g > 0.0 and (h == 0.0 or g - h / _exp_lo(kh * s) > 0.0)
    if s >= 2.0 or (kc * s >= 2.0 and c > 0.0):
        return False
    g = u_per_T * T / _exp_lo(s) - u_old - h * _exp_lo(kh * s)
    return g < 0.0 and (c == 0.0 or g + c / _exp_lo(kc * s) < 0.0)


@numba.njit(inline="always", **_JIT)
def _no_root_step(lnT, T, c, h, u_old, down, lnT_lo, room, u_per_T, s_min):
    """The longest of the steps ``min(_SKIP_MAX, room)`` / 2^k (``room``: the distance to the
    table's end) longer than ``s_min`` over which :func:`_keeps_sign` proves g keeps its
    sign, or 0."""
    if (c <= u_old - u_per_T * T) if down else (h <= u_per_T * T - u_old):
        return 0.0  # not even at T itself
    s = min(_SKIP_MAX, room)
    while s > s_min:
        if _keeps_sign(lnT, T, s, c, h, u_old, down, lnT_lo, u_per_T):
            return s
        s *= 0.5
    return 0.0


@numba.njit(error_model="numpy", **_JIT)
def cooling_time(u, rho, net):
    """Cooling time u rho / |Lambda_net| [s] of gas with specific energy ``u`` [erg g^-1],
    density ``rho`` [g cm^-3] and net rate ``net`` [erg s^-1 cm^-3]; inf where net = 0.
    Scalars or arrays (broadcast)."""
    return u * rho / np.abs(net)


@numba.njit(**_JIT)
def cool_isochoric(u_old, rho, dt, table, params):
    """One backward-Euler step of du/dt = -Lambda_net/rho at fixed density, with the
    equilibrium solved at every temperature the root finder tries.

    Parameters
    ----------
    u_old : float
        Specific internal energy at the start of the step [erg g^-1].
    rho : float
        Gas density [g cm^-3] (n_H = X rho / m_p).
    dt : float
        Step [s], >= 0.
    table, params : numpy.ndarray
        Rate table and parameter vector of a :class:`~hydrotools.cooling.CoolingModel`
        (the UV background and Compton terms of its redshift).

    Returns
    -------
    tuple
        ``(u_new, T_new, status)``: status 0 on success, 1 when the floor u(T_min) was hit,
        2 when the ceiling u(T_max) was hit, -1 when an iteration bound was reached.
    """
    return cool_isochoric_with(u_old, rho, dt, table, params, NO_LOOKUP)


@numba.njit(**_JIT)
def cool_isochoric_with(u_old, rho, dt, table, params, lookup):
    """:func:`cool_isochoric` with Lambda_net and x_e interpolated from ``lookup`` (a packed
    cooling table, :meth:`hydrotools.cooling.tables.CoolingTableLookup.packed`) when it is not
    empty; the floor and ceiling are then the table's temperature range. ``params`` still
    supplies X and y."""
    r = cool_isochoric_warm(u_old, rho, dt, -1.0, table, params, lookup)
    return r[0], r[1], r[3]


@numba.njit(**_JIT)
def cool_isochoric_warm(u_old, rho, dt, xe_guess, table, params, lookup):
    """:func:`cool_isochoric_with` warm-started: T(u_old) and the x_e iteration start from
    ``xe_guess`` (the particle's electron abundance of its previous step, as GADGET keeps
    ``Ne``; <= 0: from scratch). Returns ``(u_new, T_new, x_e_new, status)``; the answer is
    the cold start's to the solvers' tolerances, only the iterations to reach it differ.

    Warm, the first evaluation is g at T_w = U / (1 + y + xe_guess): when its x_e returns
    xe_guess (to 1e-13 in ln(1 + y + x_e), the T(u) solver's tolerance) T_w is T(u_old) and
    that one evaluation also gives g(T0); otherwise T(u_old) is solved from that x_e.
    """
    nH = params[P_X] * rho / M_PROTON
    lnT_min, lnT_max = lnT_range(params, lookup)
    args = (nH, rho, u_old, dt, table, params, lookup)
    y = params[P_Y]
    a = 0.0
    if xe_guess > 0.0:
        a = np.log(u_old * (1.0 + 4.0 * y) / U_PER_T) - np.log(1.0 + y + xe_guess)
    if xe_guess > 0.0 and lnT_min < a < lnT_max:
        fa, xe, it, ca, ha, Ta = _state_lnT(a, xe_guess, args)
        # the T(u) solver's own test, |ln((1 + y + x_e) / (1 + y + xe_guess))| <= 0.1 T_RTOL
        warm = it >= 0 and abs(xe - xe_guess) <= 0.1 * T_RTOL * (1.0 + y + xe_guess)
        xe_guess = xe
    else:
        warm = False
    if not warm:
        T0, xe, st = temperature_from_u_with(nH, u_old, xe_guess, table, params, lookup)
        if st < 0:
            return u_old, T0, xe, -1
        if st != 0:  # u_old off the table: start from the clamped end of it
            _, xe, _ = net_cooling_state(nH, T0, xe, table, params, lookup)
            u_old = u_of(T0, xe, params)
            args = (nH, rho, u_old, dt, table, params, lookup)
        a = np.log(T0)
        fa, xe, _, ca, ha, Ta = _state_lnT(a, xe, args)
    T0 = np.exp(a)
    # g is known to rounding only: stop at its noise level, 1e-15 u_old
    f_tol = 1e-15 * u_old
    if abs(fa) <= f_tol or dt == 0.0:
        return u_old, T0, xe, 0
    # bracket: walk from T0 in the direction of the net rate until g changes sign. Where the
    # slope bounds of the rates prove g keeps its sign over a longer step (dt >> t_cool:
    # dt Lambda / rho far above u_old), the walk takes that step; otherwise the first step is
    # the explicit one (dg/dlnT ~ u), the next ones the secant's prediction while it points
    # onward, so a short step brackets (or lands on) the root in one or two evaluations; no
    # such step exceeds ln 1.1, GADGET's bracket factor, so the root found is the first one
    # the gas meets at that resolution or finer (and none is skipped by a proven step).
    # Cooling down a rate that falls steeply with T (d ln Lambda / d ln T > S_CLIFF between
    # the last two points: below the H0 peak, or onto the equilibrium temperature, where
    # g rises monotonically in T), the walk jumps to just below the root of the local model
    # (see :func:`_cliff_step`)
    down = fa > 0.0
    end = lnT_min if down else lnT_max
    cap = -np.log(_BRACKET) if down else np.log(_BRACKET)
    lnT_lo = np.log(10.0 * params[P_TCMB]) if params[P_TCMB] > 0.0 else -np.inf
    # u / T bounded by x_e = 0 from below (cooling) and x_e = 1 + 2y from above (heating)
    u_per_T = U_PER_T * ((1.0 + y) if down else (2.0 + 3.0 * y)) / (1.0 + 4.0 * y)
    h = -fa / u_old
    jump = False
    for _ in range(MAX_ITER):
        if not jump:
            h = max(h, cap) if down else min(h, cap)
            sure = _no_root_step(a, Ta, ca, ha, u_old, down, lnT_lo, abs(end - a), u_per_T, abs(h))
            if sure > 0.0:
                h = -sure if down else sure
        b = a + h
        if (b <= end) if down else (b >= end):
            b = end
        la = ca - ha
        fb, xe, it, ca, ha, Tb = _state_lnT(b, xe, args)
        lb = ca - ha
        # a cliff: Lambda_net > 0 falling faster than about T^S_CLIFF from a down to b (the
        # cubic is e^x's lower bound)
        x = S_CLIFF * (a - b)
        cliff = down and b < a and lb > 0.0 and la > lb * (1.0 + x * (1.0 + x * (0.5 + x / 6.0)))
        if it < 0:
            return u_old, np.exp(b), xe, -1
        if abs(fb) <= f_tol:
            return u_of(np.exp(b), xe, params), np.exp(b), xe, 0
        if (fb < 0.0) if down else (fb > 0.0):
            if cliff:
                # close the bracket just above the root of the model refitted to both ends
                # (regula falsi would crawl from the convex g's far end a)
                c = min(_cliff_root(a, la, b, fb, lb, u_old) + CLIFF_MARGIN, 0.5 * (a + b))
                if not c > b:
                    break
                fc, xc, it, _, _, _ = _state_lnT(c, xe, args)
                if it < 0:
                    return u_old, np.exp(c), xc, -1
                if abs(fc) <= f_tol:
                    return u_of(np.exp(c), xc, params), np.exp(c), xc, 0
                if fc > 0.0:
                    a, fa = c, fc
                else:
                    b, fb, xe = c, fc, xc
            break
        if b == end:  # no root inside the table: floor (cooling) or ceiling (heating)
            return u_of(np.exp(b), xe, params), np.exp(b), xe, 1 if down else 2
        h = _cliff_root(a, la, b, fb, lb, u_old) - CLIFF_MARGIN - b if cliff else 0.0
        jump = h < 0.0  # (a model that fails points nowhere: walk on)
        if not jump:
            d = fb - fa
            h = -fb * (b - a) / d if ((d < 0.0) if down else (d > 0.0)) else cap
        a, fa, Ta = b, fb, Tb
    lnT, xe, status = regula_falsi(_residual_lnT, args, a, fa, b, fb, xe, f_tol, T_RTOL, MAX_ITER)
    if status < 0:
        return u_old, np.exp(lnT), xe, -1
    T = np.exp(lnT)
    return u_of(T, xe, params), T, xe, 0


@numba.njit(parallel=True, **_JIT)
def cool_isochoric_grid(u_old, rho, dt, table, params, u_new, T_new, status):
    """:func:`cool_isochoric` for each element (u_old[k], rho[k], dt[k]) in parallel."""
    for k in numba.prange(u_old.size):
        r = cool_isochoric(u_old[k], rho[k], dt[k], table, params)
        u_new[k] = r[0]
        T_new[k] = r[1]
        status[k] = r[2]


@numba.njit(**_JIT)
def cool_parcel(u0, rho, t_out, step_fraction, max_steps, dlnT_record, table, params, rec):
    """Integrate a parcel at fixed density through the times ``t_out`` [s] (increasing, > 0).

    Each backward-Euler step is at most ``step_fraction`` times the current cooling time
    (:func:`cooling_time`) and never passes the next output time. The state is recorded at
    t = 0, at every ``t_out`` and, in between, whenever ln T has moved by more than
    ``dlnT_record`` since the last record (so a sudden drop is sampled however the output times
    fall). ``rec`` (shape (capacity, 3): t [s], u [erg g^-1], T [K]) receives the records;
    event records stop when only room for the scheduled ones is left.

    Returns
    -------
    (n_records, n_steps) : tuple of int
        ``n_steps = -1`` if ``max_steps`` was reached or a step failed.
    """
    nH = params[P_X] * rho / M_PROTON
    u = u0
    t = 0.0
    steps = 0
    T, xe, st = temperature_from_u_with(nH, u, -1.0, table, params, NO_LOOKUP)
    if st < 0:
        return 0, -1
    rec[0, 0], rec[0, 1], rec[0, 2] = t, u, T
    n = 1
    lnT_last = np.log(T)
    for k in range(t_out.size):
        while t < t_out[k]:
            net, xe, _ = net_cooling_state(nH, T, xe, table, params, NO_LOOKUP)
            # the time to radiate step_fraction u
            dt = min(t_out[k] - t, cooling_time(step_fraction * u, rho, net))
            u, T, st = cool_isochoric(u, rho, dt, table, params)
            if st < 0:
                return n, -1
            t = t_out[k] if dt == t_out[k] - t else t + dt
            steps += 1
            if steps > max_steps:
                return n, -1
            room = rec.shape[0] - n - (t_out.size - k)
            if abs(np.log(T) - lnT_last) > dlnT_record and t < t_out[k] and room > 0:
                rec[n, 0], rec[n, 1], rec[n, 2] = t, u, T
                n += 1
                lnT_last = np.log(T)
        rec[n, 0], rec[n, 1], rec[n, 2] = t, u, T
        n += 1
        lnT_last = np.log(T)
    return n, steps
