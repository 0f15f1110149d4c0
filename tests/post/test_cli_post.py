"""``hydrotools post`` as a user drives it, on the real SWIFT and GADGET-4 snapshots."""

import json
import shutil

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.io import open_dataset


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_info(swift_path, gadget4_path):
    r = run("post", "info", swift_path, "--json")
    assert r.exit_code == 0
    info = json.loads(r.output)
    assert info["code"] == "SWIFT" and info["particles"]["PartType0"]["count"] == 4096
    assert info["smoothing_length_to_support_radius"] == pytest.approx(1.825742, rel=1e-6)
    r = run("post", "info", gadget4_path)
    assert r.exit_code == 0
    assert "GADGET-4" in r.output and "PartType4 (stars): 2834 particles" in r.output
    assert "StarFormationRate [g s^-1]" in r.output
    assert "t = 1 Gyr (1.023 in file units), redshift 0" in r.output


def test_map_profile_phase(swift_path, gadget4_path, tmp_path):
    r = run(
        "post",
        "map",
        swift_path,
        "-o",
        tmp_path / "m.nc",
        "--png",
        tmp_path / "m.png",
        "--npix",
        32,
        "--field",
        "InternalEnergy",
    )
    assert r.exit_code == 0, r.output
    ds = open_dataset(tmp_path / "m.nc")
    # the SWIFT box holds 1 g in 1 cm^2 of sky: the mean column density is 1 g cm^-2 (mass
    # conservation of the projection, 32 pixels per side resolve H >= 0.11 cm: 1e-3)
    assert float(ds["column_density"].mean()) == pytest.approx(1.0, rel=1e-3)
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "m_InternalEnergy.png").exists()
    r = run(
        "post",
        "map",
        gadget4_path,
        "-o",
        tmp_path / "s.nc",
        "--slice",
        0.5,
        "--axis",
        "x",
        "--width",
        0.5,
        "--center",
        "0.5,0.5,0.5",
        "--npix",
        16,
    )
    assert r.exit_code == 0, r.output
    assert open_dataset(tmp_path / "s.nc").attrs["mode"] == "slice"
    r = run(
        "post",
        "profile",
        swift_path,
        "-o",
        tmp_path / "p.nc",
        "--png",
        tmp_path / "p.png",
        "--field",
        "Pressure",
        "--bins",
        8,
    )
    assert r.exit_code == 0, r.output
    p = open_dataset(tmp_path / "p.nc")
    # every particle within r_max = 0.5 of the centre is counted once
    with h5py.File(swift_path) as f:
        d = f["PartType0/Coordinates"][:] - 0.5
    assert p["count"].sum() == np.sum(np.linalg.norm(d, axis=1) < 0.5)
    r = run(
        "post",
        "profile",
        gadget4_path,
        "-o",
        tmp_path / "c.nc",
        "--cylinder",
        "z",
        "--height",
        0.2,
        "--log",
    )
    assert r.exit_code == 0, r.output
    r = run(
        "post",
        "phase",
        gadget4_path,
        "-o",
        tmp_path / "ph.nc",
        "--png",
        tmp_path / "ph.png",
        "--uvb",
        "treecool",
        "--bins",
        20,
    )
    assert r.exit_code == 0, r.output
    ph = open_dataset(tmp_path / "ph.nc")
    assert float(ph["mass_fraction"].sum()) == pytest.approx(1.0, rel=1e-12)


def test_sfr_matches_gadget4(gadget4_path, tmp_path):
    """SH03 per particle with the snapshot's own parameters against GADGET-4's own SFR."""
    r = run(
        "post",
        "sfr",
        gadget4_path,
        "--snapshot-parameters",
        "--set",
        "gas.uvb=treecool",
        "-o",
        tmp_path / "sfr.nc",
        "--json",
    )
    assert r.exit_code == 0, r.output
    fig = json.loads(r.output)
    # the bound: 1% for the total (measured -0.54%)
    assert abs(fig["total_relative_difference"]) < 0.01
    # every particle is star forming in both and the per-particle offset is one systematic
    # shift (measured -0.541% ... -0.531%, tracking density): not scatter
    q = fig["per_particle_relative_difference_percentiles"]
    assert fig["star_forming_only_here"] == fig["star_forming_only_in_snapshot"] == 0
    assert -0.01 < q["0"] and q["100"] < 0.01 and q["100"] - q["0"] < 1e-3
    ds = open_dataset(tmp_path / "sfr.nc")
    with h5py.File(gadget4_path) as f:
        np.testing.assert_array_equal(ds["ParticleIDs"].values, f["PartType0/ParticleIDs"][:])
    assert ds["sfr"].attrs["units"] == "Msun yr^-1"


