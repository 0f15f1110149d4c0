"""``hydrotools grid ...``: finite-volume runs from a config."""

from __future__ import annotations

from pathlib import Path

import click

from hydrotools.cli.common import (
    HydrotoolsGroup,
    command_line,
    load,
    prepare_run_folder,
    run_progress,
)
from hydrotools.shipped import find_config


@click.group(cls=HydrotoolsGroup)
def grid() -> None:
    """Eulerian finite-volume hydrodynamics on a uniform mesh (Godunov-type schemes)."""


@grid.command("run")
@click.argument("config_path", metavar="CONFIG", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "-o",
    "--output",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Output folder (default: results/grid/<config name>).",
)
@click.option(
    "--set",
    "overrides",
    multiple=True,
    metavar="KEY.PATH=VALUE",
    help="Override a config entry (repeatable), e.g. --set cells=[400].",
)
@click.option("--resume", is_flag=True, help="Continue from the last output in the folder.")
@click.option("--force", is_flag=True, help="Overwrite the outputs of an earlier run.")
def run_cmd(config_path, output, overrides, resume, force):
    """Run the problem of CONFIG, writing output_NNNN.nc over (time, x[, y, z]).

    CONFIG is a YAML file or the name of a shipped config (`hydrotools configs list`):
    `hydrotools grid run toro1` runs hydrotools/configs/grid/toro1.yaml.

    Also writes diagnostics.nc (box totals, dt, floor counters per step). The floors and
    first-order fallbacks that acted are printed at the end.
    """
    from hydrotools.grid.config import GridRunConfig
    from hydrotools.grid.simulation import floor_report, output_times, run

    config_path = find_config(config_path, "grid")
    cfg = load(GridRunConfig, config_path, overrides)
    out = output or Path("results") / "grid" / config_path.stem
    prepare_run_folder(out, "output_*.nc", "outputs", resume, force, also=("diagnostics.nc",))
    label = f"grid {cfg.problem} {'x'.join(map(str, cfg.cells))}"
    with run_progress(label, cfg.t_end, output_times(cfg)[1:]) as progress:
        result = run(cfg, out, resume=resume, progress=progress, command=command_line())
    click.echo(
        f"wrote {cfg.n_outputs + 1} outputs and diagnostics.nc to {out} "
        f"(t = {result.time:g}, {result.steps} steps)"
    )
    click.echo(f"floors and fallbacks: {floor_report(result.counters)}")
