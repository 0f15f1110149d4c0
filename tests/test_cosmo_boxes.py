"""Issue 15's cosmological boxes from their shipped configs, shrunk: the adiabatic box's gas
cools as (1+z)^2 before structure forms, and the dark-matter box's largest scales grow as
D(a)^2 while the whole box keeps the Layzer-Irvine equation. ICs from ``hydrotools ic cosmo``
(make_cosmo_ics), runs by the SPH engine, P(k) by ``hydrotools.post.power``. Cost: ~25 s
(2 x 8^3 to z = 25; 16^3 DM to z = 2 and 8^3 DM to z = 0, both in steps of <= 0.05 in
ln a), the 32^3 growth and the 16^3 and 32^3 Layzer-Irvine runs ``slow``.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydrotools.config import load_config
from hydrotools.cosmology.ics import CosmoICConfig, make_cosmo_ics, read_ic
from hydrotools.cosmology.linear import growth_factor
from hydrotools.io.writers.gadget_ic import write_ic
from hydrotools.post.power import power_spectrum
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import run


def _ics(tmp_path, name: str, resolution: int, box: float) -> str:
    cfg = load_config(
        CosmoICConfig,
        f"configs/cosmo/ics/{name}.yaml",
        [f"resolution={resolution}", f"box_size={box}"],
    )
    ics, _ = make_cosmo_ics(cfg)
    return str(write_ic(tmp_path / f"{name}_ics.hdf5", ics))


def _run(name: str, ic_file: str, resolution: int, box: float, *extra: str):
    cfg = load_config(
        SPHRunConfig,
        f"configs/cosmo/{name}.yaml",
        [
            f"ic_file={ic_file}",
            f"resolution={resolution}",
            f"box_size={box}",
            f"gravity.solver.mesh={2 * resolution}",
            *extra,
        ],
    )
    return cfg, run(cfg)


def _mean_specific_energy(snap: dict) -> float:
    """Mass-weighted physical u = A (rho a^-3)^(gamma-1) / (gamma-1) of the gas [internal]."""
    a, g = snap["time"], snap["gas"]
    rho_phys = np.asarray(g["Density"]) / a**3
    u = np.asarray(g["Entropy"]) * rho_phys ** (2.0 / 3.0) / (2.0 / 3.0)
    return float(np.average(u, weights=np.asarray(g["Masses"])))


def test_adiabatic_box_cools_as_one_plus_z_squared(tmp_path):
    """adiabatic.yaml shrunk to 2 x 8^3 in 2.5 Mpc/h (its particle masses: 1/8 of the
    volume, 1/64 of the particles ... the sfr16 masses), z = 49 -> 25: u a^2 constant.

    Adiabatic expansion alone keeps u a^2 (T (1+z)^-2) constant to round-off (the unperturbed
    lattices of test_sph_comoving: 1e-12); the growing modes add viscous heating in their
    converging flows, measured 0.18% by z = 35 and 0.53% by z = 25 at this resolution (and
    1.4% by z = 22 at 2 x 16^3, where smaller scales collapse earlier): 1% at z = 25 is the
    issue's bound "before structure forms"."""
    ic_file = _ics(tmp_path, "adiabatic", 8, 2500.0)
    ics = read_ic(ic_file)
    u0 = float(ics.gas["InternalEnergy"][0]) * ics.a**2
    _, result = _run("adiabatic", ic_file, 8, 2500.0, "cosmology.z_end=25", "n_snapshots=2")
    for snap in result.snapshots:
        ratio = _mean_specific_energy(snap) * snap["time"] ** 2 / u0
        assert abs(ratio - 1.0) < 0.01, (1.0 / snap["time"] - 1.0, ratio)
    # and it is not constant by construction: the last snapshot has heated a little
    assert _mean_specific_energy(result.snapshots[-1]) * result.snapshots[-1]["time"] ** 2 > u0


def _largest_scale_growth(tmp_path, n: int, *extra: str) -> tuple[float, float]:
    """P(k_f) of the DM at z = 2 over that of its ICs, and D(a)^2 over the same span
    (``extra``: more overrides of the run config)."""
    ic_file = _ics(tmp_path, "dmonly", n, 50000.0)
    ics = read_ic(ic_file)
    cfg, result = _run(
        "dmonly",
        ic_file,
        n,
        50000.0,
        "cosmology.z_end=2",
        "n_snapshots=1",
        f"gravity.softening.dark_matter={52.0 * 32 / n}",
        *extra,
    )
    snap = result.snapshots[-1]

    def p_fundamental(pos, mass):
        # no Poisson shot noise to subtract: the particles started on a lattice, whose
        # discreteness does not add white noise at k_f
        r = power_spectrum(
            pos, mass, ics.box, 2 * n, "tsc", interlace=True, subtract_shot_noise=False
        )
        return float(r["power"][0])

    dm = ics.dark_matter
    ratio = p_fundamental(snap["dark_matter"]["Coordinates"], snap["dark_matter"]["Masses"])
    ratio /= p_fundamental(dm["Coordinates"], dm["Masses"])
    D = growth_factor(cfg.cosmology, np.array([ics.a, snap["time"]]))
    return ratio, float((D[1] / D[0]) ** 2)


