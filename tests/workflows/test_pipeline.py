"""The pipeline: dry runs (default config, both profiles), schema checks, a tiny config end to
end in a temporary folder, and reruns limited to what a config change touches."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

ROOT = Path(__file__).parents[2]
BIN = Path(sys.executable).parent
SNAKEMAKE = shutil.which("snakemake") or str(BIN / "snakemake")
SNAKEFILE = str(ROOT / "workflows" / "Snakefile")


def snakemake(*args, cwd=ROOT, env=None):
    return subprocess.run(
        [SNAKEMAKE, "--snakefile", SNAKEFILE, *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        env=env,
    )


def dry_run(tmp_path, *extra):
    return snakemake(
        "-n",
        "--configfile",
        str(ROOT / "configs" / "pipeline.yaml"),
        "--directory",
        str(ROOT),
        "--config",
        f"results={tmp_path}/results",
        *extra,
    )


def job_counts(output):
    """Rule -> job count from the 'Job stats' table of a (dry) run."""
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("Job stats:"))
    counts = {}
    for line in lines[start + 3 :]:
        parts = line.split()
        if len(parts) != 2 or parts[0] == "total":
            break
        counts[parts[0]] = int(parts[1])
    return counts


def test_dry_run_plans_every_job_of_the_default_config(tmp_path):
    r = dry_run(tmp_path)
    assert r.returncode == 0, r.stderr + r.stdout
    counts = job_counts(r.stdout + r.stderr)
    config = yaml.safe_load((ROOT / "configs" / "pipeline.yaml").read_text())
    n_z, n_uvb = len(config["cooling"]["redshifts"]), len(config["cooling"]["uvb"])
    assert counts["cooling_table"] == counts["cooling_plot"] == n_z * n_uvb
    assert counts["cooling_parcel"] == n_uvb
    assert counts["sfr_dataset"] == counts["sfr_plot"] == 3
    assert counts["sfr_kennicutt_t0"] == len(config["sfr"]["t0_star_Gyr"])
    assert counts["sod_sweep_run"] == len(config["sph"]["sod_sweep"]["resolutions"])
    assert counts["sph_run"] == counts["sph_compare"] == len(config["sph"]["runs"])
    assert counts["box_run"] == counts["box_check"] == len(config["sph"]["boxes"])
    for rule in ("sod_convergence", "sfr_kennicutt_sweep", "compare_sod", "summary", "report"):
        assert counts[rule] == 1, rule


@pytest.mark.parametrize("profile", ["local", "slurm"])
def test_dry_run_with_each_profile(tmp_path, profile):
    r = dry_run(tmp_path, "--profile", str(ROOT / "workflows" / "profiles" / profile))
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert job_counts(out)["sph_run"] == 3
    if profile == "slurm":
        # the profile's per-rule resources reach the jobs (no sbatch is needed for a dry run)
        sph_job = out[out.index("rule sph_run:") :].split("\n\n")[0]
        assert "mem_mb=16000" in sph_job and "runtime=240" in sph_job


def write_config(path, text):
    path.write_text(text)
    return path


def test_schema_rejects_unknown_keys(tmp_path):
    bad = write_config(
        tmp_path / "bad.yaml", (ROOT / "configs" / "pipeline.yaml").read_text() + "colour: red\n"
    )
    r = snakemake("-n", "--configfile", str(bad), "--directory", str(ROOT))
    assert r.returncode != 0
    assert "colour" in r.stdout + r.stderr


def test_schema_rejects_a_bad_value_naming_it(tmp_path):
    config = yaml.safe_load((ROOT / "configs" / "pipeline.yaml").read_text())
    config["sph"]["sod_sweep"]["resolutions"] = [100]  # an order needs two resolutions
    bad = write_config(tmp_path / "bad.yaml", yaml.safe_dump(config))
    r = snakemake("-n", "--configfile", str(bad), "--directory", str(ROOT))
    out = r.stdout + r.stderr
    assert r.returncode != 0
    assert "resolutions" in out and "too short" in out
    assert "rule " not in out  # failed before planning any job


def shrunk(src, dst, **values):
    """Copy the YAML config ``src`` to ``dst`` with the dotted keys of ``values`` replaced (each
    must exist: a renamed key fails here rather than silently running the full size)."""
    config = yaml.safe_load(src.read_text())
    for dotted, value in values.items():
        *parents, key = dotted.split(".")
        node = config
        for name in parents:
            node = node[name]
        assert key in node, (src, dotted)
        node[key] = value
    dst.write_text(yaml.safe_dump(config))
    return dst


# The smallest inputs that run every rule once: one redshift, one SPH run, one box, the two
# resolutions an order needs. The physics of each command is tested where the command's code
# is (tests/cooling, sfr, sph, grid); this proves the pipeline: every rule runs, every dataset
# opens and describes itself, the report shows every figure, reruns replan only what changed.
# One numba thread per job (the default is 2, which on the 2 cores the suite gets makes each
# kernel job run alone): the jobs are small and spend most of their time starting Python and
# loading their kernels, which two jobs side by side do in half the time; the threads key
# itself is test_the_threads_key_sets_each_kernel_jobs_threads's.
TINY = """
results: results
threads: 1
cooling:
  config: configs/cooling.yaml
  redshifts: [0.0]
  uvb: [none]
  plot_nH: [1.0]
