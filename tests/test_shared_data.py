"""The shared-data helper: skip without the file, fail under CI, the path when present."""

import pytest

from tests import shared_data


def test_a_missing_file_skips_outside_ci_and_fails_under_ci(tmp_path, monkeypatch):
    monkeypatch.setattr(shared_data, "SHARED", tmp_path)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception):
        shared_data.shared_file("absent.hdf5")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI=true"):
        shared_data.shared_file("absent.hdf5")
    (tmp_path / "present.hdf5").write_bytes(b"")
    assert shared_data.shared_file("present.hdf5") == tmp_path / "present.hdf5"


@pytest.mark.parametrize("name", ["swift_sedov16_t0.05.hdf5", "gadget4_sf_box_1Gyr.hdf5"])
def test_the_small_reference_snapshots_need_no_shared_folder(tmp_path, monkeypatch, name):
    """A clone without ../shared/data still runs the real-data tests of these two files."""
    monkeypatch.setattr(shared_data, "SHARED", tmp_path / "nowhere")
    monkeypatch.setenv("CI", "true")  # a missing file fails instead of skipping
    path = shared_data.shared_file(name)
    assert path.parent == shared_data.SHIPPED
    assert path.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"  # an HDF5 file, not an LFS pointer
