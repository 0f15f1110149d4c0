"""The pipeline checks every run's `set:` overrides against the run config's declarations
before any job (issue 19): a typo used to pass the schema and fail the job later, after
Snakemake had deleted that rule's good outputs. About 15 s (one dry run)."""

import copy
import importlib.util
from pathlib import Path

import pytest
import yaml

from tests.workflows.test_pipeline import ROOT, snakemake

spec = importlib.util.spec_from_file_location(
    "check_config", ROOT / "workflows" / "scripts" / "check_config.py"
)
check_config = importlib.util.module_from_spec(spec)
spec.loader.exec_module(check_config)

DEFAULT = yaml.safe_load((ROOT / "configs" / "pipeline.yaml").read_text())


@pytest.fixture(autouse=True)
def in_root(monkeypatch):
    monkeypatch.chdir(ROOT)  # the configs' paths are relative to the pipeline's folder


def test_the_default_config_passes():
    check_config.check_config(DEFAULT)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("boxes", "wind_box", ["resolutoin=24"]), "sph.boxes.wind_box (configs/sph/wind_box"
         ".yaml): resolutoin: unknown key"),
        (("boxes", "sf_box", ["physics.gas.uvb=treecol"]),
         "sph.boxes.sf_box (configs/sph/sf_box.yaml): physics.gas.uvb: unknown UV background "
         "'treecol'"),
        (("runs", "sedov3d", ["scheme.courant=3"]), "sph.runs.sedov3d (configs/sph/sedov3d"
         ".yaml): scheme.courant: must lie in (0, 1]"),
        (("runs", "gresho2d", ["resolution=ten"]), "sph.runs.gresho2d"),
    ],
)  # fmt: skip
def test_a_bad_override_is_named(change, message):
    group, name, sets = change
    config = copy.deepcopy(DEFAULT)
    config["sph"][group][name]["set"] = sets
    with pytest.raises(check_config.PipelineConfigError) as exc:
        check_config.check_config(config)
    assert message in str(exc.value)


def test_a_bad_uv_background_and_sweep_resolution_are_named():
    config = copy.deepcopy(DEFAULT)
    config["cooling"]["uvb"] = ["none", "treecol"]
    with pytest.raises(check_config.PipelineConfigError, match=r"cooling.uvb\[1\]: uvb: unknown"):
        check_config.check_config(config)
    config = copy.deepcopy(DEFAULT)
    config["sph"]["sod_sweep"]["config"] = "configs/sph/missing.yaml"
    with pytest.raises(check_config.PipelineConfigError, match="sph.sod_sweep"):
        check_config.check_config(config)


def test_snakemake_stops_before_planning_a_job(tmp_path: Path):
    config = copy.deepcopy(DEFAULT)
    config["sph"]["boxes"]["wind_box"]["set"] = ["resolutoin=24"]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(config))
    r = snakemake("-n", "--configfile", str(bad), "--directory", str(ROOT))
    out = r.stdout + r.stderr
    assert r.returncode != 0
    assert "sph.boxes.wind_box (configs/sph/wind_box.yaml): resolutoin: unknown key" in out
    assert "rule " not in out  # failed before planning any job
