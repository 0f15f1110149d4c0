"""``hydrotools gravity check`` through Click's CliRunner.

Cost (wall, 2 cores at load 10-12): 18 s cold, 14 s warm (4096-particle sets, 50 targets).
"""

import json

import numpy as np
import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.cli.gravity import check_cmd
from hydrotools.io import open_dataset, write_snapshot


def _snapshot(path, pos, mass, periodic=True):
    n = len(mass)
    gas = {
        "Coordinates": pos,
        "Velocities": np.zeros((n, 3)),
        "Masses": mass,
        "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64),
        "InternalEnergy": np.ones(n),
    }
    units = {"UnitLength_in_cm": 3.0e21, "UnitMass_in_g": 2.0e43, "UnitVelocity_in_cm_per_s": 1e5}
    write_snapshot(
        path,
        time=0.0,
        box=np.full(3, 2.0),
        periodic=periodic,
        dim=3,
        units=units,
        gas=gas,
        parameters={"kernel": "cubic"},
    )
    return path


def test_check_prints_and_writes_the_percentiles(tmp_path):
    out, png = tmp_path / "r.nc", tmp_path / "r.png"
    args = [
        "gravity",
        "check",
        "-n",
        "4096",
        "--targets",
        "50",
        "--save",
        str(out),
        "--png",
        str(png),
    ]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    assert "treepm against ewald: 4096 particles (uniform), 50 targets" in result.output
    ds = open_dataset(out)
    err = ds["relative_error"].values
    p = ds["error_percentile"].values
    # the file holds what was printed, and what it says it holds
    np.testing.assert_allclose(p, np.percentile(err, [50, 90, 99, 100]))
    assert f"50% {p[0]:.3e}" in result.output and f"max {p[3]:.3e}" in result.output
    assert all("units" in v.attrs and "long_name" in v.attrs for v in ds.variables.values())
    # the figures are for 32^3 (test_treepm); at 4096 particles only ~12 lie within
    # r_cut and the cut's share is larger (measured 2.4e-3 / 9e-3): a sanity bound here
    assert p[0] < 5e-3 and p[3] < 2e-2
    assert png.stat().st_size > 0
    # an existing output is refused without --force, before any work
    again = CliRunner().invoke(main, args)
    assert again.exit_code == 2 and "--force" in again.output


def test_check_on_a_snapshot(tmp_path):
    rng = np.random.default_rng(3)
    path = _snapshot(tmp_path / "s.hdf5", rng.uniform(0.0, 2.0, (3000, 3)), np.full(3000, 0.1))
    result = CliRunner().invoke(
        main,
        ["gravity", "check", "--snapshot", str(path), "--type", "0", "--targets", "40", "--json"],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    assert summary["particles"] == 3000 and summary["targets"] == 40
    assert summary["reference"] == "ewald" and summary["p99"] < 1e-2


def test_check_of_the_tree_against_the_direct_sum():
    result = CliRunner().invoke(
        main, ["gravity", "check", "--method", "tree", "-n", "3000", "--targets", "40", "--json"]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    # open boundaries, theta 0.5: the 2e-3 / 1e-2 (measured 4.7e-4 / 2.1e-3 at 32^3)
    assert summary["reference"] == "direct" and summary["p50"] < 2e-3 and summary["p99"] < 1e-2


@pytest.mark.parametrize(
    ("setup", "args", "message"),
    [
        (None, ["--softening", "0"], "--softening must be finite and > 0"),
        (None, ["--softening", "-0.1"], "--softening"),
        (None, ["--mesh", "8"], "gravity.solver.mesh"),
        (None, ["--mesh", "0"], "mesh"),
        (None, ["--asmth", "-1"], "asmth"),
        ("outside", ["--type", "0"], "lies outside the periodic box"),
        ("zero-mass", ["--type", "0"], "mass[7] must be finite and > 0"),
        ("open", ["--type", "0"], "needs a periodic box"),
        ("outside", ["--type", "1"], "--type 1"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, setup, args, message):
    rng = np.random.default_rng(4)
    pos = rng.uniform(0.0, 2.0, (200, 3))
    mass = np.full(200, 0.1)
    if setup is not None:
        if setup == "outside":
            pos[5, 1] = 2.5
        if setup == "zero-mass":
            mass[7] = 0.0
        path = _snapshot(tmp_path / "s.hdf5", pos, mass, periodic=setup != "open")
        args = ["--snapshot", str(path), *args]
    out = tmp_path / "r.nc"
    result = CliRunner().invoke(main, ["gravity", "check", "-n", "300", *args, "--save", str(out)])
    assert result.exit_code == 2, result.output
    assert message in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()


def test_every_option_has_help():
    for param in check_cmd.params:
        if param.param_type_name == "option":
            assert param.help, param.name
    result = CliRunner().invoke(main, ["gravity", "check", "--help"])
    assert result.exit_code == 0 and "--distribution" in result.output
