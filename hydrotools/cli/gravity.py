"""``hydrotools gravity ...``: the gravity solvers' accuracy on a snapshot or a test set."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from hydrotools.cli.common import HydrotoolsGroup, command_line
from hydrotools.errors import InputError

if TYPE_CHECKING:
    import numpy as np

#: default softening: this fraction of the mean interparticle spacing
SOFTENING_PER_SPACING = 0.02


def _snapshot_particles(
    path: Path, ptype: int, periodic: bool
) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Positions and masses of one type in the snapshot's own length and mass units, and its
    box side when the run is periodic."""
    import numpy as np

    from hydrotools.io import open_snapshot

    snap = open_snapshot(path)
    m = snap.meta
    if m.counts.get(ptype, 0) == 0:
        raise InputError(f"--type {ptype}: {path} has no PartType{ptype} particles")
    ds = snap.particles(ptype, ["Coordinates", "Masses"])
    pos = np.asarray(ds["Coordinates"].values, dtype=float) / m.length_unit_cm
    # in the snapshot's units with G = 1: relative errors do not depend on G or the units
    mass = np.asarray(ds["Masses"].values, dtype=float) / m.units["UnitMass_in_g"]
    if not periodic:
        return pos, mass, None
    if not m.periodic:
        raise InputError(f"--method treepm needs a periodic box; {path} is not periodic")
    box = np.asarray(m.box, dtype=float)
    if not np.allclose(box, box[0]):
        raise InputError(f"--method treepm needs a cubic box; {path} has {box.tolist()}")
    return pos, mass, float(box[0])


@click.group(cls=HydrotoolsGroup)
def gravity() -> None:
    """Self-gravity: the accuracy of the tree and TreePM solvers."""


@gravity.command("check")
@click.option(
    "--distribution",
    type=click.Choice(["uniform", "clustered"]),
    default="uniform",
    show_default=True,
    help="Generated particle set: uniform random, or three Plummer spheres whose central "
    "densities span 100:1 (ignored with --snapshot).",
)
@click.option(
    "-n",
    "--particles",
    "n",
    type=click.IntRange(2, None),
    default=32**3,
    show_default=True,
    help="Particles of the generated set.",
)
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed (set, targets).")
@click.option(
    "--snapshot",
    type=click.Path(path_type=Path),
    default=None,
    help="Check on this snapshot's particles (any code's, read by hydrotools.io).",
)
@click.option(
    "--type",
    "ptype",
    type=click.IntRange(0, 6),
    default=1,
    show_default=True,
    help="Particle type to use with --snapshot (1 dark matter, 0 gas, 4 stars).",
)
@click.option(
    "--method",
    type=click.Choice(["tree", "treepm"]),
    default="treepm",
    show_default=True,
    help="tree: open boundaries, against the direct sum; treepm: periodic, against Ewald.",
)
@click.option(
    "--softening",
    type=float,
    default=None,
    help="Plummer-equivalent softening in the particles' length unit (default: "
    f"{SOFTENING_PER_SPACING} of the mean interparticle spacing).",
)
@click.option("--theta", type=float, default=None, help="Tree opening angle (default 0.5).")
@click.option(
    "--mesh", type=int, default=None, help="TreePM mesh cells per side, PMGRID (default 64)."
)
@click.option(
    "--assignment",
    type=click.Choice(["cic", "tsc"]),
    default=None,
    help="TreePM mass assignment (default tsc).",
)
@click.option("--asmth", type=float, default=None, help="Split scale in mesh cells (1.25).")
@click.option("--rcut", type=float, default=None, help="Short-range cut-off in r_s (4.5).")
@click.option(
    "--targets",
    "n_targets",
    type=click.IntRange(1, None),
    default=200,
    show_default=True,
    help="Random targets compared (the reference costs O(targets x particles)).",
)
@click.option(
    "--save",
    "output",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write the errors (netCDF4; per target and the percentiles).",
)
@click.option(
    "--png",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also draw the errors' histogram (PNG).",
)
@click.option("--force", is_flag=True, help="Overwrite existing outputs.")
@click.option("--json", "as_json", is_flag=True, help="Print the percentiles as JSON.")
def check_cmd(
    distribution,
    n,
    seed,
    snapshot,
    ptype,
    method,
    softening,
    theta,
    mesh,
    assignment,
    asmth,
    rcut,
    n_targets,
    output,
    png,
    force,
    as_json,
):
    """Accuracy of the tree (open) or TreePM (periodic) against the direct or Ewald sum.

    Prints the 50/90/99th percentiles and the maximum of |a - a_ref| / |a_ref| over random
    targets. With the defaults both solvers aim at 2e-3 / 1e-2 at the 50th / 99th on 32^3
    particles (TreePM measured 9.5e-4 / 5.1e-3 uniform, 1.8e-4 / 7.0e-4 clustered).
    """
    import numpy as np

    from hydrotools.gravity import samples
    from hydrotools.gravity.accuracy import force_errors
    from hydrotools.io import check_not_input, check_output, write_dataset

    for path in (output, png):
        if path is not None:
            check_output(path, force)
    check_not_input([output, png], [snapshot] if snapshot is not None else [])
    periodic = method == "treepm"
    rng = np.random.default_rng(seed)
    if snapshot is not None:
        pos, mass, box = _snapshot_particles(snapshot, ptype, periodic)
        source = str(snapshot)
    else:
        make = samples.uniform if distribution == "uniform" else samples.clustered
        pos, mass = make(n, rng)
        box = 1.0 if periodic else None
        source = distribution
    if softening is None:
        extent = box if box is not None else float(np.prod(np.ptp(pos, axis=0))) ** (1 / 3)
        softening = SOFTENING_PER_SPACING * extent / len(mass) ** (1 / 3)
    if not (np.isfinite(softening) and softening > 0.0):
        raise InputError(f"--softening must be finite and > 0, got {softening!r}")
    settings = {
        k: v
        for k, v in {
            "theta": theta,
            "mesh": mesh,
            "assignment": assignment,
            "asmth": asmth,
            "rcut": rcut,
        }.items()
        if v is not None
    }
    ds = force_errors(
        pos, mass, softening, box=box, method=method, n_targets=n_targets, rng=rng, **settings
    )
    p = ds["error_percentile"].values
    ds.attrs.update(source=source, softening=softening)
    summary = {
        "method": method,
        "reference": ds.attrs["reference"],
        "particles": int(ds.attrs["particles"]),
        "targets": int(ds.sizes["target"]),
        "source": source,
        "p50": p[0],
        "p90": p[1],
        "p99": p[2],
        "max": p[3],
        "method_wall_s": ds.attrs["method_wall_s"],
    }
    if output is not None:
        parameters = {
            "method": method,
            "source": source,
            "particles": len(mass),
            "seed": seed,
            "softening": softening,
            "targets": n_targets,
            **settings,
        }
        write_dataset(ds, output, parameters=parameters, command=command_line(), force=force)
    if png is not None:
        from hydrotools.plotting import plot_force_errors

        plot_force_errors(ds, png)
    if as_json:
        click.echo(json.dumps(summary))
        return
    click.echo(
        f"{method} against {summary['reference']}: {summary['particles']} particles "
        f"({source}), {summary['targets']} targets"
    )
    click.echo(
        "  |a - a_ref| / |a_ref|: "
        + ", ".join(
            f"{name} {v:.3e}" for name, v in zip(("50%", "90%", "99%", "max"), p, strict=True)
        )
    )
    click.echo(f"  {method}: {summary['method_wall_s']:.3g} s wall time for the targets")
