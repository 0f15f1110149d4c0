"""Exports of the gravity set-ups (Evrard, Plummer): GADGET-4's Config.sh and param.txt and
SWIFT's Gravity section carry the run's gravity, the ICs carry its dark matter.

Cost: two small set-ups (Evrard at 2,176 particles, Plummer at 512) start once each.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from hydrotools.config import load_config
from hydrotools.errors import InputError
from hydrotools.export import gadget4, swift
from hydrotools.export.setup import start_state
from hydrotools.io import open_snapshot
from hydrotools.sph.config import SPHRunConfig
from tests.export.test_export import SWIFT_KEYS, gadget4_expected_tags, parse_gadget4_params

ROOT = __import__("pathlib").Path(__file__).parents[2]

#: what SWIFT's documented parameter file lists for its Gravity and PhysicalConstants sections
GRAVITY_KEYS = {
    "Gravity": (
        {
            "eta",
            "MAC",
            "theta_cr",
            "epsilon_fmm",
            "comoving_baryon_softening",
            "max_physical_baryon_softening",
            "comoving_DM_softening",
            "max_physical_DM_softening",
            "mesh_side_length",
            "a_smooth",
            "r_cut_max",
        },
        {"eta", "MAC", "theta_cr"},
    ),
    "PhysicalConstants": ({"G"}, set()),
}


@pytest.fixture(scope="module")
def states():
    evrard = load_config(SPHRunConfig, ROOT / "configs/sph/evrard.yaml", ["resolution=16"])
    plummer = load_config(SPHRunConfig, ROOT / "configs/nbody/plummer.yaml", ["resolution=8"])
    return {"evrard": start_state(evrard), "plummer": start_state(plummer)}


def test_gadget4_evrard_and_plummer(states, tmp_path):
    for name, st in states.items():
        out = tmp_path / name
        gadget4.export(st.cfg, out, allow_approximate=True, state=st)
        opts = (out / "Config.sh").read_text().split()
        values = parse_gadget4_params((out / "param.txt").read_text(), gadget4_expected_tags(
            "\n".join(opts)))  # fmt: skip
        g = st.cfg.gravity
        # isolated spheres: self-gravity on, no periodic box, the run's G, eta and opening angle
        assert "SELFGRAVITY" in opts and "PERIODIC" not in opts
        assert values["GravityConstantInternal"] == pytest.approx(g.G, rel=1e-12)
        assert values["ErrTolIntAccuracy"] == pytest.approx(g.eta, rel=1e-12)
        assert values["ErrTolTheta"] == pytest.approx(g.solver.theta, rel=1e-12)
        ptype = 0 if name == "evrard" else 1
        eps = g.softening.gas if name == "evrard" else g.softening.dark_matter
        k = values[f"SofteningClassOfPartType{ptype}"]
        assert values[f"SofteningComovingClass{k}"] == pytest.approx(eps, rel=1e-12)
        # the ICs hold the run's particles of that type (dark matter as PartType1)
        snap = open_snapshot(out / "ics.hdf5")
        assert snap.meta.counts.get(ptype, 0) == len(st.parts[ptype]["Masses"])
        assert all(snap.meta.counts.get(t, 0) == 0 for t in (0, 1) if t != ptype)


def test_swift_gravity_section(states, tmp_path):
    for name, st in states.items():
        out = tmp_path / name
        swift.export(st.cfg, out, allow_approximate=True, state=st)
        params = yaml.safe_load((out / "params.yml").read_text())
        for section, (allowed, required) in GRAVITY_KEYS.items():
            if section in params:
                assert set(params[section]) <= allowed and required <= set(params[section])
        rest = {k: v for k, v in params.items() if k not in GRAVITY_KEYS}
        assert set(rest) <= set(SWIFT_KEYS)
        g = st.cfg.gravity
        assert params["Gravity"]["eta"] == pytest.approx(g.eta)
        assert params["PhysicalConstants"]["G"] == pytest.approx(g.G)
        assert params["InitialConditions"]["periodic"] == 0
        assert "--self-gravity" in (out / "job.sh").read_text()
        key = "comoving_baryon_softening" if name == "evrard" else "comoving_DM_softening"
        eps = g.softening.gas if name == "evrard" else g.softening.dark_matter
        assert params["Gravity"][key] == pytest.approx(eps)
        snap = open_snapshot(out / "ics.hdf5")
        ptype = 0 if name == "evrard" else 1
        assert snap.meta.counts.get(ptype, 0) == len(st.parts[ptype]["Masses"])
        pos = snap.load(ptype)["Coordinates"]
        np.testing.assert_allclose(pos, st.parts[ptype]["Coordinates"], rtol=1e-15)


def test_an_external_potential_has_no_gadget4_equivalent(tmp_path):
    cfg = load_config(
        SPHRunConfig,
        ROOT / "configs/nbody/plummer.yaml",
        ["resolution=8", "gravity.external.kind=point_mass"],
    )
    with pytest.raises(InputError, match="gravity.external"):
        gadget4.export(cfg, tmp_path / "g")
    with pytest.raises(InputError, match="gravity.external"):
        swift.export(cfg, tmp_path / "s")


def test_swift_format_snapshots_keep_dark_matter_and_potential_units(tmp_path):
    """A SWIFT-format snapshot of a gravity run holds its dark matter (PartType1) and gives the
    potentials the units of a specific energy (velocity^2), not dimensionless ones."""
    from hydrotools.sph.simulation import run

    cfg = load_config(
        SPHRunConfig,
        ROOT / "configs/nbody/plummer.yaml",
        ["resolution=8", "t_end=0.01", "n_snapshots=1", "snapshot_format=swift"],
    )
    run(cfg, tmp_path / "run")
    snap = open_snapshot(tmp_path / "run" / "snapshot_000.hdf5")
    assert snap.meta.counts[1] == len(start_state(cfg).parts[1]["Masses"]) > 0
    dm = snap.particles(1, ["Masses", "Potential"])
    assert dm["Potential"].attrs["units"] == "cm^2 s^-2"
