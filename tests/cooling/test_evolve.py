"""Implicit isochoric cooling against a tight-tolerance integration of the same ODE."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hydrotools.constants import M_PROTON, YEAR
from hydrotools.cooling.cooling import net_cooling_at_T, temperature_from_u
from hydrotools.cooling.parcel import evolve_parcel, output_times

NH = 0.1
RHO = NH * M_PROTON / 0.76


def reference(model, T0, t_end, t_eval):
    """du/dt = -Lambda_net(T(u))/rho by Radau at rtol 1e-10 (error << the 1e-3 under test)."""
    u0 = float(model.internal_energy(NH, T0))

    def rhs(t, u):  # the scalar kernels directly: the array API's checks cost 50x more
        T, xe, _ = temperature_from_u(NH, u[0], -1.0, model.table, model.params)
        return [-net_cooling_at_T(NH, T, xe, model.table, model.params)[0] / RHO]

    sol = solve_ivp(rhs, (0, t_end), [u0], method="Radau", t_eval=t_eval, rtol=1e-10, atol=1.0)
    assert sol.success
    return model.temperature(NH, sol.y[0])


@pytest.mark.parametrize("name", ["cie", "treecool_z0"])
def test_matches_tight_integration_with_small_steps(name, request):
    model = request.getfixturevalue(name)
    t_end = 60e6 * YEAR  # from 1e6 K (t_cool ~ 25 Myr) through the H peak to ~1e4 K
    ds = evolve_parcel(model, NH, 1e6, t_end, step_fraction=2e-5, n_output=40)
    t = np.minimum(ds["time"].values * YEAR, t_end)
    T_ref = reference(model, 1e6, t_end, t)
    err = np.abs(ds["T"].values / T_ref - 1)
    # backward Euler's error is ~ step_fraction/2 per e-fold of u, but during the drop through
    # the H peak T falls on the local cooling time, so a timing error of ~f t (f = step
    # fraction, t ~ 20 Myr) shows up as f t / t_cool ~ 30 f in T: f = 2e-5 keeps it < 1e-3
    assert err.max() < 1e-3, err.max()
    assert ds["T"].values[-1] < 2e4


def test_first_order_convergence(cie):
    """Fixed steps over 15 Myr (T falls from 1e6 K to ~6e5 K): error ~ dt^1.

    The errors measured (1e-4 .. 4e-3) sit far above the reference's 1e-10 tolerance.
    """
    u0 = float(cie.internal_energy(NH, 1e6))
    t_end = 15e6 * YEAR
    T_ref = reference(cie, 1e6, t_end, [t_end])[0]
    errs = []
    ns = [25, 50, 100, 200, 400]
    for n in ns:
        u = u0
        for _ in range(n):
            u, T = cie.evolve(u, RHO, t_end / n)
        errs.append(abs(float(T) / T_ref - 1))
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert order == pytest.approx(1.0, abs=0.1), (errs, order)


def test_huge_steps_land_on_the_equilibrium_temperature(treecool_z0):
    nH = 1e-3
    rho = nH * M_PROTON / 0.76
    T_eq = 10 ** brentq(lambda lt: float(treecool_z0.net_cooling(nH, 10**lt)), 3.0, 6.0, xtol=1e-12)
    t_cool = float(treecool_z0.cooling_time(nH, 1e6))
    for T0 in (1e7, 1e6, 3e4, 100.0, 12.0):  # from above (cooling) and below (heating)
        u0 = float(treecool_z0.internal_energy(nH, T0))
        u, T = treecool_z0.evolve(u0, rho, 1e8 * t_cool)
        assert float(T) == pytest.approx(T_eq, rel=1e-5), T0
        assert u > 0


def test_stable_and_positive_without_uvb(cie):
    u0 = cie.internal_energy(NH, np.logspace(1.5, 8.5, 50))
    for dt in (1e10, 1e15, 1e20):
        u, T = cie.evolve(u0, RHO, dt)
        assert np.all(u > 0) and np.all(np.isfinite(u))
        assert np.all(T >= 10.0) and np.all(T <= 10**8.5 * (1 + 1e-9))
        assert np.all(u <= u0 * (1 + 1e-12))  # no UV: cooling only


def test_zero_step_changes_nothing(cie):
    u0 = cie.internal_energy(NH, [1e4, 1e6])
    u, _ = cie.evolve(u0, RHO, 0.0)
    np.testing.assert_array_equal(u, u0)


def test_output_times():
    t = output_times(10.0, 5)
    assert t[0] == pytest.approx(1e-5) and t[-1] == 10.0 and np.all(np.diff(t) > 0)


def test_fast_drops_are_sampled(cie):
    ds = evolve_parcel(cie, NH, 1e6, 1e9 * YEAR, n_output=50)
    lnT = np.log(ds["T"].values)
    # between scheduled outputs no jump in ln T exceeds the record threshold by much
    assert np.max(np.abs(np.diff(lnT))) < 0.1
    assert ds["time"].values[0] == 0 and np.all(np.diff(ds["time"].values) > 0)


@pytest.mark.parametrize("name", ["cie", "treecool_z0"])
def test_table_lookup_step_matches_the_direct_step(name, request):
    """The backward-Euler step with Lambda_net and x_e interpolated from a cooling table (the
    SPH runs' table path) lands where the step with the equilibrium solved directly does.
    The table is 0.1 dex in n_H and 0.01 dex in T, where the lookup of Lambda_net itself is
    good to 0.5% (test_tables); a relative error e in Lambda moves T by at most ~e/2 per
    e-fold in u for short steps and not at all at equilibrium, so 0.5% in T is the bound."""
    from hydrotools.cooling.evolve import cool_isochoric, cool_isochoric_with
    from hydrotools.cooling.tables import CoolingTableLookup, build_table, log_grid

    model = request.getfixturevalue(name)
    nH = log_grid(1e-5, 1e2, 0.1, "n_H", "cm^-3")
    T = log_grid(10.0, 1e9, 0.01, "T", "K")
    lookup = CoolingTableLookup(build_table(0.76, model.uvb, [0.0], nH, T), 0.0).packed
    worst = 0.0
    for n in (1e-4, 0.03, 0.1, 1.0, 30.0):
        rho = n * M_PROTON / 0.76
        for T0 in (2e4, 1e5, 1e6, 1e7):
            u0 = float(model.internal_energy(n, T0))
            t_cool = float(model.cooling_time(n, T0))
            for f in (0.01, 0.3, 3.0, 100.0):
                a = cool_isochoric(u0, rho, f * t_cool, model.table, model.params)
                b = cool_isochoric_with(u0, rho, f * t_cool, model.table, model.params, lookup)
                assert a[2] == b[2] == 0 or a[2] == b[2]
                worst = max(worst, abs(b[1] / a[1] - 1))
    assert worst < 5e-3, worst


def test_regula_falsi_finds_a_bracketed_root():
    """The one root finder of the u -> T inversion and the implicit step: a known root, the
    state carried between evaluations, and the failure flags."""
    import numba

    from hydrotools.cooling.roots import regula_falsi

    @numba.njit
    def g(x, calls, c):
        return x**3 - c[0], calls + 1.0, 0

    @numba.njit
    def fails(x, calls, c):
        return x - c[0], calls, -1

    @numba.njit
    def solve(c, max_iter):
        return regula_falsi(g, (c,), 0.0, -c, 2.0, 8.0 - c, 0.0, 1e-15, 1e-15, max_iter)

    @numba.njit
    def solve_failing(c):
        return regula_falsi(fails, (c,), 0.0, -c, 2.0, 2.0 - c, 0.0, 1e-15, 1e-15, 50)

    x, calls, status = solve(2.0, 100)
    assert status == 0 and x == pytest.approx(2.0 ** (1 / 3), rel=1e-14)
    assert 3 <= calls < 30  # Anderson-Bjorck converges superlinearly, not bisection-slow
    assert solve(2.0, 2)[2] == -1  # the iteration bound
    assert solve_failing(1.0)[2] == -1  # the inner solve of g failed


def test_warm_start_lands_on_the_cold_start_answer(treecool_z0):
    """cool_isochoric_warm from a stored x_e (GADGET's Ne) and from scratch: the same root to
    the solvers' tolerances (|d ln T| <= 1e-12, x_e to 1e-12), whatever the guess."""
    from hydrotools.cooling.cooling import NO_LOOKUP
    from hydrotools.cooling.evolve import cool_isochoric_warm

    m = treecool_z0
    for T0 in (3e3, 2e4, 1e5, 1e6):
        u0 = float(m.internal_energy(NH, T0))
        t_cool = float(m.cooling_time(NH, T0))
        cold = cool_isochoric_warm(u0, RHO, 0.3 * t_cool, -1.0, m.table, m.params, NO_LOOKUP)
        for guess in (cold[2], 0.5 * cold[2], 1e-6, 1.1):
            warm = cool_isochoric_warm(u0, RHO, 0.3 * t_cool, guess, m.table, m.params, NO_LOOKUP)
            assert warm[3] == cold[3] == 0
            assert warm[0] == pytest.approx(cold[0], rel=1e-10), (T0, guess)
            assert warm[2] == pytest.approx(cold[2], rel=1e-9), (T0, guess)


def test_step_finds_the_first_root_the_gas_meets(cie):
    """Where the implicit equation g(T) = u(T) - u_old + dt Lambda(T) / rho has several roots
    (here three, 5.38e4, 5.01e4 and 1.48e4 K, for 3.03e5 K gas at n_H = 1.28 over 1e5 yr,
    dt ~ 4 t_cool), the step lands on the first one below T0, as a scan of g on 4,000 points
    finds it: a walk in fixed steps of ln 1.1 skipped the pair 1.07 apart."""
    from hydrotools.cooling.cooling import NO_LOOKUP
    from hydrotools.cooling.evolve import cool_isochoric_warm

    nH, T0, dt = 1.28, 3.034e5, 1e5 * YEAR
    rho = nH * M_PROTON / 0.76
    u0 = float(cie.internal_energy(nH, T0))
    Ts = np.geomspace(1.2e4, T0, 4000)
    net = np.array([net_cooling_at_T(nH, t, -1.0, cie.table, cie.params)[0] for t in Ts])
    g = cie.internal_energy(nH, Ts) - u0 + dt * net / rho
    first = Ts[np.nonzero(np.diff(np.sign(g)))[0][-1]]
    for guess in (-1.0, float(cie.equilibrium(np.array([nH]), np.array([T0]))["x_e"][0])):
        _, T, _, st = cool_isochoric_warm(u0, rho, dt, guess, cie.table, cie.params, NO_LOOKUP)
        assert st == 0
        # the scan's spacing is 1e-3 in ln T
        assert T == pytest.approx(first, rel=2e-3), (guess, T, first)


@pytest.mark.parametrize(
    ("uvb", "z", "shielding"),
    [("none", 0.0, "none"), ("treecool", 0.5, "none"), ("treecool", 2.5, "rahmati13")],
)
def test_rate_slope_bounds_hold(uvb, z, shielding):
    """The slope bounds that let the implicit step skip ahead (evolve.K_COOL, K_HEAT: on
    d ln C / d ln T and -d ln H / d ln T above each T) hold on a scan other than the one they
    were measured on (n_H offset by half a grid step, other redshifts, another T spacing)."""
    from hydrotools.cooling import CoolingModel, uvb_from_name
    from hydrotools.cooling.cooling import CHANNEL_NAMES
    from hydrotools.cooling.equilibrium import P_TCMB
    from hydrotools.cooling.evolve import K_COOL, K_DLOG_T, K_HEAT, K_LOG_T0

    m = CoolingModel(0.76, uvb_from_name(uvb), z, self_shielding=shielding)
    lT = np.arange(1.6, 8.9, 0.0037)
    T = 10**lT
    kbin = np.clip(((lT[:-1] - K_LOG_T0) / K_DLOG_T).astype(int), 0, K_COOL.size - 1)
    for lnH in np.arange(-6.6, 3.5, 1.0):
        ch = m.channels(np.full(T.size, 10**lnH), T)
        C = sum(ch[k] for k in CHANNEL_NAMES[:11])
        H = sum(ch[k] for k in CHANNEL_NAMES[11:])
        dlnT = np.diff(np.log(T))
        ok = (C[1:] > 1e-250) & (C[:-1] > 1e-250) & (T[:-1] > 10 * m.params[P_TCMB])
        sc = np.diff(np.log(np.where(C > 1e-250, C, 1.0))) / dlnT
        # each K bounds every T above its bin: the neighbour pair's lower end picks it
        assert np.all(sc[ok] <= K_COOL[kbin][ok]), (lnH, np.max(sc[ok] / K_COOL[kbin][ok]))
        if uvb != "none":
            sh = -np.diff(np.log(H)) / dlnT
            assert np.all(sh <= K_HEAT[kbin]), (lnH, np.max(sh / K_HEAT[kbin]))
