"""Non-equilibrium chemistry (hydrotools.cooling.chemistry) against the equilibrium solver, the
conservation laws, a tight Radau integration of the same ODEs and the thermal equilibrium of
the rates. Cost: ~25 s on 2 loaded cores from a cold numba cache (compiles dominate)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hydrotools.constants import M_PROTON, YEAR
from hydrotools.cooling import chemistry as ch
from hydrotools.cooling.cooling import U_PER_T
from hydrotools.cooling.model import SPECIES
from hydrotools.cooling.parcel import evolve_parcel_species
from hydrotools.errors import InputError

X = 0.76


def rho_of(nH):
    return nH * M_PROTON / X


def u_of(model, T, xe):
    y = model.y
    return U_PER_T * T * (1 + y + xe) / (1 + 4 * y)


def starts(y):
    """Far-from-equilibrium starting species: half ionised, fully ionised, neutral."""
    return [
        {"x_HI": 0.5, "x_HII": 0.5, "x_HeI": y / 3, "x_HeII": y / 3, "x_HeIII": y / 3},
        {"x_HI": 0.0, "x_HII": 1.0, "x_HeI": 0.0, "x_HeII": 0.0, "x_HeIII": y},
        {"x_HI": 1.0, "x_HII": 0.0, "x_HeI": y, "x_HeII": 0.0, "x_HeIII": 0.0},
    ]


@pytest.mark.parametrize("name", ["cie", "treecool_z0"])
def test_held_at_fixed_nH_T_relaxes_to_the_equilibrium_abundances(name, request):
    model = request.getfixturevalue(name)
    y = model.y
    nH, T = np.meshgrid([1e-6, 1e-2, 1e2], [1.5e4, 3e4, 1e5, 3e5, 1e6, 1e7], indexing="ij")
    if name == "treecool_z0":  # photo-ionised gas relaxes from any start, cold gas included
        nH, T = np.meshgrid([1e-6, 1e-2, 1e2], [100.0, 3e3, 1.2e4, 1e5, 1e6, 1e7], indexing="ij")
    eq = model.equilibrium(nH, T)
    # without a UV background a neutral start has no electrons and stays neutral (the ODEs'
    # fixed point x_e = 0): those starts are the photo-ionised case's only
    for s0 in starts(y)[: 3 if name == "treecool_z0" else 2]:
        xe0 = s0["x_HII"] + s0["x_HeII"] + 2 * s0["x_HeIII"]
        u0 = u_of(model, T, xe0)
        # 1e28 s: far longer than the slowest relaxation here (He++ recombination at
        # n_H = 1e-6, 1 / (alpha n_e) ~ 1e19 s); backward Euler is L-stable, so long steps land
        res = model.evolve_species(rho_of(nH), u0, s0, 1e28, hold_temperature=True)
        for k in SPECIES:
            # the backward-Euler fixed point solves eqs. 25-28 with the same interpolated
            # rates; what is left is the x_e iterations' 1e-12 tolerances and, in traces, the
            # last sub-steps' decay 1 / (1 + h / t_relax): measured below 4e-7 down to
            # abundances of 1e-22 (x_HeIII at 1.5e4 K), the bound is 1e-6
            big = eq[k] > 1e-22
            err = np.abs(res[k][big] / eq[k][big] - 1)
            assert err.max() < 1e-6, (name, k, s0, err.max())
            assert np.all(np.abs(res[k][~big] - eq[k][~big]) < 1e-25)
        np.testing.assert_allclose(res["T"], T, rtol=1e-15)


def test_nuclei_and_charge_conserved_over_1e4_steps(treecool_z0):
    """10^4 steps of 3e11 s (1e4 yr) through the cooling of a 1e6 K parcel at n_H = 0.1."""
    m = treecool_z0
    y = m.y
    nH = 0.1
    eq = m.equilibrium(nH, 1e6)
    s = tuple(float(eq[k]) for k in SPECIES[:5])
    u = float(m.internal_energy(nH, 1e6))
    worst = np.zeros(3)
    for _ in range(10_000):
        r = ch.evolve_chemistry(
            nH, rho_of(nH), u, s, 1e4 * YEAR, False, 0.1, 10**6, m.table, m.params
        )
        assert r[9] >= 0
        u, s, xe = r[0], r[2:7], r[7]
        h = abs(s[0] + s[1] - 1.0)
        he = abs((s[2] + s[3] + s[4]) / y - 1.0)
        q = abs(xe - (s[1] + s[3] + 2 * s[4])) / xe
        worst = np.maximum(worst, [h, he, q])
    assert r[1] < 2e4  # it did cool through the H peak
    # each element is rescaled to its total every sub-step and x_e is the ions' charge, so
    # rounding does not accumulate: a few ulps, far inside the 1e-12
    assert worst.max() < 1e-14, worst


def radau_reference(model, nH, T0, t_end, t_eval):
    """The same ODEs (module docstring of chemistry.py) by scipy's Radau at rtol 1e-8."""
    y, p, tab = model.y, model.params, model.table
    rho = rho_of(nH)

    def rhs(t, v):
        xHII, xHeII, xHeIII, u = v
        xHI, xHeI, xe = 1 - xHII, y - xHeII - xHeIII, xHII + xHeII + 2 * xHeIII
        T = (1 + 4 * y) / (1 + y + xe) * u / U_PER_T
        k = ch.collisional_coefficients(T, tab, p)
        ne = xe * nH
        dHII = (k[1] * ne + p[5]) * xHI - k[0] * ne * xHII
        up = (k[4] * ne + p[6]) * xHeI - k[2] * ne * xHeII
        d3 = (k[5] * ne + p[7]) * xHeII - k[3] * ne * xHeIII
        net = ch.net_cooling_species(nH, T, (xHI, xHII, xHeI, xHeII, xHeIII), xe, tab, p)
        return [dHII, up - d3, d3, -net / rho]

    eq = model.equilibrium(nH, T0)
    v0 = [
        float(eq["x_HII"]),
        float(eq["x_HeII"]),
        float(eq["x_HeIII"]),
        float(model.internal_energy(nH, T0)),
    ]
    sol = solve_ivp(
        rhs,
        (0, t_end),
        v0,
        method="Radau",
        t_eval=t_eval,
        rtol=1e-8,
        atol=[1e-13, 1e-14, 1e-14, 1e3],
    )
    assert sol.success
    xe = sol.y[0] + sol.y[1] + 2 * sol.y[2]
    return (1 + 4 * y) / (1 + y + xe) * sol.y[3] / U_PER_T, xe


