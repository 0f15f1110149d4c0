"""``hydrotools grid run`` and ``hydrotools compare`` as a user drives them."""

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.cli.common import load
from hydrotools.exact import solve_riemann
from hydrotools.grid.config import GridRunConfig
from hydrotools.grid.simulation import read_outputs
from hydrotools.grid.simulation import run as grid_run
from hydrotools.io import open_dataset

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "grid"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_run_writes_outputs_with_units(tmp_path):
    out = tmp_path / "sod"
    r = run("grid", "run", CONFIGS / "sod1d.yaml", "-o", out, "--set", "cells=[100]")
    assert r.exit_code == 0, r.output
    assert "density floor: 0" in r.output
    assert "grid riemann 100" in r.output  # the progress bar's label (no bar without a terminal)
    assert f"wrote 5 outputs and diagnostics.nc to {out} (t = 0.2, " in r.output
    ds = read_outputs(out)
    assert ds["density"].dims == ("time", "x")
    assert ds.sizes["time"] == 5 and ds.sizes["x"] == 100
    assert np.allclose(ds["time"].values, [0, 0.05, 0.1, 0.15, 0.2])
    for name in (*ds.data_vars, *ds.coords):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    # the final density against the exact Sod solution (gamma = 5/3 as in the config)
    exact = solve_riemann((1, 0, 1), (0.125, 0, 0.1), 5 / 3).sample((ds["x"].values - 0.5) / 0.2)
    assert np.mean(np.abs(ds["density"].values[-1] - exact[0])) < 0.01
    assert (out / "diagnostics.nc").is_file()


def test_resume_reaches_the_uninterrupted_state(tmp_path):
    base = ["--set", "cells=[80]", "--set", "t_end=0.1", "--set", "n_outputs=2"]
    assert run("grid", "run", CONFIGS / "sod1d.yaml", "-o", tmp_path / "a", *base).exit_code == 0
    longer = ["--set", "cells=[80]", "--set", "t_end=0.2", "--set", "n_outputs=4"]
    r = run("grid", "run", CONFIGS / "sod1d.yaml", "-o", tmp_path / "a", *longer, "--resume")
    assert r.exit_code == 0, r.output
    assert run("grid", "run", CONFIGS / "sod1d.yaml", "-o", tmp_path / "b", *longer).exit_code == 0
    a, b = read_outputs(tmp_path / "a"), read_outputs(tmp_path / "b")
    # same step sequence (dt clipped at the same output times, sweeps ordered by the step
    # count read back), so the same floating-point state
    assert np.array_equal(a["energy"].values, b["energy"].values)
    assert a.sizes["time"] == 5


def test_in_memory_run_holds_what_a_run_writes(tmp_path, monkeypatch):
    cfg = load(GridRunConfig, CONFIGS / "sod1d.yaml", ("cells=[40]", "n_outputs=2"))
    on_disk = grid_run(cfg, tmp_path / "run")
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    in_memory = grid_run(cfg)
    assert not any((tmp_path / "cwd").iterdir())
    assert on_disk.outputs == [] and len(in_memory.outputs) == 3
    files = sorted((tmp_path / "run").glob("output_*.nc"))
    for ds, f in zip(in_memory.outputs, files, strict=True):
        # copies, not views of the state that moved on after the output
        disk = open_dataset(f)
        xr.testing.assert_identical(ds, disk.drop_attrs(deep=False).assign_attrs(ds.attrs))
        assert {k: disk.attrs[k] for k in ds.attrs} == ds.attrs
    diag = open_dataset(tmp_path / "run" / "diagnostics.nc").drop_attrs(deep=False)
    xr.testing.assert_identical(in_memory.diagnostics, diag)
    assert in_memory.steps == on_disk.steps == diag.sizes["time"] - 1


def test_resume_refuses_changed_output_times(tmp_path):
    base = ["--set", "cells=[40]", "--set", "t_end=0.1", "--set", "n_outputs=2"]
    assert run("grid", "run", CONFIGS / "sod1d.yaml", "-o", tmp_path, *base).exit_code == 0
    r = run("grid", "run", CONFIGS / "sod1d.yaml", "-o", tmp_path, "--set", "cells=[40]",
            "--set", "t_end=0.3", "--set", "n_outputs=2", "--resume")  # fmt: skip
    assert r.exit_code == 2 and "output times" in r.output


def test_refuses_to_overwrite(tmp_path):
    args = ("grid", "run", CONFIGS / "sod1d.yaml", "-o", tmp_path, "--set", "cells=[40]")
    assert run(*args).exit_code == 0
    r = run(*args)
    assert r.exit_code == 2 and "--force" in r.output
    assert run(*args, "--force").exit_code == 0


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("riemann.left=[-1,0,1]", "riemann.left[0]: density must be > 0, got -1.0"),
        ("riemann.right=[0.125,0,-0.1]", "riemann.right[2]: pressure must be > 0, got -0.1"),
        ("scheme.cfl=1.5", "scheme.cfl: must lie in (0, 1], got 1.5"),
        ("scheme.cfl=0", "scheme.cfl: must lie in (0, 1], got 0.0"),
        ("scheme.reconstruction=weno5", "scheme.reconstruction: must be one of constant, plm_mc"),
        ("scheme.flux=roe", "scheme.flux: must be one of exact, hllc, hlle; got 'roe'"),
        ("scheme.integrator=euler", "scheme.integrator: euler"),
    ],
)
def test_bad_input_names_the_value_and_writes_nothing(tmp_path, override, message):
    out = tmp_path / "run"
    r = run("grid", "run", CONFIGS / "sod1d.yaml", "-o", out, "--set", override)
    assert r.exit_code == 2
    assert message in r.output
    assert not out.exists() or not any(out.iterdir())


def test_negative_initial_pressure_from_a_wave(tmp_path):
    """A sound wave whose pressure dips below zero is refused before anything is written."""
    out = tmp_path / "w"
    r = run("grid", "run", CONFIGS / "sod1d.yaml", "-o", out, "--set", "problem=sound_wave",
            "--set", "scheme.boundaries=[periodic]", "--set", "wave.amplitude=0.9",
            "--set", "wave.pressure=0.01")  # fmt: skip
    assert r.exit_code == 2 and "initial pressure must be > 0" in r.output
    assert not out.exists() or not any(out.iterdir())


def test_compare_sod_json(tmp_path):
    png = tmp_path / "sod.png"
    r = run("compare", "sod", "--methods", "grid,sph", "--grid-cells", "100",
            "--sph-resolution", "100", "--json", "--png", png)  # fmt: skip
    assert r.exit_code == 0, r.output
    figures = json.loads(r.stdout)
    assert set(figures["results"]) == {"grid", "sph"}
    for res in figures["results"].values():
        assert res["seconds"] > 0
        # both runs resolve Sod: L1(rho) well below the density jump x a few elements' width
        assert 0 < res["L1"]["rho"] < 0.03
    # the grid resolves the contact and the shock in fewer elements than SPH (README: 0.0027
    # against 0.0065 at 200 cells / 400 particles); checked here rather than in the pipeline
    grid, sph = (figures["results"][m]["L1"]["rho"] for m in ("grid", "sph"))
    assert grid < sph
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_kh_grid_text(tmp_path):
    r = run("compare", "kh", "--methods", "grid", "--grid-cells", "32")
    assert r.exit_code == 0, r.output
    assert "linear theory: growth rate 2.83" in r.output
    assert "grid [32^2 cells" in r.output


def test_compare_rejects_an_unknown_method():
    r = run("compare", "sod", "--methods", "grid,ale")
    assert r.exit_code == 2 and "unknown method 'ale'" in r.output
