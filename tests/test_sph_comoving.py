"""Comoving SPH + gravity (issue 15): the Zel'dovich pancake against its analytic solution,
cosmological snapshots and diagnostics, resume, and the config's refusals.

Cost: one 2 x 8^3 pancake from z = 100 to z = 2 (~90 steps, ~10 s on 2 loaded cores after
the numba cache is warm), its resume (half of it again) and yt's load of a snapshot; the
2 x 32^3 version is ``@pytest.mark.slow``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil

import h5py
import numpy as np
import pytest
import xarray as xr

from hydrotools.config import load_config
from hydrotools.cosmology import ics as cosmo_ics
from hydrotools.cosmology.background import Background
from hydrotools.cosmology.ics import CosmoICs
from hydrotools.errors import ConfigError, InputError
from hydrotools.io import read_snapshot
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.ics import zeldovich_solution
from hydrotools.sph.simulation import run, snapshot_times

CONFIG = "configs/cosmo/zeldovich.yaml"
A_CAUSTIC = 0.5  # z_c = 1


def hubble0(cfg: SPHRunConfig) -> float:
    """H0 in the run's internal units (0.1 up to the kpc of GADGET's unit length)."""
    return Background(cfg.cosmology, cfg.units.system()).H0


def pancake_config(n: int, *extra: str) -> SPHRunConfig:
    """The shipped pancake at n^3 per species, to z = 2 (a = 1/3, before the caustic)."""
    over = [
        f"resolution={n}",
        f"gravity.solver.mesh={2 * n}",
        "cosmology.z_end=2.0",
        "output_redshifts=[]",
        *extra,
    ]
    return load_config(SPHRunConfig, CONFIG, over)


def errors_against_theory(snap: dict, H0: float) -> dict[str, float]:
    """Per species: the largest position error / L, the L1 velocity error over the
    velocity amplitude, and (gas) the L1 density error, against the Zel'dovich solution at
    the snapshot's a. The Lagrangian x of a particle follows from its ID (lattice order)."""
    a = snap["time"]
    L = float(snap["box"][0])
    hubble = H0 * a**-1.5  # Einstein-de Sitter
    n = round(len(snap["gas"]["Masses"]) ** (1 / 3))
    out = {}
    for name, first_id in (("gas", 1), ("dark_matter", n**3 + 1)):
        g = snap[name]
        i = (g["ParticleIDs"].astype(np.int64) - first_id) // (n * n)
        q = (i + 0.5) * L / n
        x, w, rho = zeldovich_solution(q, a, A_CAUSTIC, L, hubble)
        dx = (g["Coordinates"][:, 0] - x % L + 0.5 * L) % L - 0.5 * L
        amp = a**1.5 * H0 / (A_CAUSTIC * 2 * math.pi / L)  # |w| max; GADGET's u = w / a^1.5
        u_theory = w / a**1.5
        out[f"{name}_x"] = float(np.abs(dx).max() / L)
        out[f"{name}_v"] = float(np.mean(np.abs(g["Velocities"][:, 0] - u_theory)) * a**1.5 / amp)
        out[f"{name}_v_transverse"] = float(np.abs(g["Velocities"][:, 1:]).max() * a**1.5 / amp)
        if name == "gas":
            ratio = g["Density"] / (g["Masses"].sum() / L**3)
            out["gas_rho"] = float(np.mean(np.abs(ratio - rho)) / np.mean(rho))
        else:  # the DM density from the spacing of its planes (1-D mapping, exact per plane)
            xs = np.sort(np.unique(np.round(g["Coordinates"][:, 0], 6)))
            gaps = np.diff(np.concatenate([xs, [xs[0] + L]]))
            q_mid = (np.arange(n) + 1.0) * L / n  # between planes i and i+1
            _, _, rho_mid = zeldovich_solution(q_mid, a, A_CAUSTIC, L, hubble)
            order = np.argsort((xs - x.min()) % L)  # planes in Lagrangian order
            rho_planes = (L / n) / gaps[order]
            out["dark_matter_rho"] = float(np.mean(np.abs(np.sort(rho_planes) - np.sort(rho_mid))))
    return out


# the pancake fixture (2 x 8^3, z = 100 -> 2, global steps) is tests/conftest.py's, shared
# with test_sph_comoving_bins


