"""Runs that cannot be trusted are refused (issue 19): a resume continues the same run or
refuses (a changed resolution, problem or dimension used to continue the old particles under
the new config's provenance), and a run that stopped part-way is not scored as finished.
About 15 s on 2 shared cores with numba's cache warm (tiny 1-D Sod runs, a 1-D grid run and
two 6^3 SF boxes)."""

import json

import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.config import load_config
from hydrotools.errors import InputError
from hydrotools.io import open_dataset
from hydrotools.sph.config import SPHRunConfig
from hydrotools.sph.simulation import run

SOD = ["resolution=40", "t_end=0.02", "n_snapshots=2", "scheme.n_ngb=5"]


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def sod_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("sod")
    run(load_config(SPHRunConfig, None, SOD), out)
    return out


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        (["resolution=50"], "resolution = 40; the config has resolution = 50"),
        (["problem=gresho", "dim=2", "resolution=8"], "problem = sod, dim = 1, resolution = 40"),
        (["gamma=1.4"], "gamma = 1.6666"),
    ],
)
def test_a_resume_refuses_another_particle_set(sod_run, overrides, named):
    before = sorted(p.stat().st_mtime_ns for p in sod_run.iterdir())
    with pytest.raises(InputError, match="--resume: snapshot_001.hdf5 was written with") as exc:
        run(load_config(SPHRunConfig, None, [*SOD, "n_snapshots=3", *overrides]), sod_run,
            resume=True)  # fmt: skip
    assert named in str(exc.value)
    assert sorted(p.stat().st_mtime_ns for p in sod_run.iterdir()) == before  # nothing written


def test_a_resume_may_change_the_end(sod_run):
    r = run(load_config(SPHRunConfig, None, [*SOD, "t_end=0.03", "n_snapshots=3"]), sod_run,
            resume=True)  # fmt: skip
    assert r.particles.time == pytest.approx(0.03)


def test_cli_refuses_resume_with_force_and_a_changed_grid(tmp_path):
    conf = tmp_path / "sod.yaml"
    conf.write_text("problem: sod\nresolution: 40\nt_end: 0.02\nn_snapshots: 1\n")
    r = cli("sph", "run", conf, "-o", tmp_path / "s", "--resume", "--force")
    assert r.exit_code == 2 and "pass one" in r.output
    r = cli("grid", "run", conf.parent / "missing.yaml", "--resume", "--force")
    assert r.exit_code == 2
    grid = tmp_path / "g.yaml"
    grid.write_text("cells: [50]\nt_end: 0.02\nn_outputs: 1\n")
    assert cli("grid", "run", grid, "-o", tmp_path / "g").exit_code == 0
    r = cli("grid", "run", grid, "-o", tmp_path / "g", "--resume", "--force")
    assert r.exit_code == 2 and "pass one" in r.output
    r = cli("grid", "run", grid, "-o", tmp_path / "g", "--resume", "--set", "scheme.gamma=1.6",
            "--set", "n_outputs=2", "--set", "t_end=0.04")  # fmt: skip
    assert r.exit_code == 2 and "scheme.gamma = 1.4; the config has scheme.gamma = 1.6" in r.output


def test_plot_box_refuses_a_run_that_stopped_part_way(tmp_path):
    box = ["--set", "resolution=6", "--set", "t_end=0.02", "--set", "n_snapshots=2"]
    out = tmp_path / "sf"
    assert cli("sph", "run", "configs/sph/sf_box.yaml", "-o", out, *box).exit_code == 0
    ds = open_dataset(out / "diagnostics.nc")
    assert ds.attrs["complete"] == 1 and ds.attrs["outputs_written"] == 2
    r = cli("sph", "plot-box", out / "diagnostics.nc", "--json")
    assert r.exit_code == 0 and "stellar_mass_sigma" in json.loads(r.output)
    # the same run stopped (max_steps) between its two snapshots
    half = int(0.75 * (ds.sizes["time"] - 1))
    r = cli("sph", "run", "configs/sph/sf_box.yaml", "-o", out, *box, "--force",
            "--set", f"max_steps={half}")  # fmt: skip
    assert r.exit_code == 1 and "max_steps" in r.output
    assert sorted(p.name for p in out.glob("snapshot_*")) == ["snapshot_000.hdf5"]
    ds = open_dataset(out / "diagnostics.nc")
    assert ds.attrs["complete"] == 0 and ds.attrs["outputs_written"] == 1
    r = cli("sph", "plot-box", out / "diagnostics.nc", "--json")
    assert r.exit_code == 2
    assert "is of an incomplete run: it ends at t = 0.01 of t_end = 0.02" in r.output
    # a file of an earlier version (no `complete` attribute) is judged by its end time
    del ds.attrs["complete"]
    ds.to_netcdf(tmp_path / "old.nc", engine="h5netcdf")
    r = cli("sph", "plot-box", tmp_path / "old.nc")
    assert r.exit_code == 2 and "incomplete run" in r.output
