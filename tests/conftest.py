"""Shared fixtures."""

import os

# figures go to files: the library leaves the backend to its user, and the tests run headless
os.environ.setdefault("MPLBACKEND", "Agg")

import pytest

from hydrotools.cooling import CoolingModel, uvb_from_name


@pytest.fixture(scope="session", autouse=True)
def glass_cache(tmp_path_factory):
    """Relaxed glasses go to a cache of this test session, not the user's."""
    path = tmp_path_factory.mktemp("glass_cache")
    old = os.environ.get("HYDROTOOLS_CACHE")
    os.environ["HYDROTOOLS_CACHE"] = str(path)
    yield path
    if old is None:
        del os.environ["HYDROTOOLS_CACHE"]
    else:
        os.environ["HYDROTOOLS_CACHE"] = old


@pytest.fixture(scope="session")
def cie() -> CoolingModel:
    """Collisional ionisation equilibrium (no UV background), X = 0.76, z = 0."""
    return CoolingModel(0.76, uvb_from_name("none"), 0.0)


@pytest.fixture(scope="session")
def katz96_z3() -> CoolingModel:
    """Katz96 power-law UV background at z = 3."""
    return CoolingModel(0.76, uvb_from_name("katz96"), 3.0)


@pytest.fixture(scope="session")
def treecool_z0() -> CoolingModel:
    """GADGET-4's TREECOOL background at z = 0."""
    return CoolingModel(0.76, uvb_from_name("treecool"), 0.0)


@pytest.fixture(scope="session")
def pancake(tmp_path_factory):
    """The 2 x 8^3 Zel'dovich pancake of configs/cosmo/zeldovich.yaml, z = 100 -> 2, global
    steps of <= 0.05 in ln a, two snapshots (evenly in ln a) written to a folder: ``(cfg,
    folder, result)``. One run for the session: tests/test_sph_comoving.py checks it against
    the analytic solution, its snapshots, diagnostics and resume, and
    tests/test_sph_comoving_bins.py compares individual steps with it. Its users read the
    folder and never write into it."""
    from hydrotools.sph.simulation import run
    from tests.test_sph_comoving import pancake_config

    cfg = pancake_config(8, "n_snapshots=2", "max_step_log_a=0.05")
    out = tmp_path_factory.mktemp("pancake")
    return cfg, out, run(cfg, out)
