"""Gravity in SPH runs (:mod:`hydrotools.sph.gravity`): the gravity section's checks, the
external potentials against their analytic forms, circular orbits through the KDK step, and
small Plummer and Evrard runs (the issue's sizes are in ``test_gravity_slow.py``).

Cost on 2 cores, numba cache warm: 12 s in all at load 2.5 (2.5 min at load 15; the
Plummer run and the CLI calls dominate); a cold cache adds the compilation of the tree and of
the SPH and individual-step kernels that the other SPH tests share.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hydrotools.config import ConfigError, load_config
from hydrotools.errors import InputError
from hydrotools.gravity.external import KINDS, external_field
from hydrotools.io import read_snapshot
from hydrotools.sph import ics
from hydrotools.sph.config import (
    ExternalPotential,
    GravityConfig,
    Softening,
    SPHRunConfig,
)
from hydrotools.sph.gravity import Gravity
from hydrotools.sph.particles import Collisionless, SPHParams
from hydrotools.sph.simulation import run
from hydrotools.sph.step import compute_forces, kdk_step
from hydrotools.units import UnitSystem

EVRARD = "configs/sph/evrard.yaml"
PLUMMER = "configs/nbody/plummer.yaml"


ROOT = Path(__file__).resolve().parents[2]


def _cfg(path: str, *overrides: str) -> SPHRunConfig:
    return load_config(SPHRunConfig, ROOT / path, list(overrides))


# -- bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["gravity.softening.gas=0"], "gravity.softening.gas"),
        (["gravity.softening.gas=-0.1"], "gravity.softening.gas"),
        (["gravity.enabled=false"], "gravity.enabled"),
        (["gravity.solver.method=treepm"], "gravity.solver.method"),
        (["gravity.eta=0"], "gravity.eta"),
        (["gravity.external.kind=plummer"], "gravity.external.kind"),
    ],
)
def test_bad_gravity_config_names_the_key(overrides, key):
    with pytest.raises(ConfigError) as exc:
        _cfg(EVRARD, *overrides)
    assert exc.value.path == key


def test_gravity_in_a_periodic_box_needs_treepm_and_dark_matter_a_softening():
    with pytest.raises(ConfigError) as exc:
        _cfg(
            "configs/sph/sedov3d.yaml",
            "gravity.enabled=true",
            "gravity.softening.gas=0.01",
            "gravity.solver.method=direct",
        )
    assert exc.value.path == "gravity.solver.method"
    with pytest.raises(ConfigError) as exc:
        _cfg(PLUMMER, "gravity.softening.dark_matter=0")
    assert exc.value.path == "gravity.softening.dark_matter"


def test_cli_refuses_gravity_without_softening_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run(
        [
            *(sys.executable, "-m", "hydrotools", "sph", "run", str(ROOT / EVRARD)),
            *("-o", str(out), "--set", "gravity.softening.gas=0"),
        ],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2
    assert "gravity.softening.gas" in res.stderr
    assert not out.exists()


def test_collisionless_particles_outside_a_periodic_box_are_refused():
    prm = SPHParams(dim=3, box=(1.0, 1.0, 1.0), periodic=True)
    dm = Collisionless(np.array([[0.5, 0.5, 0.5], [0.5, 1.2, 0.5]]), np.zeros((2, 3)), np.ones(2))
    dm.ids = np.array([7, 8])
    with pytest.raises(InputError, match="particle 8 .* outside"):
        dm.check(prm, "dark matter")


# -- external potentials ------------------------------------------------------------------------
M_EXT, A_EXT, EPS_EXT = 2.0, 0.5, 0.05


def _analytic(kind: str, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Potential and circular velocity^2 (G = 1) from the formulas of the papers."""
    if kind == "point_mass":
        s2 = r * r + EPS_EXT**2
        return -M_EXT / np.sqrt(s2), M_EXT * r * r / s2**1.5
    if kind == "hernquist":  # Hernquist (1990) eqs. 2, 3
        return -M_EXT / (r + A_EXT), M_EXT * r / (r + A_EXT) ** 2
    x = r / A_EXT  # NFW, M_s = 4 pi rho_0 r_s^3
    return -M_EXT * np.log1p(x) / r, M_EXT * (np.log1p(x) - x / (1 + x)) / r


