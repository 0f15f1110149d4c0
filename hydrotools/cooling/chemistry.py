"""Non-equilibrium primordial chemistry: the six Katz96 species and the energy equation.

The species H0, H+, He0, He+, He++ and e (number densities over n_H, ``x_X = n_X / n_H``)
evolve at fixed density under the Katz, Weinberg & Hernquist (1996, ApJS 105, 19) Table 2
rates and the photo-ionisation rates of the UV background (the terms of their eqs. 25-28
without the equilibrium assumption):

* dx_HI/dt   = alpha_H+ n_e x_HII - (Gamma_eH0 n_e + Gamma_gH0) x_HI
* dx_HeI/dt  = (alpha_He+ + alpha_d) n_e x_HeII - (Gamma_eHe0 n_e + Gamma_gHe0) x_HeI
* dx_HeIII/dt = (Gamma_eHe+ n_e + Gamma_gHe+) x_HeII - alpha_He++ n_e x_HeIII

with x_HII = 1 - x_HI, x_HeII = y - x_HeI - x_HeIII and x_e = x_HII + x_HeII + 2 x_HeIII,
coupled to du/dt = -Lambda_net(T, x) / rho through the channels of
:func:`hydrotools.cooling.cooling.channels` evaluated with the *current* species and
``T = mu u / U_PER_T``, ``mu = (1 + 4y) / (1 + y + x_e)``.

Integrator
----------
Backward differentiation of first order (backward Euler) with sub-cycling on the chemistry
time scale, as in Anninos, Zhang, Abel & Norman (1997, New Astron. 2, 209, section 3: the
BDF1 species update) and Grackle (Smith et al. 2017, MNRAS 466, 2217, section 4.1: sub-steps
of 0.1 of the electron, H0 and energy time scales). Each sub-step of length ``h``:

1. **Species, fully implicit at fixed T.** Given the new electron density, the backward-Euler
   equations of each element are *linear* (2x2 for H, tridiagonal 3x3 for He) and are solved
   in closed form, with every term a sum of non-negative parts (no cancellation: small
   fractions keep their relative precision, and nothing turns negative). The electron fraction
   at the new time then satisfies the scalar equation ``x_e = N_h(x_e)`` (the ions' charge),
   solved by Newton's method safeguarded by bisection on ``[0, 1 + 2y]`` from the old x_e, to
   ``|dx_e| <= 1e-12 x_e``. Unlike Anninos et al.'s Gauss-Seidel sweep, n_e is not lagged:
   this is the exact backward-Euler step, and as ``h -> inf`` ``N_h`` becomes the equilibrium
   map of :mod:`hydrotools.cooling.equilibrium` (eqs. 25-28), so gas held at fixed (n_H, T)
   relaxes to exactly the abundances the equilibrium solver gives.
2. **Conservation.** The linear solves conserve each element exactly in exact arithmetic;
   the rounding left (~1e-16 per step) is removed by rescaling each element's species to its
   total (1 for H, y for He), and x_e is the charge closure of the ions, so H and He nuclei
   and charge hold to rounding however many steps are taken (renormalisation, not a separate
   equation for the dependent species).
3. **Energy, linearly implicit** with the new species: ``u += h udot / (1 - h J)`` with
   ``J = min(d udot / du, 0)`` at fixed species (a Rosenbrock-Euler step on the stabilising
   part; the unstable part, where cooling falls with T, is explicit and limited by the
   sub-step). Its fixed point is Lambda_net = 0, so photo-heated gas relaxes to the thermal
   equilibrium temperature of the rates in use.

The sub-step is ``h = 0.1 min(x_e / |dx_e/dt|, x_HI / |dx_HI/dt|, u / |du/dt|)`` (the
species' abundances floored at 1e-4 of their element so that traces do not set it; Grackle's
factor 0.1), cut to land on the end of the step.
"""

import numba
import numpy as np