def test_cooling_json(gadget4_path, tmp_path):
    r = run("post", "cooling", gadget4_path, "--uvb", "treecool", "-o", tmp_path / "c.nc", "--json")
    assert r.exit_code == 0, r.output
    fig = json.loads(r.output)
    assert fig["particles"] == 1262 and fig["redshift"] == 0.0
    ds = open_dataset(tmp_path / "c.nc")
    # SH03 gas: GADGET-4 stores the effective u, ~ 4e4 K (u_eff of the effective EOS)
    assert 2e4 < fig["T_median_K"] < 1e5 and np.all(ds["cooling_time"].values > 0)


def test_refuses_to_overwrite_and_bad_input(gadget4_path, tmp_path):
    out = tmp_path / "c.nc"
    out.write_text("precious")
    r = run("post", "cooling", gadget4_path, "-o", out)
    assert r.exit_code == 2 and "--force" in r.output and out.read_text() == "precious"
    junk = tmp_path / "junk.hdf5"
    junk.write_text("no")
    r = run("post", "info", junk)
    assert r.exit_code == 2 and "junk.hdf5 is not an HDF5 snapshot" in r.output
    r = run("post", "map", gadget4_path, "--type", 1, "-o", tmp_path / "m.nc")
    assert r.exit_code == 2 and "no PartType1 (dark matter) particles" in r.output
    bad = tmp_path / "nou.hdf5"
    shutil.copy(gadget4_path, bad)
    with h5py.File(bad, "a") as f:
        del f["PartType0/InternalEnergy"]
    r = run("post", "cooling", bad, "-o", tmp_path / "x.nc")
    assert r.exit_code == 2 and "nou.hdf5: PartType0 has no field 'InternalEnergy'" in r.output
    r = run("post", "sfr", tmp_path / "nou.hdf5", "--snapshot-parameters", "-o", tmp_path / "y.nc")
    assert r.exit_code == 0  # sfr needs no InternalEnergy
    with h5py.File(bad, "a") as f:
        del f["Parameters"].attrs["FactorEVP"]
    r = run("post", "sfr", bad, "--snapshot-parameters", "-o", tmp_path / "z.nc")
    assert r.exit_code == 2 and "nou.hdf5: Parameters has no FactorEVP" in r.output


def test_progress_bar_for_large_snapshots(gadget4_path, tmp_path, monkeypatch):
    import importlib

    post_cli = importlib.import_module("hydrotools.cli.post")  # the module, not the group
    monkeypatch.setattr(post_cli, "LARGE", 100)  # the GADGET-4 box counts as large now
    r = run("post", "cooling", gadget4_path, "-o", tmp_path / "c.nc", "--json")
    assert r.exit_code == 0
    assert json.loads(r.stdout)["particles"] == 1262  # the bar stays off stdout
    assert r.stderr.startswith("cooling")  # the bar (its label only, off a terminal)


def test_gadget2_file_needs_units(gadget4_path, tmp_path):
    """A GADGET-2-style file (no unit attributes anywhere): refused, then read with --units."""
    g2 = tmp_path / "g2.hdf5"
    with h5py.File(gadget4_path) as src, h5py.File(g2, "w") as dst:
        src.copy("Header", dst)
        for key in ("Git_commit", "Git_date"):
            del dst["Header"].attrs[key]
        for t in (0, 4):
            grp = dst.create_group(f"PartType{t}")
            for name, ds in src[f"PartType{t}"].items():
                grp.create_dataset(name, data=ds[...])  # no attributes
    r = run("post", "info", g2)
    assert r.exit_code == 2 and "g2.hdf5: unknown units" in r.output and "--units" in r.output
    units = "3.085678e21,1.989e43,1e5"
    r = run("post", "info", g2, "--units", units, "--json")
    assert r.exit_code == 0, r.output
    info = json.loads(r.output)
    assert (
        info["code"] == "GADGET"
        and info["particles"]["PartType0"]["fields"]["Density"] == "g cm^-3"
    )
    r4 = run("post", "map", gadget4_path, "-o", tmp_path / "a.nc", "--npix", 8)
    r2 = run("post", "map", g2, "--units", units, "-o", tmp_path / "b.nc", "--npix", 8)
    assert r4.exit_code == r2.exit_code == 0
    # the same map from GADGET's table of dimensions as from GADGET-4's to_cgs attributes
    np.testing.assert_allclose(
        open_dataset(tmp_path / "b.nc")["column_density"].values,
        open_dataset(tmp_path / "a.nc")["column_density"].values,
        rtol=1e-12,
    )
    r = run("post", "info", g2, "--units", "1,2")
    assert r.exit_code == 2 and "--units needs three" in r.output


