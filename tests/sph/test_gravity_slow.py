"""The issue's gravity runs at full size (``make test-slow``): a Plummer sphere of 16,384
particles over five crossing times and the Evrard collapse at 11,536 particles to t = 3.

Cost (the Barnes-Hut tree at theta = 0.5): 330 s (Plummer) and 460 s (Evrard) on 2 threads
at load 3; the same runs through ``sph run`` took 35 and 60 min on one thread at load 10-19.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydrotools.sph.simulation import run
from tests.sph.test_gravity import EVRARD, PLUMMER, RADII_NOISE, _cfg, plummer_drift

pytestmark = pytest.mark.slow


def test_plummer_equilibrium_over_five_crossing_times():
    t_cr = 2 * math.sqrt(2)
    n_snap = 20
    cfg = _cfg(PLUMMER, "resolution=16384", f"t_end={5 * t_cr}", f"n_snapshots={n_snap}")
    r = run(cfg)
    E = r.diagnostics["total_energy"].values
    # the 0.1% with global steps
    assert np.max(np.abs(E / E[0] - 1)) < 1e-3
    drift = plummer_drift(r.snapshots, cfg)  # (20, 3)
    # the drift over 5 t_cr is the least-squares line through the start (0 at t = 0) and the
    # 20 snapshots: at 16,384 particles each value scatters by 1.0, 0.7, 1.3% (RADII_NOISE /
    # sqrt(n)), the fitted line's end by ~0.5 of that; the bound is 2%
    s = np.arange(1, n_snap + 1) / n_snap
    trend = (s[:, None] * drift).sum(axis=0) / (s * s).sum()
    assert np.all(np.abs(trend) < 0.02), trend
    # and no single snapshot strays beyond 4 sigma of that noise
    noise = RADII_NOISE / math.sqrt(cfg.resolution)
    assert np.all(np.abs(drift) < 4 * noise), drift


def test_evrard_collapse_conserves_energy_and_bounces():
    r = run(_cfg(EVRARD))
    d = r.diagnostics
    t = d["time"].values
    E, U, K = (d[k].values for k in ("total_energy", "thermal_energy", "kinetic_energy"))
    assert r.particles.n > 10_000
    # the 1% of the total energy to t = 3
    assert np.max(np.abs(E - E[0])) < 0.01 * abs(E[0])
    # the thermal energy peaks near t ~ 1 (maximum compression; 1.0-1.3 in the literature's
    # SPH runs at 1e4 particles) at ~20 times its initial 0.05
    k = int(np.argmax(U))
    assert 0.8 < t[k] < 1.4
    assert U[k] > 15 * U[0]
    # the bounce: the kinetic energy falls to a minimum at maximum compression, then rises
    # again as the shock carries gas outward, and the thermal energy relaxes below the peak
    near = np.abs(t - t[k]) < 0.3
    k_min = np.nonzero(near)[0][int(np.argmin(K[near]))]
    assert K[k_min:].max() > 1.3 * K[k_min]
    assert U[-1] < 0.7 * U[k]