from hydrotools.cooling.cooling import (
    N_CHANNELS,
    N_COOLING_CHANNELS,
    U_PER_T,
    channels,
    table_T_range,
)
from hydrotools.cooling.equilibrium import (
    P_G_HEI,
    P_G_HEII,
    P_G_HI,
    P_Y,
    rate,
    shielding_factor,
    table_index,
)
from hydrotools.cooling.rates import A_D, A_HEII, A_HEIII, A_HII, G_EHEI, G_EHEII, G_EHI

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}

#: sub-step as a fraction of the shortest chemistry/energy time scale (Grackle's 0.1)
STEP_FACTOR = 0.1
#: abundance floor (fraction of the element) in the time-scale estimate
SCALE_FLOOR = 1e-4
XE_RTOL = 1e-12
MAX_ITER = 200
#: relative temperature offset of the finite-difference d Lambda / d T
_DT_REL = 1e-4
_X_FLOOR = 1e-100
#: species order of the state arrays
SPECIES_ORDER = ("x_HI", "x_HII", "x_HeI", "x_HeII", "x_HeIII", "x_e")


@numba.njit(inline="always", **_JIT)
def collisional_coefficients(T, table, params):
    """Rate coefficients [cm^3 s^-1] at T: alpha_H+, Gamma_eH0, alpha_He+ + alpha_d,
    alpha_He++, Gamma_eHe0, Gamma_eHe+ (Katz96 Table 2, interpolated in the rate table)."""
    i, w = table_index(T, params)
    return (
        rate(table, i, w, A_HII),
        rate(table, i, w, G_EHI),
        rate(table, i, w, A_HEII) + rate(table, i, w, A_D),
        rate(table, i, w, A_HEIII),
        rate(table, i, w, G_EHEI),
        rate(table, i, w, G_EHEII),
    )


@numba.njit(inline="always", **_JIT)
def _be_species(ne, h, s, k, photo):
    """Backward-Euler ions after a step ``h`` [s] at electron density ``ne`` [cm^-3] (held at
    its new value), and dN/dn_e of their charge N = x_HII + x_HeII + 2 x_HeIII.

    ``s``: old (x_HI, x_HII, x_HeI, x_HeII, x_HeIII); ``k``: the coefficients of
    :func:`collisional_coefficients`; ``photo``: Gamma_gH0, Gamma_gHe0, Gamma_gHe+ [s^-1].
    """
    aH, gH, bHe, dHe, gHe0, gHep = k
    xHI, xHII, xHeI, xHeII, xHeIII = s
    # hydrogen: I = ionisation, R = recombination rate per atom
    I_ = gH * ne + photo[0]
    R = aH * ne
    sH = xHI + xHII
    iD = 1.0 / (1.0 + h * (I_ + R))
    nHI = ((1.0 + h * R) * xHI + h * R * xHII) * iD
    nHII = (xHII + h * I_ * sH) * iD
    dHII = h * (gH * sH - nHII * (gH + aH)) * iD
    # helium: a = He0 -> He+, b = He+ -> He0, c = He+ -> He++, d = He++ -> He+ (each times h)
    a = h * (gHe0 * ne + photo[1])
    b = h * bHe * ne
    c = h * (gHep * ne + photo[2])
    d = h * dHe * ne
    da, db, dc, dd = h * gHe0, h * bHe, h * gHep, h * dHe
    E = (1.0 + a) * (1.0 + d) + b * (1.0 + d) + c * (1.0 + a)
    Q = xHeII * (1.0 + a) * (1.0 + d) + a * (1.0 + d) * xHeI + d * (1.0 + a) * xHeIII
    iE = 1.0 / E
    nHeII = Q * iE
    nHeI = (xHeI + b * nHeII) / (1.0 + a)
    nHeIII = (xHeIII + c * nHeII) / (1.0 + d)
    dE = da * (1.0 + d) + (1.0 + a) * dd + db * (1.0 + d) + b * dd + dc * (1.0 + a) + c * da
    dQ = (
        xHeII * (da * (1.0 + d) + (1.0 + a) * dd)
        + (da * (1.0 + d) + a * dd) * xHeI
        + (dd * (1.0 + a) + d * da) * xHeIII
    )
    dHeII = (dQ - nHeII * dE) * iE
    dHeIII = (dc * nHeII + c * dHeII - nHeIII * dd) / (1.0 + d)
    N = nHII + nHeII + 2.0 * nHeIII
    dN = dHII + dHeII + 2.0 * dHeIII
    return nHI, nHII, nHeI, nHeII, nHeIII, N, dN