def test_cooling_from_a_table_file(gadget4_path, tmp_path):
    grid = [
        "--set", "table.grid.nH_step_dex=0.5", "--set", "table.grid.T_step_dex=0.02",
        "--set", "table.grid.nH_min=1e-2", "--set", "table.grid.nH_max=1e1",
        "--set", "table.grid.T_min=1e3", "--set", "table.grid.T_max=1e6",
    ]  # fmt: skip
    r = run(
        "cooling", "table", "--uvb", "treecool", "--redshift", "0", *grid, "-o", tmp_path / "t.nc"
    )
    assert r.exit_code == 0, r.output
    for name, extra in (("direct.nc", ()), ("table.nc", ("--table", tmp_path / "t.nc"))):
        r = run("post", "cooling", gadget4_path, "--uvb", "treecool", *extra, "-o", tmp_path / name)
        assert r.exit_code == 0, r.output
    direct, table = open_dataset(tmp_path / "direct.nc"), open_dataset(tmp_path / "table.nc")
    assert table.attrs["net_cooling_from"] == "table"
    # log-bilinear lookup: 0.5% on a 0.01 dex T grid (CoolingTableLookup), so ~2% on this 0.02
    # dex one (second order in the step); measured 7.4e-4
    np.testing.assert_allclose(table["net_cooling"].values, direct["net_cooling"].values, rtol=0.02)
    np.testing.assert_array_equal(table["T"].values, direct["T"].values)


def test_results_added_to_a_copy_of_the_snapshot(gadget4_path, tmp_path):
    copy = tmp_path / "with_sfr.hdf5"
    r = run("post", "sfr", gadget4_path, "--snapshot-parameters", "--set", "gas.uvb=treecool",
            "-o", tmp_path / "s.nc", "--into-copy", copy)  # fmt: skip
    assert r.exit_code == 0, r.output
    ds = open_dataset(tmp_path / "s.nc")
    with h5py.File(copy) as f, h5py.File(gadget4_path) as g:
        assert set(g["PartType0"]) < set(f["PartType0"])  # everything kept, fields added
        np.testing.assert_array_equal(f["PartType0/sfr"][:], ds["sfr"].values)
        assert f["PartType0/sfr"].attrs["units"] == "Msun yr^-1"
        assert "sfr_snapshot" not in f["PartType0"]
    # the copy is itself a snapshot the readers open, with units on the new field
    r = run("post", "info", copy, "--json")
    assert r.exit_code == 0
    assert json.loads(r.output)["particles"]["PartType0"]["fields"]["sfr"] == "Msun yr^-1"
    # a second copy must not overwrite, and the fields must not clash
    r = run("post", "sfr", gadget4_path, "-o", tmp_path / "t.nc", "--into-copy", copy)
    assert r.exit_code == 2 and "--force" in r.output
    r = run("post", "sfr", copy, "-o", tmp_path / "u.nc", "--into-copy", tmp_path / "again.hdf5")
    assert r.exit_code == 2 and "PartType0 already has" in r.output


def test_post_cooling_and_post_sfr_are_configured_alike():
    """Both take their command group's config (--config/--set) and the same gas options;
    each keeps only its own extra (--table, --snapshot-parameters)."""
    from hydrotools.cli.post import cooling_cmd, sfr_cmd

    def opts(cmd):
        return {p.opts[-1] for p in cmd.params if not getattr(p, "hidden", False)}

    common = {"--config", "--set", "--uvb", "--redshift", "--hydrogen-fraction", "--output"}
    common |= {"--force", "--json", "--into-copy", "--units", "snapshot", "--threads", "--physical"}
    common |= {"--scheduler", "--workers", "--memory-limit"}
    assert opts(cooling_cmd) - {"--table", "--self-shielding"} == common
    assert opts(sfr_cmd) - {"--snapshot-parameters"} == common


def test_sfr_warns_when_the_snapshot_ran_other_parameters(gadget4_path, tmp_path):
    """Defaults on the GADGET-4 box are 17.7% off its own rates: say which Parameters differ
    and point at --snapshot-parameters."""
    r = run("post", "sfr", gadget4_path, "-o", tmp_path / "a.nc", "--json")
    assert r.exit_code == 0, r.output
    fig = json.loads(r.stdout)
    assert fig["total_relative_difference"] < -0.15  # the 17.7% the warning explains
    assert "Parameters differ" in r.stderr and "--snapshot-parameters" in r.stderr
    assert "MaxSfrTimescale (sh03.t0_star = 1.46669e+09 yr there, 2.1e+09 yr here)" in r.stderr
    assert "TreecoolFile" in r.stderr
    assert [d.split(" ")[0] for d in fig["snapshot_parameters_differing"]] == [
        "MaxSfrTimescale",
        "TreecoolFile",
    ]
    # the snapshot's own parameters and UV background (--uvb, as in post cooling): no warning
    r = run("post", "sfr", gadget4_path, "--snapshot-parameters", "--uvb", "treecool",
            "-o", tmp_path / "b.nc", "--json")  # fmt: skip
    assert r.exit_code == 0 and "warning" not in r.stderr
    assert abs(json.loads(r.stdout)["total_relative_difference"]) < 0.01