sfr:
  config: configs/sh03.yaml
  t0_star_Gyr: [1.0, 2.1]
sph:
  runs:
    gresho2d:
      config: configs/gresho.yaml
      set: [resolution=12, t_end=0.02]
  sod_sweep:
    config: configs/sod1d.yaml
    resolutions: [16, 32]
  boxes:
    cooling_box:
      config: configs/cooling_box.yaml
      set: [resolution=6, t_end=0.005]
compare:
  sod: {grid_cells: 32, sph_resolution: 32}
cosmo:
  zeldovich:
    config: configs/zeldovich.yaml
    set: [resolution=8, gravity.solver.mesh=16, max_step_log_a=0.1]
  boxes:
    tiny:
      ics: configs/tiny_ics.yaml
      config: configs/sfr16.yaml
      set: [resolution=8, box_size=2500.0, gravity.solver.mesh=16, cosmology.z_end=20, n_snapshots=1]
"""
#: the aggregating rules are inputs of `all`, not jobs
AGGREGATES = {"cooling_all", "sfr_all", "sph_all", "cosmo_all", "report_all"}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny config run end to end in a temporary working folder (snakemake's CLI); its
    configs are copies (shrunk) so that the rerun tests may touch them."""
    work = tmp_path_factory.mktemp("pipeline")
    configs = work / "configs"
    configs.mkdir()
    shipped = ROOT / "configs"
    shrunk(
        shipped / "cooling.yaml",
        configs / "cooling.yaml",
        **{
            "table.grid.T_step_dex": 0.25,
            "table.grid.nH_step_dex": 2.0,
            "evolve.t_end": "0.05 Gyr",
            "evolve.n_output": 10,
        },
    )
    shrunk(
        shipped / "sh03.yaml",
        configs / "sh03.yaml",
        **{
            "eos.n_points": 12,
            "evolve.t_end": "0.05 Gyr",
            "evolve.n_output": 10,
            "kennicutt.n_points": 6,
        },
    )
    shrunk(shipped / "sph" / "gresho_small.yaml", configs / "gresho.yaml")
    shrunk(shipped / "sph" / "sod1d.yaml", configs / "sod1d.yaml")
    shrunk(shipped / "sph" / "cooling_box.yaml", configs / "cooling_box.yaml")
    shrunk(shipped / "cosmo" / "zeldovich.yaml", configs / "zeldovich.yaml")
    shrunk(shipped / "cosmo" / "sfr16.yaml", configs / "sfr16.yaml")
    shrunk(
        shipped / "cosmo" / "ics" / "sfr16.yaml",
        configs / "tiny_ics.yaml",
        **{"resolution": 8, "box_size": 2500.0},
    )
    config = write_config(work / "tiny.yaml", TINY)
    r = snakemake(
        "--cores",
        "2",
        "--configfile",
        str(config),
        "--directory",
        str(work),
        cwd=work,
        env={"PATH": f"{BIN}:/usr/bin:/bin", "PYTHONPATH": str(ROOT)},
    )
    assert r.returncode == 0, r.stderr[-4000:]
    return work, r.stdout + r.stderr


def test_tiny_pipeline_runs_every_rule(tiny_run):
    _, log = tiny_run
    listed = snakemake("--list-rules", cwd=ROOT)
    assert listed.returncode == 0, listed.stderr
    rules = {line.strip() for line in listed.stdout.splitlines() if line.strip()}
    assert set(job_counts(log)) == rules - AGGREGATES
    n = sum(job_counts(log).values())
    assert f"{n} of {n} steps (100%) done" in log


