"""``hydrotools compare sod|kh``: SPH and the grid on the same problem."""

from __future__ import annotations

import json

import click

from hydrotools.cli.common import HydrotoolsCommand, png_option
from hydrotools.errors import InputError

#: :data:`hydrotools.compare.METHODS` and ``PROBLEMS``, named here so that --help need not
#: import the engines (a test checks that they agree)
METHODS = ("sph", "grid")
PROBLEMS = ("sod", "kh")


@click.command("compare", cls=HydrotoolsCommand)
@click.argument("problem", type=click.Choice(PROBLEMS))
@click.option(
    "--methods",
    default="sph,grid",
    show_default=True,
    help=f"Comma-separated methods among {', '.join(METHODS)}.",
)
@click.option(
    "--grid-cells",
    type=click.IntRange(8, 4096),
    default=None,
    help="Grid cells per side (default: 200 for sod, 128 for kh).",
)
@click.option(
    "--sph-resolution",
    type=click.IntRange(8, 4096),
    default=None,
    help="SPH particles per unit length (default: 400 for sod, 64 for kh).",
)
@png_option("the methods against the reference", deprecated=("-o", "--output"))
@click.option("--force", is_flag=True, help="Overwrite the figure if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the figures as JSON.")
def compare_cmd(problem, methods, grid_cells, sph_resolution, png, force, as_json):
    """Run the methods on PROBLEM against the exact (sod) or linear (kh) solution.

    sod: L1 norms of rho, v and P at t = 0.2; kh: the growth rate of the seeded mode against
    linear theory. Both: the wall-clock time each method took.
    """
    from hydrotools.compare import compare, summary
    from hydrotools.io import check_output

    chosen = tuple(m.strip() for m in methods.split(",") if m.strip())
    if not chosen:
        raise InputError("--methods names no method")
    if png is not None:
        check_output(png, force)
    result = compare(problem, chosen, grid=grid_cells, sph=sph_resolution)
    figures = summary(result)
    if as_json:
        click.echo(json.dumps(figures, indent=2))
    else:
        click.echo(f"{problem}: against the {figures['reference']}")
        if problem == "kh":
            click.echo(f"  linear theory: growth rate {figures['growth_rate_linear']:.4g}")
        for m, r in figures["results"].items():
            if problem == "sod":
                what = ", ".join(f"L1({k}) = {v:.4g}" for k, v in r["L1"].items())
            else:
                what = (
                    f"growth rate {r['growth_rate']:.4g} "
                    f"({100 * r['growth_rate_error']:+.1f}% from linear theory)"
                )
            click.echo(
                f"  {m} [{r['resolution']}]: {what}; {r['seconds']:.2f} s, {r['steps']} steps"
            )
            if "floors" in r:
                click.echo(f"    floors and fallbacks: {r['floors']}")
    if png is not None:
        from hydrotools.plotting import plot_method_comparison

        plot_method_comparison(result, png)
        click.echo(f"wrote {png}", err=as_json)
