"""Cooling curves: shape of the primordial curve, photo-heating, mu, u <-> T, lookups."""

import numpy as np
import pytest
from scipy.optimize import brentq

from hydrotools.constants import K_BOLTZMANN, M_PROTON, T_CMB0
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.tables import CoolingTableLookup, build_table, log_grid
from hydrotools.errors import InputError

T_FINE = np.logspace(3.5, 8.5, 2001)


def per_nH2(model, nH, T):
    return model.channels(nH, T)["cooling"] / nH**2


def test_two_primordial_peaks(cie):
    lam = per_nH2(cie, 1.0, T_FINE)
    logT = np.log10(T_FINE)
    h = (logT > 4) & (logT < 4.6)
    he = (logT > 4.8) & (logT < 5.2)
    T_h = T_FINE[h][np.argmax(lam[h])]
    T_he = T_FINE[he][np.argmax(lam[he])]
    # Katz96 Fig. 1: H peak near 1.5-2e4 K, He+ peak near 1e5 K, both of order 1e-22
    assert 1.4e4 < T_h < 2.2e4
    assert 8e4 < T_he < 1.3e5
    for peak in (lam[h].max(), lam[he].max()):
        assert 3e-23 < peak < 3e-22
    # they are real local maxima: a dip between them
    between = (T_FINE > T_h) & (T_FINE < T_he)
    assert lam[between].min() < 0.8 * min(lam[h].max(), lam[he].max())


def test_free_free_dominates_hot_gas_with_sqrt_T_slope(cie):
    T = np.logspace(7.2, 8.5, 50)
    ch = cie.channels(1.0, T)
    assert np.all(ch["free_free"] > 0.5 * ch["cooling"])
    # d ln Lambda / d ln T -> 1/2; the Gaunt factor's tail still adds a little near 1e7 K
    slope = np.polyfit(np.log(T[T > 3e7]), np.log(ch["free_free"][T > 3e7]), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.03)
    hot = T > 3e7
    slope_total = np.polyfit(np.log(T[hot]), np.log(ch["cooling"][hot]), 1)[0]
    assert slope_total == pytest.approx(0.5, abs=0.05)


def test_uvb_photoheats_low_density_gas_to_about_1e4K(katz96_z3):
    f = lambda lt: float(katz96_z3.net_cooling(1e-4, 10**lt))
    assert f(3.0) < 0 < f(6.0)  # heated when cold, cooling when hot
    T_eq = 10 ** brentq(f, 3.0, 6.0, xtol=1e-10)
    assert 5e3 < T_eq < 8e4  # "of order 1e4 K"


def test_compton_formula_and_cmb_subtraction():
    model = CoolingModel(0.76, uvb_from_name("katz96"), 5.0)  # T_CMB = 16.4 K
    T = np.array([12.0, 1e7])
    ch = model.channels(1.0, T)
    ne = ch["x_e"]
    want = 5.41e-36 * ne * (T - T_CMB0 * 6.0) * 6.0**4
    np.testing.assert_allclose(ch["compton"], want, rtol=1e-13)
    assert ch["compton"][0] < 0  # gas colder than the CMB is Compton heated
    assert ch["heating"][0] >= -ch["compton"][0]


def test_net_is_cooling_minus_heating(treecool_z0):
    ch = treecool_z0.channels(1e-3, T_FINE)
    np.testing.assert_allclose(ch["net_cooling"], ch["cooling"] - ch["heating"], rtol=1e-14)
    np.testing.assert_allclose(
        treecool_z0.net_cooling(1e-3, T_FINE), ch["net_cooling"], rtol=1e-12, atol=1e-40
    )


def test_mu_limits(cie):
    assert float(cie.equilibrium(1, 1e8)["mu"]) == pytest.approx(4 / (8 - 5 * 0.24), rel=1e-6)
    assert float(cie.equilibrium(1, 100.0)["mu"]) == pytest.approx(4 / (1 + 3 * 0.76), rel=1e-12)


@pytest.mark.parametrize("name", ["cie", "treecool_z0"])
def test_u_T_round_trip(name, request):
    model = request.getfixturevalue(name)
    T = np.logspace(1.01, 8.99, 500)
    nH = np.logspace(-6, 3, 500)
    u = model.internal_energy(nH, T)
    mu = model.equilibrium(nH, T)["mu"]
    np.testing.assert_allclose(u, K_BOLTZMANN * T / (2 / 3 * mu * M_PROTON), rtol=1e-14)
    # the u -> T iteration stops at |d ln T| <= 1e-12
    np.testing.assert_allclose(model.temperature(nH, u), T, rtol=1e-10)


def test_u_off_the_table(cie):
    with pytest.raises(InputError, match="off the cooling table"):
        cie.temperature(1.0, 1.0)


