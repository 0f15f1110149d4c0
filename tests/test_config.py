"""Config loading: unknown keys, units, bad values and overrides name the key path."""

import dataclasses

import pytest

from hydrotools.config import describe, load_config, parse_quantity
from hydrotools.cooling.config import CoolingConfig
from hydrotools.errors import ConfigError


def write(tmp_path, text):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    return p


def test_defaults_match_the_shipped_config():
    from pathlib import Path

    shipped = load_config(CoolingConfig, Path(__file__).parents[1] / "configs" / "cooling.yaml")
    assert shipped == CoolingConfig()


def test_units_are_converted(tmp_path):
    cfg = load_config(
        CoolingConfig,
        write(tmp_path, "evolve:\n  t_end: 2.1 Gyr\n  T0: 1e8 K\n  nH: 1e3 m^-3\n"),
    )
    assert cfg.evolve.t_end == pytest.approx(2.1e9)
    assert cfg.evolve.T0 == 1e8
    assert cfg.evolve.nH == pytest.approx(1e-3)


def test_bare_numbers_take_the_documented_unit():
    cfg = load_config(CoolingConfig, None, ["evolve.t_end=5e8", "evolve.nH=0.5"])
    assert cfg.evolve.t_end == 5e8 and cfg.evolve.nH == 0.5


@pytest.mark.parametrize(
    ("text", "path", "why"),
    [
        ("colour: red\n", "colour", "unknown key"),
        ("table:\n  grid:\n    Tmin: 10\n", "table.grid.Tmin", "unknown key"),
        ("evolve:\n  T0: 1e6 km\n", "evolve.T0", "do not convert to K"),
        ("evolve:\n  T0: -5\n", "evolve.T0", "must be > 0"),
        ("evolve:\n  nH: .nan\n", "evolve.nH", "finite"),
        ("evolve:\n  nH: nan cm^-3\n", "evolve.nH", "finite"),
        ("evolve:\n  n_output: 2.5\n", "evolve.n_output", "integer"),
        ("hydrogen_fraction: 1.5\n", "hydrogen_fraction", "(0, 1)"),
        ("table:\n  redshifts: [3, 0]\n", "table.redshifts", "increase"),
        ("table:\n  redshifts: [0, -1]\n", "table.redshifts[1]", ">= 0"),
        ("table:\n  grid:\n    T_min: 1e5\n    T_max: 1e4\n", "table.grid.T_max", "exceed"),
        ("table: 3\n", "table", "mapping"),
        ("evolve:\n  T0: hot\n", "evolve.T0", "cannot read"),
    ],
)
def test_bad_entries_name_their_key(tmp_path, text, path, why):
    with pytest.raises(ConfigError) as info:
        load_config(CoolingConfig, write(tmp_path, text))
    assert info.value.path == path
    assert why in info.value.why


def test_overrides_are_validated_the_same_way():
    with pytest.raises(ConfigError, match="evolve.T0: must be > 0"):
        load_config(CoolingConfig, None, ["evolve.T0=-1"])
    with pytest.raises(ConfigError, match="evolve.bogus: unknown key"):
        load_config(CoolingConfig, None, ["evolve.bogus=1"])
    with pytest.raises(ConfigError, match="key.path=value"):
        load_config(CoolingConfig, None, ["evolve.T0"])
    cfg = load_config(CoolingConfig, None, ["table.redshifts=[0, 2]", 'evolve.T0="3e5 K"'])
    assert cfg.table.redshifts == (0.0, 2.0) and cfg.evolve.T0 == 3e5


def test_override_wins_over_file(tmp_path):
    cfg = load_config(CoolingConfig, write(tmp_path, "uvb: katz96\n"), ["uvb=treecool"])
    assert cfg.uvb == "treecool"


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(CoolingConfig, tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(CoolingConfig, write(tmp_path, "a: [1, 2\n"))
    with pytest.raises(ConfigError, match="mapping"):
        load_config(CoolingConfig, write(tmp_path, "- 1\n- 2\n"))
    assert load_config(CoolingConfig, write(tmp_path, "")) == CoolingConfig()


def test_describe_round_trips(tmp_path):
    import yaml

    cfg = load_config(CoolingConfig, None, ["evolve.t_end=2 Gyr", "uvb=katz96"])
    text = yaml.safe_dump(describe(cfg))
    assert "2000000000.0 yr" in text
    assert load_config(CoolingConfig, write(tmp_path, text)) == cfg


def test_configs_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        CoolingConfig().uvb = "x"


def test_parse_quantity():
    assert parse_quantity("1e5 K", "K", "T") == 1e5
    assert parse_quantity(3, "K", "T") == 3.0
    with pytest.raises(ConfigError, match="T: expected a number"):
        parse_quantity(True, "K", "T")
    with pytest.raises(ConfigError, match="plain number"):
        parse_quantity("3 K", None, "z")
