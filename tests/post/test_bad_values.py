"""Snapshots whose values would make a result silently wrong are refused, and so are cooling
tables built for other gas (issue 19). About 4 s (copies of the GADGET-4 box, one small
table)."""

import shutil

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.tables import CoolingTableLookup
from hydrotools.errors import DataFileError, InputError
from hydrotools.io import open_dataset, open_snapshot
from hydrotools.post.maps import sph_map
from hydrotools.post.physics import cooling_per_particle
from hydrotools.post.profiles import profile


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture
def damaged(gadget4_path, tmp_path):
    """The GADGET-4 box with 3 NaN masses, 2 infinite and 1 negative smoothing lengths, 4
    negative internal energies and one infinite coordinate."""
    path = tmp_path / "damaged.hdf5"
    shutil.copy(gadget4_path, path)
    with h5py.File(path, "a") as f:
        g = f["PartType0"]
        g["Masses"][[5, 7, 9]] = np.nan
        H = g["SmoothingLength"][...]
        H[[1, 2]], H[3] = np.inf, -H[3]
        g["SmoothingLength"][...] = H
        g["InternalEnergy"][[10, 11, 12, 13]] = -1.0
        x = g["Coordinates"][...]
        x[20, 1] = np.inf
        g["Coordinates"][...] = x
    return path


def test_map_refuses_bad_values_with_their_counts(damaged, tmp_path):
    out, png = tmp_path / "m.nc", tmp_path / "m.png"
    r = run("post", "map", damaged, "-o", out, "--png", png, "--npix", 16)
    assert r.exit_code == 2, r.output
    assert (
        "PartType0/Masses has 3 of 1262 values that are not finite and > 0 (the first, nan, "
        "at particle 5)"
    ) in r.output
    assert "PartType0/SmoothingLength has 3 of 1262 values" in r.output
    assert "PartType0/Coordinates has 1 of 1262 values that are not finite" in r.output
    assert not out.exists() and not png.exists()
    gas = open_snapshot(damaged).particles(0)
    # counted over the whole file, whatever the chunks
    with pytest.raises(InputError, match="Masses has 3 of 1262"):
        sph_map(gas, npix=8, chunk_size=4)


def test_profile_refuses_bad_values(damaged, tmp_path):
    r = run("post", "profile", damaged, "--field", "InternalEnergy", "-o", tmp_path / "p.nc")
    assert r.exit_code == 2, r.output
    assert "PartType0/InternalEnergy has 4 of 1262 values that are not finite and > 0" in r.output
    assert "SmoothingLength" not in r.output  # a profile does not use it
    assert not (tmp_path / "p.nc").exists()
    with pytest.raises(InputError, match="Masses has 3 of 1262"):
        profile(open_snapshot(damaged).particles(0), chunk_size=100)


def test_a_clean_file_still_maps(gadget4_path):
    ds = sph_map(open_snapshot(gadget4_path).particles(0), npix=8)
    assert np.all(np.isfinite(ds["column_density"].values))


@pytest.fixture(scope="module")
def treecool_table(tmp_path_factory):
    path = tmp_path_factory.mktemp("table") / "t.nc"
    grid = [
        "--set", "table.grid.nH_step_dex=1", "--set", "table.grid.T_step_dex=0.1",
        "--set", "table.grid.nH_min=1e-3", "--set", "table.grid.nH_max=1e2",
    ]  # fmt: skip
    r = run("cooling", "table", "--uvb", "treecool", "--redshift", "0", *grid, "-o", path)
    assert r.exit_code == 0, r.output
    return path


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ((), "was made with the UV background 'treecool'; the command has --uvb = 'none'"),
        (("--uvb", "treecool", "--hydrogen-fraction", "0.7"),
         "was made with X = 0.76; the command has --hydrogen-fraction = 0.7"),
    ],
)  # fmt: skip
def test_post_cooling_refuses_a_table_of_other_gas(
    gadget4_path, treecool_table, tmp_path, options, message
):
    out = tmp_path / "c.nc"
    r = run("post", "cooling", gadget4_path, "--table", treecool_table, *options, "-o", out)
    assert r.exit_code == 2, r.output
    assert message in r.output and not out.exists()
    r = run("post", "cooling", gadget4_path, "--table", treecool_table, "--uvb", "treecool",
            "-o", out)  # fmt: skip
    assert r.exit_code == 0, r.output


def test_the_api_refuses_a_table_of_other_gas(gadget4_path, treecool_table):
    table = CoolingTableLookup(open_dataset(treecool_table), 0.0)
    gas = open_snapshot(gadget4_path).particles(0)
    with pytest.raises(DataFileError, match="UV background 'treecool'; the model has uvb"):
        cooling_per_particle(gas, CoolingModel(0.76, uvb_from_name("none"), 0.0), table)