@numba.njit(inline="always", **_JIT)
def species_step(nH, xe_old, s, h, k, photo, y):
    """One backward-Euler species step of ``h`` [s] at fixed T (step 1 and 2 of the module
    docstring): the new (x_HI, x_HII, x_HeI, x_HeII, x_HeIII, x_e) and the Newton
    iterations (-1 on failure)."""
    x_max = 1.0 + 2.0 * y
    lo = 0.0
    hi = x_max
    x = min(max(xe_old, _X_FLOOR), x_max)
    r = _be_species(x * nH, h, s, k, photo)
    status = -1
    for it in range(1, MAX_ITER + 1):
        r = _be_species(x * nH, h, s, k, photo)
        F = x - r[5]
        if F > 0.0:
            hi = x
        else:
            lo = x
        dF = 1.0 - nH * r[6]
        x_new = x - F / dF if dF > 0.0 else -1.0
        if not (lo < x_new < hi):
            x_new = 0.5 * (lo + hi)
        # (hi at the floor: gas without electrons or ionising photons stays neutral)
        if abs(x_new - x) <= XE_RTOL * x or F == 0.0 or hi <= _X_FLOOR:
            status = it
            break
        x = max(x_new, _X_FLOOR)
    # rescale each element to its total (removes the rounding drift), charge closes x_e
    fH = 1.0 / (r[0] + r[1])
    fHe = y / (r[2] + r[3] + r[4])
    xHI, xHII = r[0] * fH, r[1] * fH
    xHeI, xHeII, xHeIII = r[2] * fHe, r[3] * fHe, r[4] * fHe
    return xHI, xHII, xHeI, xHeII, xHeIII, xHII + xHeII + 2.0 * xHeIII, status


@numba.njit(inline="always", **_JIT)
def net_cooling_species(nH, T, s, xe, table, params):
    """Lambda_net [erg s^-1 cm^-3] of gas at (nH, T) with the species ``s`` and ``xe``."""
    i, w = table_index(T, params)
    c = channels(nH, T, i, w, s[0], s[1], s[2], s[3], s[4], xe, table, params)
    net = 0.0
    for j in range(N_COOLING_CHANNELS):
        net += c[j]
    for j in range(N_COOLING_CHANNELS, N_CHANNELS):
        net -= c[j]
    return net


@numba.njit(inline="always", **_JIT)
def _mu(xe, y):
    return (1.0 + 4.0 * y) / (1.0 + y + xe)


@numba.njit(inline="always", **_JIT)
def _time_scale(x, floor, rate_):
    """x / |dx/dt| with x floored; inf where the rate vanishes."""
    r = abs(rate_)
    return max(x, floor) / r if r > 0.0 else np.inf


