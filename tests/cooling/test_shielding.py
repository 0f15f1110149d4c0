"""Self-shielding (Rahmati et al. 2013) in the equilibrium and non-equilibrium paths, tables
and the CLI. Cost: ~10 s on 2 loaded cores, mostly compiling."""

import numpy as np
import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.constants import M_PROTON
from hydrotools.cooling import CoolingModel, Gas, uvb_from_name
from hydrotools.cooling.chemistry import collisional_coefficients
from hydrotools.cooling.cooling import U_PER_T
from hydrotools.errors import ConfigError
from hydrotools.io import open_dataset

# Rahmati et al. (2013) Table 2, typed here from the paper (not from the package):
# z: (n_H,SSh [cm^-3], alpha_1, alpha_2, beta, 1 - f)
TABLE2 = {
    0.0: (10**-2.94, -3.98, -1.09, 1.29, 0.99),
    3.0: (10**-2.13, -1.99, -0.88, 1.72, 0.96),
    4.0: (10**-2.23, -2.05, -0.75, 1.93, 0.98),
    5.0: (10**-2.35, -2.63, -0.57, 1.77, 0.99),
}


def rahmati_eq14(nH, z):
    """Gamma_phot / Gamma_UVB, Rahmati et al. (2013) eq. 14."""
    n0, a1, a2, b, omf = TABLE2[z]
    return omf * (1 + (nH / n0) ** b) ** a1 + (1 - omf) * (1 + nH / n0) ** a2


@pytest.mark.parametrize("z", [0.0, 3.0, 4.0, 5.0])
def test_HI_fraction_follows_rahmati_curve(z):
    m = CoolingModel(0.76, uvb_from_name("treecool"), z, self_shielding="rahmati13")
    bare = CoolingModel(0.76, uvb_from_name("treecool"), z)
    nH = np.logspace(-5, 1, 25)  # a uniform slab at each density, 1e4 K
    T = 1e4
    eq = m.equilibrium(nH, T)
    # the photo-ionisation rate implied by the model's H balance (Katz96 eq. 25):
    # Gamma_phot x_HI = alpha n_e x_HII - Gamma_e n_e x_HI
    k = collisional_coefficients(T, m.table, m.params)
    ne = eq["x_e"] * nH
    gamma = (k[0] * ne * eq["x_HII"] - k[1] * ne * eq["x_HI"]) / eq["x_HI"]
    expected = m.uvb.rates(z).gamma_HI * rahmati_eq14(nH, z)
    # the balance holds to the n_e iteration's 1e-12; the subtraction of the recombination
    # and collisional terms loses up to ~1e3 of that where x_HI -> 1 (dense end): 1e-7
    np.testing.assert_allclose(gamma, expected, rtol=1e-7)
    # far below n_H,SSh nothing changes; far above, the gas turns neutral
    low = nH < 1e-2 * TABLE2[z][0]
    b = bare.equilibrium(nH, T)
    np.testing.assert_allclose(eq["x_HI"][low], b["x_HI"][low], rtol=1e-2)
    assert np.all(eq["x_HI"] >= b["x_HI"] * (1 - 1e-12))
    j = np.argmin(np.abs(nH - 10 * TABLE2[z][0]))  # ten times the shielding density
    # (at z = 5 the weaker background leaves the bare gas there 36% neutral already)
    assert eq["x_HI"][j] > max(0.5, 2 * b["x_HI"][j]), (eq["x_HI"][j], b["x_HI"][j])
    assert np.all(np.diff(eq["x_HI"]) > 0)


def test_non_equilibrium_path_is_shielded_too():
    m = CoolingModel(0.76, uvb_from_name("treecool"), 3.0, self_shielding="rahmati13")
    nH = np.logspace(-4, 1, 6)
    eq = m.equilibrium(nH, 1e4)
    y = m.y
    start = {"x_HI": 0.0, "x_HII": 1.0, "x_HeI": 0.0, "x_HeII": 0.0, "x_HeIII": y}
    u0 = U_PER_T * 1e4 * (1 + y + 1 + 2 * y) / (1 + 4 * y)
    res = m.evolve_species(nH * M_PROTON / 0.76, u0, start, 1e26, hold_temperature=True)
    # the same fixed point as the equilibrium solver (test_chemistry's bound)
    np.testing.assert_allclose(res["x_HI"], eq["x_HI"], rtol=1e-6)


def test_shielding_without_a_uv_background_is_refused():
    with pytest.raises(ConfigError, match="self_shielding"):
        CoolingModel(0.76, uvb_from_name("none"), 0.0, self_shielding="rahmati13")
    with pytest.raises(ConfigError, match="self_shielding"):
        Gas(uvb="none", self_shielding="rahmati13")
    with pytest.raises(ConfigError, match="self_shielding: must be one of"):
        Gas(uvb="treecool", self_shielding="rahmati")


def test_cli_table_records_the_shielding(tmp_path):
    out = tmp_path / "t.nc"
    small = ["--set", "table.grid.nH_step_dex=2", "--set", "table.grid.T_step_dex=0.5"]
    args = ["cooling", "table", "--uvb", "treecool", "--redshift", "3", *small]
    r = CliRunner().invoke(main, [*args, "--self-shielding", "rahmati13", "-o", str(out)])
    assert r.exit_code == 0, r.output
    ds = open_dataset(out)
    assert ds.attrs["self_shielding"] == "rahmati13"
    assert "Rahmati" in ds.attrs["self_shielding_reference"]
    # dense cold rows are neutral with shielding
    assert float(ds["x_HI"].isel(redshift=0).sel(n_H=1e2, T=1e4, method="nearest")) > 0.99
    bad = tmp_path / "bad.nc"
    r = CliRunner().invoke(
        main, ["cooling", "table", *small, "--self-shielding", "rahmati13", "-o", str(bad)]
    )
    assert r.exit_code == 2 and "self_shielding" in r.output and "UV background" in r.output
    assert not bad.exists()
