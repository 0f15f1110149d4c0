"""Config loading: unknown keys, units, bad values and overrides name the key path."""

import dataclasses
import typing

import pytest

from hydrotools.config import build, describe, load_config, parse_quantity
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
        ("gas:\n  hydrogen_fraction: 1.5\n", "gas.hydrogen_fraction", "(0, 1)"),
        ("gas:\n  hydrogen_fraction: 1\n", "gas.hydrogen_fraction", "(0, 1)"),
        ("gas:\n  redshift: -1\n", "gas.redshift", ">= 0"),
        ("rate_table_step_dex: 0.5\n", "rate_table_step_dex", "[1e-5, 0.1] dex"),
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


@pytest.mark.parametrize(
    ("cls", "override", "hint"),
    [
        ("cooling", "hydrogen_fraction=0.7", "did you mean gas.hydrogen_fraction?"),
        ("sph", "physics.uvb=katz96", "did you mean physics.gas.uvb?"),
        ("grid", "cfl=0.5", "did you mean scheme.cfl?"),
    ],
)
def test_a_key_that_moved_into_a_section_is_pointed_to(cls, override, hint):
    """A key of an older config that now lives in a nested section (the shared gas section,
    the grid's scheme) is refused with the path where it lives now."""
    from hydrotools.grid.config import GridRunConfig
    from hydrotools.sph.config import SPHRunConfig

    root = {"cooling": CoolingConfig, "sph": SPHRunConfig, "grid": GridRunConfig}[cls]
    with pytest.raises(ConfigError) as info:
        load_config(root, None, [override])
    assert info.value.why.endswith(hint)
    with pytest.raises(ConfigError) as info:
        load_config(root, None, ["no_such_key=1"])
    assert "did you mean" not in info.value.why


