"""Shared data for the post-processing tests: the real SWIFT and GADGET-4 snapshots."""

from pathlib import Path

import pytest

SHARED = Path(__file__).parents[3] / "shared" / "data"


@pytest.fixture(scope="session")
def swift_path() -> Path:
    path = SHARED / "swift_sedov16_t0.05.hdf5"
    if not path.exists():
        pytest.skip("shared SWIFT snapshot not available")
    return path


@pytest.fixture(scope="session")
def gadget4_path() -> Path:
    path = SHARED / "gadget4_sf_box_1Gyr.hdf5"
    if not path.exists():
        pytest.skip("shared GADGET-4 snapshot not available")
    return path
