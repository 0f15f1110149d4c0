"""Gresho-Chan vortex: the Balsara switch keeps the vortex alive (small CI version)."""

import pytest

from hydrotools.config import load_config
from hydrotools.io import read_snapshot
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.diagnostics import compare
from hydrotools.sph.simulation import run


def l1_vphi(tmp_path, balsara):
    cfg = load_config(
        SPHRunConfig,
        None,
        [
            "problem=gresho",
            "dim=2",
            "resolution=32",
            "t_end=0.5",
            "n_snapshots=1",
            "scheme.n_ngb=20",
            f"scheme.balsara={balsara}",
        ],
    )
    out = tmp_path / str(balsara)
    run(cfg, out)
    return compare(read_snapshot(out / "snapshot_000.hdf5"), "gresho")["L1"]["v_phi"]


def test_balsara_switch_slows_the_decay(tmp_path):
    with_switch = l1_vphi(tmp_path, True)
    without = l1_vphi(tmp_path, False)
    # measured at 32^2, t = 0.5: 0.094 with the switch, 0.142 without (64^2, t = 1: 0.128 / 0.191).
    # Regression ceilings: the ratio 0.66 against 0.8, and 0.15 ~1.6x the measured 0.094.
    assert with_switch < 0.8 * without
    assert with_switch < 0.15


@pytest.mark.slow
def test_gresho_64_to_t1(tmp_path):
    cfg = load_config(SPHRunConfig, "configs/sph/gresho2d.yaml", ["n_snapshots=1"])
    run(cfg, tmp_path)
    # regression ceiling: measured 0.128 (README), 0.14 ~1.1x
    assert compare(read_snapshot(tmp_path / "snapshot_000.hdf5"), "gresho")["L1"]["v_phi"] < 0.14