def test_cooling_time(cie):
    t = cie.cooling_time(0.1, 1e6)
    u = cie.internal_energy(0.1, 1e6)
    rho = 0.1 * M_PROTON / 0.76
    assert t == pytest.approx(u * rho / cie.net_cooling(0.1, 1e6), rel=1e-14)
    assert 1e12 < t < 1e15  # ~ 1 Myr at n_H = 0.1, T = 1e6 K


def test_table_lookup_agrees_with_direct_solution(treecool_z0):
    # the default grid spacing: 0.1 dex in n_H, 0.01 dex in T
    nH = log_grid(1e-6, 1e2, 0.1, "n_H", "cm^-3")
    T = log_grid(10.0, 1e9, 0.01, "T", "K")
    ds = build_table(0.76, treecool_z0.uvb, [0.0, 1.0], nH, T)
    look = CoolingTableLookup(ds, 0.0)
    # off-node points: mid-cells in both n_H and T
    rng = np.random.default_rng(1)
    n = 10 ** rng.uniform(-5.9, 1.9, 4000)
    t = 10 ** rng.uniform(1.1, 8.9, 4000)
    direct = treecool_z0.channels(n, t)
    got = look.net_cooling(n, t)
    # bilinear interpolation of log rates errs by ~ step^2 x curvature / 8; the worst place is
    # low-density photo-ionised gas near 1e5-1e6 K, where measured errors are ~0.2% on this
    # grid (1.2% on a 0.25 dex n_H grid, scaling as step^2). Bound: 0.5% of the larger of
    # cooling and heating (the net rate itself crosses zero at the equilibrium temperature).
    scale = np.maximum(direct["cooling"], direct["heating"])
    assert np.max(np.abs(got - direct["net_cooling"]) / scale) < 5e-3
    # at the nodes it is exact to rounding
    np.testing.assert_allclose(
        look.net_cooling(nH[:, None], T[None, :]),
        ds["net_cooling"].isel(redshift=0).values * nH[:, None] ** 2,
        rtol=1e-9,
        atol=1e-300,
    )
    with pytest.raises(InputError, match="off the table"):
        look.net_cooling(1e3, 1e4)


def test_table_dataset_conventions(cie):
    nH = log_grid(1e-2, 1e2, 1.0, "n_H", "cm^-3")
    T = log_grid(10.0, 1e9, 0.1, "T", "K")
    ds = build_table(0.76, cie.uvb, [0.0], nH, T)
    assert ds["net_cooling"].dims == ("redshift", "n_H", "T")
    for name, var in {**ds.coords, **ds.data_vars}.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    assert ds["net_cooling"].attrs["units"] == "erg cm^3 s^-1"
    assert "Katz" in ds.attrs["rates"] and ds.attrs["hydrogen_fraction"] == 0.76


@pytest.mark.parametrize(
    ("lo", "hi", "match"),
    [
        (1e2, 1e1, "empty or inverted"),
        (1e1, 1e1, "empty or inverted"),
        (-1.0, 1e3, "> 0"),
        (np.nan, 1e3, "> 0"),
    ],
)
def test_bad_grids(lo, hi, match):
    with pytest.raises(InputError, match=match):
        log_grid(lo, hi, 0.1, "T", "K")


def test_cooling_time_is_inf_without_net_cooling():
    """One cooling_time for the model, the tables, the parcel and SPH: u rho / |Lambda_net|,
    inf where the net rate vanishes, scalars and broadcast arrays alike."""
    from hydrotools.cooling.evolve import cooling_time

    assert cooling_time(2.0, 3.0, -4.0) == 1.5
    assert cooling_time(2.0, 3.0, 0.0) == np.inf
    got = cooling_time(np.array([[2.0], [4.0]]), np.array([3.0]), np.array([[4.0, 0.0]]))
    np.testing.assert_array_equal(got, [[1.5, np.inf], [3.0, np.inf]])


def test_lambda_at_given_u_matches_its_parts(treecool_z0):
    """net_cooling_u_grid (benchmarked in bench_cooling.py) is T from u, then Lambda_net at T."""
    from hydrotools.cooling.cooling import net_cooling_u_grid

    nH = np.array([1e-4, 1e-2, 1.0, 10.0])
    T = np.array([2e4, 3e5, 1e6, 5e7])
    u = treecool_z0.internal_energy(nH, T)
    out, T_out, status = np.empty(4), np.empty(4), np.empty(4, dtype=np.int64)
    m = treecool_z0
    net_cooling_u_grid(nH, u, m.table, m.params, out, T_out, status)
    assert np.all(status == 0)
    np.testing.assert_allclose(T_out, T, rtol=1e-10)
    np.testing.assert_allclose(out, m.net_cooling(nH, T_out), rtol=1e-10)
