"""Shared data for the post-processing tests: the real SWIFT and GADGET-4 snapshots.

They skip where ``../shared/data`` is absent, except under CI (``CI=true``), where a missing
file fails (:func:`tests.shared_data.shared_file`).
"""

from pathlib import Path

import numpy as np
import pytest

from tests.shared_data import shared_file


@pytest.fixture(scope="session")
def swift_path() -> Path:
    return shared_file("swift_sedov16_t0.05.hdf5")


@pytest.fixture(scope="session")
def gadget4_path() -> Path:
    return shared_file("gadget4_sf_box_1Gyr.hdf5")


@pytest.fixture(scope="session")
def glass():
    """A 16^3 glass in the unit periodic box (rho = 1, 48 neighbours) as an SPHField."""
    from hydrotools.post.estimates import SPHField
    from hydrotools.sph.config import SchemeConfig
    from hydrotools.sph.ics import make_glass
    from hydrotools.sph.particles import SPHParams

    p = make_glass(16, SPHParams(dim=3, scheme=SchemeConfig(n_ngb=48.0)), steps=150, seed=3)
    return SPHField(p.pos, p.H, p.mass, p.rho, np.ones(3))


@pytest.fixture(scope="session")
def cosmo_path() -> Path:
    return shared_file("gadget4_cosmo_box_z1.hdf5")
