"""Subgrid physics in SPH boxes, each coupling held to the stand-alone model it came from.

The CI boxes are 6^3 particles (the configs/sph/*_box.yaml use 12^3-16^3): the subgrid
physics acts per particle, so the box size changes only the Poisson noise of star formation,
which the tolerances below are stated in.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from hydrotools.config import build
from hydrotools.constants import M_PROTON
from hydrotools.cooling import CoolingModel, uvb_from_name
from hydrotools.cooling.tables import CoolingTableLookup, build_table, log_grid
from hydrotools.errors import ConfigError, DataFileError, InputError
from hydrotools.io import read_snapshot
from hydrotools.io.datasets import open_dataset, write_dataset
from hydrotools.sph.boxes import box_checks
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.particles import DECOUPLED_UNTIL
from hydrotools.sph.simulation import gas_particle_mass, initial_conditions, run, scheme_params
from hydrotools.sph.step import compute_forces
from hydrotools.sph.subgrid import Stars, Subgrid

COOLING_BOX = {
    "problem": "box",
    "dim": 3,
    "resolution": 6,
    "box_size": 1.0,
    "box_nH": 0.1,
    "box_T": 1e6,
    "t_end": 0.03,
    "n_snapshots": 1,
    "physics": {"cooling": "direct", "cooling_time_step": 0.01},
}
SF_BOX = {
    "problem": "box",
    "dim": 3,
    "resolution": 6,
    "box_size": 1.0,
    "box_nH": 1.3,
    "box_T": 1e5,
    "t_end": 0.1,
    "n_snapshots": 2,
    "physics": {"cooling": "direct", "star_formation": "sh03"},
}


def _merge(base: dict, **changes) -> dict:
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in base.items()}
    for key, value in changes.items():
        if key == "physics":
            out["physics"].update(value)
        else:
            out[key] = value
    return out


def _run(tmp_path, name, spec):
    cfg = build(SPHRunConfig, spec)
    out = tmp_path / name
    run(cfg, out)
    return cfg, out, open_dataset(out / "diagnostics.nc")


def _table(tmp_path, uvb: str, z: float, X: float = 0.76):
    nH = log_grid(1e-6, 1e2, 0.1, "n_H", "cm^-3")
    T = log_grid(10.0, 1e9, 0.01, "T", "K")
    path = tmp_path / f"table_{uvb}_{X}.nc"
    write_dataset(build_table(X, uvb_from_name(uvb), [z], nH, T), path, parameters={})
    return path


def test_cooling_box_follows_cooling_evolve(tmp_path):
    """Mean T of the box against `cooling evolve` of the same gas. Both take backward-Euler
    steps of at most 1% of the cooling time, so they differ only by where the steps fall: an
    O(1%) of one step in time, far below 1% in T except on the drop through the H peak,
    where the crossing times are compared instead (1%). Energy: the cooling removes
    exactly what radiated_energy counts (round-off)."""
    _, _, ds = _run(tmp_path, "cool", COOLING_BOX)
    c = box_checks(ds)
    assert c["max_T_error_smooth"] < 0.01, c
    assert c["max_crossing_time_error"] < 0.01, c
    assert abs(c["final_T_error"]) < 0.01, c
    assert c["energy_plus_radiated_drift"] < 1e-12, c
    assert ds["mean_temperature"].attrs["units"] == "K"
    assert ds["radiated_energy"].attrs["units"].endswith("erg")


def test_cooling_box_table_path_agrees_with_direct(tmp_path):
    """The table path (Lambda_net and x_e interpolated, 0.1 dex x 0.01 dex) against the
    direct path: 1% in the crossing times and the final temperature (the lookup is good to
    0.5% in Lambda, test_evolve)."""
    table = _table(tmp_path, "none", 0.0)
    spec = _merge(COOLING_BOX, physics={"cooling": "table", "cooling_table": str(table)})
    _, _, ds = _run(tmp_path, "table", spec)
    c = box_checks(ds)
    assert c["max_crossing_time_error"] < 0.01, c
    assert abs(c["final_T_error"]) < 0.01, c
    assert c["max_T_error_smooth"] < 0.01, c


@pytest.mark.parametrize("cooling", ["direct", "table"])
def test_uvb_box_settles_at_the_photoheating_equilibrium(tmp_path, cooling):
    """Gas at n_H = 1e-4 under the Katz96 background at z = 3 ends at the temperature where
    the net cooling of the rates in use vanishes. Steps of ~1 Gyr are thousands of cooling
    times, where the backward-Euler step lands on the root (test_evolve: 1e-5); 0.5% allows
    the SPH density of the lattice (0.3% off the nominal n_H, so T_eq moves ~0.1%)."""
    table = _table(tmp_path, "katz96", 3.0)
    spec = _merge(
        COOLING_BOX,
        box_size=300.0,
        box_nH=1e-4,
        box_T=1e4,
        t_end=6.0,
        physics={
            "cooling": cooling,
            "cooling_table": str(table),
            "cooling_time_step": 0.0,
            "gas": {"uvb": "katz96", "redshift": 3.0},
        },
    )
    _, _, ds = _run(tmp_path, cooling, spec)
    nH = float(ds["mean_nH"][-1])
    if cooling == "direct":
        model = CoolingModel(0.76, uvb_from_name("katz96"), 3.0)
        T_eq = brentq(lambda T: float(model.net_cooling(nH, T)), 1e4, 1e5, xtol=1e-3)
    else:
        lk = CoolingTableLookup(open_dataset(table), 3.0)
        T_eq = brentq(lambda T: float(lk.net_cooling(nH, T)), 1e4, 1e5, xtol=1e-3)
    T = float(ds["mean_temperature"][-1])
    assert T == pytest.approx(T_eq, rel=5e-3), (T, T_eq)
    assert 2e4 < T_eq < 6e4  # Katz96 at z = 3, n_H = 1e-4: ~3.6e4 K (issue 2)


@pytest.mark.parametrize("chemistry", ["equilibrium", "non_equilibrium"])
def test_sf_box_forms_stars_at_the_sh03_rate(tmp_path, chemistry):
    """Stellar mass against the running integral of the SH03 rate of the box's gas, within
    3 sigma of the Poisson scatter of the star particle count; pressures on P_eff(rho) of
    `hydrotools sfr eos` to 1% (the particles relax to u_eff on tau ~ 2 Myr, 50 x shorter
    than the run); mass and momentum (gas + stars) conserved to round-off. With
    non-equilibrium chemistry the same (multiphase gas keeps its species), and the species
    written still sum to the H and He totals."""
    cfg, out, ds = _run(tmp_path, "sf", _merge(SF_BOX, physics={"chemistry": chemistry}))
    c = box_checks(ds)
    assert c["expected_star_particles"] > 30  # enough events for the 3-sigma statement
    assert abs(c["stellar_mass_sigma"]) < 3.0, c
    mass = ds["mass"].values
    assert np.max(np.abs(mass / mass[0] - 1)) < 1e-12
    snap = read_snapshot(out / "snapshot_001.hdf5")
    gas, stars = snap["gas"], snap["stars"]
    scale = np.sum(gas["Masses"] * np.abs(gas["Velocities"][:, 0]))
    assert scale > 0
    for ax in "xyz":
        assert abs(float(ds[f"momentum_{ax}"][-1])) < 1e-12 * scale
    assert len(stars["Masses"]) == c["star_particles"]
    assert set(stars) >= {"Coordinates", "Velocities", "Masses", "ParticleIDs"}
    assert np.all(stars["StellarFormationTime"] > 0)
    ids = np.concatenate([gas["ParticleIDs"], stars["ParticleIDs"]])
    assert len(np.unique(ids)) == len(ids)
    units = cfg.units.system()
    sub = Subgrid(cfg.physics, units, gas_particle_mass(cfg))
    rho = gas["Density"] * units.density
    P_eff = sub.sh03.evaluate(rho)["P_eff"]
    P = gas["Pressure"] * units.mass / (units.length * units.time**2)
    assert np.allclose(P, P_eff, rtol=1e-2), np.max(np.abs(P / P_eff - 1))
    assert np.all(gas["StarFormationRate"] > 0)
    if chemistry == "non_equilibrium":
        xH = gas["NeutralHydrogenAbundance"] + gas["IonizedHydrogenAbundance"]
        np.testing.assert_allclose(xH, 1.0, rtol=1e-14)
        he = gas["NeutralHeliumAbundance"] + gas["HeliumIIAbundance"] + gas["HeliumIIIAbundance"]
        np.testing.assert_allclose(he, (1 - 0.76) / (4 * 0.76), rtol=1e-14)


@pytest.mark.parametrize("steps", ["global", "individual"])
def test_resume_with_stars_reaches_the_same_state(tmp_path, steps):
    """Star formation draws its random numbers from (seed, time, stream), and outputs end
    intervals where every particle is synchronised (individual steps too), so a resumed run
    forms the same stars as the uninterrupted one (1e-12, as the hydro resume test)."""
    spec = _merge(SF_BOX, t_end=0.04)
    spec["scheme"] = {"time_steps": steps}
    cfg = build(SPHRunConfig, spec)
    run(cfg, tmp_path / "full")
    run(cfg, tmp_path / "part")
    (tmp_path / "part" / "snapshot_001.hdf5").unlink()
    run(cfg, tmp_path / "part", resume=True)
    a = read_snapshot(tmp_path / "full" / "snapshot_001.hdf5")
    b = read_snapshot(tmp_path / "part" / "snapshot_001.hdf5")
    assert len(a["stars"]["Masses"]) > 0
    for group in ("gas", "stars"):
        for name in ("Coordinates", "Masses", "ParticleIDs"):
            np.testing.assert_allclose(b[group][name], a[group][name], rtol=1e-12, atol=0)


def test_wind_box_launches_eta_times_the_stellar_mass(tmp_path):
    """Launched wind mass / stellar mass = eta within 3 sigma (Poisson on both counts). The
    fast winds shorten the steps, so the CI box forms stars 4x faster (t0* = 0.5 Gyr; the
    threshold moves up with 1/t0*, hence n_H = 5.5, ~10 rho_th)."""
    spec = _merge(
        SF_BOX,
        box_nH=5.5,
        t_end=0.015,
        physics={"winds": True, "sh03": {"t0_star": 0.5e9}},
    )
    _, _, ds = _run(tmp_path, "wind", spec)
    c = box_checks(ds)
    # ~27 launches expected (eta x stellar mass / gas particle mass): enough for the ratio
    # test to mean something; the floor sits 3 sigma (Poisson) below that
    assert float(ds["n_wind_launches"][-1]) > 27 - 3 * 27**0.5
    assert abs(c["wind_ratio_sigma"]) < 3.0, c


def test_winds_leave_at_v_w_and_decouple():
    """A launched particle's velocity changes by exactly v_w (round-off); while decoupled it
    feels no hydrodynamic force and adds no mass to its neighbours' densities."""
    cfg = build(SPHRunConfig, _merge(SF_BOX, physics={"winds": True}))
    prm = scheme_params(cfg)
    p = initial_conditions(cfg, prm)
    compute_forces(p, prm)
    sub = Subgrid(cfg.physics, cfg.units.system(), gas_particle_mass(cfg))
    v0 = p.vel.copy() + 1.0  # a uniform bulk velocity: kicks are relative to the gas
    p.vel = v0.copy()
    ids0 = p.ids.copy()
    stars = Stars()
    launched = 0
    for k in range(40):
        p.time = 0.01 * (k + 1)
        before = dict(zip(p.ids.tolist(), p.vel.copy(), strict=True))
        rep, _ = sub.apply(p, stars, prm, 0.01, 10**6 + 100 * k)
        if rep.n_winds:
            new = p.extra[DECOUPLED_UNTIL] > p.time
            for i in np.nonzero(new & (p.extra[DECOUPLED_UNTIL] > p.time + 0.009))[0]:
                dv = np.linalg.norm(p.vel[i] - before[int(p.ids[i])])
                assert dv == pytest.approx(sub.v_wind, rel=1e-12)
                launched += 1
            break
    assert launched > 0
    assert sub.v_wind * cfg.units.velocity / 1e5 == pytest.approx(241.8, rel=1e-3)  # issue 3
    dec = p.decoupled()
    compute_forces(p, prm)
    assert np.all(p.acc[dec] == 0.0) and np.all(p.dthermal[dec] == 0.0)
    rho_with = p.rho.copy()
    p.extra[DECOUPLED_UNTIL][:] = -np.inf
    compute_forces(p, prm)
    assert np.all(rho_with[~dec] <= p.rho[~dec] * (1 + 1e-12))  # winds no longer missing
    assert np.any(rho_with[~dec] < p.rho[~dec] * (1 - 1e-6))
    assert set(p.ids) <= set(ids0)