def test_pancake_follows_zeldovich(pancake):
    cfg, out, _ = pancake
    snap = read_snapshot(out / "snapshot_001.hdf5")
    assert snap["time"] == pytest.approx(1.0 / 3.0, rel=1e-12)
    err = errors_against_theory(snap, hubble0(cfg))
    # transverse velocities vanish by the lattice's symmetry (theta = 0.3 keeps the tree
    # walk symmetric): round-off of the forces, 1e-12 of the amplitude
    assert err["gas_v_transverse"] < 1e-10 and err["dark_matter_v_transverse"] < 1e-10
    # positions: the displacement amplitude is L / (2 pi) (a / a_c) = 0.11 L at z = 2; the
    # TreePM force of an 8^3 lattice (mesh 16) is the sheet's to ~1-2% (measured at the
    # start), so positions to 1% of L
    assert err["gas_x"] < 0.01 and err["dark_matter_x"] < 0.01
    # velocities: the same force error, integrated: 5% of the amplitude at this
    # resolution (the 32^3 version below is held to the 1%)
    assert err["gas_v"] < 0.05 and err["dark_matter_v"] < 0.05
    # densities: the SPH estimate smooths the peak (rho / rho_mean = 3 at x = L/2) over H ~
    # 0.3 L at 8^3: L1 within 25%; the DM plane spacing is exact per plane (positions 1%)
    assert err["gas_rho"] < 0.25
    assert err["dark_matter_rho"] < 0.1


def test_cosmological_snapshot_and_diagnostics(pancake):
    cfg, out, _ = pancake
    path = out / "snapshot_000.hdf5"
    a = snapshot_times(cfg)[0]
    with h5py.File(path) as f:
        h, p = f["Header"].attrs, f["Parameters"].attrs
        assert h["Time"] == pytest.approx(a, rel=1e-14)
        assert h["Redshift"] == pytest.approx(1.0 / a - 1.0, rel=1e-12)
        assert int(p["ComovingIntegrationOn"]) == 1
        assert (h["Omega0"], h["OmegaLambda"], h["HubbleParam"]) == (1.0, 0.0, 0.7)
        assert p["OmegaBaryon"] == 0.15
        for ptype in ("PartType0", "PartType1"):
            v = f[ptype]["Velocities"]
            assert (v.attrs["a_scaling"], v.attrs["h_scaling"]) == (0.5, 0.0)
            c = f[ptype]["Coordinates"]
            assert (c.attrs["a_scaling"], c.attrs["h_scaling"]) == (1.0, -1.0)
            # GADGET's Velocities = w / a^1.5 of the canonical w stored beside them
            w = f[ptype]["canonical_velocity"][...]
            np.testing.assert_allclose(v[...], w / a**1.5, rtol=1e-14)
        d = f["PartType0"]["Density"].attrs
        assert (d["a_scaling"], d["h_scaling"]) == (-3.0, 2.0)
    ds = xr.open_dataset(out / "diagnostics.nc")
    assert ds["time"].attrs["long_name"] == "scale factor" and ds["time"].attrs["units"] == "1"
    np.testing.assert_allclose(ds["redshift"], 1.0 / ds["time"] - 1.0, rtol=1e-12)
    # cosmic time of Einstein-de Sitter: t = 2 a^1.5 / (3 H0)
    H0 = hubble0(cfg)
    np.testing.assert_allclose(ds["cosmic_time"], 2.0 * ds["time"] ** 1.5 / (3 * H0), rtol=1e-12)
    # the steps' cosmic times add up to the age difference (1e-10: Background's tables)
    total = float(ds["dt"].sum())
    assert total == pytest.approx(2.0 * (1 / 27**0.5 - (1 / 101) ** 1.5) / (3 * H0), rel=1e-9)
    assert int(ds.attrs["ComovingIntegrationOn"]) == 1
    assert ds.attrs["HubbleParam"] == 0.7


LATTICE_BOX = 10_000.0  # comoving kpc/h


def lattice_ics(n: int, cfg: SPHRunConfig, box: float = LATTICE_BOX) -> CosmoICs:
    """Unperturbed gas and dark matter n^3 lattices at rest (the DM offset by half a cell)
    at z_start of ``cfg``'s cosmology, as :func:`hydrotools.cosmology.ics.read_ic` gives an
    IC file: masses from Omega_b and Omega_m, gas at 100 K (u in (km/s)^2)."""
    bg = Background(cfg.cosmology, cfg.units.system())
    q = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5
    q *= box / n
    rho_crit = bg.critical_density()
    c = cfg.cosmology
    m_gas, m_dm = (o * rho_crit * box**3 / n**3 for o in (c.Omega_b, c.Omega_m - c.Omega_b))
    zeros = np.zeros((n**3, 3))
    ids = np.arange(1, n**3 + 1, dtype=np.uint64)
    gas = {
        "Coordinates": q,
        "Velocities": zeros,
        "Masses": np.full(n**3, m_gas),
        "ParticleIDs": ids,
        "InternalEnergy": np.full(n**3, 0.0124),  # 100 K, neutral: 1.5 kT / (1.22 m_p)
    }
    dm = {
        "Coordinates": (q + 0.5 * box / n) % box,
        "Velocities": zeros,
        "Masses": np.full(n**3, m_dm),
        "ParticleIDs": ids + n**3,
    }
    return CosmoICs(
        box, c.a_start, cfg.units.system(), gas, dm, c.h, c.Omega_m, c.Omega_Lambda, c.Omega_b
    )