def test_tiny_pipeline_writes_datasets_and_report(tiny_run):
    results = tiny_run[0] / "results"
    datasets = sorted(results.rglob("*.nc"))
    # cooling table and parcel, three SH03 datasets and two of the t0* sweep, one run, two
    # sweep runs, one box (their diagnostics), the pancake's and the cosmological box's
    # diagnostics and the box's SFR history, the summary
    assert len(datasets) == 15, datasets
    for path in datasets:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            assert ds.attrs["hydrotools_version"], path
            for name, var in ds.variables.items():
                assert "units" in var.attrs and "long_name" in var.attrs, (path, name)
    figures = sorted(results.rglob("*.png"))
    report = (results / "report.md").read_text()
    for png in figures:
        assert png.stat().st_size > 10_000, png
        assert f"]({png.relative_to(results).as_posix()})" in report, png
    html = (results / "report.html").read_text()
    assert html.count("<img ") == len(figures)
    assert "Sod 1-D: fitted order of L1(rho)" in report
    with xr.open_dataset(results / "summary.nc", engine="h5netcdf") as s:
        assert list(s["resolution"].values) == [16, 32]
        assert list(s["t0_star"].values) == [1.0, 2.1]
        for name in (
            "gresho2d_L1_v_phi",
            "cooling_box_final_T_error",
            "compare_sod_grid_L1_rho",
            "zeldovich_gas_v_L1",
            "tiny_stellar_fraction",
        ):
            assert np.isfinite(s[name].values).all(), name
        for var in s.variables.values():
            assert var.attrs["units"] and var.attrs["long_name"]
    sweep = json.loads((results / "sfr" / "kennicutt_t0_sweep.json").read_text())
    assert len(sweep["ratio_median"]) == 2


def test_finished_run_plans_nothing_and_a_new_redshift_only_its_jobs(tiny_run):
    """Nothing is planned on the finished run; a new redshift plans only its jobs and the report."""
    work, _ = tiny_run
    config = work / "tiny.yaml"
    r = snakemake("-n", "--configfile", str(config), "--directory", str(work), cwd=work)
    assert r.returncode == 0, r.stderr
    assert "Nothing to be done" in r.stdout + r.stderr
    changed = write_config(
        work / "changed.yaml",
        config.read_text().replace("redshifts: [0.0]", "redshifts: [0.0, 4.0]"),
    )
    r = snakemake("-n", "--configfile", str(changed), "--directory", str(work), cwd=work)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert job_counts(out) == {"cooling_table": 1, "cooling_plot": 1, "report": 1, "all": 1}
    planned = [line.strip() for line in out.splitlines() if line.strip().startswith("output:")]
    assert any(line.endswith("cooling/table_none_z4.nc") for line in planned), planned
    assert not any("z0" in line for line in planned), planned


def test_editing_a_config_file_replans_only_its_dependants(tiny_run):
    """A run's config file is an input of its rule: editing the box's config reruns the box,
    its check and the summary and report that collect them, nothing else. (Snakemake >= 9
    compares the content of a newer input with the one recorded: a bare ``touch`` replans
    nothing, an edit does.)"""
    work, _ = tiny_run
    box = work / "configs" / "cooling_box.yaml"
    box.write_text(box.read_text() + "# edited\n")
    r = snakemake("-n", "--configfile", str(work / "tiny.yaml"), "--directory", str(work), cwd=work)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert job_counts(out) == {
        "box_run": 1,
        "box_check": 1,
        "summary": 1,
        "report": 1,
        "all": 1,
    }


def test_the_threads_key_sets_each_kernel_jobs_threads(tmp_path):
    """`threads:` in the pipeline config becomes the rules' threads (NUMBA_NUM_THREADS); the
    schema refuses a count below one."""
    r = dry_run(tmp_path, "threads=3", "--cores", "4", "--printshellcmds")
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "NUMBA_NUM_THREADS=3 hydrotools sph run" in out
    assert "NUMBA_NUM_THREADS=3 hydrotools cooling table" in out
    assert "NUMBA_NUM_THREADS=2" not in out
    r = dry_run(tmp_path, "threads=0")
    assert r.returncode != 0 and "threads" in r.stdout + r.stderr