@numba.njit(**_JIT)
def evolve_chemistry(nH, rho, u, s0, dt, hold_T, step_factor, max_sub, table, params):
    """Advance the six species and u of one cell by ``dt`` (module docstring).

    Parameters
    ----------
    nH : float
        Hydrogen density [cm^-3].
    rho : float
        Gas density [g cm^-3] (n_H = X rho / m_p).
    u : float
        Specific internal energy [erg g^-1] at the start.
    s0 : tuple of 5 float
        (x_HI, x_HII, x_HeI, x_HeII, x_HeIII) at the start, each n_X / n_H.
    dt : float
        Step [s], >= 0.
    hold_T : bool
        Hold T (from u and the starting x_e) fixed instead of integrating the energy; u at
        the end is then u(T, x_e) with the new x_e.
    step_factor : float
        Sub-step as a fraction of the shortest time scale (:data:`STEP_FACTOR` = 0.1, as
        Grackle; the error is first order in it).
    max_sub : int
        Bound on the sub-steps.
    table, params : numpy.ndarray
        Rate table and parameter vector of a :class:`~hydrotools.cooling.CoolingModel`.

    Returns
    -------
    tuple
        ``(u, T, x_HI, x_HII, x_HeI, x_HeII, x_HeIII, x_e, n_sub, status)``: status 0 on
        success, 1 when T reached the rate table's floor, 2 its ceiling (and was held
        there), -1 when an iteration bound was hit.
    """
    y = params[P_Y]
    T_min, T_max = table_T_range(params)
    fs = shielding_factor(nH, params)  # Rahmati et al. 2013 (1 without self-shielding)
    photo = (params[P_G_HI] * fs, params[P_G_HEI] * fs, params[P_G_HEII])
    s = s0
    xe = s[1] + s[3] + 2.0 * s[4]
    T = _mu(xe, y) * u / U_PER_T
    status = 0
    if T < T_min or T > T_max:
        status = 1 if T < T_min else 2
        T = min(max(T, T_min), T_max)
        u = U_PER_T * T / _mu(xe, y)
    t = 0.0
    n_sub = 0
    while t < dt:
        if n_sub >= max_sub:
            return u, T, s[0], s[1], s[2], s[3], s[4], xe, n_sub, -1
        k = collisional_coefficients(T, table, params)
        ne = xe * nH
        # rates of the present state: the sub-step's time scales
        dHII = (k[1] * ne + photo[0]) * s[0] - k[0] * ne * s[1]
        dHeII_up = (k[4] * ne + photo[1]) * s[2] - k[2] * ne * s[3]
        dHeIII = (k[5] * ne + photo[2]) * s[3] - k[3] * ne * s[4]
        dxe = dHII + dHeII_up + dHeIII
        tau = min(_time_scale(xe, SCALE_FLOOR, dxe), _time_scale(s[0], SCALE_FLOOR, dHII))
        if not hold_T:
            net = net_cooling_species(nH, T, s, xe, table, params)
            tau = min(tau, _time_scale(u, 0.0, net / rho))
        h = step_factor * tau
        if t + h >= dt or not h < np.inf:
            h = dt - t
        r = species_step(nH, xe, s, h, k, photo, y)
        if r[6] < 0:
            return u, T, s[0], s[1], s[2], s[3], s[4], xe, n_sub, -1
        s = (r[0], r[1], r[2], r[3], r[4])
        xe = r[5]
        if hold_T:
            u = U_PER_T * T / _mu(xe, y)
        else:
            T = _mu(xe, y) * u / U_PER_T  # u is unchanged by the species step, mu is not
            T = min(max(T, T_min), T_max)
            u = U_PER_T * T / _mu(xe, y)
            net = net_cooling_species(nH, T, s, xe, table, params)
            T2 = T * (1.0 + _DT_REL)
            if T2 > T_max:
                T2 = T * (1.0 - _DT_REL)
            net2 = net_cooling_species(nH, T2, s, xe, table, params)
            # d udot / du at fixed species: udot = -net / rho, T proportional to u
            J = -(net2 - net) / (T2 - T) * T / (u * rho)
            J = min(J, 0.0)
            u_new = u - h * net / rho / (1.0 - h * J)
            T_new = T * u_new / u if u_new > 0.0 else 0.0
            status = 0
            if T_new <= T_min:
                T_new, status = T_min, 1
            elif T_new >= T_max:
                T_new, status = T_max, 2
            T = T_new
            u = U_PER_T * T / _mu(xe, y)
        t = dt if h == dt - t else t + h
        n_sub += 1
    return u, T, s[0], s[1], s[2], s[3], s[4], xe, n_sub, status


