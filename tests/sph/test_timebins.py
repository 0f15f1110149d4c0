"""Individual power-of-two time steps against global steps on the same problems."""

import numpy as np
import pytest

from hydrotools.config import load_config
from hydrotools.io import read_snapshot
from hydrotools.io.datasets import open_dataset
from hydrotools.sph.config import SchemeConfig, SPHRunConfig
from hydrotools.sph.diagnostics import compare
from hydrotools.sph.particles import Particles, SPHParams
from hydrotools.sph.simulation import run
from hydrotools.sph.timebins import LIMIT, MAX_BIN, TIME_BIN, _align, _limit


def _run(tmp_path, config, steps, *extra):
    cfg = load_config(SPHRunConfig, config, ["n_snapshots=1", f"scheme.time_steps={steps}", *extra])
    out = tmp_path / steps
    run(cfg, out)
    return compare(read_snapshot(out / "snapshot_000.hdf5"), cfg.problem), open_dataset(
        out / "diagnostics.nc"
    )


def test_align_starts_steps_on_multiples_of_their_length():
    now = 3 << (MAX_BIN - 4)  # 3/16 of the interval
    b = _align(np.array([0, 1, 2, 3, 4, 5]), now)
    assert list(b) == [4, 4, 4, 4, 4, 5]
    assert np.all(now % (1 << (MAX_BIN - b)) == 0)


def test_sod_1d_individual_steps_match_global(tmp_path):
    """Sod 1-D, 100 per unit length: the same L1(rho) as global steps to 5% (measured 0.6%),
    total energy to 5e-4 (3.2e-4 measured: the step lengths are powers of two of the Courant
    step, so the integration error is of the same order as with global steps)."""
    glob, _ = _run(tmp_path, "configs/sph/sod1d.yaml", "global", "resolution=100")
    ind, diag = _run(tmp_path, "configs/sph/sod1d.yaml", "individual", "resolution=100")
    assert ind["L1"]["rho"] == pytest.approx(glob["L1"]["rho"], rel=0.05)
    E = diag["total_energy"].values
    # regression ceiling, ~1.6x the measured 3.18e-4 (deterministic: fixed-order sums)
    assert abs(E[-1] / E[0] - 1) < 5e-4


def test_sedov_individual_steps_do_less_work(tmp_path):
    """Sedov 16^3: the cold gas ahead of the blast takes long steps (woken by the limiter as
    the shock nears), so far fewer particle-updates than global steps (measured 0.33x here,
    0.4x at 32^3 in wall time); the peak within 3% of the global run's, energy to 0.7% (0.47%
    measured at 16^3, 0.7% at 32^3; global steps: 0.24% and 0.34%)."""
    glob, gd = _run(tmp_path, "configs/sph/sedov3d.yaml", "global", "resolution=16")
    ind, idg = _run(tmp_path, "configs/sph/sedov3d.yaml", "individual", "resolution=16")
    work_g = float(gd["particle_updates"].sum())
    work_i = float(idg["particle_updates"].sum())
    assert work_i < 0.6 * work_g, (work_i, work_g)
    assert ind["peak_radius"] == pytest.approx(glob["peak_radius"], rel=0.03)
    assert ind["peak_density"] == pytest.approx(glob["peak_density"], rel=0.1)
    E = idg["total_energy"].values
    # regression ceiling, 1.5x the measured 4.72e-3 at 16^3 (global steps: 2.43e-3)
    assert abs(E[-1] / E[0] - 1) < 7e-3


def test_resume_with_individual_steps(tmp_path):
    """Every output time ends an interval where all particles are synchronised, so a resume
    from a snapshot reproduces the uninterrupted run (1e-12)."""
    args = ["resolution=50", "t_end=0.1", "n_snapshots=2", "scheme.time_steps=individual"]
    cfg = load_config(SPHRunConfig, "configs/sph/sod1d.yaml", args)
    run(cfg, tmp_path / "full")
    run(cfg, tmp_path / "part")
    (tmp_path / "part" / "snapshot_001.hdf5").unlink()
    run(cfg, tmp_path / "part", resume=True)
    a = read_snapshot(tmp_path / "full" / "snapshot_001.hdf5")["gas"]
    b = read_snapshot(tmp_path / "part" / "snapshot_001.hdf5")["gas"]
    for name in ("Coordinates", "Velocities", "Entropy"):
        np.testing.assert_allclose(b[name], a[name], rtol=1e-12, atol=1e-14)


def test_limiter_wakes_exactly_the_neighbours_of_lower_bins():
    """The two-pass limiter (counts, then private slices) against a direct search: j is woken
    iff some active i has r_ij < H_i and bins[j] < bins[i] - LIMIT; the active bins are raised
    to their neighbours' largest bin - LIMIT."""
    rng = np.random.default_rng(5)
    n = 600
    pos = np.zeros((n, 3))
    pos[:, :2] = rng.random((n, 2))
    prm = SPHParams(dim=2, box=(1.0, 1.0, 1.0), scheme=SchemeConfig(n_ngb=20.0))
    p = Particles(
        pos, np.zeros((n, 3)), np.full(n, 1.0 / n), np.ones(n), np.full(n, 0.0), np.arange(n)
    )
    p.H = rng.uniform(0.04, 0.12, n)
    p.extra[TIME_BIN] = rng.integers(0, 12, n)
    idx = np.sort(rng.choice(n, 150, replace=False))
    bins = rng.integers(0, 12, idx.size)
    all_bins = p.extra[TIME_BIN].copy()
    all_bins[idx] = bins
    raised = bins.copy()
    wake = _limit(p, prm, idx, raised)
    want_wake = np.zeros(n, dtype=bool)
    want_bins = bins.copy()
    for t, i in enumerate(idx):
        d = pos[i, :2] - pos[:, :2]
        d -= np.rint(d)
        near = (d * d).sum(axis=1) < p.H[i] ** 2
        want_bins[t] = max(bins[t], all_bins[near].max() - LIMIT)
        want_wake |= near & (all_bins < all_bins[i] - LIMIT)
    want_wake[idx] = False
    assert want_wake.sum() > 10  # the case is exercised
    np.testing.assert_array_equal(wake, want_wake)
    np.testing.assert_array_equal(raised, want_bins)
