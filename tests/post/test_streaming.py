"""Streaming through dask (issue 20, "Scale"): a snapshot written as several files and read in
many chunks, on the threaded, multiprocessing and dask.distributed schedulers, gives what the
same particles give loaded whole (one chunk of one file).

Tolerances: per-particle results are computed particle by particle, so they agree exactly;
maps, bins, histograms and meshes are sums over the particles, whose order of addition
changes with the chunks, so they agree to round-off (rtol 1e-12, well inside the issue's
1e-10).
"""

import numpy as np
import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.io import open_dataset, open_snapshot
from hydrotools.post import chunked
from hydrotools.post.chunked import Stream, order_statistics
from hydrotools.post.maps import sph_map
from hydrotools.post.physics import cooling_per_particle, phase_of_gas, sfr_per_particle
from hydrotools.post.power import power_of_particles, power_spectrum
from hydrotools.post.profiles import profile
from hydrotools.sfr import SH03Model
from tests.post.test_readers import _split

ROUND_OFF = 1e-12  # sums in another order (module docstring)


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def split_box(gadget4_path, tmp_path_factory):
    """The GADGET-4 SF box (1262 gas particles) as 3 files of uneven pieces."""
    base = tmp_path_factory.mktemp("split") / "snap_010"
    _split(gadget4_path, base, 3, drop_star_masses=False)
    return base.with_name("snap_010.0.hdf5")


def close(a, b, exact=False):
    for name in a.data_vars:
        if exact:
            np.testing.assert_array_equal(b[name].values, a[name].values, err_msg=name)
        else:
            np.testing.assert_allclose(
                b[name].values, a[name].values, rtol=ROUND_OFF, atol=0, err_msg=name
            )


def test_streamed_results_are_those_of_the_whole_set(gadget4_path, split_box):
    whole = open_snapshot(gadget4_path).particles(0)
    parts = open_snapshot(split_box).particles(0, chunk_size=200)
    one = Stream("sync", chunk_size=10**6)  # one chunk: the set loaded whole
    many = Stream("threads", workers=2, chunk_size=97)  # 14 chunks across 3 files
    kw = {"npix": 24, "fields": ("InternalEnergy",)}
    close(sph_map(whole, stream=one, **kw), sph_map(parts, stream=many, **kw))
    kw = {"bins": 8, "fields": ("Density",), "log": True}
    close(profile(whole, stream=one, **kw), profile(parts, stream=many, **kw))
    model = CoolingModel(0.76, uvb_from_name("katz96"), 0.0)
    a = phase_of_gas(whole, model, bins=12, stream=one)
    close(a, phase_of_gas(parts, model, bins=12, stream=many))
    a, b = (
        cooling_per_particle(whole, model, stream=one),
        cooling_per_particle(parts, model, stream=many),
    )
    close(a, b, exact=True)
    assert b.attrs["net_cooling_luminosity_erg_s"] == pytest.approx(
        a.attrs["net_cooling_luminosity_erg_s"], rel=ROUND_OFF
    )
    a, b = (
        sfr_per_particle(whole, SH03Model(), stream=one),
        sfr_per_particle(parts, SH03Model(), stream=many),
    )
    close(a, b, exact=True)
    assert b.attrs["total_sfr"] == pytest.approx(a.attrs["total_sfr"], rel=ROUND_OFF)
    assert b.attrs["star_forming"] == a.attrs["star_forming"] > 0


def test_streamed_power_spectrum_is_the_in_memory_one(cosmo_path):
    snap = open_snapshot(cosmo_path)
    ds = snap.particles(1, ["Coordinates", "Masses"], chunk_size=5000)
    box = float(snap.meta.box_cm[0])
    ref = power_spectrum(ds["Coordinates"].values, ds["Masses"].values, box, 16, "tsc", True)
    got = power_of_particles(
        [ds], 1.0, box, 16, "tsc", True, stream=Stream("threads", 2, chunk_size=8192)
    )
    for key in ("power", "power_raw", "shot_noise", "k"):
        np.testing.assert_allclose(got[key], ref[key], rtol=1e-10, err_msg=key)