@numba.njit(parallel=True, **_JIT)
def evolve_chemistry_grid(
    nH,
    rho,
    u,
    x,
    dt,
    hold_T,
    step_factor,
    max_sub,
    table,
    params,
    u_out,
    T_out,
    x_out,
    n_sub,
    status,
):
    """:func:`evolve_chemistry` for each cell k in parallel: ``x`` (n, 5) the starting ions,
    ``x_out`` (n, 6) the final species with x_e."""
    for k in numba.prange(nH.size):
        r = evolve_chemistry(
            nH[k],
            rho[k],
            u[k],
            (x[k, 0], x[k, 1], x[k, 2], x[k, 3], x[k, 4]),
            dt[k],
            hold_T,
            step_factor,
            max_sub,
            table,
            params,
        )
        u_out[k] = r[0]
        T_out[k] = r[1]
        x_out[k, 0], x_out[k, 1], x_out[k, 2] = r[2], r[3], r[4]
        x_out[k, 3], x_out[k, 4], x_out[k, 5] = r[5], r[6], r[7]
        n_sub[k] = r[8]
        status[k] = r[9]


@numba.njit(parallel=True, **_JIT)
def net_cooling_species_grid(nH, T, x, table, params, out):
    """:func:`net_cooling_species` [erg s^-1 cm^-3] for each (nH[k], T[k], x[k, :5])."""
    for k in numba.prange(nH.size):
        s = (x[k, 0], x[k, 1], x[k, 2], x[k, 3], x[k, 4])
        out[k] = net_cooling_species(nH[k], T[k], s, s[1] + s[3] + 2.0 * s[4], table, params)


@numba.njit(**_JIT)
def chemistry_parcel(
    nH, rho, u0, s0, t_out, pieces, dlnT_record, step_factor, max_sub, table, params, rec
):
    """A parcel at fixed density with non-equilibrium chemistry through the times ``t_out``
    [s] (increasing, > 0): :func:`evolve_chemistry` over each interval, recorded at t = 0,
    at every ``t_out`` and in between whenever ln T moved by more than ``dlnT_record``.

    Each output interval is cut into ``pieces`` equal parts (the sub-cycling inside
    :func:`evolve_chemistry` sets the accuracy; the parts only set where events can be
    recorded); ``rec`` (capacity, 9) receives t [s], u, T, x_HI ... x_HeIII, x_e.

    Returns
    -------
    (n_records, n_substeps) : tuple of int
        ``n_substeps = -1`` when a step failed.
    """
    y = params[P_Y]
    s = s0
    xe = s[1] + s[3] + 2.0 * s[4]
    u = u0
    T = _mu(xe, y) * u / U_PER_T
    t = 0.0
    total = 0
    n = 0
    n = _record(rec, n, t, u, T, s, xe)
    lnT_last = np.log(T)
    for kk in range(t_out.size):
        t_prev = t
        t_next = t_out[kk]
        for piece in range(1, pieces + 1):
            t_end = t_next if piece == pieces else t_prev + (t_next - t_prev) * piece / pieces
            r = evolve_chemistry(
                nH, rho, u, s, t_end - t, False, step_factor, max_sub, table, params
            )
            if r[9] < 0:
                return n, -1
            total += r[8]
            u, T = r[0], r[1]
            s = (r[2], r[3], r[4], r[5], r[6])
            xe = r[7]
            t = t_end
            room = rec.shape[0] - n - (t_out.size - kk)
            if abs(np.log(T) - lnT_last) > dlnT_record and piece < pieces and room > 0:
                n = _record(rec, n, t, u, T, s, xe)
                lnT_last = np.log(T)
        n = _record(rec, n, t, u, T, s, xe)
        lnT_last = np.log(T)
    return n, total


@numba.njit(inline="always", **_JIT)
def _record(rec, n, t, u, T, s, xe):
    rec[n, 0], rec[n, 1], rec[n, 2] = t, u, T
    rec[n, 3], rec[n, 4], rec[n, 5], rec[n, 6], rec[n, 7] = s[0], s[1], s[2], s[3], s[4]
    rec[n, 8] = xe
    return n + 1