@pytest.mark.parametrize("kind", ["point_mass", "hernquist", "nfw"])
def test_external_potential_matches_its_formula_and_its_gradient(kind):
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(200, 3))
    r = np.sqrt((pos**2).sum(axis=1))
    acc, pot = np.empty((200, 3)), np.empty(200)
    external_field(pos, np.zeros(3), KINDS[kind], M_EXT, A_EXT, EPS_EXT, 1.0, acc, pot)
    phi, vc2 = _analytic(kind, r)
    # closed forms evaluated two ways: round-off (log1p, powers), 1e-12
    np.testing.assert_allclose(pot, phi, rtol=1e-12)
    np.testing.assert_allclose((acc * pos).sum(axis=1), -vc2, rtol=1e-12)
    # a = -grad phi by central differences of the kernel's potential: truncation h^2 phi'''
    # ~ 1e-8 relative at h = 1e-4, round-off 1e-16 / h ~ 1e-12: 1e-6 is safe
    h = 1e-4
    for d in range(3):
        step = np.zeros(3)
        step[d] = h
        up, down = np.empty(200), np.empty(200)
        external_field(
            pos + step, np.zeros(3), KINDS[kind], M_EXT, A_EXT, EPS_EXT, 1.0, acc * 0, up
        )
        external_field(
            pos - step, np.zeros(3), KINDS[kind], M_EXT, A_EXT, EPS_EXT, 1.0, acc * 0, down
        )
        np.testing.assert_allclose(acc[:, d], -(up - down) / (2 * h), rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("kind", ["point_mass", "hernquist", "nfw"])
def test_circular_orbit_in_an_external_potential_keeps_radius_and_energy(kind):
    """A test particle at r0 with the analytic v_c, two orbits of global KDK steps."""
    prm = SPHParams(dim=3, box=(2.0, 2.0, 2.0), periodic=False)
    cfg = GravityConfig(
        enabled=True,
        self_gravity=False,
        G=1.0,
        softening=Softening(dark_matter=0.01),
        external=ExternalPotential(kind=kind, mass=M_EXT, scale_radius=A_EXT, softening=EPS_EXT),
    )
    r0 = 0.8
    _, vc2 = _analytic(kind, np.array([r0]))
    vc = math.sqrt(vc2[0])
    centre = 0.5 * prm.length
    dm = Collisionless(
        centre + np.array([[r0, 0.0, 0.0]]), np.array([[0.0, 0.0, vc]]), np.array([1e-6])
    )
    p = ics.no_gas()
    grav = Gravity(cfg, UnitSystem(1.0, 1.0, 1.0), prm, {"dark_matter": dm})
    compute_forces(p, prm)  # no gas: the SPH side is empty
    grav.forces(p)
    t, period = 0.0, 2 * math.pi * r0 / vc
    e0 = 0.5 * vc * vc + dm.extra["external_potential"][0]
    radii, energies = [], []
    while t < 2 * period:
        dt = grav.min_time_step(p)
        kdk_step(p, prm, dt, grav)
        t += dt
        radii.append(np.linalg.norm(dm.pos[0] - centre))
        energies.append(0.5 * (dm.vel[0] ** 2).sum() + dm.extra["external_potential"][0])
    # dt = sqrt(2 eta eps / a) gives omega dt ~ 0.03-0.05 here: the leapfrog's radius and
    # energy oscillate by ~(omega dt)^2 / 8 < 5e-4 without secular drift; 2e-3 is the margin
    assert np.max(np.abs(np.array(radii) / r0 - 1)) < 2e-3
    assert np.max(np.abs(np.array(energies) / e0 - 1)) < 2e-3
    assert len(radii) > 200  # the criterion really took small steps


# -- Plummer sphere -----------------------------------------------------------------------------
def lagrangian_radii(pos, mass, centre=None, fractions=(0.1, 0.5, 0.9)) -> np.ndarray:
    """Radii about ``centre`` (default: the centre of mass) enclosing the mass fractions."""
    c = (mass[:, None] * pos).sum(axis=0) / mass.sum() if centre is None else centre
    r = np.sqrt(((pos - c) ** 2).sum(axis=1))
    order = np.argsort(r)
    cum = np.cumsum(mass[order]) / mass.sum()
    return np.interp(fractions, cum, r[order])


def test_plummer_sampling_follows_the_model():
    """The sampled sphere's Lagrangian radii and virial ratio are the model's."""
    dm = ics.plummer(20000, _prm(), seed=5)
    a = 3 * math.pi / 16
    X = np.array([0.1, 0.5, 0.9])
    exact = a / np.sqrt(X ** (-2 / 3) - 1)
    # stratified radii: only the +-1/2 particle of each shell: < 1e-3 at 20000
    radii = lagrangian_radii(dm.pos, dm.mass, centre=0.5 * _prm().length)
    np.testing.assert_allclose(radii, exact, rtol=1e-3)
    # kinetic energy 3 pi / 64 G M^2 / a = 1/4 in Henon's units; the speeds are random: the
    # relative error of a mean of 20000 v^2 with their spread (~1.2 x the mean) is ~1%: 4%
    kin = 0.5 * float((dm.mass * (dm.vel**2).sum(axis=1)).sum())
    assert kin == pytest.approx(0.25, rel=0.04)


#: relative 1-sigma noise of the 10, 50 and 90% Lagrangian radii of n particles once their
#: orbital phases have mixed: the enclosed mass fraction X scatters by sqrt(X (1 - X) / n) / X
#: (binomial counts), and d ln r = d ln M / (d ln M / d ln r), with Plummer's
#: d ln M / d ln r = 3 a^2 / (r^2 + a^2) = 2.35, 1.11, 0.20 at X = 0.1, 0.5, 0.9
RADII_NOISE = np.sqrt((1 - np.array([0.1, 0.5, 0.9])) / np.array([0.1, 0.5, 0.9])) / np.array(
    [2.35, 1.11, 0.20]
)


def plummer_drift(snapshots, cfg) -> np.ndarray:
    """Relative change of the Lagrangian radii at each snapshot from the initial sphere's,
    shape (snapshots, 3)."""
    n = cfg.resolution
    dm0 = ics.plummer(n, _prm(), G=1.0, seed=cfg.seed)
    r0 = lagrangian_radii(dm0.pos, dm0.mass)
    return np.array(
        [
            lagrangian_radii(s["dark_matter"]["Coordinates"], s["dark_matter"]["Masses"]) / r0 - 1
            for s in snapshots
        ]
    )


def test_plummer_stays_in_equilibrium_small():
    """1024 particles over two crossing times with global steps (fast version)."""
    t_cr = 2 * math.sqrt(2)
    cfg = _cfg(PLUMMER, "resolution=1024", f"t_end={2 * t_cr}", "n_snapshots=4")
    r = run(cfg)
    E = r.diagnostics["total_energy"].values
    # the KDK leapfrog with eta = 0.025 conserved 1.4e-4 at 2048 over 2 t_cr: the 0.1%
    assert np.max(np.abs(E / E[0] - 1)) < 1e-3
    # the radii's noise at 1024 particles is 4.0, 2.8, 5.2% (RADII_NOISE / sqrt(n)); the 12
    # values (4 snapshots x 3 radii) each within 4 sigma (the largest measured: 3.0 sigma).
    # A sphere out of equilibrium (speeds off by 10%) moves the 50% radius by ~20% in a
    # crossing time
    drift = plummer_drift(r.snapshots, cfg)
    assert np.all(np.abs(drift) < 4 * RADII_NOISE / math.sqrt(cfg.resolution)), drift


def _prm() -> SPHParams:
    return SPHParams(dim=3, box=(2.0, 2.0, 2.0), periodic=False)


def test_plummer_restart_continues_bit_for_bit(tmp_path):
    """PartType1 with its gravitational state: a resumed run ends where a straight one does."""
    over = ("resolution=128", "t_end=0.6", "n_snapshots=2")
    straight = run(_cfg(PLUMMER, *over), tmp_path / "a")
    run(_cfg(PLUMMER, *over), tmp_path / "b")
    (tmp_path / "b" / "snapshot_001.hdf5").unlink()
    resumed = run(_cfg(PLUMMER, *over), tmp_path / "b", resume=True)
    np.testing.assert_array_equal(straight.dark_matter.pos, resumed.dark_matter.pos)
    np.testing.assert_array_equal(straight.dark_matter.vel, resumed.dark_matter.vel)
    snap = read_snapshot(tmp_path / "a" / "snapshot_001.hdf5")
    assert snap["dark_matter"]["Masses"].size == 128
    assert "Potential" in snap["dark_matter"]


# -- Evrard collapse ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def evrard_small():
    """912 gas particles to t = 0.5 with global and with individual steps."""
    over = ("resolution=12", "t_end=0.5", "n_snapshots=1")
    return {
        ts: run(_cfg(EVRARD, *over, f"scheme.time_steps={ts}")) for ts in ("global", "individual")
    }


def test_evrard_small_conserves_energy_and_collapses(evrard_small):
    d = evrard_small["global"].diagnostics
    E, W, U, K = (
        d[k].values
        for k in ("total_energy", "potential_energy", "thermal_energy", "kinetic_energy")
    )
    # measured 1.2e-4 at 912 particles; the 1% holds for the whole collapse (slow)
    assert np.max(np.abs(E - E[0])) < 2e-3 * abs(E[0])
    # softened W0 of rho ~ 1/r is -2/3 G M^2 / R, less the softening's and the lattice's
    # share at 912 particles (-0.655 measured): within 5%
    assert W[0] == pytest.approx(-2.0 / 3.0, rel=0.05)
    assert U[0] == pytest.approx(0.05, rel=1e-12)
    # by t = 0.5 the inner shells (free-fall time pi/2 sqrt(r0/2) < 0.5 for r0 < 0.2) have
    # fallen in and shocked: kinetic and thermal energy grow as the potential deepens
    assert K[-1] > 0.05 and U[-1] > 0.06 and W[-1] < W[0] - 0.1


def test_evrard_individual_and_global_steps_agree(evrard_small):
    g, i = (evrard_small[k].diagnostics.isel(time=-1) for k in ("global", "individual"))
    # each conserves energy to ~1e-4 of |E|; the two step sequences differ by second-order
    # errors of that size: 0.5% of each energy is a tenfold margin
    for k in ("kinetic_energy", "thermal_energy", "potential_energy", "total_energy"):
        assert float(i[k]) == pytest.approx(float(g[k]), rel=5e-3), k
    ig = evrard_small["individual"].diagnostics["particle_updates"].values.sum()
    gg = evrard_small["global"].diagnostics["particle_updates"].values.sum()
    assert ig < gg  # individual steps updated fewer particles


def test_evrard_restart_with_gravity_is_bit_for_bit(tmp_path):
    over = ("resolution=8", "t_end=0.2", "n_snapshots=2")
    straight = run(_cfg(EVRARD, *over), tmp_path / "a")
    run(_cfg(EVRARD, *over), tmp_path / "b")
    (tmp_path / "b" / "snapshot_001.hdf5").unlink()
    resumed = run(_cfg(EVRARD, *over), tmp_path / "b", resume=True)
    np.testing.assert_array_equal(straight.particles.pos, resumed.particles.pos)
    np.testing.assert_array_equal(straight.particles.thermal, resumed.particles.thermal)
    np.testing.assert_array_equal(
        straight.diagnostics["potential_energy"].values,
        resumed.diagnostics["potential_energy"].values,
    )


def test_sph_compare_evrard_plots_energies_and_profiles_beside_another_resolution(tmp_path):
    import json

    from click.testing import CliRunner

    from hydrotools.cli import main

    for res in (8, 10):
        run(_cfg(EVRARD, f"resolution={res}", "t_end=0.4", "n_snapshots=2"), tmp_path / f"r{res}")
    png = tmp_path / "evrard.png"
    args = ["sph", "compare", str(tmp_path / "r10" / "snapshot_001.hdf5"), "--problem", "evrard"]
    against = ["--against", str(tmp_path / "r8" / "snapshot_001.hdf5")]
    res = CliRunner().invoke(main, [*args, *against, "-o", str(png), "--json"])
    assert res.exit_code == 0, res.output
    figures = json.loads(res.stdout)
    assert figures["time"] == pytest.approx(0.4)
    assert figures["n_particles"] > figures["reference_n_particles"]
    # both runs conserve energy to ~1e-4 by t = 0.4 (see above); their binned profiles differ
    # by resolution only: mean |log10 ratio| well below 0.3 (a factor of 2)
    assert figures["energy_error"] < 2e-3 and figures["reference_energy_error"] < 2e-3
    assert 0 < figures["profile_difference_rho"] < 0.3
    assert png.stat().st_size > 10_000
    # the reference must be at the same time
    bad = CliRunner().invoke(main, [*args, "--against", str(tmp_path / "r8" / "snapshot_000.hdf5")])
    assert bad.exit_code == 2 and "t = 0.2" in bad.output


def test_gravity_stacks_gas_dark_matter_and_stars_into_one_source_set():
    """Forces of a mixed set through the coupling equal the direct sum of the stacked set
    (softening per type), the external field added, for a subset of targets per set."""
    from hydrotools.gravity import accelerations
    from hydrotools.sph.subgrid import Stars

    rng = np.random.default_rng(11)
    prm = _prm()
    p = ics.evrard(6, prm)
    dm = Collisionless(
        1.0 + rng.normal(size=(40, 3)), np.zeros((40, 3)), np.full(40, 0.01), np.arange(40)
    )
    stars = Stars()
    stars.add(1.0 + rng.normal(size=(5, 3)), np.zeros((5, 3)), np.full(5, 0.02), np.arange(5), 0.0)
    cfg = GravityConfig(
        enabled=True,
        G=2.0,
        softening=Softening(gas=0.03, dark_matter=0.05, stars=0.01),
        solver=dataclasses.replace(GravityConfig().solver, method="direct"),
        external=ExternalPotential(kind="hernquist", mass=3.0, scale_radius=0.4),
    )
    grav = Gravity(cfg, UnitSystem(1.0, 1.0, 1.0), prm, {"dark_matter": dm, "stars": stars})
    compute_forces(p, prm)
    hydro = p.acc.copy()
    picks = [np.array([0, 3, 7]), np.array([1, 39]), np.array([4])]
    grav.forces(p, picks[0], picks[1:])
    sets = [p, dm, stars]
    pos = np.concatenate([s.pos for s in sets])
    mass = np.concatenate([s.mass for s in sets])
    eps = np.concatenate([np.full(s.n, e) for s, e in zip(sets, (0.03, 0.05, 0.01), strict=True)])
    offsets = np.cumsum([0, p.n, dm.n])
    ref = accelerations(pos, mass, eps, G=2.0, method="direct")
    ext_a, ext_p = np.empty((pos.shape[0], 3)), np.empty(pos.shape[0])
    external_field(pos, np.ones(3), KINDS["hernquist"], 3.0, 0.4, 0.0, 2.0, ext_a, ext_p)
    got = [p.acc[picks[0]] - hydro[picks[0]], dm.acc[picks[1]], stars.acc[picks[2]]]
    for s, t, o, a in zip(sets, picks, offsets, got, strict=True):
        # the same kernel summed in the same order over the same pairs: round-off
        np.testing.assert_allclose(a, ref.acc[o + t] + ext_a[o + t], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(s.extra["potential"][t], ref.pot[o + t], rtol=1e-12)
        np.testing.assert_allclose(s.extra["external_potential"][t], ext_p[o + t], rtol=1e-12)
    np.testing.assert_array_equal(dm.acc[0], 0.0)  # not a target: untouched