def lattice_config(*extra: str) -> SPHRunConfig:
    over = [
        "problem=cosmo",
        "ic_file=lattice.hdf5",
        "resolution=8",
        f"box_size={LATTICE_BOX}",
        "cosmology.z_start=49.0",
        "cosmology.z_end=9.0",
        "cosmology.Omega_m=0.3089",
        "cosmology.Omega_Lambda=0.6911",
        "cosmology.Omega_b=0.0486",
        "cosmology.h=0.6774",
        "n_snapshots=2",
        "max_step_log_a=0.2",
        "output_redshifts=[]",
        "gravity.solver.mesh=16",
        *extra,
    ]
    return load_config(SPHRunConfig, CONFIG, over)


@pytest.fixture(scope="module")
def lattice_run(tmp_path_factory):
    """2 x 8^3 unperturbed lattices in Planck 2015 LCDM, z = 49 -> 9 (~9 steps)."""
    cfg = lattice_config()
    ics = lattice_ics(8, cfg)
    out = tmp_path_factory.mktemp("lattice")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cosmo_ics, "read_ic", lambda path: ics, raising=False)
        result = run(cfg, out)
    return cfg, ics, out, result


def test_uniform_lattice_stays_put(lattice_run):
    _, ics, out, result = lattice_run
    assert_lattice_kept(ics, out, result.diagnostics)


def assert_lattice_kept(ics: CosmoICs, out, ds: xr.Dataset) -> None:
    """The unperturbed lattices of ``ics`` run into folder ``out`` (diagnostics ``ds``) kept
    their sites, rest, entropy and a^-2 thermal energy."""
    snap = read_snapshot(out / "snapshot_001.hdf5")
    # forces vanish by the lattices' symmetry (to round-off, ~1e-15 of one particle's pull):
    # the particles stay on their lattice sites and at rest
    for group, ic in (("gas", ics.gas), ("dark_matter", ics.dark_matter)):
        order = np.argsort(snap[group]["ParticleIDs"])
        dx = snap[group]["Coordinates"][order] - ic["Coordinates"]
        assert np.abs(dx).max() < 1e-9 * LATTICE_BOX
        assert np.abs(snap[group]["canonical_velocity"]).max() < 1e-9
    # the Hubble flow recedes across every pair: no viscosity, the entropy is unchanged to
    # the last bit, and the physical temperature falls as a^-2 (u ~ (rho a^-3)^(2/3))
    first = read_snapshot(out / "snapshot_000.hdf5")["gas"]
    A0 = first["thermal_variable"][np.argsort(first["ParticleIDs"])]
    A = snap["gas"]["thermal_variable"][np.argsort(snap["gas"]["ParticleIDs"])]
    np.testing.assert_array_equal(A, A0)
    a = ds["time"].values
    np.testing.assert_allclose(
        ds["thermal_energy"] * a**2, ds["thermal_energy"][0] * a[0] ** 2, rtol=1e-12
    )


def test_yt_loads_cosmological(lattice_run):
    yt = pytest.importorskip("yt")
    _, _, out, _ = lattice_run
    path = out / "snapshot_000.hdf5"
    ds = yt.load(str(path))
    assert ds.cosmological_simulation
    with h5py.File(path) as f:
        z = f["Header"].attrs["Redshift"]
    assert ds.current_redshift == pytest.approx(z, rel=1e-10)
    assert ds.hubble_constant == pytest.approx(0.6774)


@pytest.mark.parametrize(
    ("ics_change", "named"),
    [({"box": 5000.0}, "box_size"), ({"a": 0.1}, "z_start"), ({"Omega_m": 0.3}, "Omega_m")],
)
def test_ic_file_must_match_the_config(monkeypatch, ics_change, named):
    cfg = lattice_config()
    ics = dataclasses.replace(lattice_ics(8, cfg), **ics_change)
    monkeypatch.setattr(cosmo_ics, "read_ic", lambda path: ics, raising=False)
    with pytest.raises(InputError, match=named):
        run(cfg)