def test_streamed_quantiles_are_numpys():
    import xarray as xr

    rng = np.random.default_rng(4)
    x = rng.lognormal(0.0, 4.0, 1001) * np.where(rng.random(1001) < 0.2, -1, 1)
    x[10:30] = x[9]  # ties
    ds = xr.Dataset({"v": ("particle", x)})
    got, n = order_statistics(ds, ["v"], _v, [0, 5, 50, 95, 100], Stream("sync"), 97)
    ref = np.percentile(x, [0, 5, 50, 95, 100])
    # the ranks' values exactly; the interpolation between two of them to round-off
    np.testing.assert_array_equal(got[[0, 2, 4]], ref[[0, 2, 4]])
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=0)
    (med,), _ = order_statistics(
        ds[{"particle": slice(0, 1000)}], ["v"], _v, [50], Stream("sync"), 97, median=True
    )
    assert n == 1001 and med == np.median(x[:1000])


def _v(part):
    return part["v"]


def test_processes_scheduler(gadget4_path, split_box):
    whole = sph_map(open_snapshot(gadget4_path).particles(0), npix=16)
    gas = open_snapshot(split_box).particles(0, chunk_size=400)
    close(whole, sph_map(gas, npix=16, stream=Stream("processes", 1, chunk_size=400)))


def test_post_commands_on_a_distributed_cluster(split_box, gadget4_path, tmp_path):
    distributed = pytest.importorskip("distributed")
    try:
        cluster = distributed.LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=False,
            protocol="tcp",
            dashboard_address=None,
        )
    except Exception as exc:  # pragma: no cover - a CI machine without sockets
        pytest.skip(f"no LocalCluster here: {exc}")
    with cluster:
        for cmd, extra in (("map", ["--npix", 16]), ("sfr", [])):
            a, b = tmp_path / f"{cmd}_threads.nc", tmp_path / f"{cmd}_cluster.nc"
            assert cli("post", cmd, gadget4_path, "-o", a, *extra).exit_code == 0
            r = cli(
                "post", cmd, split_box, "--scheduler", cluster.scheduler_address, "-o", b, *extra
            )
            assert r.exit_code == 0, r.output
            close(open_dataset(a), open_dataset(b), exact=cmd == "sfr")


def test_bad_streaming_options_exit_2_naming_them(split_box, tmp_path, monkeypatch):
    out = tmp_path / "m.nc"
    for value in ("lots", "-5GB", "0"):
        r = cli("post", "map", split_box, "--memory-limit", value, "-o", out)
        assert r.exit_code == 2 and "--memory-limit" in r.output, r.output
    r = cli("post", "powerspectrum", split_box, "--mesh", 512, "--memory-limit", "100MB", "-o", out)
    assert r.exit_code == 2 and "--memory-limit" in r.output and "too small" in r.output
    monkeypatch.setattr(chunked, "CONNECT_TIMEOUT", 0.5)
    r = cli("post", "map", split_box, "--scheduler", "tcp://127.0.0.1:9", "-o", out)
    assert r.exit_code == 2 and "--scheduler tcp://127.0.0.1:9" in r.output, r.output
    r = cli("post", "map", split_box, "--scheduler", "thread", "-o", out)
    assert r.exit_code == 2 and "--scheduler 'thread'" in r.output, r.output
    assert not out.exists() and not list(tmp_path.glob(".*"))


def test_fof_across_files_and_chunks_gives_the_groups_of_the_whole_set(cosmo_path, tmp_path):
    """The DM of the z = 1 GADGET-4 box (32^3) as 3 files, linked in 4 slabs from chunks of
    8192 particles (straddling the files), against the in-memory FoF of the same positions:
    the same group number for every particle (groups of >= 2 and of >= 32)."""
    from hydrotools.constants import KPC
    from hydrotools.post.fof import friends_of_friends, linking_length, number_groups
    from hydrotools.post.fof_stream import streamed_roots

    _split(cosmo_path, tmp_path / "c", 3, drop_star_masses=False)
    whole, parts = open_snapshot(cosmo_path), open_snapshot(tmp_path / "c.0.hdf5")
    m = whole.meta
    to_unit = m.hubble / (m.scale_factor * KPC)
    box = m.box_cm * to_unit
    pos = whole.particles(1, ["Coordinates"], comoving=False)["Coordinates"].values * to_unit
    ids = whole.stored(1, "ParticleIDs")
    ll = linking_length(box, len(ids))
    ds = parts.particles(1, ["Coordinates"], comoving=False, chunk_size=8192)
    root = streamed_roots(
        ds, to_unit, box, ll, slabs=4, stream=Stream("threads", 2), chunk_size=8192
    )
    for members in (2, 32):
        ref = friends_of_friends(pos, box, ll, ids, members)
        assert ref.max() >= 10 and np.any(ref < 0)
        np.testing.assert_array_equal(number_groups(root, ids, members), ref)
