"""Ionisation equilibrium: Katz96 eqs. 25-28 hold, closures are exact, limits are right."""

import numpy as np
import pytest

from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling import rates as R
from hydrotools.errors import InputError

# temperatures on nodes of the 1e-3 dex rate table, so the interpolated rates the solver used
# equal the Table 2 functions evaluated here (to ~1e-13)
NODES = 10.0 ** np.array([3.0, 3.9, 4.0, 4.2, 4.5, 5.0, 5.5, 6.0, 7.0, 8.0])


def residuals(model, nH, T):
    """Relative residuals of eqs. 25, 26 and 28 with the solution plugged in."""
    eq = model.equilibrium(nH, T)
    ph = model.uvb.rates(model.redshift)
    n = {k: eq[k] * nH for k in ("x_HI", "x_HII", "x_HeI", "x_HeII", "x_HeIII", "x_e")}
    ne = n["x_e"]
    out = []
    pairs = [
        (
            R.gamma_eHI(T) * ne * n["x_HI"] + ph.gamma_HI * n["x_HI"],
            R.alpha_HII(T) * n["x_HII"] * ne,
        ),
        (
            R.gamma_eHeI(T) * n["x_HeI"] * ne + ph.gamma_HeI * n["x_HeI"],
            (R.alpha_HeII(T) + R.alpha_d(T)) * n["x_HeII"] * ne,
        ),
        (
            R.alpha_HeIII(T) * n["x_HeIII"] * ne,
            R.gamma_eHeII(T) * n["x_HeII"] * ne + ph.gamma_HeII * n["x_HeII"],
        ),
    ]
    for lhs, rhs in pairs:
        scale = max(lhs, rhs)
        out.append(0.0 if scale < 1e-280 else abs(lhs - rhs) / scale)
    return out, eq


@pytest.mark.parametrize("uvb", ["none", "katz96", "treecool"])
@pytest.mark.parametrize("nH", [1e-6, 1e-2, 1e2])
def test_balance_equations_hold_to_1e_10(uvb, nH):
    model = CoolingModel(0.76, uvb_from_name(uvb), 3.0 if uvb == "katz96" else 0.0)
    for T in NODES:
        res, eq = residuals(model, nH, float(T))
        # the n_e iteration stops at |dx_e| <= 1e-12 x_e; the balances inherit that, with
        # rounding from interpolating the table at a node (~1e-12): 1e-10 is the bound
        assert max(res) < 1e-10, (uvb, nH, T, res)
        # electron closure n_e = n_H+ + n_He+ + 2 n_He++
        assert eq["x_e"] == pytest.approx(eq["x_HII"] + eq["x_HeII"] + 2 * eq["x_HeIII"], rel=1e-14)


def test_element_totals_sum_to_rounding(treecool_z0):
    T = np.logspace(1, 9, 801)
    eq = treecool_z0.equilibrium(1e-3, T)
    y = treecool_z0.y
    # each fraction is a product with one shared reciprocal: the sums are exact to a few ulp
    np.testing.assert_allclose(eq["x_HI"] + eq["x_HII"], 1.0, rtol=1e-15, atol=0)
    np.testing.assert_allclose(eq["x_HeI"] + eq["x_HeII"] + eq["x_HeIII"], y, rtol=1.5e-15, atol=0)
    assert y == pytest.approx(0.078947368, rel=1e-8)  # REFERENCES.md: (1-X)/(4X)


def test_fully_ionised_at_high_T(cie, treecool_z0):
    for model in (cie, treecool_z0):
        eq = model.equilibrium(1.0, 1e8)
        assert eq["x_HII"] > 1 - 1e-8
        assert eq["x_HeIII"] > model.y * (1 - 1e-6)
        assert eq["x_e"] == pytest.approx(1 + 2 * model.y, rel=1e-6)
        assert eq["mu"] == pytest.approx(0.588235, rel=1e-5)  # REFERENCES.md


def test_neutral_when_cold_without_uvb(cie):
    eq = cie.equilibrium(1.0, 3000.0)
    assert eq["x_HI"] == pytest.approx(1.0, abs=1e-15)
    assert eq["mu"] == pytest.approx(1.219512, rel=1e-6)  # REFERENCES.md


def test_cie_does_not_depend_on_density(cie):
    T = np.logspace(1, 9, 161)
    a = cie.equilibrium(1e-8, T)
    b = cie.equilibrium(1e4, T)
    for k in a:
        np.testing.assert_allclose(a[k], b[k], rtol=1e-14, atol=0)


def test_uvb_ionises_low_density_gas(katz96_z3):
    low = katz96_z3.equilibrium(1e-6, 1e4)
    high = katz96_z3.equilibrium(1e2, 1e4)
    assert low["x_HI"] < 1e-3 < high["x_HI"]


def test_newton_converges_in_a_few_iterations(treecool_z0):
    from hydrotools.cooling.equilibrium import equilibrium_grid

    nH = np.repeat(np.logspace(-8, 4, 25), 81)
    T = np.tile(np.logspace(1, 9, 81), 25)
    out = np.empty((nH.size, 6))
    iters = np.empty(nH.size, dtype=np.int64)
    equilibrium_grid(nH, T, treecool_z0.table, treecool_z0.params, out, iters)
    assert iters.min() >= 1 and iters.max() <= 30


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_bad_density_and_temperature_are_named(cie, bad):
    with pytest.raises(InputError, match="n_H must be finite and > 0"):
        cie.equilibrium(bad, 1e4)
    with pytest.raises(InputError, match="T must be finite and > 0"):
        cie.equilibrium(1.0, bad)


def test_temperature_off_the_table(cie):
    with pytest.raises(InputError, match=r"T = 2000000000.0 K lies off the cooling table"):
        cie.equilibrium(1.0, [1e4, 2e9])
    with pytest.raises(InputError, match="off the cooling table"):
        cie.equilibrium(1.0, 5.0)


def test_quantities_are_converted(cie):
    import astropy.units as u

    a = cie.equilibrium(1e-3 * u.m**-3 * 1e6, 1e4 * u.K)
    b = cie.equilibrium(1e-3, 1e4)
    assert a["x_e"] == pytest.approx(b["x_e"], rel=1e-14)
    with pytest.raises(InputError, match="units of km"):
        cie.equilibrium(1.0, 1e4 * u.km)


def test_failed_solves_raise_naming_the_point():
    from hydrotools.errors import ConvergenceError

    ok = np.array([True, False, True])
    with pytest.raises(
        ConvergenceError, match=r"n_e iteration did not converge at n_H = 2.0, T = 20.0"
    ):
        CoolingModel._raise_failures(
            ok,
            "the n_e iteration",
            ("n_H", np.array([1.0, 2.0, 3.0])),
            ("T", np.array([10.0, 20.0, 30.0])),
        )
