"""The default pipeline parses, validates its config and plans the expected jobs."""

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[2]
SNAKEMAKE = shutil.which("snakemake") or str(Path(sys.executable).parent / "snakemake")


def dry_run(tmp_path, *extra):
    return subprocess.run(
        [
            SNAKEMAKE,
            "-n",
            "--snakefile",
            str(ROOT / "workflows" / "Snakefile"),
            "--configfile",
            str(ROOT / "configs" / "pipeline.yaml"),
            "--directory",
            str(ROOT),
            "--config",
            f"results={tmp_path}/results",
            *extra,
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )


def test_dry_run_plans_every_cooling_job(tmp_path):
    r = dry_run(tmp_path)
    assert r.returncode == 0, r.stderr + r.stdout
    out = r.stdout + r.stderr
    for rule in (
        "cooling_table",
        "cooling_plot",
        "cooling_parcel",
        "sfr_dataset",
        "sfr_plot",
        "sph_run",
        "sph_compare",
    ):
        assert rule in out


def test_schema_rejects_unknown_keys(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "configs" / "pipeline.yaml").read_text() + "colour: red\n")
    r = subprocess.run(
        [
            SNAKEMAKE,
            "-n",
            "--snakefile",
            str(ROOT / "workflows" / "Snakefile"),
            "--configfile",
            str(bad),
            "--directory",
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    assert r.returncode != 0
    assert "colour" in r.stdout + r.stderr


def test_default_pipeline_end_to_end(tmp_path):
    r = subprocess.run(
        [
            SNAKEMAKE,
            "--cores",
            "2",
            "--snakefile",
            str(ROOT / "workflows" / "Snakefile"),
            "--configfile",
            str(ROOT / "configs" / "pipeline.yaml"),
            "--directory",
            str(ROOT),
            "--config",
            f"results={tmp_path}/results",
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
        env={"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin"},
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert (tmp_path / "results" / "cooling" / "curve_treecool.png").stat().st_size > 10_000
    for kind in ("eos", "kennicutt", "evolve"):
        assert (tmp_path / "results" / "sfr" / f"{kind}.png").stat().st_size > 10_000
    import json

    sod = json.loads((tmp_path / "results" / "sph" / "sod1d_compare.json").read_text())
    assert sod["L1"]["rho"] < 0.008
