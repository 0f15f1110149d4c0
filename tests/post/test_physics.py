"""Cooling and SH03 star formation per particle of a snapshot."""

import numpy as np
import pytest

from hydrotools.constants import M_PROTON, M_SUN
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.tables import CoolingTableLookup, build_table, log_grid
from hydrotools.errors import InputError
from hydrotools.io import open_snapshot
from hydrotools.post.physics import cooling_per_particle, sfr_per_particle
from hydrotools.sfr import SH03Model
from tests.post.helpers import lattice_snapshot

KPC = 3.085678e21
UNITS = {"UnitLength_in_cm": KPC, "UnitMass_in_g": 1.989e43, "UnitVelocity_in_cm_per_s": 1e5}


@pytest.fixture(scope="module")
def model():
    return CoolingModel(0.76, uvb_from_name("katz96"), 2.0)


def gas_at(tmp_path, T_values, model, nH=0.1):
    """Particles at n_H and equilibrium temperatures T, in GADGET's kpc / 1e10 Msun units."""
    n = 8
    T = np.resize(np.asarray(T_values, float), n**3)
    u_cgs = model.internal_energy(nH, T)
    rho_cgs = nH * M_PROTON / 0.76
    rho_unit = UNITS["UnitMass_in_g"] / KPC**3
    path = lattice_snapshot(
        tmp_path / "s.hdf5",
        n=n,
        u=u_cgs / 1e10,
        units=UNITS,
        extra={"Density": np.full(n**3, rho_cgs / rho_unit)},
    )
    return open_snapshot(path).particles(0), T


def test_cooling_recovers_the_temperatures_and_rates(tmp_path, model):
    gas, T = gas_at(tmp_path, [1.5e4, 1e5, 3e5, 1e6, 1e7], model)
    ds = cooling_per_particle(gas, model, chunk_size=100)
    # T from u inverts u(T) of the same equilibrium (a regula falsi iteration to 1e-10)
    np.testing.assert_allclose(ds["T"].values, T, rtol=1e-8)
    np.testing.assert_allclose(ds["n_H"].values, 0.1, rtol=1e-12)
    net = model.net_cooling(0.1, T)
    np.testing.assert_allclose(ds["net_cooling"].values, net, rtol=1e-8)
    np.testing.assert_allclose(ds["cooling_time"].values, model.cooling_time(0.1, T), rtol=1e-8)
    np.testing.assert_array_equal(ds["ParticleIDs"].values, np.arange(1, 513))
    for v in ds.data_vars.values():
        assert v.attrs["units"] and v.attrs["long_name"]
    # abundances close: x_HI + x_HII = 1, and He to y = (1 - X) / 4X
    np.testing.assert_allclose(ds["x_HI"] + ds["x_HII"], 1.0, rtol=1e-12)
    np.testing.assert_allclose(ds["x_HeI"] + ds["x_HeII"] + ds["x_HeIII"], 0.24 / 3.04, rtol=1e-12)


def test_cooling_from_a_table(tmp_path, model):
    gas, T = gas_at(tmp_path, [2e4, 1e5, 1e6], model)
    table = build_table(
        0.76,
        model.uvb,
        [2.0],
        log_grid(1e-3, 10, 0.05, "n_H", "cm^-3"),
        log_grid(1e3, 1e8, 0.01, "T", "K"),
    )
    ds = cooling_per_particle(gas, model, CoolingTableLookup(table, 2.0))
    # the lookup's documented accuracy on a 0.01 dex T grid: 0.5%
    np.testing.assert_allclose(ds["net_cooling"].values, model.net_cooling(0.1, T), rtol=5e-3)
    assert ds.attrs["net_cooling_from"] == "table"


