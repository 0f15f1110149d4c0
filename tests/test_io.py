"""Dataset writing: atomic, refuses to overwrite, carries units and provenance."""

import json

import numpy as np
import pytest
import xarray as xr

from hydrotools import __version__
from hydrotools.errors import DataFileError, InputError
from hydrotools.io import atomic_path, open_dataset, write_dataset


def ds():
    return xr.Dataset(
        {"a": ("x", np.arange(3.0), {"units": "K", "long_name": "a thing"})},
        coords={"x": ("x", np.arange(3), {"units": "1", "long_name": "index"})},
    )


def test_round_trip_with_provenance(tmp_path):
    out = write_dataset(ds(), tmp_path / "sub" / "a.nc", parameters={"k": 1}, command="test")
    back = open_dataset(out)
    np.testing.assert_array_equal(back["a"].values, np.arange(3.0))
    assert back["a"].attrs["units"] == "K"
    assert back.attrs["hydrotools_version"] == __version__
    assert json.loads(back.attrs["parameters"]) == {"k": 1}
    assert "created" in back.attrs and back.attrs["command"] == "test"


def test_written_files_get_the_usual_permissions(tmp_path):
    import os
    import stat

    p = write_dataset(ds(), tmp_path / "a.nc", parameters={})
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(p.stat().st_mode) == 0o666 & ~mask


def test_refuses_to_overwrite_without_force(tmp_path):
    p = tmp_path / "a.nc"
    write_dataset(ds(), p, parameters={})
    with pytest.raises(InputError, match="--force"):
        write_dataset(ds(), p, parameters={})
    write_dataset(ds() * 2, p, parameters={}, force=True)
    assert open_dataset(p)["a"].values[1] == 2.0


def test_missing_units_is_a_bug():
    bad = xr.Dataset({"a": ("x", np.arange(3.0))})
    with pytest.raises(ValueError, match="without units"):
        write_dataset(bad, "never.nc", parameters={})


def test_failed_write_keeps_the_old_file(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("good")
    with pytest.raises(RuntimeError), atomic_path(p) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert p.read_text() == "good"
    assert [f.name for f in tmp_path.iterdir()] == ["a.txt"]


def test_open_errors(tmp_path):
    with pytest.raises(DataFileError, match="does not exist"):
        open_dataset(tmp_path / "none.nc")
    junk = tmp_path / "junk.nc"
    junk.write_text("not netcdf")
    with pytest.raises(DataFileError, match="cannot read"):
        open_dataset(junk)
