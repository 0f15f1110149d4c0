"""An SPH cooling box with non-equilibrium chemistry (physics.chemistry: non_equilibrium),
checked like the equilibrium box against `cooling evolve --non-equilibrium`; its species in
the snapshots under GADGET-4's names, and a restart that reads them back. Cost: ~30 s on 2
loaded cores (the 6^3 box through the H drop, ~570 steps)."""

import glob

import numpy as np
import pytest

from hydrotools.config import build
from hydrotools.errors import ConfigError
from hydrotools.io import open_dataset, read_snapshot
from hydrotools.sph.boxes import box_checks
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import run

BOX = {
    "problem": "box",
    "dim": 3,
    "resolution": 6,
    "box_size": 1.0,
    "box_nH": 0.1,
    "box_T": 1e6,
    "t_end": 0.03,
    "n_snapshots": 1,
    "physics": {"cooling": "direct", "cooling_time_step": 0.01, "chemistry": "non_equilibrium"},
}


def test_non_equilibrium_cooling_box_follows_the_parcel(tmp_path):
    cfg = build(SPHRunConfig, BOX)
    run(cfg, tmp_path / "box")
    ds = open_dataset(tmp_path / "box" / "diagnostics.nc")
    c = box_checks(ds)
    # box and parcel take steps of at most 1% of the cooling time (the box's limiter uses its
    # particles' own species), so they differ by where the steps fall: crossing times and
    # the final (lagging, 7.4e3 K) temperature within 1% (measured 0.48%, 0.24%)
    assert c["max_crossing_time_error"] < 0.01, c
    assert abs(c["final_T_error"]) < 0.01, c
    assert c["final_T_K"] < 8e3  # below the equilibrium box's 9.8e3 K: the recombination lag
    # "smooth" still takes the foot of the drop (|dlnT/dlnt| ~ 9), where that 0.5% timing
    # shows as ~5% in T (measured 6%): bounded, not a statement of accuracy
    assert c["max_T_error_smooth"] < 0.1, c
    assert c["energy_plus_radiated_drift"] < 1e-12, c
    (snap,) = glob.glob(str(tmp_path / "box" / "snapshot_*.hdf5"))
    g = read_snapshot(snap)["gas"]
    xHI, xHII = np.asarray(g["NeutralHydrogenAbundance"]), np.asarray(g["IonizedHydrogenAbundance"])
    he = [
        np.asarray(g[k])
        for k in ("NeutralHeliumAbundance", "HeliumIIAbundance", "HeliumIIIAbundance")
    ]
    xe = np.asarray(g["ElectronAbundance"])
    np.testing.assert_allclose(xHI + xHII, 1.0, rtol=1e-14)
    np.testing.assert_allclose(sum(he), (1 - 0.76) / (4 * 0.76), rtol=1e-14)
    np.testing.assert_allclose(xe, xHII + he[1] + 2 * he[2], rtol=1e-15)
    assert np.all(xe > 1e-3)  # ~5e-2 at 7e3 K after 29 Myr: far above equilibrium's ~1e-6


def test_non_equilibrium_needs_direct_cooling():
    with pytest.raises(ConfigError, match="physics.chemistry"):
        build(SPHRunConfig, {**BOX, "physics": {"cooling": "off", "chemistry": "non_equilibrium"}})


def test_resume_carries_the_species(tmp_path):
    short = {**BOX, "t_end": 0.004, "n_snapshots": 2}
    full = run(build(SPHRunConfig, short), tmp_path / "full").particles
    half = tmp_path / "half"
    run(build(SPHRunConfig, {**short, "t_end": 0.002, "n_snapshots": 1}), half)
    resumed = run(build(SPHRunConfig, short), half, resume=True).particles
    # float64 snapshots and deterministic steps: the species continue as if uninterrupted
    for k in ("x_HI", "x_HII", "x_HeI", "x_HeII", "x_HeIII"):
        np.testing.assert_allclose(resumed.extra[k], full.extra[k], rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(resumed.thermal, full.thermal, rtol=1e-12)


def test_equilibrium_box_stores_the_electron_abundance(tmp_path):
    """Equilibrium chemistry keeps x_e per particle (the next step's warm start) and writes it
    as GADGET-4's ElectronAbundance."""
    spec = {**BOX, "t_end": 0.004, "physics": {"cooling": "direct", "cooling_time_step": 0.01}}
    res = run(build(SPHRunConfig, spec), tmp_path / "eq")
    (snap,) = glob.glob(str(tmp_path / "eq" / "snapshot_*.hdf5"))
    g = read_snapshot(snap)["gas"]
    assert "NeutralHydrogenAbundance" not in g
    xe = np.asarray(g["ElectronAbundance"])
    np.testing.assert_array_equal(xe, res.particles.extra["x_e"])
    y = (1 - 0.76) / (4 * 0.76)
    assert np.all((xe > 1.15) & (xe <= 1 + 2 * y))  # ~fully ionised at ~9e5 K