def test_cooling_names_the_file_for_unusable_particles(tmp_path, model):
    path = lattice_snapshot(tmp_path / "hot.hdf5", n=4, u=1e30)  # T far above the table
    with pytest.raises(InputError, match=r"hot\.hdf5: .*off the cooling table.*IDs 1 to 64\)"):
        cooling_per_particle(open_snapshot(path).particles(0), model)
    rho = np.ones(64)
    rho[37] = -1.0
    neg = lattice_snapshot(tmp_path / "neg.hdf5", n=4, extra={"Density": rho})
    with pytest.raises(
        InputError, match=r"neg\.hdf5: PartType0/Density = -1\.0 g cm\^-3 at ParticleID 38"
    ):
        cooling_per_particle(open_snapshot(neg).particles(0), model)
    gas = open_snapshot(path).particles(0, ["ParticleIDs", "Density"])
    with pytest.raises(InputError, match=r"hot\.hdf5: post cooling needs PartType0/InternalEnergy"):
        cooling_per_particle(gas, model)


def test_sfr_below_and_above_threshold(tmp_path):
    sh03 = SH03Model()
    rho = np.array([0.1, 10.0]) * sh03.rho_th
    path = lattice_snapshot(tmp_path / "s.hdf5", n=4, extra={"Density": np.resize(rho, 64)})
    ds = sfr_per_particle(open_snapshot(path).particles(0), sh03)
    direct = sh03.evaluate(np.resize(rho, 64))
    assert np.all(ds["sfr"].values[::2] == 0) and np.all(ds["sfr"].values[1::2] > 0)
    # SFR = (1 - beta) x m / t*, m = 1/64 g in Msun
    np.testing.assert_allclose(ds["sfr"].values, direct["sfr_per_mass"] / 64 / M_SUN, rtol=1e-6)
    np.testing.assert_allclose(ds["P_eff"].values, direct["P_eff"], rtol=1e-12)
    assert ds.attrs["total_sfr"] == pytest.approx(float(ds["sfr"].sum()))
    assert "sfr_snapshot" not in ds


def test_each_block_is_read_and_solved_once(gadget4_path):
    """Per-particle results do not depend on the blocks, and one call solves each block once
    (the progress callback counts the particles solved)."""
    gas = open_snapshot(gadget4_path).particles(
        0, ["ParticleIDs", "Density", "InternalEnergy", "Masses"], chunk_size=300
    )
    model = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    done = []
    whole = cooling_per_particle(gas, model)
    parts = cooling_per_particle(gas, model, chunk_size=97, progress=done.append)
    # 13 chunks of 97 and one of 1, in batches of two tasks (one worker)
    assert done[-1] == 1262 and len(done) == 7
    for name in whole.data_vars:
        np.testing.assert_array_equal(parts[name].values, whole[name].values, err_msg=name)
    # the luminosity is summed per block, then over the blocks: round-off apart
    assert parts.attrs["net_cooling_luminosity_erg_s"] == pytest.approx(
        whole.attrs["net_cooling_luminosity_erg_s"], rel=1e-13
    )
    sh03 = SH03Model()
    a, b = sfr_per_particle(gas, sh03), sfr_per_particle(gas, sh03, chunk_size=97)
    for name in a.data_vars:
        np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)


def test_the_streamed_phase_diagram_is_the_whole_one(gadget4_path):
    from hydrotools.post.physics import phase_of_gas
    from hydrotools.post.profiles import phase_diagram

    gas = open_snapshot(gadget4_path).particles(0, chunk_size=300)
    model = CoolingModel(0.76, uvb_from_name("treecool"), 0.0)
    done = []
    streamed = phase_of_gas(gas, model, bins=20, chunk_size=97, progress=done.append)
    assert done[-1] == 2 * 1262  # the extent, then the histogram
    T_all = cooling_per_particle(gas, model)["T"].values
    whole = phase_diagram(gas["Density"].values, T_all, gas["Masses"].values, bins=20)
    # the same bins for every particle: the bin masses (summed per chunk, then over the
    # chunks) agree to round-off, the bin centres exactly
    np.testing.assert_allclose(streamed["mass"].values, whole["mass"].values, rtol=1e-13)
    np.testing.assert_array_equal(streamed["log_T"].values, whole["log_T"].values)
