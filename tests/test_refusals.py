"""Inputs that used to be silently replaced or accepted, now refused with the range or the
reason (issue 19): points off a cooling table, a Courant factor beyond stability, an empty
config file. About 3 s (one small table)."""

import pytest
from click.testing import CliRunner

from hydrotools.cli import main
from hydrotools.config import ConfigError, load_config
from hydrotools.cooling import uvb_from_name
from hydrotools.cooling.tables import build_table, log_grid, table_point
from hydrotools.errors import InputError
from hydrotools.sph.config import SPHRunConfig

SMALL = ["--set", "table.grid.nH_step_dex=2", "--set", "table.grid.T_step_dex=0.1"]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    path = tmp_path_factory.mktemp("table") / "t.nc"
    r = run("cooling", "table", *SMALL, "--redshift", "0", "--redshift", "3", "-o", path)
    assert r.exit_code == 0, r.output
    return path


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--nH", "-1"], "n_H = -1.0 cm^-3 lies off the table (1e-08 to 10000 cm^-3)"),
        (["--nH", "1e5"], "n_H = 100000.0 cm^-3 lies off the table"),
        (["--redshift", "5"], "redshift 5.0 is not in the table (it holds 0, 3)"),
    ],
)
def test_cooling_plot_refuses_points_off_the_table(table, tmp_path, option, message):
    png = tmp_path / "c.png"
    r = run("cooling", "plot", table, *option, "-o", png)
    assert r.exit_code == 2, r.output
    assert message in r.output and not png.exists()


def test_table_point_takes_the_nearest_grid_density_within_the_range():
    nH = log_grid(1e-4, 1.0, 1.0, "n_H", "cm^-3")
    T = log_grid(1e4, 1e5, 0.5, "T", "K")
    ds = build_table(0.76, uvb_from_name("none"), [0.0], nH, T, 0.01)
    assert float(table_point(ds, 0.0, 0.12).n_H) == pytest.approx(0.1)  # nearest in log
    assert float(table_point(ds, 1e-9, 1.0).redshift) == 0.0
    with pytest.raises(InputError, match="off the table"):
        table_point(ds, 0.0, 2.0)


@pytest.mark.parametrize("courant", ["5", "1.01", "0", "-0.1"])
def test_courant_factor_beyond_stability_is_refused(courant):
    with pytest.raises(ConfigError, match=r"scheme.courant: must lie in \(0, 1\]"):
        load_config(SPHRunConfig, None, [f"scheme.courant={courant}"])
    assert load_config(SPHRunConfig, None, ["scheme.courant=1"]).scheme.courant == 1.0


@pytest.mark.parametrize("text", ["", "\n", "# only a comment\n"])
def test_an_empty_config_file_is_refused(tmp_path, text):
    conf = tmp_path / "empty.yaml"
    conf.write_text(text)
    r = run("sph", "run", conf, "-o", tmp_path / "out")
    assert r.exit_code == 2 and f"config file {conf} is empty" in r.output
    assert not (tmp_path / "out").exists()
    explicit = tmp_path / "defaults.yaml"
    explicit.write_text("{}\n")
    assert load_config(SPHRunConfig, explicit).problem == "sod"
