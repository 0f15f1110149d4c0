"""Exports to GADGET-4 and SWIFT: initial conditions read back by our readers, parameter files
parsed by the formats' own rules, the mapping tables and refusals, and SWIFT-format snapshots
opened by swiftsimio.

Cost: four small set-ups (Sedov 8^3, Sod 3-D on 32/16 lattices, the cooling and SF boxes at 6^3)
start once each (one density pass), one Sedov 8^3 run of two steps; about 10 s with a warm
numba cache.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import swiftsimio
import yaml
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.config import load_config
from hydrotools.export import gadget4, swift
from hydrotools.export.setup import start_state
from hydrotools.io import open_snapshot, read_snapshot
from hydrotools.sph.config import SPHRunConfig

CONFIGS = Path(__file__).parents[2] / "configs" / "sph"

#: The README's four set-ups, shrunk so that the tests start them in seconds.
SETUPS = {
    "sedov3d": ("sedov3d.yaml", ["resolution=8"]),
    "sod3d": ("sod3d.yaml", ["resolution=32", "cross_section=16", "glass_steps=0"]),
    "cooling_box": ("cooling_box.yaml", ["resolution=6"]),
    "sf_box": ("sf_box.yaml", ["resolution=6"]),
}

# -- GADGET-4's parameter file rules (src/io/parameters.cc, src/data/allvars.cc) --------------
#: The tags GADGET-4 registers in every build, with their types, as its documentation
#: (documentation/05_parameterfile.md) and allvars.cc list them.
G4_BASE = {
    **dict.fromkeys(
        ["InitCondFile", "OutputDir", "SnapshotFileBase", "OutputListFilename"], "string"
    ),
    **dict.fromkeys(
        [
            "OutputListOn",
            "MaxMemSize",
            "DesNumNgb",
            "ComovingIntegrationOn",
            "ICFormat",
            "SnapFormat",
            "NumFilesPerSnapshot",
            "MaxFilesWithConcurrentIO",
            "TypeOfOpeningCriterion",
        ],
        "int",
    ),
    **dict.fromkeys(
        [
            "Omega0",
            "OmegaBaryon",
            "OmegaLambda",
            "Hubble",
            "HubbleParam",
            "BoxSize",
            "TimeOfFirstSnapshot",
            "CpuTimeBetRestartFile",
            "TimeBetStatistics",
            "TimeBegin",
            "TimeMax",
            "TimeBetSnapshot",
            "UnitVelocity_in_cm_per_s",
            "UnitLength_in_cm",
            "UnitMass_in_g",
            "GravityConstantInternal",
            "ErrTolIntAccuracy",
            "ErrTolTheta",
            "ErrTolThetaMax",
            "ErrTolForceAcc",
            "MaxSizeTimestep",
            "MinSizeTimestep",
            "ArtBulkViscConst",
            "CourantFac",
            "TopNodeFactor",
            "ActivePartFracForNewDomainDecomp",
            "MaxNumNgbDeviation",
            "TimeLimitCPU",
            "InitGasTemp",
            "MinEgySpec",
        ],
        "double",
    ),
}
G4_COOLING = {"TreecoolFile": "string"}
G4_STARFORMATION = dict.fromkeys(
    [
        "CritOverDensity",
        "CritPhysDensity",
        "FactorSN",
        "FactorEVP",
        "TempSupernova",
        "TempClouds",
        "MaxSfrTimescale",
    ],
    "double",
)


def gadget4_expected_tags(config_sh: str) -> dict[str, str]:
    """The tags a GADGET-4 build with these Config.sh options registers."""
    opts = dict(
        [*line.split("="), ""][:2] for line in config_sh.split() if not line.startswith("#")
    )
    tags = dict(G4_BASE)
    for k in range(int(opts.get("NSOFTCLASSES", 1))):
        tags[f"SofteningComovingClass{k}"] = tags[f"SofteningMaxPhysClass{k}"] = "double"
    for t in range(int(opts.get("NTYPES", 6))):
        tags[f"SofteningClassOfPartType{t}"] = "int"
    if "COOLING" in opts:
        tags.update(G4_COOLING)
    if "STARFORMATION" in opts:
        tags.update(G4_STARFORMATION)
    return tags


def parse_gadget4_params(text: str, tags: dict[str, str]) -> dict[str, object]:
    """Parse param.txt as GADGET-4 does: whitespace-separated ``Tag value`` lines (more
    tokens ignored), lines with fewer than 2 tokens or a first token starting with % or #
    skipped; an unknown or repeated tag, a missing one or a value of the wrong type fails."""
    values: dict[str, object] = {}
    for line in text.splitlines():
        tokens = line.split()
        if len(tokens) < 2 or tokens[0][0] in "%#":
            continue
        tag, value = tokens[0], tokens[1]
        assert tag in tags, f"tag {tag} not allowed"
        assert tag not in values, f"tag {tag} multiply defined"
        kind = tags[tag]
        if kind == "int":
            assert re.fullmatch(r"[+-]?\d+", value), f"{tag} = {value} is not an integer"
            values[tag] = int(value)
        elif kind == "double":
            values[tag] = float(value)
        else:
            values[tag] = value
    missing = set(tags) - set(values)
    assert not missing, f"missing tags {sorted(missing)}"
    return values


# -- SWIFT's parameters (examples/parameter_example.yml) -------------------------------------
#: Sections and keys SWIFT's documented parameter file lists (those the exports may use),
#: with the keys it requires in each.
SWIFT_KEYS = {
    "MetaData": ({"run_name"}, set()),
    "InternalUnitSystem": (
        {
            "UnitMass_in_cgs",
            "UnitLength_in_cgs",
            "UnitVelocity_in_cgs",
            "UnitCurrent_in_cgs",
            "UnitTemp_in_cgs",
        },
        {
            "UnitMass_in_cgs",
            "UnitLength_in_cgs",
            "UnitVelocity_in_cgs",
            "UnitCurrent_in_cgs",
            "UnitTemp_in_cgs",
        },
    ),
    "TimeIntegration": (
        {"time_begin", "time_end", "dt_min", "dt_max", "max_dt_RMS_factor"},
        {"time_begin", "time_end", "dt_min", "dt_max"},
    ),
    "Snapshots": (
        {"basename", "time_first", "delta_time", "compression", "subdir"},
        {"basename", "delta_time"},
    ),
    "Statistics": ({"delta_time", "time_first"}, {"delta_time"}),
    "SPH": (
        {
            "resolution_eta",
            "CFL_condition",
            "h_tolerance",
            "h_max",
            "viscosity_alpha",
            "H_mass_fraction",
            "minimal_temperature",
            "initial_temperature",
        },
        {"resolution_eta", "CFL_condition"},
    ),
    "InitialConditions": (
        {"file_name", "periodic", "smoothing_length_scaling"},
        {"file_name", "periodic"},
    ),
    "Scheduler": ({"tasks_per_cell", "max_top_level_cells", "cell_split_size"}, set()),
    "EAGLECooling": (
        {
            "dir_name",
            "H_reion_z",
            "H_reion_eV_p_H",
            "He_reion_z_centre",
            "He_reion_z_sigma",
            "He_reion_eV_p_H",
            "Ca_over_Si_in_solar",
            "S_over_Si_in_solar",
        },
        {
            "dir_name",
            "H_reion_z",
            "H_reion_eV_p_H",
            "He_reion_z_centre",
            "He_reion_z_sigma",
            "He_reion_eV_p_H",
        },
    ),
    "EAGLEChemistry": (
        {
            "init_abundance_metal",
            *(
                f"init_abundance_{e}"
                for e in (
                    "Hydrogen",
                    "Helium",
                    "Carbon",
                    "Nitrogen",
                    "Oxygen",
                    "Neon",
                    "Magnesium",
                    "Silicon",
                    "Iron",
                )
            ),
        },
        {
            "init_abundance_metal",
            *(
                f"init_abundance_{e}"
                for e in (
                    "Hydrogen",
                    "Helium",
                    "Carbon",
                    "Nitrogen",
                    "Oxygen",
                    "Neon",
                    "Magnesium",
                    "Silicon",
                    "Iron",
                )
            ),
        },
    ),
}


def check_swift_params(params: dict) -> None:
    for section, keys in params.items():
        assert section in SWIFT_KEYS, f"section {section} is not SWIFT's"
        allowed, required = SWIFT_KEYS[section]
        assert set(keys) <= allowed, f"{section}: unknown keys {set(keys) - allowed}"
        assert required <= set(keys), f"{section}: missing {required - set(keys)}"
        for key, value in keys.items():
            assert isinstance(value, (int, float, str)), f"{section}:{key} = {value!r}"
    for section in (
        "InternalUnitSystem",
        "TimeIntegration",
        "Snapshots",
        "SPH",
        "InitialConditions",
    ):
        assert section in params


# -- fixtures ------------------------------------------------------------------------------
def config(name: str, extra: tuple[str, ...] = ()) -> SPHRunConfig:
    path, sets = SETUPS[name]
    return load_config(SPHRunConfig, CONFIGS / path, [*sets, *extra])


@pytest.fixture(scope="module")
def states():
    return {name: start_state(config(name)) for name in SETUPS}


# -- round trips -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(SETUPS))
@pytest.mark.parametrize("code", ["gadget4", "swift"])
def test_exported_ics_read_back(name, code, states, tmp_path):
    """post reads the exported ICs and finds the run's starting particles: positions, masses,
    IDs, u and H to float64 round-off (SWIFT: h gamma_K with gamma_K stored as float32)."""
    st = states[name]
    module = gadget4 if code == "gadget4" else swift
    module.export(st.cfg, tmp_path / "out", allow_approximate=True, state=st)
    snap = open_snapshot(tmp_path / "out" / "ics.hdf5")
    gas = snap.particles(0).compute()
    U = st.cfg.units.system()
    ours = st.parts[0]
    scale = {
        "Coordinates": U.length,
        "Masses": U.mass,
        "InternalEnergy": U.specific_energy,
        "SmoothingLength": U.length,
        "Velocities": U.velocity,
    }
    for field, factor in scale.items():
        # float64 stored; the cgs conversion multiplies once (1 ulp) and h gamma_K adds one
        np.testing.assert_allclose(
            gas[field].values, ours[field] * factor, rtol=4e-16 * 4, atol=0, err_msg=field
        )
    np.testing.assert_array_equal(gas["ParticleIDs"].values, ours["ParticleIDs"])
    assert snap.meta.dim == st.dim
    np.testing.assert_allclose(snap.meta.box, st.box, rtol=1e-15)


def test_gadget4_param_file_parses_with_its_rules(states, tmp_path):
    for name in ("sedov3d", "sod3d", "cooling_box", "sf_box"):
        st = states[name]
        out = tmp_path / name
        gadget4.export(st.cfg, out, allow_approximate=True, state=st)
        config_sh = (out / "Config.sh").read_text()
        values = parse_gadget4_params(
            (out / "param.txt").read_text(), gadget4_expected_tags(config_sh)
        )
        cfg = st.cfg
        assert values["TimeMax"] == pytest.approx(cfg.t_end, rel=1e-9)
        assert values["CourantFac"] == pytest.approx(cfg.scheme.courant / 2, rel=1e-9)
        assert values["DesNumNgb"] == round(cfg.scheme.n_ngb)
        assert values["UnitMass_in_g"] == pytest.approx(cfg.units.mass, rel=1e-9)
        assert values["ICFormat"] == 3 and (out / f"{values['InitCondFile']}.hdf5").is_file()
        if cfg.physics.cooling != "off":
            assert "COOLING" in config_sh.split() and (out / values["TreecoolFile"]).is_file()
    # the SF box: SH03 parameters in GADGET's names and units
    cfg = states["sf_box"].cfg
    values = parse_gadget4_params(
        (tmp_path / "sf_box" / "param.txt").read_text(),
        gadget4_expected_tags((tmp_path / "sf_box" / "Config.sh").read_text()),
    )
    p, U = cfg.physics.sh03, cfg.units.system()
    assert values["MaxSfrTimescale"] == pytest.approx(p.t0_star * 3.15576e7 / U.time, rel=1e-4)
    assert (values["FactorSN"], values["FactorEVP"]) == (p.beta, p.A0)
    assert (values["TempSupernova"], values["TempClouds"]) == (p.T_SN, p.T_cold)
    # the Sod tube's 2 x 0.25 x 0.25 box: BoxSize 2 with y and z shortened by 2^3
    sod_sh = (tmp_path / "sod3d" / "Config.sh").read_text().split()
    assert {"LONG_Y_BITS=3", "LONG_Z_BITS=3"} <= set(sod_sh)


def test_gadget4_parser_rejects_what_gadget4_rejects():
    """The parser used above can fail: unknown, repeated, missing tags and bad integers."""
    tags = {"A": "int", "B": "double"}
    parse_gadget4_params("A 1\n% comment\nB 2.5 trailing words\n", tags)
    for text in ("A 1\nB 2\nC 3\n", "A 1\nA 2\nB 2\n", "A 1\n", "A 1.5\nB 2\n"):
        with pytest.raises(AssertionError):
            parse_gadget4_params(text, tags)


def test_swift_params_against_documented_keys(states, tmp_path):
    for name in ("sedov3d", "sod3d", "cooling_box"):
        st = states[name]
        out = tmp_path / name
        swift.export(st.cfg, out, allow_approximate=True, state=st)
        params = yaml.safe_load((out / "params.yml").read_text())
        check_swift_params(params)
        cfg = st.cfg
        assert params["SPH"]["CFL_condition"] == pytest.approx(cfg.scheme.courant / 2)
        # eta gives back the neighbour number within H = gamma_K h: (4 pi / 3)(gamma eta)^3
        eta = params["SPH"]["resolution_eta"]
        assert 4 * np.pi / 3 * (1.825742 * eta) ** 3 == pytest.approx(cfg.scheme.n_ngb, rel=1e-6)
        configure = (out / "configure.sh").read_text()
        assert "--with-hydro=gadget2" in configure and "--with-kernel=cubic-spline" in configure
        if cfg.physics.cooling != "off":
            assert "--with-cooling=EAGLE" in configure
            assert (out / params["EAGLECooling"]["dir_name"] / "redshifts.dat").is_file()
    with pytest.raises(AssertionError):
        check_swift_params({"SPH": {"resolution_eta": 1.2, "CFL_condtion": 0.1}})


# -- refusals --------------------------------------------------------------------------------
def test_inexpressible_option_exits_2_naming_it(tmp_path):
    runner = CliRunner()
    args = ["export", "gadget4", str(CONFIGS / "wind_box.yaml"), "--set", "resolution=6"]
    r = runner.invoke(main, [*args, "-o", str(tmp_path / "a")])
    assert r.exit_code == 2
    assert "physics.winds" in r.output and "--allow-approximate" in r.output
    assert not (tmp_path / "a").exists()
    r = runner.invoke(main, [*args, "-o", str(tmp_path / "b"), "--allow-approximate"])
    assert r.exit_code == 0, r.output
    readme = (tmp_path / "b" / "README.md").read_text()
    assert "`physics.winds`" in readme and "No equivalent" in readme
    assert "`physics.stars_per_gas`" in readme  # an approximation, listed too
    # SWIFT: no SH03 at all
    r = runner.invoke(
        main,
        [
            "export",
            "swift",
            str(CONFIGS / "sf_box.yaml"),
            "--set",
            "resolution=6",
            "-o",
            str(tmp_path / "c"),
        ],
    )
    assert r.exit_code == 2 and "physics.star_formation" in r.output


def test_existing_folder_refused_without_force(tmp_path):
    runner = CliRunner()
    out = tmp_path / "e"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    args = [
        "export",
        "swift",
        str(CONFIGS / "sedov3d.yaml"),
        "--set",
        "resolution=6",
        "-o",
        str(out),
    ]
    r = runner.invoke(main, args)
    assert r.exit_code == 2 and "--force" in r.output
    r = runner.invoke(main, [*args, "--force"])
    assert r.exit_code == 0, r.output
    assert (out / "ics.hdf5").is_file() and (out / "keep.txt").is_file()


# -- SWIFT-format snapshots --------------------------------------------------------------------
def test_swift_snapshot_opens_in_swiftsimio_with_units(tmp_path):
    """The same snapshot of one run written in both formats: swiftsimio's densities, internal
    energies and smoothing lengths (h) in cgs equal ours (H = gamma_K h) from the GADGET-4
    dialect, and a restart reads H back."""
    from hydrotools.sph.simulation import SNAPSHOTS, particles_from_snapshot, run, scheme_params

    cfg = load_config(
        SPHRunConfig, CONFIGS / "sedov3d.yaml", ["resolution=8", "t_end=0.002", "n_snapshots=1"]
    )
    snap = run(cfg).snapshots[-1]
    for fmt, name in (("gadget4", "g.hdf5"), ("swift", "s.hdf5")):
        parameters = {**snap["parameters"], "snapshot_format": fmt}
        SNAPSHOTS.write({**snap, "parameters": parameters}, tmp_path / name)
    ref = open_snapshot(tmp_path / "g.hdf5").particles(0).compute()
    data = swiftsimio.load(str(tmp_path / "s.hdf5"))
    gamma_k = float(data.metadata.hydro_scheme["Kernel gamma"][0])
    checks = {
        "Density": (data.gas.densities, "g/cm**3", 1.0),
        "InternalEnergy": (data.gas.internal_energies, "erg/g", 1.0),
        "SmoothingLength": (data.gas.smoothing_lengths, "cm", gamma_k),
    }
    for field, (arr, unit, factor) in checks.items():
        # swiftsimio rounds each base unit of the file to 5 significant figures
        # (find_nearest_base_unit: 1.989e43 g -> 1.0003e10 Msun, 3.0e-6 off); rho ~ M L^-3
        # and u ~ L^2 t^-2 carry up to four such roundings
        np.testing.assert_allclose(
            np.asarray(arr.to(unit).value) * factor, ref[field].values, rtol=2.5e-5, err_msg=field
        )
    # our reader of the SWIFT layout agrees too, and a restart gets H back
    ours = open_snapshot(tmp_path / "s.hdf5").particles(0).compute()
    np.testing.assert_allclose(
        ours["SmoothingLength"].values, ref["SmoothingLength"].values, rtol=1e-15
    )
    p = particles_from_snapshot(read_snapshot(tmp_path / "s.hdf5"), scheme_params(cfg))
    np.testing.assert_allclose(p.H, snap["gas"]["SmoothingLength"], rtol=1e-15)
    np.testing.assert_array_equal(p.thermal, snap["gas"]["thermal_variable"])