def test_override_wins_over_file(tmp_path):
    cfg = load_config(CoolingConfig, write(tmp_path, "gas:\n  uvb: katz96\n"), ["gas.uvb=treecool"])
    assert cfg.gas.uvb == "treecool"


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(CoolingConfig, tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(CoolingConfig, write(tmp_path, "a: [1, 2\n"))
    with pytest.raises(ConfigError, match="mapping"):
        load_config(CoolingConfig, write(tmp_path, "- 1\n- 2\n"))
    with pytest.raises(ConfigError, match="is empty"):  # issue 19: not "every default"
        load_config(CoolingConfig, write(tmp_path, ""))
    assert load_config(CoolingConfig, write(tmp_path, "{}\n")) == CoolingConfig()


def test_describe_round_trips(tmp_path):
    import yaml

    cfg = load_config(CoolingConfig, None, ["evolve.t_end=2 Gyr", "gas.uvb=katz96"])
    text = yaml.safe_dump(describe(cfg))
    assert "2000000000.0 yr" in text
    assert load_config(CoolingConfig, write(tmp_path, text)) == cfg


# -- every config of the package, and every section inside it --------------------------------
def _roots():
    from hydrotools.grid.config import GridRunConfig
    from hydrotools.sfr.config import SFRConfig
    from hydrotools.sph.config import SPHRunConfig

    return [CoolingConfig, SFRConfig, SPHRunConfig, GridRunConfig]


def _sections(cls, seen=None):
    """Every config dataclass reachable from ``cls`` (itself included), each once."""
    seen = {} if seen is None else seen
    seen.setdefault(cls, None)
    for f in dataclasses.fields(cls):
        tp = typing.get_type_hints(cls)[f.name]
        if dataclasses.is_dataclass(tp) and tp not in seen:
            _sections(tp, seen)
    return seen


def _package_dataclasses():
    """Every dataclass defined in a module of the hydrotools package."""
    import importlib
    import inspect
    import pkgutil

    import hydrotools

    found = set()
    for info in pkgutil.walk_packages(hydrotools.__path__, "hydrotools."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if dataclasses.is_dataclass(obj) and obj.__module__ == info.name:
                found.add(obj)
    return found


#: model arguments that are not config entries: CoolingModel takes X, a UVBackground object and
#: the redshift directly and checks X and z with Gas's declarations (test below); a snapshot's
#: redshift is data read from a file
NOT_DECLARATIONS = {
    ("CoolingModel", "hydrogen_fraction"),
    ("CoolingModel", "uvb"),
    ("CoolingModel", "redshift"),
    ("SnapshotMeta", "redshift"),
}


@pytest.mark.parametrize(
    "name",
    ["hydrogen_fraction", "uvb", "redshift", "c_star", "wind_chi", "t0_star", "cfl", "flux"],
)
def test_each_parameter_is_declared_once(name):
    """X, the UV background, the redshift, c*, chi, ... each have one declaration (one
    default, one check) in the whole package: the configs embed the model sections that own
    them instead of mirroring their fields (Katz96SF and Katz96Config, SH03Params and
    SH03Config, Scheme and GridRunConfig each declared them twice, with different checks)."""
    owners = [
        f"{cls.__module__}.{cls.__qualname__}"
        for cls in _package_dataclasses()
        for f in dataclasses.fields(cls)
        if f.name == name and (cls.__name__, name) not in NOT_DECLARATIONS
    ]
    assert len(owners) == 1, owners
    if name in ("hydrogen_fraction", "uvb", "redshift"):
        assert owners == ["hydrotools.cooling.model.Gas"]


def test_the_gas_section_is_shared():
    from hydrotools.cooling import Gas

    for root in _roots()[:3]:
        assert Gas in _sections(root), root


@pytest.mark.parametrize("X", [1.0, 0.0, 1.5, -0.2])
def test_cooling_model_refuses_what_a_config_refuses(X):
    """CoolingModel validates X with the config's own check: the same key, the same reason."""
    from hydrotools.cooling import CoolingModel

    with pytest.raises(ConfigError) as from_config:
        load_config(CoolingConfig, None, [f"gas.hydrogen_fraction={X}"])
    with pytest.raises(ConfigError) as from_model:
        CoolingModel(X)
    assert from_config.value.path == "gas.hydrogen_fraction"
    assert from_model.value.path == "hydrogen_fraction"
    assert from_model.value.why == from_config.value.why


@pytest.mark.parametrize(
    ("cls", "kwargs", "path", "why"),
    [
        ("SH03Params", {"wind_chi": 1.5}, "wind_chi", "(0, 1]"),
        ("SH03Params", {"beta": 1.0}, "beta", "(0, 1)"),
        ("SH03Params", {"T_cold": 2e8}, "T_cold", "below T_SN"),
        ("Katz96SF", {"c_star": 0.0}, "c_star", "(0, 1]"),
        ("Katz96SF", {"m_sn": 200.0}, "m_sn", "between m_lo"),
        ("Scheme", {"cfl": 1.5}, "cfl", "(0, 1]"),
        ("Scheme", {"integrator": "euler"}, "integrator", "constant"),
    ],
)
def test_model_sections_check_themselves_as_the_loader_does(cls, kwargs, path, why):
    """A model built in code and the same values read from a config fail the same check."""
    from hydrotools.grid.solver import Scheme
    from hydrotools.sfr.katz96 import Katz96SF
    from hydrotools.sfr.sh03 import SH03Params

    model = {"SH03Params": SH03Params, "Katz96SF": Katz96SF, "Scheme": Scheme}[cls]
    with pytest.raises(ConfigError) as direct:
        model(**kwargs)
    with pytest.raises(ConfigError) as loaded:
        build(model, kwargs)
    assert direct.value.path == loaded.value.path == path
    assert why in direct.value.why and direct.value.why == loaded.value.why


def test_edges_of_the_unified_checks_are_accepted():
    """c* = 1 and chi = 1 are allowed everywhere (they were refused by the configs before)."""
    from hydrotools.sfr.config import SFRConfig

    cfg = load_config(SFRConfig, None, ["katz96.c_star=1", "sh03.wind_chi=1"])
    assert cfg.katz96.c_star == 1.0 and cfg.sh03.wind_chi == 1.0


@pytest.mark.parametrize("root", range(4))
def test_describe_round_trips_every_config(tmp_path, root):
    """The provenance of every output (describe of its config) loads back to the same config."""
    import yaml

    cls = _roots()[root]
    cfg = cls()
    text = yaml.safe_dump(describe(cfg))
    assert load_config(cls, write(tmp_path, text)) == cfg


def test_shipped_configs_load():
    from pathlib import Path

    from hydrotools.grid.config import GridRunConfig
    from hydrotools.sfr.config import SFRConfig
    from hydrotools.sph.config import SPHRunConfig

    configs = Path(__file__).parents[1] / "configs"
    assert load_config(SFRConfig, configs / "sh03.yaml") == SFRConfig()
    for path in sorted((configs / "grid").glob("*.yaml")):
        load_config(GridRunConfig, path)
    for path in sorted((configs / "sph").glob("*.yaml")):
        load_config(SPHRunConfig, path)


def test_configs_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        CoolingConfig().rate_table_step_dex = 1.0


def test_parse_quantity():
    assert parse_quantity("1e5 K", "K", "T") == 1e5
    assert parse_quantity(3, "K", "T") == 3.0
    with pytest.raises(ConfigError, match="T: expected a number"):
        parse_quantity(True, "K", "T")
    with pytest.raises(ConfigError, match="plain number"):
        parse_quantity("3 K", None, "z")
