"""The pipeline: dry runs (default config, both profiles), schema checks, a tiny config end to
end in a temporary folder, and reruns limited to what a config change touches."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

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


TINY = """
results: results
cooling:
  config: {root}/configs/cooling.yaml
  redshifts: [0.0, 3.0]
  uvb: [none]
  plot_nH: [1.0]
sfr:
  config: {root}/configs/sh03.yaml
  t0_star_Gyr: [1.0, 2.1]
sph:
  runs:
    sod3d:
      config: {root}/configs/sph/sod3d.yaml
      set: [resolution=32, cross_section=16, glass_steps=20]
    sedov3d:
      config: {root}/configs/sph/sedov3d.yaml
      set: [resolution=16]
    gresho2d:
      config: {root}/configs/sph/gresho_small.yaml
  sod_sweep:
    config: {root}/configs/sph/sod1d.yaml
    resolutions: [64, 128]
  boxes:
    cooling_box:
      config: {root}/configs/sph/cooling_box.yaml
      set: [resolution=6]
    sf_box:
      config: {root}/configs/sph/sf_box.yaml
      set: [resolution=6]
    wind_box:
      config: {root}/configs/sph/wind_box.yaml
      set: [resolution=8, t_end=0.05]
compare:
  sod: {{grid_cells: 100, sph_resolution: 100}}
"""


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny config run end to end in a temporary working folder (snakemake's CLI)."""
    work = tmp_path_factory.mktemp("pipeline")
    config = write_config(work / "tiny.yaml", TINY.format(root=ROOT))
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
    return work


def test_tiny_pipeline_writes_datasets_and_report(tiny_run):
    results = tiny_run / "results"
    datasets = sorted(results.rglob("*.nc"))
    assert len(datasets) >= 15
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


def test_tiny_pipeline_figures_within_tolerances(tiny_run):
    results = tiny_run / "results"
    with xr.open_dataset(results / "summary.nc", engine="h5netcdf") as s:
        s = s.load()
    assert list(s["resolution"].values) == [64, 128]
    assert s["sod1d_sweep_L1_rho"].sel(resolution=64) < 0.03
    assert s["sod1d_sweep_order_rho"] > 0.5
    # the tolerances of the SPH tests at these sizes (tests/sph)
    assert s["sod3d_L1_rho"] < 0.04
    assert abs(float(s["sedov3d_radius_error"])) < 0.2
    assert s["gresho2d_L1_v_phi"] < 0.15
    for run in ("sod3d", "sedov3d", "gresho2d"):
        assert s[f"{run}_energy_drift"] < 5e-3, run
        assert s[f"{run}_momentum_drift"] < 1e-10, run
        assert s[f"{run}_mass_drift"] < 1e-12, run
    # boxes: the cooling box within 1% of the parcel model, star and wind masses within 3 sigma
    assert abs(float(s["cooling_box_final_T_error"])) < 0.01
    assert s["cooling_box_max_T_error_smooth"] < 0.01
    assert abs(float(s["sf_box_stellar_mass_sigma"])) < 3
    assert abs(float(s["wind_box_stellar_mass_sigma"])) < 3
    assert abs(float(s["wind_box_wind_ratio_sigma"])) < 3
    assert 0.12 < float(s["n_H_threshold"]) < 0.14  # SH03's n_H,th = 0.13 cm^-3
    assert 0.3 < float(s["kennicutt_ratio"]) < 3
    assert list(s["t0_star"].values) == [1.0, 2.1]
    # a longer star formation timescale forms stars more slowly
    ratio = s["kennicutt_sweep_ratio"].values
    assert ratio[1] < ratio[0]
    assert s["compare_sod_grid_L1_rho"] < s["compare_sod_sph_L1_rho"] < 0.05
    sweep = json.loads((results / "sfr" / "kennicutt_t0_sweep.json").read_text())
    assert sweep["ratio_median"] == pytest.approx(list(ratio))
    for var in s.variables.values():
        assert var.attrs["units"] and var.attrs["long_name"]


def test_changing_one_redshift_reruns_only_its_jobs(tiny_run):
    """Nothing is planned on the finished run; a new redshift plans only its jobs and the report."""
    config = tiny_run / "tiny.yaml"
    r = snakemake("-n", "--configfile", str(config), "--directory", str(tiny_run), cwd=tiny_run)
    assert r.returncode == 0, r.stderr
    assert "Nothing to be done" in r.stdout + r.stderr
    changed = write_config(
        tiny_run / "changed.yaml", config.read_text().replace("[0.0, 3.0]", "[0.0, 4.0]")
    )
    r = snakemake("-n", "--configfile", str(changed), "--directory", str(tiny_run), cwd=tiny_run)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert job_counts(out) == {"cooling_table": 1, "cooling_plot": 1, "report": 1, "all": 1}
    planned = [line.strip() for line in out.splitlines() if line.strip().startswith("output:")]
    assert any(line.endswith("cooling/table_none_z4.nc") for line in planned), planned
    assert not any("z0" in line or "z3" in line for line in planned), planned
