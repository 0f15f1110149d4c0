"""Individual power-of-two time steps in ln a for comoving runs
(:func:`hydrotools.sph.timebins.advance_comoving`; Springel 2005, sections 3-4).

Cost: one 2 x 8^3 pancake z = 100 -> 2 with individual steps (~140 system steps) and its
resume (its global-step twin is the session's ``pancake`` of tests/conftest.py, which
test_sph_comoving runs anyway), a 2 x 8^3 lattice and two short one-bin runs: ~20 s on 2
loaded cores once the numba cache is warm.
"""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from hydrotools.cosmology import ics as cosmo_ics
from hydrotools.io import read_snapshot
from hydrotools.sph.simulation import run
from tests.test_sph_comoving import (
    assert_lattice_kept,
    errors_against_theory,
    hubble0,
    lattice_config,
    lattice_ics,
    pancake_config,
)

INDIVIDUAL = "scheme.time_steps=individual"


@pytest.fixture(scope="module")
def pancakes(pancake, tmp_path_factory):
    """The 2 x 8^3 pancake z = 100 -> 2 (two snapshots), with global steps (the session's
    run of tests/conftest.py, which test_sph_comoving checks against theory) and with
    individual steps."""
    cfg = pancake_config(8, "n_snapshots=2", "max_step_log_a=0.05", INDIVIDUAL)
    folder = tmp_path_factory.mktemp("individual")
    return {"global": pancake, "individual": (cfg, folder, run(cfg, folder))}


def test_pancake_with_individual_steps_matches_theory_as_global_steps_do(pancakes):
    err = {}
    for name, (cfg, folder, _) in pancakes.items():
        snap = read_snapshot(folder / "snapshot_001.hdf5")
        assert snap["time"] == pytest.approx(1.0 / 3.0, rel=1e-12)
        err[name] = errors_against_theory(snap, hubble0(cfg))
    for key, e_global in err["global"].items():
        e = err["individual"][key]
        if key.endswith("transverse"):  # round-off of the symmetric forces (1e-16)
            assert e < 1e-10
            continue
        # the errors at 8^3 are the TreePM force's on the lattice (1-5% of the amplitude),
        # not the integrator's: with steps of <= 0.05 in ln a either way the two agree to
        # ~1% of themselves (measured 0.1-15% of the position error, whose 3e-4 L is
        # itself tiny); allow 20% of the global error plus 1e-4 of the amplitude
        assert e <= 1.2 * e_global + 1e-4, (key, e, e_global)


def test_individual_steps_resume_bit_for_bit(pancakes, tmp_path):
    cfg, out, _ = pancakes["individual"]
    for name in ("snapshot_000.hdf5", "diagnostics.nc"):
        shutil.copy(out / name, tmp_path / name)
    run(cfg, tmp_path, resume=True)
    a, b = read_snapshot(out / "snapshot_001.hdf5"), read_snapshot(tmp_path / "snapshot_001.hdf5")
    keys = {
        "gas": ("Coordinates", "canonical_velocity", "Density", "thermal_variable", "Acceleration"),
        "dark_matter": ("Coordinates", "canonical_velocity", "Acceleration"),
    }
    for group, names in keys.items():
        for key in names:
            np.testing.assert_array_equal(a[group][key], b[group][key], err_msg=f"{group} {key}")


def test_one_bin_reproduces_global_steps(tmp_path):
    """Caps of span / 16 in ln a (z = 100 -> 50; the Courant and gravity steps are longer
    there): every particle steps in bin 4, the system steps are the global ones."""
    span = math.log(101.0 / 51.0)
    cap = f"max_step_log_a={span / 16 * (1 + 1e-12)!r}"
    snaps = {}
    for name, extra in (("global", ()), ("individual", (INDIVIDUAL,))):
        cfg = pancake_config(8, "cosmology.z_end=50.0", "n_snapshots=1", cap, *extra)
        result = run(cfg, tmp_path / name)
        assert result.diagnostics.sizes["time"] == 17  # the start and 16 steps
        snaps[name] = read_snapshot(tmp_path / name / "snapshot_000.hdf5")
    # the same steps, but global steps end at a0 exp(k dlna) with dlna 1e-12 longer than
    # the timeline's span / 16 (so the last is cut to land on a_end), and the timeline's
    # kick factors split at a0 exp(m tick) where the global step takes sqrt(a0 a1): both
    # move every quantity by ~1e-12 relative, which the force evaluation carries along
    # unamplified over 16 steps (measured: 5e-14 of the largest w and acceleration, 4e-16
    # of the positions); 1e-11 of each quantity's largest value leaves two decades for it
    for group, keys in (
        ("gas", ("Coordinates", "canonical_velocity", "Density", "thermal_variable")),
        ("dark_matter", ("Coordinates", "canonical_velocity")),
    ):
        g, i = snaps["global"][group], snaps["individual"][group]
        for key in keys:
            scale = np.abs(g[key]).max()
            np.testing.assert_allclose(i[key], g[key], rtol=0, atol=1e-11 * scale, err_msg=key)


def test_unperturbed_lattice_stays_put_with_individual_steps(tmp_path):
    """As with global steps (test_sph_comoving): sites, rest, entropy to the last bit."""
    cfg = lattice_config(INDIVIDUAL)
    ics = lattice_ics(8, cfg)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cosmo_ics, "read_ic", lambda path: ics, raising=False)
        result = run(cfg, tmp_path)
    assert_lattice_kept(ics, tmp_path, result.diagnostics)