def test_dm_box_largest_scale_grows_as_D_squared(tmp_path):
    """dmonly.yaml shrunk to 16^3 in 50 Mpc/h, z = 49 -> 2: the power of the fundamental mode
    (k_f = 0.126 h/Mpc, the same 6 modes at both times, so no cosmic variance in the ratio)
    grows by D(2)^2 / D(49)^2 = 270. It is linear there (Delta^2 ~ 0.03 at z = 2: one-loop
    corrections of that order) and the PM force of the box-scale mode is exact to ~1e-3;
    measured 0.22% off with the shipped steps of <= 0.01 in ln a (311 steps; at 8^3, mesh
    16, 6% low: too coarse). Here steps of <= 0.05 (137 steps, the gravity step takes over
    below z ~ 4): 0.29% off, the leapfrog's O(dlna^2) error on the growing mode adding
    7e-4. The issue asks 5%; 3% leaves the one-loop term."""
    ratio, expected = _largest_scale_growth(tmp_path, 16, "max_step_log_a=0.05")
    # 3%: the one-loop term (~Delta^2 = 3%) bounds the deviation from linear growth; the
    # time stepping's 7e-4 and the force's 1e-3 are below it
    assert ratio == pytest.approx(expected, rel=0.03)


@pytest.mark.slow
def test_dm_box_32_largest_scale_grows_as_D_squared(tmp_path):
    """The shipped dmonly.yaml's 32^3, its steps of <= 0.01 in ln a (minutes)."""
    ratio, expected = _largest_scale_growth(tmp_path, 32)
    assert ratio == pytest.approx(expected, rel=0.03)


def cosmic_energy_residual(ds) -> np.ndarray:
    """The Layzer-Irvine (cosmic energy) equation of a comoving run's diagnostics ``ds``:
    d(K + W)/dt + H (2K + W) = 0 for the physical peculiar K and W, multiplied by a, is
    d[a (K + W)] = -K da (Peebles 1980, The Large-Scale Structure of the Universe, eq. 24.9),
    integrated by the trapezoid rule over the rows: a (K + W) - a0 (K0 + W0) + int K da, per
    row (internal energy). In this form the lattice's own W (positive, constant comoving:
    a W fixed) cancels exactly, row by row, instead of through the quadrature: its W0 is 23x
    the structure's |W| at z = 0 at 8^3, and the trapezoid in ln a of the other form misses
    dlna^2 / 12 of it (0.5% of |W(z = 0)| at steps of 0.05)."""
    a = ds["time"].values
    K, W = ds["kinetic_energy"].values, ds["potential_energy"].values
    work = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(a) * (K[1:] + K[:-1]))])
    return a * (K + W) - a[0] * (K[0] + W[0]) + work


def _dm_box_to_z0(tmp_path, n: int, *extra: str):
    """dmonly.yaml shrunk to n^3 in 50 Mpc/h (softening 1/30 of the spacing, mesh 2n), run
    from z = 49 to 0: its diagnostics."""
    ic_file = _ics(tmp_path, "dmonly", n, 50000.0)
    _, result = _run(
        "dmonly",
        ic_file,
        n,
        50000.0,
        "n_snapshots=1",
        f"gravity.softening.dark_matter={52.0 * 32 / n}",
        *extra,
    )
    return result.diagnostics


def test_dm_box_keeps_the_layzer_irvine_equation(tmp_path):
    """dmonly.yaml shrunk to 8^3 in 50 Mpc/h, z = 49 -> 0 in steps of <= 0.05 in ln a (150
    steps; the shipped 0.01 is 400): the cosmic energy equation holds to 1% of a |W| at
    z = 0 (issue 15), where W < 0 is the structure's (the clustered box at z = 0).

    Measured 0.11% at the end, 0.24% at most over the run (0.26% / 0.35% with steps of
    0.01: the leapfrog's dlna^2 error is ~0.2%, of either sign). Part of what is left at
    small steps is the short-range potential's truncation at r_cut = 4.5 r_s (TreePM): the
    pair potential jumps by erfc(2.25) / r_cut there while the force has no such step, so W
    changes with no work done as pairs cross r_cut; at mesh 2n, r_cut = 2.81 spacings sits
    0.6% inside the lattice's shell of 12 neighbours at sqrt(8) spacings, which the growing
    displacements carry across it early on (the end's 0.26% is 0.04% with mesh 17, whose
    r_cut is 7% off any shell). It falls as n^-2 (the lattice's pair energies over the
    structure's W): 0.08% at 16^3, below."""
    ds = _dm_box_to_z0(tmp_path, 8, "max_step_log_a=0.05")
    a, W = ds["time"].values, ds["potential_energy"].values
    assert W[-1] < 0.0 and a[-1] == pytest.approx(1.0)
    residual = cosmic_energy_residual(ds)
    # 1%: the bound; the leapfrog (0.2%) and the r_cut truncation (0.3%) add to less
    assert np.abs(residual).max() < 0.01 * abs(a[-1] * W[-1])


@pytest.mark.slow
@pytest.mark.parametrize("n", [16, 32])
def test_dm_box_large_keeps_the_layzer_irvine_equation(tmp_path, n):
    """The same at 16^3 and at the shipped 32^3 (dmonly.yaml as it is), with the shipped
    steps of <= 0.01 in ln a (660 and 800 steps; ~4 and ~30 minutes on 2 loaded cores): both
    integrated forms of the equation, the one over ln a as test_sph_comoving_growth writes
    it (the lattice's W through the quadrature) included. Measured at most 0.09% and 0.22%
    at 16^3, 0.055% and 0.135% at 32^3 (the a d(K + W) form, then the ln a form)."""
    ds = _dm_box_to_z0(tmp_path, n)
    a, K, W = (ds[k].values for k in ("time", "kinetic_energy", "potential_energy"))
    assert np.abs(cosmic_energy_residual(ds)).max() < 0.01 * abs(a[-1] * W[-1])
    lna, f = np.log(a), 2 * K + W
    integral = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(lna) * (f[1:] + f[:-1]))])
    residual = (K + W) - (K[0] + W[0]) + integral
    # 1% of |W| at z = 0 (the issue's); the ln a form carries the early energy errors at
    # their physical (1/a larger) size, hence 0.22% against 0.09%
    assert np.abs(residual).max() < 0.01 * abs(W[-1])