def compare_with_radau(cie, t_end, f):
    ds = evolve_parcel_species(cie, 0.1, 1e6, t_end, n_output=30, step_factor=f)
    t = np.minimum(ds["time"].values * YEAR, t_end)
    T_ref, xe_ref = radau_reference(cie, 0.1, 1e6, t_end, t)
    return np.abs(ds["T"].values / T_ref - 1), np.abs(ds["x_e"].values / xe_ref - 1), T_ref


def test_parcel_matches_a_tight_integration_while_hot(cie):
    """1e6 K down to ~4e5 K (13 Myr): the smooth part, where the order shows."""
    f = 1e-3
    eT, ee, T_ref = compare_with_radau(cie, 13e6 * YEAR, f)
    assert T_ref[-1] < 5e5
    # backward Euler with sub-steps f t_cool: ~f/2 per e-fold of u, 0.9 e-folds here
    # (measured 4e-4); twice the estimate
    assert eT.max() < f, eT.max()
    assert ee.max() < 1e-5, ee.max()  # x_e follows T (collisional, near equilibrium here)


@pytest.mark.slow
def test_parcel_matches_a_tight_integration_through_the_drop(cie):
    """1e6 K through the H peak (at ~19 Myr) to ~7e3 K, 40 Myr (25 s of Radau)."""
    eT, ee, _ = compare_with_radau(cie, 40e6 * YEAR, 1e-3)
    # through the drop the T error is a timing error, ~f t / t_cool (measured 1.8e-2 in T at
    # 5e4 K, 6.5e-3 in x_e): bounded at about three times that
    assert eT.max() < 0.05 and ee.max() < 0.02, (eT.max(), ee.max())
    assert eT[-1] < 1e-3  # and it lands on the same cold state