def test_katz96_box_follows_c_star_rho_over_t_g(tmp_path):
    """Katz96: stellar mass against the integrated c* rho / t_g within 3 sigma, and the rate
    of the first step against the analytic c* M_gas / t_dyn, t_dyn = (4 pi G rho)^(-1/2)
    (the cold gas cools in << t_dyn, so t_g = t_dyn): 1% (the SPH density of the lattice is
    0.3% off the nominal one, and t_dyn goes as rho^(-1/2))."""
    from hydrotools.constants import G_NEWTON

    spec = _merge(
        SF_BOX,
        box_size=4.0,
        box_nH=1.0,
        box_T=1e4,
        t_end=0.02,
        physics={"star_formation": "katz96", "katz96": {"convergent_flow": False}},
    )
    cfg, _, ds = _run(tmp_path, "katz", spec)
    c = box_checks(ds)
    assert c["expected_star_particles"] > 30
    assert abs(c["stellar_mass_sigma"]) < 3.0, c
    units = cfg.units.system()
    rho = 1.0 * M_PROTON / 0.76
    t_dyn = 1.0 / np.sqrt(4 * np.pi * G_NEWTON * rho)
    M_gas = float(ds["mass"][0]) * units.mass
    sfr1 = float(ds["sfr"][1]) * units.mass / units.time
    assert sfr1 == pytest.approx(0.1 * M_gas / t_dyn, rel=1e-2)
    assert float(ds["feedback_energy"][-1]) > 0


