"""``hydrotools configs ...``: the shipped set-ups, listed and shown by name."""

from __future__ import annotations

import json
import textwrap

import click

from hydrotools.cli.common import HydrotoolsGroup
from hydrotools.errors import InputError
from hydrotools.shipped import SHIPPED, shipped_configs


@click.group(cls=HydrotoolsGroup)
def configs() -> None:
    """The configs shipped with hydrotools (SPH and grid runs, the commands' defaults).

    `hydrotools sph run NAME` and `hydrotools grid run NAME` run a shipped config by name;
    `--config NAME` of the other commands reads one of the defaults files.
    """


@configs.command("list")
@click.option("--json", "as_json", is_flag=True, help="Print the list as JSON.")
def list_cmd(as_json):
    """Every shipped config: name, one-line description and the command that runs it."""
    found = shipped_configs()
    if as_json:
        rows = [
            {
                "kind": c.kind,
                "name": c.name,
                "description": c.description,
                "command": c.command,
                "path": str(c.path),
            }
            for c in found
        ]
        click.echo(json.dumps(rows, indent=2))
        return
    click.echo(f"shipped configs ({SHIPPED}):")
    for kind in dict.fromkeys(c.kind for c in found):
        click.echo(f"\n{kind}:")
        for c in (c for c in found if c.kind == kind):
            lines = textwrap.wrap(c.description, 80) or [""]
            click.echo(f"  {c.name:<14} {lines[0]}")
            for line in lines[1:]:
                click.echo(f"  {'':<14} {line}")
            click.echo(f"  {'':<14} $ {c.command}")
    click.echo("\nA copy to edit: hydrotools configs show sph/sod1d > my.yaml")


@configs.command("show")
@click.argument("name")
def show_cmd(name):
    """Print the shipped config NAME (as `configs list` names it: sph/sod1d, grid/toro1,
    cooling, sh03), comments included, e.g. to copy and edit it."""
    found = {f"{c.kind}/{c.name}" if c.kind != "defaults" else c.name: c for c in shipped_configs()}
    match = found.get(name.removesuffix(".yaml"))
    if match is None:
        same = [k for k in found if k.rsplit("/", 1)[-1] == name]
        hint = f"did you mean {' or '.join(same)}?" if same else "see hydrotools configs list"
        raise InputError(f"no shipped config {name!r}; {hint}")
    click.echo(match.path.read_text(), nl=False)