def test_map_of_stars_generates_their_smoothing_lengths(gadget4_path, tmp_path):
    r = run("post", "map", gadget4_path, "--type", 4, "--npix", 32, "-o", tmp_path / "s.nc",
            "--png", tmp_path / "s.png")  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "PartType4 has no SmoothingLength: generated" in r.output
    ds = open_dataset(tmp_path / "s.nc")
    assert "32 nearest particles of type 4" in ds.attrs["smoothing_length"]
    assert json.loads(ds.attrs["parameters"])["neighbours"] == 32
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"


def test_lengths_with_units_and_titles_with_times(gadget4_path, tmp_path):
    """--width "0.5 kpc" on a kpc snapshot is --width 0.5 (a bare number stays in the file's
    unit); the time of the titles carries its unit; a slice's plane is in the axes' unit."""
    from hydrotools.plotting import map_colour_label
    from hydrotools.units import time_label

    common = ["--npix", 16, "--axis", "z"]
    a = run("post", "map", gadget4_path, *common, "--width", 0.5, "--center", "0.5,0.5,0.5",
            "--slice", 0.4, "-o", tmp_path / "a.nc")  # fmt: skip
    b = run("post", "map", gadget4_path, *common, "--width", "0.5 kpc", "--center",
            "500,500,500 pc", "--slice", "400 pc", "-o", tmp_path / "b.nc")  # fmt: skip
    assert a.exit_code == 0 and b.exit_code == 0, a.output + b.output
    da, db = open_dataset(tmp_path / "a.nc"), open_dataset(tmp_path / "b.nc")
    # the file's kpc is 3.085678e21 cm, astropy's 3.0856776e21 cm: 1.4e-7 apart
    np.testing.assert_allclose(db["x"].values, da["x"].values, rtol=1e-6)
    np.testing.assert_allclose(db["density"].values, da["density"].values, rtol=1e-5)
    r = run("post", "profile", gadget4_path, "--r-max", "300 pc", "-o", tmp_path / "p.nc")
    assert r.exit_code == 0, r.output
    p = open_dataset(tmp_path / "p.nc")
    assert float(p["r_hi"].values[-1]) == pytest.approx(300 * 3.0856775814913673e18, rel=1e-6)
    r = run("post", "map", gadget4_path, "--width", "0.5 kg", "-o", tmp_path / "c.nc")
    assert r.exit_code == 2 and "--width: '0.5 kg' has units of kg" in r.output
    # 1.0227 internal time units of 1 kpc / (km/s) = 1.000 Gyr
    assert time_label(da.attrs) == "t = 1 Gyr (1.023 in file units)"
    assert map_colour_label(da, "density") == "SPH density on z = 400 pc [g cm^-3]"


def test_titles_of_a_cosmological_snapshot_give_a_and_z(cosmo_path):
    from hydrotools.io import open_snapshot
    from hydrotools.units import time_label

    assert time_label(open_snapshot(cosmo_path).particles(0).attrs) == "a = 0.4989, z = 1.004"


def test_cooling_with_self_shielding(gadget4_path, tmp_path):
    """Rahmati et al. (2013) shielding raises x_HI of the dense gas; without a UVB: exit 2."""
    args = ["post", "cooling", gadget4_path, "--uvb", "treecool"]
    assert run(*args, "-o", tmp_path / "a.nc").exit_code == 0
    r = run(*args, "--self-shielding", "rahmati13", "-o", tmp_path / "b.nc")
    assert r.exit_code == 0, r.output
    a, b = open_dataset(tmp_path / "a.nc"), open_dataset(tmp_path / "b.nc")
    assert np.all(b["x_HI"].values >= a["x_HI"].values * (1 - 1e-12))
    # this box is hot (~4e4 K, collisionally ionised): shielding moves x_HI only slightly
    assert np.all(b["x_HI"].values > (1 + 1e-6) * a["x_HI"].values)
    r = run(
        "post", "cooling", gadget4_path, "--self-shielding", "rahmati13", "-o", tmp_path / "c.nc"
    )
    assert r.exit_code == 2 and "self_shielding" in r.output
    assert not (tmp_path / "c.nc").exists()
