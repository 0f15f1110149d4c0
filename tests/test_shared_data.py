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