def test_bad_physics_input(tmp_path):
    """A table of another X or UV background, gas off the table, bad units: named errors."""
    table = _table(tmp_path, "none", 0.0, X=0.75)
    spec = _merge(COOLING_BOX, physics={"cooling": "table", "cooling_table": str(table)})
    cfg = build(SPHRunConfig, spec)
    with pytest.raises(DataFileError, match="X = 0.75"):
        Subgrid(cfg.physics, cfg.units.system(), 1.0)
    table = _table(tmp_path, "none", 0.0)
    spec = _merge(spec, physics={"cooling_table": str(table), "gas": {"uvb": "treecool"}})
    cfg = build(SPHRunConfig, spec)
    with pytest.raises(DataFileError, match="UV background"):
        Subgrid(cfg.physics, cfg.units.system(), 1.0)
    # a table that stops below the box's density: an error naming n_H, or clamped and counted
    nH = log_grid(1e-6, 1e-2, 0.1, "n_H", "cm^-3")
    T = log_grid(10.0, 1e9, 0.01, "T", "K")
    short = tmp_path / "short.nc"
    write_dataset(build_table(0.76, uvb_from_name("none"), [0.0], nH, T), short, parameters={})
    spec = _merge(
        COOLING_BOX, t_end=0.001, physics={"cooling": "table", "cooling_table": str(short)}
    )
    with pytest.raises(InputError, match="n_H = 0.1"):
        _run(tmp_path, "off", spec)
    spec = _merge(spec, physics={"off_table": "clamp"})
    with pytest.warns(UserWarning, match="clamped"):
        _, _, ds = _run(tmp_path, "clamp", spec)
    assert float(ds["n_off_table"][-1]) > 0
    with pytest.raises(ConfigError, match="units.length"):
        build(SPHRunConfig, _merge(COOLING_BOX, units={"length": 0.0}))
    with pytest.raises(ConfigError, match="winds"):
        build(SPHRunConfig, _merge(COOLING_BOX, physics={"winds": True}))
    with pytest.raises(ConfigError, match="star_formation"):
        build(SPHRunConfig, {"problem": "sod", "physics": {"star_formation": "sh03"}})
    with pytest.raises(InputError, match="does not exist"):
        Subgrid(
            build(
                SPHRunConfig,
                _merge(COOLING_BOX, physics={"cooling": "table", "cooling_table": "nope.nc"}),
            ).physics,
            cfg.units.system(),
            1.0,
        )
