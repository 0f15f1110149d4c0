"""Subgrid physics with individual time steps (:class:`hydrotools.sph.timebins.StepPhysics`):
each gas particle is cooled, forms stars and launches winds over every step it closes, woken
particles over the part of the step they took.

The boxes are those of test_subgrid (6^3): a uniform box steps in one bin, so they check
the physics of the timeline's per-particle steps and star removal against the same
stand-alone models; the time accounting is checked where the bins differ and the limiter
wakes particles (a Sedov blast, a comoving pancake).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydrotools.config import build, load_config
from hydrotools.io import read_snapshot
from hydrotools.sph.boxes import box_checks
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import SPHSimulation, gas_particle_mass
from hydrotools.sph.subgrid import Subgrid
from hydrotools.sph.timebins import TIME_BIN, advance, advance_comoving
from tests.sph.test_subgrid import COOLING_BOX, SF_BOX, _merge, _run
from tests.test_sph_comoving import pancake_config

INDIVIDUAL = "scheme.time_steps=individual"


def _individual(spec: dict) -> dict:
    out = _merge(spec)
    out["scheme"] = {"time_steps": "individual"}
    return out


class Spy:
    """A :class:`~hydrotools.sph.timebins.StepPhysics` that changes nothing and adds up the
    step each particle (by ID) was given, per random stream."""

    def __init__(self, p):
        self.p = p
        self.total = np.zeros(int(p.ids.max()) + 1)
        self.calls = [0, 0]

    def apply(self, rows, dt, stream):
        np.add.at(self.total, self.p.ids[rows], dt)
        self.calls[stream] += 1
        return None

    def time_steps(self, idx):
        return np.full(len(idx), np.inf)


def test_cooling_box_with_individual_steps_follows_cooling_evolve(tmp_path):
    """test_subgrid's cooling box, each particle's step limited to 1% of its own cooling
    time through its bin: the same 1% bounds against `cooling evolve` (measured 0.41% on
    the smooth part, 0.05% in the crossing times, 0.015% at the end: the power-of-two steps
    are up to 2x shorter than the global ones), and the energy radiated is exactly what the
    gas lost (round-off)."""
    _, _, ds = _run(tmp_path, "cool", _individual(COOLING_BOX))
    c = box_checks(ds)
    assert c["max_T_error_smooth"] < 0.01, c
    assert c["max_crossing_time_error"] < 0.01, c
    assert abs(c["final_T_error"]) < 0.01, c
    assert c["energy_plus_radiated_drift"] < 1e-12, c


def test_sf_box_with_individual_steps_forms_stars_at_the_sh03_rate(tmp_path):
    """test_subgrid's SH03 box: the stellar mass within 3 sigma of the Poisson scatter about
    the running integral of the rate, pressures on P_eff(rho) to 1%, mass (gas + stars)
    conserved to round-off and IDs unique while whole gas particles turn into stars and
    leave the timeline (momentum is not conserved to round-off with individual steps)."""
    cfg, out, ds = _run(tmp_path, "sf", _individual(SF_BOX))
    c = box_checks(ds)
    assert c["expected_star_particles"] > 30
    assert abs(c["stellar_mass_sigma"]) < 3.0, c
    mass = ds["mass"].values
    assert np.max(np.abs(mass / mass[0] - 1)) < 1e-12
    snap = read_snapshot(out / "snapshot_001.hdf5")
    gas, stars = snap["gas"], snap["stars"]
    assert len(stars["Masses"]) == c["star_particles"] > 0
    ids = np.concatenate([gas["ParticleIDs"], stars["ParticleIDs"]])
    assert len(np.unique(ids)) == len(ids)
    units = cfg.units.system()
    sub = Subgrid(cfg.physics, units, gas_particle_mass(cfg))
    P_eff = sub.sh03.evaluate(gas["Density"] * units.density)["P_eff"]
    P = gas["Pressure"] * units.mass / (units.length * units.time**2)
    assert np.allclose(P, P_eff, rtol=1e-2), np.max(np.abs(P / P_eff - 1))


def test_every_particle_gets_physics_over_exactly_the_interval_sedov(tmp_path):
    """Sedov 12^3 to t = 0.01 with individual steps: the steps handed to the physics, those
    each particle closed plus the parts woken particles took, add up to the interval for
    every particle (round-off of sums of powers of two of the tick: 1e-12), with bins that
    differ and the limiter waking particles (stream 1)."""
    cfg = load_config(
        SPHRunConfig,
        "configs/sph/sedov3d.yaml",
        ["resolution=12", "t_end=0.01", "scheme.time_steps=individual"],
    )
    sim = SPHSimulation(cfg)
    p = sim.particles
    spy = Spy(p)
    bins = set()
    advance(p, sim.prm, 0.01, lambda dt, n: bins.update(np.unique(p.extra[TIME_BIN])), physics=spy)
    assert len(bins) >= 3 and spy.calls[1] > 0, (bins, spy.calls)
    np.testing.assert_allclose(spy.total[p.ids], 0.01, rtol=1e-12)


def test_individual_steps_take_the_physics_time_step():
    """``cooling_time_step`` limits each particle's bin by its own cooling time: right after
    a system step no particle's step is longer than 1% of its cooling time (the bins are
    rounded down to powers of two of it)."""
    cfg = build(SPHRunConfig, _individual(COOLING_BOX))
    sim = SPHSimulation(cfg)
    p = sim.particles
    sub = sim.sub
    seen = []

    def check(dt_sys, n):
        span = 0.001
        dt = span / 2.0 ** p.extra[TIME_BIN]
        seen.append(float(np.max(dt / sub.time_steps(p, sim.prm))))

    advance(p, sim.prm, 0.001, check, physics=sim._timeline_physics())
    assert max(seen) <= 1.0 + 1e-12, max(seen)


def test_comoving_split_steps_and_physics_time(monkeypatch):
    """The 2 x 8^3 pancake z = 100 -> 2 in ln a with individual steps (the centre takes
    shorter steps as the caustic nears) and TreePM's split steps:

    * each gas particle's cosmic time handed to the physics adds up to the cosmic time of
      the interval (the kick factors' Gauss-Legendre integrals: 1e-10);
    * the long range is computed for all particles once per PM step (at least one per
      ``max_step_log_a`` of the interval, fewer than the system steps), with every
      particle synchronised there;
    * after the interval the stored forces and potentials are the totals: a fresh
      whole-force evaluation at the end state gives the same accelerations (short + long =
      both: round-off, 1e-10 of the largest) and potential energy."""
    from hydrotools.sph.gravity import Gravity

    cfg = pancake_config(8, "cosmology.z_end=2.0", "max_step_log_a=0.05", INDIVIDUAL)
    sim = SPHSimulation(cfg)
    p, bg, grav = sim.particles, sim.background, sim.gravity
    assert grav.splits
    calls = {"long": 0, "short": 0, "unsynchronised": 0}
    forces = Gravity.forces

    def counted(self, p_, gas=None, others=None, part="both"):
        calls[part] = calls.get(part, 0) + 1
        if part == "long":
            ends = [s.extra["step_start"] + (1 << (40 - s.extra[TIME_BIN])) for s in (p_, sim.dm)]
            calls["unsynchronised"] += sum(int(np.ptp(e)) for e in ends)
        return forces(self, p_, gas, others, part)

    monkeypatch.setattr(Gravity, "forces", counted)
    a0, a1 = p.time, 1.0 / 3.0
    spy = Spy(p)
    steps = advance_comoving(p, sim.prm, a1, bg, grav, cfg.max_step_log_a, physics=spy)
    monkeypatch.undo()
    np.testing.assert_allclose(spy.total[p.ids], bg.time_between(a0, a1), rtol=1e-10)
    assert math.log(a1 / a0) / 0.05 <= calls["long"] < steps, (calls, steps)
    assert calls["unsynchronised"] == 0
    acc, W = sim.dm.acc.copy(), grav.potential_energy(p)
    grav.scale_factor = a1
    sim.gravity.forces(p)  # the whole force (gas acc gets it added: compare the DM)
    scale = np.abs(sim.dm.acc).max()
    np.testing.assert_allclose(acc, sim.dm.acc, rtol=0, atol=1e-10 * scale)
    assert grav.potential_energy(p) == pytest.approx(W, rel=1e-10)
