"""``hydrotools export ...``: hand a set-up to GADGET-4 or SWIFT, cooling tables they read."""

from __future__ import annotations

from pathlib import Path

import click

from hydrotools.cli.common import HydrotoolsGroup, load
from hydrotools.errors import DataFileError, InputError
from hydrotools.shipped import find_config


@click.group(cls=HydrotoolsGroup)
def export() -> None:
    """Export SPH set-ups and cooling tables to GADGET-4 and SWIFT."""


def _setup_options(func):
    func = click.option("--force", is_flag=True, help="Write into an existing folder.")(func)
    func = click.option(
        "--allow-approximate",
        is_flag=True,
        help="Export options the code has no equivalent for (listed in the README).",
    )(func)
    func = click.option(
        "--set",
        "overrides",
        multiple=True,
        metavar="KEY.PATH=VALUE",
        help="Override a config entry (repeatable), e.g. --set resolution=32.",
    )(func)
    func = click.option(
        "-o",
        "--output",
        type=click.Path(file_okay=False, path_type=Path),
        required=True,
        help="Export folder.",
    )(func)
    return click.argument(
        "config_path", metavar="CONFIG", type=click.Path(dir_okay=False, path_type=Path)
    )(func)


def _run(name, config_path, output, overrides, allow_approximate, force) -> None:
    import importlib

    from hydrotools.sph.config import SPHRunConfig

    module = importlib.import_module(f"hydrotools.export.{name}")
    config_path = find_config(config_path, "sph")
    cfg = load(SPHRunConfig, config_path, overrides)
    files = module.export(
        cfg,
        output,
        config_name=str(config_path),
        overrides=overrides,
        allow_approximate=allow_approximate,
        force=force,
    )
    click.echo(f"wrote {len(files)} files to {output} (see {output / 'README.md'})")


@export.command("gadget4")
@_setup_options
def gadget4_cmd(config_path, output, overrides, allow_approximate, force):
    """GADGET-4 run folder of CONFIG (a YAML file or a shipped SPH config's name): ics.hdf5,
    param.txt, Config.sh, TREECOOL, job.sh."""
    _run("gadget4", config_path, output, overrides, allow_approximate, force)


@export.command("swift")
@_setup_options
def swift_cmd(config_path, output, overrides, allow_approximate, force):
    """SWIFT run folder of CONFIG (a YAML file or a shipped SPH config's name): ics.hdf5,
    params.yml, configure.sh, cooling tables."""
    _run("swift", config_path, output, overrides, allow_approximate, force)


@export.command("cooling-table")
@click.argument("table", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["swift-eagle", "gadget4-treecool"]),
    required=True,
    help="swift-eagle: SWIFT's EAGLE tables (metal-free); gadget4-treecool: a TREECOOL file.",
)
@click.option(
    "-o", "--output", type=click.Path(path_type=Path), required=True, help="Output folder."
)
@click.option("--force", is_flag=True, help="Write into an existing folder.")
def cooling_table_cmd(table, fmt, output, force):
    """TABLE's cooling model (X and UV background of a `hydrotools cooling table` file) in a
    format a production code reads."""
    import xarray as xr

    from hydrotools.cooling.uvb import uvb_from_name
    from hydrotools.export.cooling_tables import write_eagle_tables, write_treecool
    from hydrotools.export.setup import prepare_folder

    if not table.is_file():
        raise InputError(f"cooling table {table} does not exist")
    try:
        with xr.open_dataset(table, engine="h5netcdf") as ds:
            X = float(ds.attrs["hydrogen_fraction"])
            name, label = str(ds.attrs["uv_background_name"]), str(ds.attrs["uv_background"])
            # a TREECOOL file of the user's is named "treecool" and described by its path
            uvb = uvb_from_name(label if name == "treecool" and Path(label).is_file() else name)
    except (KeyError, OSError, ValueError) as exc:
        raise DataFileError(f"{table} is not a hydrotools cooling table ({exc})") from None
    if fmt == "gadget4-treecool":
        write = lambda: [write_treecool(output / "TREECOOL", uvb)]  # noqa: E731
    else:
        write = lambda: write_eagle_tables(output, X, uvb)  # noqa: E731
    prepare_folder(output, force)
    files = write()
    click.echo(f"wrote {len(files)} files to {output}")
