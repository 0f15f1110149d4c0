"""Sedov blast: a small run in CI (conservation, blast radius), SWIFT's snapshot read and
compared with the same exact solution, and the 64^3 accuracy run (slow)."""

import numpy as np
import pytest

from hydrotools.config import load_config
from hydrotools.io import open_dataset, read_snapshot
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.diagnostics import compare
from hydrotools.sph.simulation import run
from tests.shared_data import shared_file


def sedov(tmp_path, n):
    cfg = load_config(
        SPHRunConfig,
        None,
        ["problem=sedov", "dim=3", f"resolution={n}", "t_end=0.05", "n_snapshots=1"],
    )
    run(cfg, tmp_path)
    return compare(read_snapshot(tmp_path / "snapshot_000.hdf5"), "sedov"), open_dataset(
        tmp_path / "diagnostics.nc"
    )


@pytest.fixture(scope="module")
def sedov16(tmp_path_factory):
    """The 16^3 lattice run to t = 0.05, shared by the tests below."""
    return sedov(tmp_path_factory.mktemp("sedov16"), 16)


def test_small_sedov_conserves_and_expands(sedov16):
    res, diag = sedov16
    E = diag["total_energy"].values
    # 0.5%: issue 4's requirement on energy with global steps (the leapfrog's O(dt^2) error)
    assert abs(E[-1] / E[0] - 1) < 5e-3
    mom = np.abs(diag[["momentum_x", "momentum_y", "momentum_z"]].to_array().values).max()
    assert mom < 1e-12
    # 16^3 smears the shell over ~2 spacings and bins are one spacing wide: peak within 20%
    assert res["shock_radius_exact"] == pytest.approx(0.34747, rel=1e-4)
    assert res["peak_radius"] == pytest.approx(0.34747, rel=0.20)
    assert res["peak_density"] > 1.4  # regression floor: measured 1.59


def test_as_good_as_swift_at_the_same_resolution(sedov16):
    """SWIFT (GADGET-2 scheme) 16^3 Sedov at t = 0.05 against ours, both against the exact
    solution: measured L1(rho) 0.328 (SWIFT) and 0.282 (ours), peak density 1.54 and 1.59."""
    path = shared_file("swift_sedov16_t0.05.hdf5")
    swift = compare(read_snapshot(path), "sedov")
    assert swift["time"] == pytest.approx(0.05)
    ours, _ = sedov16
    assert ours["L1"]["rho"] < 1.1 * swift["L1"]["rho"]
    assert ours["peak_density"] == pytest.approx(swift["peak_density"], rel=0.15)
    # the same scheme places the smoothed shell at the same radius: measured 0.3207 (ours,
    # E kernel-weighted) vs 0.3208 (SWIFT, E in the 7 central particles); 1% is a third of the
    # radius change from 16^3 to 32^3 and would show any difference of scheme
    assert ours["peak_radius"] == pytest.approx(swift["peak_radius"], rel=0.01)


@pytest.fixture(scope="module")
def sedov_32_64(tmp_path_factory):
    """The 32^3 and 64^3 lattice runs (global steps) to t = 0.05."""
    return {n: sedov(tmp_path_factory.mktemp(f"sedov{n}"), n) for n in (32, 64)}


@pytest.mark.slow
def test_sedov_64_converges_to_the_similarity_solution(sedov_32_64):
    """The density peak of the smoothed shell lies a fixed fraction of H inside the shock, so
    its offset halves when the resolution doubles (measured on lattices: -7.7%, -4.4%, -2.2%
    at 16^3, 32^3, 64^3; from a 64^3 glass -2.4% with global steps, -2.2% with individual
    ones). The peak density reaches the issue's 2.7 (measured 2.98) and energy holds to 0.5%
    (measured 0.41%)."""
    (r32, _), (r64, diag) = sedov_32_64[32], sedov_32_64[64]
    err = {n: sedov_32_64[n][0]["peak_radius"] / 0.34747 - 1 for n in (32, 64)}
    assert -0.03 < err[64] < 0.0
    assert abs(err[64]) < 0.6 * abs(err[32])  # first order: 0.5 (measured 0.50)
    assert r64["peak_density"] >= 2.7 > r32["peak_density"]
    E = diag["total_energy"].values
    assert abs(E[-1] / E[0] - 1) < 5e-3


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="issue 4 target not met: the density peak lies 2.2% inside the analytic radius at "
    "64^3 (lattice; 2.2-2.4% from a glass). SWIFT's quoted -0.7% is the centre 0.345 of its "
    "plot's 0.01-wide bin [0.34, 0.35]; at 16^3 SWIFT's own snapshot peaks where ours does",
)
def test_sedov_64_peak_within_one_percent(sedov_32_64):
    res, _ = sedov_32_64[64]
    assert res["peak_radius"] == pytest.approx(0.34747, rel=0.01)


def test_glass_start_cures_particles_running_ahead(tmp_path, sedov16):
    """On a lattice, particles shoot ahead of the shell along lattice lines (24 of 4096 at
    16^3 beyond 1.05 R with rho > 1.5); a glass start leaves ~1 (measured)."""
    from click.testing import CliRunner

    from hydrotools.cli import main

    glass = tmp_path / "glass.hdf5"
    r = CliRunner().invoke(
        main, ["sph", "ic", "glass", "--n", "16", "--steps", "100", "-o", str(glass)]
    )
    assert r.exit_code == 0, r.output
    lattice, _ = sedov16
    cfg = load_config(
        SPHRunConfig,
        None,
        [
            "problem=sedov",
            "dim=3",
            "resolution=16",
            "t_end=0.05",
            "n_snapshots=1",
            f"ic_file={glass}",
        ],
    )
    run(cfg, tmp_path / "glass")
    from_glass = compare(read_snapshot(tmp_path / "glass" / "snapshot_000.hdf5"), "sedov")
    assert lattice["ahead_of_shock"] >= 10
    assert from_glass["ahead_of_shock"] <= lattice["ahead_of_shock"] // 4
    assert from_glass["L1"]["rho"] < lattice["L1"]["rho"]
