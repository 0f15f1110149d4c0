"""Damaged (not truncated) snapshots: h5py's errors become a DataFileError naming the file, at
open and when a chunk is read, and the CLI prints one line and exits 2 (issue 19).

Each file is a copy of a small lattice snapshot with bytes zeroed where HDF5 keeps a group's
symbol table node, a group's object header, or the middle of a compressed chunk; the offsets
come from the file itself (the node's signature, h5py's object and chunk addresses). Costs a
few seconds (snapshot reads through dask).
"""

import shutil

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.errors import DataFileError
from hydrotools.io import open_snapshot
from tests.post.helpers import lattice_snapshot


@pytest.fixture(scope="module")
def snapshot(tmp_path_factory):
    return lattice_snapshot(tmp_path_factory.mktemp("damaged") / "lattice.hdf5", n=8)


def zeroed(src, dst, offset, n=16):
    """A copy of ``src`` with ``n`` bytes zeroed from ``offset``."""
    shutil.copyfile(src, dst)
    with open(dst, "r+b") as f:
        f.seek(offset)
        f.write(bytes(n))
    return dst


def read_everything(path):
    snap = open_snapshot(path)
    for name in snap.fields(0):
        np.asarray(snap.particles(0, [name])[name].values)


def test_the_undamaged_copy_reads(snapshot, tmp_path):
    read_everything(zeroed(snapshot, tmp_path / "copy.hdf5", 0, 0))


def test_a_zeroed_symbol_table_node(snapshot, tmp_path):
    """h5py: RuntimeError 'Unable to get group info (bad symbol table node signature)'."""
    data = snapshot.read_bytes()
    nodes = [i for i in range(len(data) - 4) if data[i : i + 4] == b"SNOD"]
    assert len(nodes) >= 2  # the root group's and PartType0's (old-style groups)
    for k, offset in enumerate(nodes):
        bad = zeroed(snapshot, tmp_path / f"snod{k}.hdf5", offset)
        with pytest.raises(DataFileError, match=f"{bad}.*symbol table node"):
            read_everything(bad)


def test_a_zeroed_object_header(snapshot, tmp_path):
    """h5py: KeyError '... (bad object header version number)'."""
    with h5py.File(snapshot) as f:
        offset = h5py.h5o.get_info(f["PartType0"].id).addr
    bad = zeroed(snapshot, tmp_path / "ohdr.hdf5", offset)
    with pytest.raises(DataFileError, match=f"{bad}.*object header"):
        read_everything(bad)
    r = CliRunner().invoke(main, ["post", "info", str(bad)])
    assert r.exit_code == 2 and str(bad) in r.output
    assert len(r.output.strip().splitlines()) == 1 and "Traceback" not in r.output


def test_a_damaged_compressed_chunk(snapshot, tmp_path):
    """The file opens; reading the chunk fails in the gzip filter (OSError 'filter returned
    failure during read'), inside a dask task: DataFileError at chunk-read time."""
    packed = tmp_path / "gzip.hdf5"
    shutil.copyfile(snapshot, packed)
    with h5py.File(packed, "a") as f:
        g = f["PartType0"]
        values = g["InternalEnergy"][...] * (1 + np.arange(g["InternalEnergy"].size) % 7)
        attrs = dict(g["InternalEnergy"].attrs)
        del g["InternalEnergy"]
        ds = g.create_dataset("InternalEnergy", data=values, chunks=(512,), compression="gzip")
        ds.attrs.update(attrs)
        offset, size = ds.id.get_chunk_info(0).byte_offset, ds.id.get_chunk_info(0).size
    bad = zeroed(packed, tmp_path / "chunk.hdf5", offset + size // 2, 32)
    snap = open_snapshot(bad)  # the headers are intact
    u = snap.particles(0, ["InternalEnergy"])["InternalEnergy"]
    with pytest.raises(DataFileError, match=f"{bad}.*filter returned failure"):
        np.asarray(u.values)
    out = tmp_path / "phase.nc"
    r = CliRunner().invoke(main, ["post", "phase", str(bad), "-o", str(out)])
    assert r.exit_code == 2 and str(bad) in r.output and "Traceback" not in r.output
    assert not out.exists()


def test_a_damaged_netcdf_dataset(tmp_path):
    """`open_dataset` (cooling tables, sfr datasets): h5py's KeyError for a zeroed object
    header becomes a DataFileError naming the file; `cooling plot` exits 2."""
    import xarray as xr

    from hydrotools.io import open_dataset, write_dataset

    ds = xr.Dataset({"a": ("x", np.arange(100.0), {"units": "1", "long_name": "a"})})
    ds["x"] = ("x", np.arange(100.0), {"units": "1", "long_name": "x"})
    good = write_dataset(ds, tmp_path / "good.nc", parameters={})
    with h5py.File(good) as f:
        offset = h5py.h5o.get_info(f["a"].id).addr
    bad = zeroed(good, tmp_path / "bad.nc", offset)
    with pytest.raises(DataFileError, match=f"{bad}.*object header"):
        open_dataset(bad)
    r = CliRunner().invoke(main, ["cooling", "plot", str(bad), "-o", str(tmp_path / "p.png")])
    assert r.exit_code == 2 and str(bad) in r.output and "Traceback" not in r.output