def test_ic_particle_counts_must_match(monkeypatch):
    cfg = lattice_config("resolution=6")
    ics = lattice_ics(8, lattice_config())
    monkeypatch.setattr(cosmo_ics, "read_ic", lambda path: ics, raising=False)
    with pytest.raises(InputError, match="resolution 6"):
        run(cfg)


def test_resume_reaches_the_same_state(pancake, tmp_path):
    cfg, out, _ = pancake
    shutil.copy(out / "snapshot_000.hdf5", tmp_path / "snapshot_000.hdf5")
    shutil.copy(out / "diagnostics.nc", tmp_path / "diagnostics.nc")
    run(cfg, tmp_path, resume=True)
    a, b = read_snapshot(out / "snapshot_001.hdf5"), read_snapshot(tmp_path / "snapshot_001.hdf5")
    keys = {
        "gas": ("Coordinates", "canonical_velocity", "Density", "thermal_variable", "Acceleration"),
        "dark_matter": ("Coordinates", "canonical_velocity", "Acceleration"),
    }
    for group, names in keys.items():
        for key in names:
            np.testing.assert_array_equal(a[group][key], b[group][key], err_msg=f"{group} {key}")


def test_snapshot_times_evenly_in_log_a():
    cfg = pancake_config(8, "n_snapshots=4")
    t = snapshot_times(cfg)
    np.testing.assert_allclose(np.diff(np.log(t)), math.log(101 / 3) / 4, rtol=1e-12)
    assert t[-1] == 1.0 / 3.0
    cfg = pancake_config(8, "output_redshifts=[10.0, 5.0]")
    np.testing.assert_allclose(snapshot_times(cfg), [1 / 11, 1 / 6, 1 / 3], rtol=1e-15)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        (["cosmology.Omega_m=0.3", "cosmology.Omega_Lambda=0.7"], "cosmology.Omega_m"),
        (["cosmology.enabled=false"], "cosmology.enabled"),
        (["problem=sod", "dim=1", "gravity.enabled=false"], "cosmology.enabled"),
        (["problem=cosmo"], "ic_file"),
        (["scheme.formulation=energy"], "scheme.formulation"),
        (["output_redshifts=[200.0]"], "output_redshifts[0]"),
        (["zeldovich.z_caustic=150.0"], "zeldovich.z_caustic"),
    ],
)
def test_refusals(override, key):
    with pytest.raises(ConfigError) as err:
        load_config(SPHRunConfig, CONFIG, override)
    assert err.value.path == key


@pytest.mark.slow
def test_pancake_32_velocity_within_one_percent():
    """The issue's criterion: 2 x 32^3, L1 of the velocity below 1% of its amplitude at z =
    2 (~180 steps of 0.02 in ln a; minutes)."""
    cfg = pancake_config(32, "n_snapshots=1")
    result = run(cfg)
    err = errors_against_theory(result.snapshots[-1], hubble0(cfg))
    assert err["gas_v"] < 0.01 and err["dark_matter_v"] < 0.01
    assert err["gas_x"] < 0.002 and err["dark_matter_x"] < 0.002


def test_sph_compare_zeldovich_matches_the_tests_own_theory(pancake, tmp_path):
    """``sph compare --problem zeldovich`` (diagnostics.compare_zeldovich) gives the figures
    this file's own evaluation of Zel'dovich (1970) gives, to round-off, and no crossed
    shells before the caustic; its plot is written."""
    from click.testing import CliRunner

    from hydrotools.cli import main
    from hydrotools.sph.diagnostics import compare_zeldovich

    cfg, out, _ = pancake
    snap = read_snapshot(out / "snapshot_001.hdf5")
    result = compare_zeldovich(snap)
    err = errors_against_theory(snap, hubble0(cfg))
    for name in ("gas", "dark_matter"):
        assert result[f"{name}_v_L1"] == pytest.approx(err[f"{name}_v"], rel=1e-12)
        assert result[f"{name}_x_error"] == pytest.approx(err[f"{name}_x"], rel=1e-12)
        assert result[f"{name}_crossed_planes"] == 0.0
    assert result["gas_rho_L1"] == pytest.approx(err["gas_rho"], rel=1e-12)
    png = tmp_path / "pancake.png"
    r = CliRunner().invoke(
        main, ["sph", "compare", str(out / "snapshot_001.hdf5"), "--json", "--png", str(png)]
    )
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["gas_v_L1"] == pytest.approx(err["gas_v"], rel=1e-12)
    assert png.stat().st_size > 0