def test_recombination_lag_without_uvb(cie):
    ds = evolve_parcel_species(cie, 0.1, 1e6, 1e9 * YEAR, n_output=60, step_factor=0.01)
    T = ds["T"].values
    lag = ds["x_e"].values / ds["x_e_equilibrium"].values
    hot = T > 3e5
    # above 3e5 K recombination (~1 Myr) keeps up with cooling (~20 Myr): within 1e-3
    assert np.all(np.abs(lag[hot] - 1) < 1e-3), lag[hot]
    cold = T < 1e5
    assert cold.sum() > 5
    # below 1e5 K the gas cools faster than it recombines: x_e stays above equilibrium, by
    # orders of magnitude once T < 1e4 K (x_e^eq ~ 1e-7 there)
    assert np.all(lag[cold] > 1.01), lag[cold]
    assert lag[T < 1e4].min() > 100
    # and the equilibrium parcel, which has no such lag, ends warmer (it stops at ~1e4 K)
    assert T[-1] < 9e3


def test_photoionisation_equilibrium_temperature(treecool_z0):
    m = treecool_z0
    for nH in (1e-4, 1e-2, 1.0):
        T_eq = 10 ** brentq(lambda lt, n=nH: float(m.net_cooling(n, 10**lt)), 3.0, 6.0, xtol=1e-12)
        for T0 in (1e3, 1e6):  # heated from below and cooled from above
            eq = m.equilibrium(nH, T0)
            u0 = m.internal_energy(nH, T0)
            res = m.evolve_species(rho_of(nH), u0, eq, 1e21)
            # the coupled fixed point is Lambda_net(T, x_eq(T)) = 0: measured 2e-13
            assert float(res["T"]) == pytest.approx(T_eq, rel=5e-3), (nH, T0)
            assert float(res["T"]) == pytest.approx(T_eq, rel=1e-9), (nH, T0)


def test_one_long_step_is_stable_and_positive(cie, treecool_z0):
    nH = np.logspace(-6, 3, 10)
    for m in (cie, treecool_z0):
        for T0 in (20.0, 1e4, 1e6, 1e8):
            eq = m.equilibrium(nH, T0)
            res = m.evolve_species(rho_of(nH), m.internal_energy(nH, T0), eq, 1e17)
            for k in SPECIES:
                assert np.all(res[k] >= 0) and np.all(np.isfinite(res[k]))
            assert np.all((res["T"] >= 10.0) & (res["T"] <= 1e9))


@pytest.mark.parametrize(
    "change, match",
    [
        ({"x_HII": -0.1}, "x_HII = -0.1"),
        ({"x_HI": 0.7, "x_HII": 0.5}, "x_HI \\+ x_HII = 1.2"),
        ({"x_HeIII": 0.1}, "x_HeI \\+ x_HeII \\+ x_HeIII"),
        ({"x_e": 3.0}, "x_e = 3.0"),
        ({"x_HI": float("nan")}, "x_HI = nan"),
    ],
)
def test_bad_species_are_named(cie, change, match):
    s = {k: float(v) for k, v in cie.equilibrium(1.0, 2e4).items()}
    s.update(change)
    with pytest.raises(InputError, match=match):
        cie.evolve_species(rho_of(1.0), 1e12, s, 1e10)


@pytest.mark.parametrize("dt", [float("nan"), float("inf"), -1.0])
def test_bad_time_step_is_named(cie, dt):
    s = cie.equilibrium(1.0, 2e4)
    with pytest.raises(InputError, match=f"dt = {dt!r}"):
        cie.evolve_species(rho_of(1.0), 1e12, s, dt)


def test_cli_evolve_non_equilibrium(tmp_path):
    from click.testing import CliRunner

    from hydrotools.cli import main
    from hydrotools.io import open_dataset

    out, png = tmp_path / "ne.nc", tmp_path / "ne.png"
    args = ["cooling", "evolve", "--non-equilibrium", "--nH", "0.1", "--T0", "1e6"]
    args += ["--t-end", "1e9yr", "--set", "evolve.n_output=40", "-o", str(out)]
    r = CliRunner().invoke(main, [*args, "--plot", str(png)], catch_exceptions=False)
    assert r.exit_code == 0, r.output
    ds = open_dataset(out)
    for name in (*SPECIES, "T", "u", "mu", "x_e_equilibrium", "T_equilibrium_parcel"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    cold = ds["T"].values < 1e5
    assert np.all(ds["x_e"].values[cold] > ds["x_e_equilibrium"].values[cold])
    # the equilibrium parcel beside it stops near 1e4 K, the lagging one cools below
    assert ds["T"].values[-1] < 0.9 * ds["T_equilibrium_parcel"].values[-1]
    assert png.read_bytes()[:4] == b"\x89PNG"
