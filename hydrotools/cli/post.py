"""``hydrotools post ...``: look inside any snapshot (ours, GADGET-2/4, SWIFT) and analyse it.

Lengths given on the command line (--width, --center, --r-max, --slice, --height) are bare
numbers in the snapshot's own length unit (comoving kpc/h for a cosmological GADGET file) or
carry a unit, as "0.5 kpc" (parsed by astropy: a physical length, or a comoving one under
--comoving); every output is in cgs with units on each variable.

Cosmological snapshots: every command reads them in physical units (--physical, the default:
the scale factor a and h applied) or comoving ones (--comoving: a left out, h still divided
out), and every output records which (``units_frame``), with a, z, h and the cosmology; each
variable read from the snapshot carries ``a_scale_exponent`` (physical = comoving x a^that).
The physics (`post cooling`, `post sfr`, the temperatures of `post phase`) always runs on the
physical densities.
"""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from hydrotools.cli.common import (
    HydrotoolsGroup,
    command_line,
    config_options,
    load,
    output_options,
    png_option,
)

if TYPE_CHECKING:
    import numpy as np

    from hydrotools.io.readers import Snapshot

#: Show a progress bar from this many particles on.
LARGE = 200_000

SNAP_ARG = click.argument("snapshot", type=click.Path(path_type=Path))
UNITS_OPT = click.option(
    "--units",
    "units_text",
    default=None,
    metavar="L,M,V",
    help="The file's unit system in cgs (length, mass, velocity), for files that do not "
    "store it (GADGET-2); e.g. 3.085678e21,1.989e43,1e5.",
)


def _remember_frame(ctx: click.Context, param: click.Parameter, value: bool) -> bool:
    ctx.meta["hydrotools.post.comoving"] = bool(value)
    return value


FRAME_OPT = click.option(
    "--physical/--comoving",
    "physical",
    default=True,
    expose_value=False,
    callback=lambda ctx, param, value: _remember_frame(ctx, param, not value),
    help="Units of a cosmological snapshot: physical (a and h applied; the default) or "
    "comoving (a left out, h divided out). Recorded in the output's attributes "
    "(units_frame). No effect on non-cosmological snapshots.",
)


def _remember(key: str) -> Callable[[click.Context, click.Parameter, Any], Any]:
    def callback(ctx: click.Context, param: click.Parameter, value: Any) -> Any:
        ctx.meta[f"hydrotools.post.{key}"] = value
        return value

    return callback


def _memory_limit(ctx: click.Context, param: click.Parameter, value: str | None) -> Any:
    from hydrotools.errors import InputError
    from hydrotools.post.chunked import parse_memory

    try:
        ctx.meta["hydrotools.post.memory_limit"] = parse_memory(value)
    except InputError as exc:
        raise click.BadParameter(str(exc).removeprefix("--memory-limit ")) from None
    return value


SCHEDULER_OPT = click.option(
    "--scheduler",
    default="threads",
    show_default=True,
    metavar="threads|processes|ADDRESS",
    expose_value=False,
    callback=_remember("scheduler"),
    help="Where the chunks are processed: dask's threaded or multiprocessing scheduler, or "
    "the address of a dask.distributed scheduler (tcp://HOST:8786; README: on SLURM). "
    "Workers read the snapshot's files themselves: they must see the same paths.",
)
WORKERS_OPT = click.option(
    "--workers",
    type=click.IntRange(1),
    default=1,
    show_default=True,
    expose_value=False,
    callback=_remember("workers"),
    help="Threads or processes of --scheduler threads|processes (a cluster has its own).",
)
MEMORY_OPT = click.option(
    "--memory-limit",
    default=None,
    metavar="SIZE",
    expose_value=False,
    callback=_memory_limit,
    help="Memory the pass may hold, e.g. 2GB or 512MiB: sets the particles per chunk so "
    "that the chunks in flight and the accumulators (maps, meshes) fit. Default: 2^20 "
    "particles per chunk.",
)


def SNAP(func: Callable[..., Any]) -> Callable[..., Any]:
    """The SNAPSHOT argument, --units, --physical/--comoving and the streaming options
    --scheduler, --workers, --memory-limit (held in the click context, not passed to the
    command: :func:`_open` and :func:`_stream` read them)."""
    return SNAP_ARG(UNITS_OPT(FRAME_OPT(SCHEDULER_OPT(WORKERS_OPT(MEMORY_OPT(func))))))


def _stream() -> contextlib.AbstractContextManager[Any]:
    """The command's :class:`~hydrotools.post.chunked.Stream` (--scheduler, --workers,
    --memory-limit), its session held open for the command: a scheduler address that does
    not answer stops the command here, before any work (exit 2, naming --scheduler)."""
    from hydrotools.post.chunked import Stream, open_stream

    meta = click.get_current_context().meta
    stream = Stream(
        scheduler=meta.get("hydrotools.post.scheduler", "threads"),
        workers=meta.get("hydrotools.post.workers", 1),
        memory_limit=meta.get("hydrotools.post.memory_limit"),
    )
    return open_stream(stream)


def _open(snapshot: Path, units_text: str | None) -> Snapshot:
    """Open SNAPSHOT, with the --units unit system if given, in the --physical/--comoving
    frame of the command line."""
    from hydrotools.io import open_snapshot
    from hydrotools.io.readers import UNIT_KEYS

    units = None
    if units_text is not None:
        try:
            values = [float(v) for v in units_text.split(",")]
        except ValueError:
            values = []
        if len(values) != 3:
            raise click.BadParameter(
                f"--units needs three comma-separated numbers L,M,V, got {units_text!r}"
            )
        units = dict(zip(UNIT_KEYS, values, strict=True))
    ctx = click.get_current_context(silent=True)
    comoving = bool(ctx.meta.get("hydrotools.post.comoving", False)) if ctx else False
    return open_snapshot(snapshot, units, comoving=comoving)


def _write(ds: Any, output: Path, snap: Snapshot, parameters: dict[str, Any], force: bool):
    """Write a command's dataset with the snapshot's unit frame and cosmology in its
    attributes (:meth:`~hydrotools.io.readers.base.Snapshot.frame_attrs`)."""
    from hydrotools.io import write_dataset

    for key, value in snap.frame_attrs(ds.attrs.get("units_frame")).items():
        ds.attrs.setdefault(key, value)  # what the command set itself stands
    parameters = {**parameters, "units_frame": ds.attrs["units_frame"]}
    write_dataset(ds, output, parameters=parameters, command=command_line(), force=force)


def _cm_per_length(snap: Snapshot) -> float:
    """cm per length unit of the snapshot in the command's frame (comoving: a left out)."""
    m = snap.meta
    return m.length_unit_cm / (m.scale_factor if snap.comoving else 1.0)


TYPE = click.option(
    "--type",
    "ptype",
    type=click.IntRange(0, 6),
    default=0,
    show_default=True,
    help="Particle type (0 gas, 4 stars, ...).",
)


def _outputs(func: Callable[..., Any]) -> Callable[..., Any]:
    func = click.option("--force", is_flag=True, help="Overwrite existing outputs.")(func)
    func = png_option("the result")(func)
    return click.option(
        "-o",
        "--output",
        type=click.Path(dir_okay=False, path_type=Path),
        required=True,
        help="Output dataset (netCDF4); parent folders are created.",
    )(func)


@contextlib.contextmanager
def _progress(n: int, label: str) -> Iterator[Callable[[int], None] | None]:
    """A progress bar on stderr for large snapshots (the callback takes particles done)."""
    if n < LARGE:
        yield None
        return
    with click.progressbar(length=n, label=label, file=sys.stderr) as bar:
        state = {"done": 0}

        def update(done: int) -> None:
            bar.update(done - state["done"])
            state["done"] = done

        yield update


def _length(text: str | None, snap: Snapshot, name: str) -> float | None:
    """A length option [physical cm]: a bare number in the snapshot's length unit, or a
    quantity with a unit ("0.5 kpc")."""
    if text is None:
        return None
    from hydrotools.config import parse_quantity

    try:
        return float(text) * _cm_per_length(snap)
    except ValueError:
        return parse_quantity(text, "cm", name)


def _vector(text: str | None, snap: Snapshot, name: str) -> np.ndarray | None:
    """X,Y,Z [physical cm]: bare numbers in the snapshot's length unit, or with one unit
    after them ("1,2,3 kpc")."""
    import numpy as np

    if text is None:
        return None
    numbers, _, unit = text.strip().partition(" ")
    try:
        values = np.array([float(v) for v in numbers.split(",")])
    except ValueError:
        raise click.BadParameter(
            f"{name} needs three comma-separated numbers (and a unit), got {text!r}"
        ) from None
    if values.size != 3:
        raise click.BadParameter(f"{name} needs three comma-separated numbers, got {text!r}")
    if not unit.strip():
        return values * _cm_per_length(snap)
    from hydrotools.config import parse_quantity

    return values * parse_quantity(f"1 {unit.strip()}", "cm", name)


def _parameters(snapshot: Path, **kw: Any) -> dict[str, Any]:
    return {"snapshot": str(snapshot), **{k: v for k, v in kw.items() if v is not None}}


def HALO(func: Callable[..., Any]) -> Callable[..., Any]:
    """--halo ID, --haloes CATALOGUE, --select: restrict a command to one halo."""
    func = click.option(
        "--select",
        type=click.Choice(["r200c", "members"]),
        default="r200c",
        show_default=True,
        help="With --halo: the particles within R_200c of its centre, or its FoF members "
        "(catalogues that list them: post fof's, GADGET-4's with IDs).",
    )(func)
    func = click.option(
        "--haloes",
        "haloes_path",
        type=click.Path(dir_okay=False, path_type=Path),
        default=None,
        help="Halo catalogue of SNAPSHOT for --halo: a `post fof` output or GADGET-4's "
        "fof_subhalo_tab_NNN.hdf5.",
    )(func)
    return click.option(
        "--halo",
        type=click.IntRange(0),
        default=None,
        help="Only this halo of --haloes (number: by decreasing size), centred on it.",
    )(func)


def _halo(
    snap: Snapshot, halo: int | None, haloes_path: Path | None, select: str
) -> dict[str, Any] | None:
    """The halo of --halo: centre and R_200c [physical cm, and ``frame_`` ones in the frame of
    ``snap``: comoving cm under --comoving], member IDs, and what the command records; None
    without --halo."""
    import math

    from hydrotools.constants import KPC
    from hydrotools.errors import InputError
    from hydrotools.post.haloes import halo_row, open_haloes

    if halo is None:
        if haloes_path is not None:
            raise click.UsageError("--haloes is for --halo: give the halo number too")
        return None
    if haloes_path is None:
        raise click.UsageError("--halo needs --haloes CATALOGUE")
    cat = open_haloes(haloes_path)
    m = snap.meta
    to_cm = m.scale_factor * KPC / m.hubble  # comoving kpc/h -> physical cm
    a_cat = float(cat.attrs.get("scale_factor", m.scale_factor))
    box_cat = float(cat.attrs.get("box_size", 0.0))
    box_snap = float(m.box_cm[0] / to_cm)
    if not (
        math.isclose(a_cat, m.scale_factor, rel_tol=1e-5)
        and math.isclose(box_cat, box_snap, rel_tol=1e-5)
    ):
        raise InputError(
            f"{haloes_path} does not belong to {snap.meta.path}: its scale factor {a_cat:.6g} "
            f"and box {box_cat:.6g} kpc/h, the snapshot's {m.scale_factor:.6g} and "
            f"{box_snap:.6g} kpc/h"
        )
    row = halo_row(cat, halo)
    if select == "members" and row["member_ids"] is None:
        raise InputError(f"{haloes_path} lists no member IDs: use --select r200c")
    if select == "r200c" and not row["R_200c"] > 0:
        raise InputError(f"{haloes_path}: halo {halo} has no R_200c ({row['R_200c']!r})")
    # the map's and profile's centre and size in the frame they are drawn in
    frame = 1.0 if snap.frame == "physical" else 1.0 / m.scale_factor
    return {
        "centre": row["centre"] * to_cm,
        "R_200c": row["R_200c"] * to_cm,
        "frame_centre": row["centre"] * to_cm * frame,
        "frame_R_200c": row["R_200c"] * to_cm * frame,
        "ids": row["member_ids"],
        "select": select,
        "halo": halo,
        "haloes": str(haloes_path),
    }


def _in_halo(snap: Snapshot, ptype: int, ds: Any, sel: dict[str, Any]) -> Any:
    """The particles of ``ds`` (type ``ptype``) in the halo: within R_200c or members."""
    import numpy as np

    from hydrotools.errors import InputError

    if sel["select"] == "members":
        keep = np.isin(snap.stored(ptype, "ParticleIDs").astype(np.int64), sel["ids"])
    else:  # the halo's centre and radius are physical: so are these coordinates
        pos = snap.particles(ptype, ["Coordinates"], comoving=False)["Coordinates"]
        d = np.asarray(pos.values) - sel["centre"]
        box = snap.meta.box_cm
        d -= box * np.round(d / box)
        keep = np.einsum("ij,ij->i", d, d) < sel["R_200c"] ** 2
    if not keep.any():
        raise InputError(
            f"halo {sel['halo']} of {sel['haloes']} holds no PartType{ptype} particles "
            f"({sel['select']})"
        )
    return ds.isel(particle=np.flatnonzero(keep))


@contextlib.contextmanager
def _staging(output: Path) -> Iterator[Path]:
    """A staging file beside ``output`` for per-particle columns streamed out of a pass
    (the output is then written from it atomically); removed when the command ends, however
    it ends."""
    import os

    output.parent.mkdir(parents=True, exist_ok=True)
    path = output.with_name(f".{output.name}.streamed-{os.getpid()}.nc")
    try:
        yield path
    finally:
        path.unlink(missing_ok=True)


def _halo_parameters(sel: dict[str, Any] | None) -> dict[str, Any]:
    if sel is None:
        return {}
    return {"halo": sel["halo"], "haloes": sel["haloes"], "select": sel["select"]}


@click.group(cls=HydrotoolsGroup)
def post() -> None:
    """Post-process snapshots of hydrotools, GADGET-2/4 and SWIFT (HDF5, one or many files).

    SNAPSHOT is a file, any file BASE.K.hdf5 of a multi-file snapshot, or its BASE.
    """


@post.command("info")
@SNAP
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def info_cmd(snapshot, units_text, as_json):
    """What SNAPSHOT holds: code, particle counts, units, time/redshift, fields and units."""
    from hydrotools.io.readers import PARTICLE_TYPES

    snap = _open(snapshot, units_text)
    m = snap.meta
    summary = {
        "files": [str(f) for f in m.files],
        "code": m.code,
        **snap.frame_attrs(),
        "box_cm": m.box_cm.tolist(),
        "periodic": m.periodic,
        "dimension": m.dim,
        "units": m.units,
        "kernel": m.kernel,
        "smoothing_length_to_support_radius": m.kernel_gamma,
        "particles": {},
    }
    if m.comoving:
        summary["comoving_units"] = {
            "length": f"{m.units['UnitLength_in_cm']:g} cm / h comoving (x a / h: physical)",
            "mass": f"{m.units['UnitMass_in_g']:g} g / h",
            "velocity": f"{m.units['UnitVelocity_in_cm_per_s']:g} cm/s (stored: x a^"
            "a_scale_exponent for the peculiar velocity)",
            "box_comoving_cm": (m.box_cm / m.scale_factor).tolist(),
        }
    for t, n in m.counts.items():
        ds = snap.particles(t)
        summary["particles"][f"PartType{t}"] = {
            "name": PARTICLE_TYPES.get(t, "?"),
            "count": n,
            "fields": {k: v.attrs["units"] for k, v in ds.data_vars.items()},
            "a_scale_exponents": {
                k: v.attrs["a_scale_exponent"]
                for k, v in ds.data_vars.items()
                if "a_scale_exponent" in v.attrs
            },
            "fields_without_units": ds.attrs["fields_without_units"],
        }
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    click.echo(f"{snapshot}: {m.code} snapshot in {len(m.files)} file(s)")
    from hydrotools.units import time_label

    when = time_label(m.time_attrs()) + ("" if m.comoving else f", redshift {m.redshift:g}")
    click.echo(f"  {when}, periodic {m.periodic}")
    box = m.box_cm
    click.echo(f"  box {box[0]:.6g} x {box[1]:.6g} x {box[2]:.6g} cm (physical)")
    click.echo("  units: " + ", ".join(f"{k} = {v:g}" for k, v in m.units.items()))
    if m.comoving:
        cosmo = {
            k: v
            for k, v in summary.items()
            if k in ("HubbleParam", "Omega0", "OmegaLambda", "OmegaBaryon")
        }
        click.echo(
            f"  cosmological: a = {m.scale_factor:.6g}, z = {m.redshift:.6g}; "
            + ", ".join(f"{k} {v:g}" for k, v in cosmo.items())
        )
        c = summary["comoving_units"]
        click.echo(
            f"  comoving units (as stored): length {c['length']}, mass {c['mass']}, "
            f"velocity {c['velocity']}; box {c['box_comoving_cm'][0]:.6g} cm comoving"
        )
        click.echo(
            f"  fields below in {snap.frame} cgs (h divided out); [a^e]: physical = comoving x a^e"
        )
    click.echo(f"  kernel {m.kernel}; stored smoothing length x {m.kernel_gamma:g} = H")
    for key, p in summary["particles"].items():
        click.echo(f"  {key} ({p['name']}): {p['count']} particles")
        for name, unit in p["fields"].items():
            e = p["a_scale_exponents"].get(name)
            click.echo(f"    {name} [{unit}]" + ("" if e is None else f" [a^{e:g}]"))
        if p["fields_without_units"]:
            click.echo(f"    (units unknown, left out: {p['fields_without_units']})")


@post.command("map")
@SNAP
@TYPE
@click.option(
    "--axis",
    type=click.Choice(["x", "y", "z"]),
    default="z",
    show_default=True,
    help="Line of sight (projection) or slice normal.",
)
@click.option(
    "--npix", type=click.IntRange(1, 8192), default=256, show_default=True, help="Pixels per side."
)
@click.option(
    "--width",
    default=None,
    help='Map side: a number in the snapshot\'s length unit, or with a unit ("0.5 kpc"); '
    "default: the box.",
)
@click.option(
    "--center",
    default=None,
    metavar="X,Y,Z",
    help='Map centre in the snapshot\'s length unit, or with a unit ("1,2,3 kpc"); default: '
    "the box centre.",
)
@click.option(
    "--field",
    "fields",
    multiple=True,
    help="Also map this field as a mass-weighted mean (repeatable).",
)
@click.option(
    "--slice",
    "slice_at",
    default=None,
    help="Slice at this coordinate along --axis (snapshot length unit, or with a unit) "
    "instead of projecting.",
)
@HALO
@click.option(
    "--neighbours",
    type=click.IntRange(1, 10000),
    default=32,
    show_default=True,
    help="For particles without a SmoothingLength (stars, dark matter): H is the radius "
    "holding this many nearest particles of the type.",
)
@_outputs
def map_cmd(
    snapshot,
    units_text,
    ptype,
    axis,
    npix,
    width,
    center,
    fields,
    slice_at,
    neighbours,
    halo,
    haloes_path,
    select,
    output,
    png,
    force,
):
    """Project (column density, mass-weighted means) or slice SNAPSHOT onto a square grid.

    With --halo N --haloes CATALOGUE: only that halo's particles, centred on it, the map
    2 R_200c wide unless --width says otherwise."""
    from hydrotools.io import check_not_input, check_output
    from hydrotools.plotting import plot_post_map
    from hydrotools.post.maps import sph_map, with_smoothing_lengths

    check_output(output, force)
    if png is not None:
        check_output(png, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, png], snap.meta.files)
    sel = _halo(snap, halo, haloes_path, select)
    has_H = "SmoothingLength" in snap.fields(ptype)
    names = ["Coordinates", "Masses", *(["SmoothingLength"] if has_H else []), *fields]
    gas = snap.particles(ptype, names)
    if not has_H:
        gas = with_smoothing_lengths(gas, neighbours)
        click.echo(f"PartType{ptype} has no SmoothingLength: {gas.attrs['smoothing_length']}")
    map_center, map_width = _vector(center, snap, "--center"), _length(width, snap, "--width")
    if sel is not None:
        gas = _in_halo(snap, ptype, gas, sel)
        map_center = sel["frame_centre"] if map_center is None else map_center
        map_width = 2 * sel["frame_R_200c"] if map_width is None else map_width
    with _stream() as stream, _progress(gas.sizes["particle"], "map") as bar:
        ds = sph_map(
            gas,
            axis="xyz".index(axis),
            center=map_center,
            width=map_width,
            npix=npix,
            fields=tuple(fields),
            slice_at=_length(slice_at, snap, "--slice"),
            progress=bar,
            stream=stream,
        )
    params = _parameters(
        snapshot,
        type=ptype,
        axis=axis,
        npix=npix,
        width=width,
        center=center,
        fields=list(fields),
        slice=slice_at,
        neighbours=None if has_H else neighbours,
        **_halo_parameters(sel),
    )
    _write(ds, output, snap, params, force)
    main = "column_density" if slice_at is None else "density"
    click.echo(
        f"wrote {output}: {main} {npix}x{npix}, mean {float(ds[main].mean()):.4g} "
        f"{ds[main].attrs['units']}"
    )
    for name in (main, *fields) if png is not None else ():
        target = png if name == main else png.with_name(f"{png.stem}_{name}{png.suffix}")
        plot_post_map(ds, name, target)
        click.echo(f"wrote {target}")


@post.command("profile")
@SNAP
@TYPE
@click.option("--field", "fields", multiple=True, help="Profile this field (repeatable).")
@click.option(
    "--bins",
    type=click.IntRange(1, 100000),
    default=32,
    show_default=True,
    help="Radial bins, from the centre (or r_max / 1000 with --log) to r_max.",
)
@click.option(
    "--r-max",
    default=None,
    help='Outer radius, snapshot length unit or with a unit ("20 kpc"); default: half the box.',
)
@click.option("--log", "log_bins", is_flag=True, help="Logarithmic bins (from r_max / 1000).")
@click.option(
    "--center",
    default=None,
    metavar="X,Y,Z",
    help='Centre, snapshot length unit or with a unit ("1,2,3 kpc"); default: the box centre.',
)
@click.option(
    "--cylinder",
    type=click.Choice(["x", "y", "z"]),
    default=None,
    help="Cylindrical radius about this axis instead of spherical.",
)
@click.option(
    "--height",
    default=None,
    help="Cylinder height (snapshot length unit, or with a unit; default: all particles).",
)
@HALO
@_outputs
def profile_cmd(
    snapshot,
    units_text,
    ptype,
    fields,
    bins,
    r_max,
    log_bins,
    center,
    cylinder,
    height,
    halo,
    haloes_path,
    select,
    output,
    png,
    force,
):
    """Mass-weighted radial or cylindrical profile of SNAPSHOT's particles.

    With --halo N --haloes CATALOGUE: that halo's particles about its centre, out to R_200c
    unless --r-max says otherwise."""
    from hydrotools.io import check_not_input, check_output
    from hydrotools.plotting import plot_post_profile
    from hydrotools.post.profiles import profile

    check_output(output, force)
    if png is not None:
        check_output(png, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, png], snap.meta.files)
    sel = _halo(snap, halo, haloes_path, select)
    ds_in = snap.particles(ptype, ["Coordinates", "Masses", *fields])
    prof_center, prof_r_max = _vector(center, snap, "--center"), _length(r_max, snap, "--r-max")
    if sel is not None:
        ds_in = _in_halo(snap, ptype, ds_in, sel)
        prof_center = sel["frame_centre"] if prof_center is None else prof_center
        prof_r_max = sel["frame_R_200c"] if prof_r_max is None else prof_r_max
    with _stream() as stream, _progress(ds_in.sizes["particle"], "profile") as bar:
        ds = profile(
            ds_in,
            fields=tuple(fields),
            center=prof_center,
            bins=bins,
            r_max=prof_r_max,
            log=log_bins,
            cylinder_axis=None if cylinder is None else "xyz".index(cylinder),
            height=_length(height, snap, "--height"),
            progress=bar,
            stream=stream,
        )
    params = _parameters(
        snapshot,
        type=ptype,
        fields=list(fields),
        bins=bins,
        r_max=r_max,
        log=log_bins,
        center=center,
        cylinder=cylinder,
        height=height,
        **_halo_parameters(sel),
    )
    _write(ds, output, snap, params, force)
    click.echo(f"wrote {output}: {ds.attrs['geometry']} profile, {bins} bins")
    if png is not None:
        plot_post_profile(ds, png)
        click.echo(f"wrote {png}")


#: particle types of each --species of `post powerspectrum`
SPECIES = {"matter": (0, 1, 2, 3, 4, 5), "dm": (1,), "gas": (0,), "stars": (4,)}


@post.command("powerspectrum")
@SNAP
@click.option(
    "--species",
    type=click.Choice(sorted(SPECIES)),
    default="matter",
    show_default=True,
    help="Whose mass: all particles (matter), dark matter (PartType1), gas (0) or stars (4).",
)
@click.option(
    "--mesh",
    "n_mesh",
    type=click.IntRange(8, 2048),
    default=128,
    show_default=True,
    help="Mesh nodes per side (k_Nyquist = pi mesh / box).",
)
@click.option(
    "--assignment",
    type=click.Choice(["cic", "tsc"]),
    default="tsc",
    show_default=True,
    help="Mass assignment window (deconvolved).",
)
@click.option(
    "--interlace/--no-interlace",
    default=True,
    show_default=True,
    help="Average with a mesh shifted by half a cell (cancels the odd aliases; 2x the work).",
)
@click.option("--keep-shot-noise", is_flag=True, help="Do not subtract the Poisson shot noise.")
@_outputs
def powerspectrum_cmd(
    snapshot,
    units_text,
    species,
    n_mesh,
    assignment,
    interlace,
    keep_shot_noise,
    output,
    png,
    force,
):
    """Power spectrum P(k) of SNAPSHOT's mass (periodic cubic box), beside the linear P(k).

    Cosmological snapshots: comoving k in h/Mpc and P in (Mpc/h)^3 (whatever the frame), and
    the linear matter P(k) (Eisenstein & Hu 1998, sigma_8 and n_s from the file's Sigma8 and
    PrimordialIndex where stated) at the snapshot's redshift. Otherwise k and P in the file's
    length unit.
    """
    import numba
    import numpy as np
    import xarray as xr

    from hydrotools.constants import KPC
    from hydrotools.errors import InputError
    from hydrotools.io import check_not_input, check_output
    from hydrotools.plotting import plot_post_power
    from hydrotools.post.power import power_of_particles

    check_output(output, force)
    if png is not None:
        check_output(png, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, png], snap.meta.files)
    m = snap.meta
    if not m.periodic or not np.allclose(m.box, m.box[0], rtol=1e-12) or m.box[0] <= 0:
        raise InputError(
            f"{snapshot}: a power spectrum needs a periodic cubic box, got box "
            f"{m.box.tolist()} (periodic {m.periodic})"
        )
    types = [t for t in SPECIES[species] if m.counts.get(t, 0) > 0]
    if not types:
        raise InputError(
            f"{snapshot}: no {species} particles (PartType {', '.join(map(str, SPECIES[species]))})"
        )
    # comoving lengths in Mpc/h (cosmological; h the cosmology's, SWIFT's units have none)
    # or the file's unit: cm x to_unit
    h = m.cosmology.get("HubbleParam", m.hubble)
    to_unit = h / (1e3 * KPC) if m.comoving else 1.0 / m.length_unit_cm
    parts = [snap.particles(t, ["Coordinates", "Masses"], comoving=True) for t in types]
    box = float(m.box_cm[0] / (m.scale_factor if m.comoving else 1.0) * to_unit)
    n_all = sum(p.sizes["particle"] for p in parts)
    passes = 2 if interlace else 1  # the interlaced mesh is a second pass
    with _stream() as stream, _progress(passes * n_all, "mass assignment") as bar:
        r = power_of_particles(
            parts,
            to_unit,
            box,
            n_mesh,
            assignment,
            interlace,
            stream=stream,
            progress=bar,
            subtract_shot_noise=not keep_shot_noise,
            workers=numba.get_num_threads(),
        )
    if m.comoving:
        k_unit, p_unit = "h Mpc^-1", "Mpc^3 h^-3"
    else:
        k_unit, p_unit = f"({m.length_unit_cm:.7g} cm)^-1", f"({m.length_unit_cm:.7g} cm)^3"
    what = "comoving " if m.comoving else ""
    variables = {
        "power": (
            "k",
            r["power"],
            {
                "units": p_unit,
                "long_name": f"{what}power spectrum P(k)"
                + ("" if keep_shot_noise else ", shot noise subtracted"),
            },
        ),
        "power_raw": (
            "k",
            r["power_raw"],
            {"units": p_unit, "long_name": "P(k) before the shot noise is subtracted"},
        ),
        "shot_noise": (
            "k",
            r["shot_noise"],
            {
                "units": p_unit,
                "long_name": "expected shot noise (Poisson, with the window's aliases)",
            },
        ),
        "modes": ("k", r["modes"], {"units": "1", "long_name": "modes in the bin"}),
        "k_lo": ("k", r["k_lo"], {"units": k_unit, "long_name": "bin lower edge"}),
        "k_hi": ("k", r["k_hi"], {"units": k_unit, "long_name": "bin upper edge"}),
    }
    linear_note = ""
    if m.comoving:
        cfg, linear_note = _snapshot_cosmology(snap)
        variables["power_linear"] = (
            "k",
            _linear(cfg, r["k"], m.redshift),
            {
                "units": p_unit,
                "long_name": f"linear matter P(k) at z = {m.redshift:.4g} (Eisenstein & Hu 1998; "
                f"NaN beyond k = {LINEAR_K_MAX:g} h/Mpc)",
            },
        )
    ds = xr.Dataset(
        variables,
        coords={
            "k": (
                "k",
                r["k"],
                {"units": k_unit, "long_name": f"{what}wavenumber (mean of the bin's modes)"},
            )
        },
        attrs={
            "kind": "post_powerspectrum",
            "code": m.code,
            "source": str(snapshot),
            "species": species,
            "particle_types": ", ".join(f"PartType{t}" for t in types),
            "n_mesh": n_mesh,
            "assignment": assignment,
            "interlaced": int(interlace),
            "shot_noise_subtracted": int(not keep_shot_noise),
            "k_fundamental": r["k_fundamental"],
            "k_nyquist": r["k_nyquist"],
            "box": box,
            "units_frame": "comoving" if m.comoving else "physical",
            **({"linear_power": linear_note} if linear_note else {}),
        },
    )
    params = _parameters(
        snapshot,
        species=species,
        mesh=n_mesh,
        assignment=assignment,
        interlace=interlace,
        keep_shot_noise=keep_shot_noise,
    )
    _write(ds, output, snap, params, force)
    click.echo(
        f"wrote {output}: {species} P(k), {ds.sizes['k']} bins, k = "
        f"{r['k'][0]:.4g}-{r['k'][-1]:.4g} {k_unit}"
    )
    if png is not None:
        plot_post_power(ds, png)
        click.echo(f"wrote {png}")


#: the linear P(k) is given up to this k [h/Mpc] (EH98 is a fit to the CDM transfer function;
#: colossus refuses k beyond its tables)
LINEAR_K_MAX = 1e4


def _linear(cfg: Any, k: np.ndarray, redshift: float) -> np.ndarray:
    """The linear matter P(k) [(Mpc/h)^3] at ``k`` [h/Mpc], NaN beyond :data:`LINEAR_K_MAX`."""
    import numpy as np

    from hydrotools.cosmology.linear import linear_power

    out = np.full(k.shape, np.nan)
    ok = k <= LINEAR_K_MAX
    if np.any(ok):
        out[ok] = linear_power(cfg, k[ok], redshift)
    return out


def _snapshot_cosmology(snap: Snapshot) -> tuple[Any, str]:
    """The :class:`~hydrotools.cosmology.config.CosmologyConfig` a cosmological snapshot
    states (Omega0, OmegaBaryon, OmegaLambda, h; Sigma8 and PrimordialIndex of GADGET-4's
    NGENIC), and a note naming the defaults taken for what it does not state."""
    from hydrotools.cosmology.config import CosmologyConfig
    from hydrotools.errors import ConfigError, InputError
    from hydrotools.io.readers.base import cosmology_of

    c = cosmology_of(snap.meta)
    names = {"Omega_m": "Omega0", "Omega_b": "OmegaBaryon", "Omega_Lambda": "OmegaLambda"}
    names |= {"h": "HubbleParam", "sigma_8": "Sigma8", "n_s": "PrimordialIndex"}
    given = {ours: c.get(theirs) for ours, theirs in names.items()}
    stated = {k: float(v) for k, v in given.items() if v is not None}
    try:
        cfg = CosmologyConfig(**stated)
    except ConfigError as exc:
        raise InputError(f"{snap.meta.path}: its cosmology: {exc}") from None
    missing = [k for k in given if k not in stated]
    note = "Eisenstein & Hu 1998 of the snapshot's cosmology"
    if missing:
        note += "; not in the file, defaults taken: " + ", ".join(
            f"{k} = {getattr(cfg, k):g}" for k in missing
        )
        click.echo(f"note: {note}", err=True)
    return cfg, note


UVB = click.option(
    "--uvb",
    default=None,
    help="UV background: none, katz96, treecool (GADGET-4's table) or a TREECOOL path; "
    "sets gas.uvb (default: the config's, none).",
)
REDSHIFT = click.option(
    "--redshift",
    type=float,
    default=None,
    help="Redshift of the UV background and Compton cooling; sets gas.redshift "
    "(default: the snapshot's).",
)
X_OPT = click.option(
    "--hydrogen-fraction",
    "X",
    type=float,
    default=None,
    help="Hydrogen mass fraction X; sets gas.hydrogen_fraction (default: the config's, 0.76).",
)


def GAS(func: Callable[..., Any]) -> Callable[..., Any]:
    """--uvb, --redshift and --hydrogen-fraction: the gas section of the command's config."""
    return UVB(REDSHIFT(X_OPT(func)))


def _gas_overrides(
    snap: Snapshot, overrides: tuple[str, ...], uvb: str | None, redshift: float | None, X
) -> tuple[str, ...]:
    """The ``--set`` overrides of a command on ``snap``: the snapshot's redshift first (so
    that ``--set gas.redshift=Z`` still wins), the user's, then the explicit options."""
    z = float(snap.meta.redshift if redshift is None else redshift)
    explicit = [
        f"gas.{key}={value}"
        for key, value in (("uvb", uvb), ("redshift", redshift), ("hydrogen_fraction", X))
        if value is not None
    ]
    return (f"gas.redshift={z!r}", *overrides, *explicit)


INTO_COPY = click.option(
    "--into-copy",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Also write a copy of SNAPSHOT (single file) with the per-particle results added "
    "to its PartType0 (cgs, with units and long_name attributes).",
)


def _cooling_model(snap: Snapshot, uvb: str | None, redshift: float | None, X: float | None):
    """The cooling model of --uvb/--redshift/--hydrogen-fraction (the ``gas:`` defaults)."""
    from hydrotools.cooling.config import CoolingConfig

    return load(CoolingConfig, None, _gas_overrides(snap, (), uvb, redshift, X)).model()


SELF_SHIELDING = click.option(
    "--self-shielding",
    "self_shielding",
    default=None,
    help="Self-shielding from the UV background: none or rahmati13 (Rahmati et al. 2013); "
    "sets gas.self_shielding.",
)


def _physical_gas(snap: Snapshot, names: list[str]) -> Any:
    """The gas fields ``names`` in physical units whatever the frame (the microphysics needs
    physical densities); under --comoving a note on stderr says so."""
    if snap.comoving and snap.meta.comoving:
        click.echo(
            "note: --comoving: the per-particle physics runs on physical densities and its "
            "outputs are physical (units_frame = physical)",
            err=True,
        )
    return snap.particles(0, names, comoving=False)


@post.command("phase")
@SNAP
@click.option(
    "--bins",
    type=click.IntRange(2, 4096),
    default=100,
    show_default=True,
    help="Bins along each axis, log-spaced over the gas's range of rho and of T.",
)
@GAS
@HALO
@_outputs
def phase_cmd(
    snapshot, units_text, bins, uvb, redshift, X, halo, haloes_path, select, output, png, force
):
    """Mass-weighted rho-T phase diagram of SNAPSHOT's gas (T from u, Katz96 equilibrium mu).

    With --halo N --haloes CATALOGUE: that halo's gas only."""
    from hydrotools.io import check_not_input, check_output
    from hydrotools.plotting import plot_post_phase
    from hydrotools.post.physics import phase_of_gas

    check_output(output, force)
    if png is not None:
        check_output(png, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, png], snap.meta.files)
    sel = _halo(snap, halo, haloes_path, select)
    names = ["ParticleIDs", "Density", "InternalEnergy", "Masses"]
    gas = snap.particles(0, names, comoving=False)
    if sel is not None:
        gas = _in_halo(snap, 0, gas, sel)
    model = _cooling_model(snap, uvb, redshift, X)
    # the density axis in the command's frame; the temperatures from the physical density
    comoving = snap.comoving and snap.meta.comoving
    # two passes over the particles: the extent of (rho, T), then the histogram
    with _stream() as stream, _progress(2 * gas.sizes["particle"], "temperatures") as bar:
        ds = phase_of_gas(
            gas,
            model,
            bins=bins,
            rho_scale=snap.meta.scale_factor**3 if comoving else 1.0,
            progress=bar,
            stream=stream,
        )
    if comoving:
        ds["log_rho"].attrs.update(long_name="log10 comoving density", a_scale_exponent=-3.0)
    ds.attrs.update(
        code=snap.meta.code,
        **snap.meta.time_attrs(),
        source=str(snapshot),
        temperature="from u with the Katz96 equilibrium mean molecular weight",
    )
    params = _parameters(
        snapshot,
        bins=bins,
        uvb=uvb or "none",
        redshift=model.redshift,
        hydrogen_fraction=model.hydrogen_fraction,
        **_halo_parameters(sel),
    )
    _write(ds, output, snap, params, force)
    click.echo(f"wrote {output}: {bins}x{bins} bins, {gas.sizes['particle']} gas particles")
    if png is not None:
        plot_post_phase(ds, png)
        click.echo(f"wrote {png}")


@post.command("cooling")
@SNAP
@config_options(example="gas.uvb=treecool")
@GAS
@click.option(
    "--table",
    "table_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Take Lambda_net from this `hydrotools cooling table` file.",
)
@output_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary figures as JSON.")
@INTO_COPY
@SELF_SHIELDING
def cooling_cmd(
    snapshot,
    units_text,
    config_path,
    overrides,
    uvb,
    redshift,
    X,
    table_path,
    output,
    force,
    as_json,
    into_copy,
    self_shielding,
):
    """Katz96 equilibrium abundances, net cooling rate and cooling time of every gas particle.

    The config is the `hydrotools cooling` one (configs/cooling.yaml: its gas section, X and
    the UV background), set as for `post sfr`; the redshift is the snapshot's unless --redshift
    or --set gas.redshift=Z says otherwise.
    """

    from hydrotools.config import describe
    from hydrotools.cooling.config import CoolingConfig
    from hydrotools.cooling.tables import CoolingTableLookup
    from hydrotools.io import (
        add_to_copy,
        check_not_input,
        check_output,
        open_dataset,
    )
    from hydrotools.post.chunked import ParticleSink
    from hydrotools.post.physics import cooling_per_particle, median_of

    check_output(output, force)
    if into_copy is not None:
        check_output(into_copy, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, into_copy], [*snap.meta.files, table_path])
    shielding = [*overrides, *([f"gas.self_shielding={self_shielding}"] if self_shielding else [])]
    cfg = load(CoolingConfig, config_path, _gas_overrides(snap, shielding, uvb, redshift, X))
    model = cfg.model()
    table = None
    if table_path is not None:
        table = CoolingTableLookup(open_dataset(table_path), model.redshift)
        table.check_model(
            model, str(table_path), ("--hydrogen-fraction", "--uvb"), "the command has"
        )
    gas = _physical_gas(snap, ["ParticleIDs", "Density", "InternalEnergy", "Masses"])
    n = gas.sizes["particle"]
    with (
        _stream() as stream,
        _staging(output) as staged,
        _progress(n, "cooling") as bar,
    ):
        sink = ParticleSink(staged, n)
        ds = cooling_per_particle(gas, model, table, progress=bar, stream=stream, sink=sink)
        ds.attrs["units_frame"] = "physical"
        figures = {
            "particles": int(ds.sizes["particle"]),
            "redshift": model.redshift,
            "T_median_K": median_of(ds, "T"),
            "cooling_time_min_s": float(ds["cooling_time"].min()),
            "cooling_time_median_s": median_of(ds, "cooling_time"),
            "net_cooling_luminosity_erg_s": ds.attrs["net_cooling_luminosity_erg_s"],
        }
        params = {
            **_parameters(snapshot, table=None if table_path is None else str(table_path)),
            "gas": describe(cfg)["gas"],
            "rate_table_step_dex": cfg.rate_table_step_dex,
        }
        _write(ds, output, snap, params, force)
        if into_copy is not None:
            add_to_copy(snap, ds.load(), into_copy, force)
            click.echo(f"wrote {into_copy}", err=as_json)
        ds.close()
    if as_json:
        click.echo(json.dumps(figures, indent=2))
    else:
        click.echo(
            f"wrote {output}: {figures['particles']} gas particles, median T = "
            f"{figures['T_median_K']:.4g} K, median cooling time = "
            f"{figures['cooling_time_median_s']:.4g} s"
        )


#: GADGET-4 parameter names of the SH03 model -> hydrotools config keys (and conversions)
GADGET_SH03 = {
    "FactorSN": "beta",
    "FactorEVP": "A0",
    "TempSupernova": "T_SN",
    "TempClouds": "T_cold",
}


def _gadget_sh03_overrides(snap: Snapshot) -> list[str]:
    """``--set`` overrides from a GADGET-4 snapshot's Parameters (MaxSfrTimescale, ...)."""
    from hydrotools.constants import YEAR
    from hydrotools.errors import InputError

    p = snap.meta.parameters
    missing = [k for k in ("MaxSfrTimescale", *GADGET_SH03) if k not in p]
    if missing:
        raise InputError(
            f"{snap.meta.path}: Parameters has no {', '.join(missing)} "
            "(not a GADGET-4 star-formation run)"
        )
    time_unit = snap.meta.units["UnitLength_in_cm"] / snap.meta.units["UnitVelocity_in_cm_per_s"]
    hubble = float(p.get("HubbleParam", 1.0)) or 1.0
    t0 = float(p["MaxSfrTimescale"]) * time_unit / hubble / YEAR
    out = [f"sh03.t0_star={t0!r}"]
    out += [f"sh03.{ours}={float(p[key])!r}" for key, ours in GADGET_SH03.items()]
    return out


def _overdensity_threshold(snap: Snapshot) -> float:
    """GADGET-4's second star-formation threshold of a cosmological run [g cm^-3, physical]:
    ``CritOverDensity`` x the mean baryon density, CritOverDensity Omega_b rho_crit,0 a^-3
    (``sfr_eos.cc``: ``OverDensThresh`` on the comoving density); 0 for other snapshots."""
    import math

    m, p = snap.meta, snap.meta.parameters
    c = m.cosmology
    if not m.comoving or "CritOverDensity" not in p or "OmegaBaryon" not in c:
        return 0.0
    from hydrotools.constants import G_NEWTON, KPC

    H0 = 100e5 * c.get("HubbleParam", m.hubble) / (1e3 * KPC)  # s^-1
    rho_crit0 = 3.0 * H0 * H0 / (8.0 * math.pi * G_NEWTON)
    return float(p["CritOverDensity"]) * c["OmegaBaryon"] * rho_crit0 * m.scale_factor**-3


def _differing_snapshot_parameters(snap: Snapshot, cfg: Any) -> list[str]:
    """The GADGET-4 star-formation Parameters of ``snap`` that differ from the SH03 parameters
    (and UV background) of ``cfg``, each as ``Name (key = theirs there, ours here)``; empty
    for a snapshot without them."""
    import math

    p = snap.meta.parameters
    if not all(k in p for k in ("MaxSfrTimescale", *GADGET_SH03)):
        return []
    names = {"t0_star": "MaxSfrTimescale", **{ours: key for key, ours in GADGET_SH03.items()}}
    units = {"t0_star": " yr", "T_SN": " K", "T_cold": " K"}
    out = []
    for override in _gadget_sh03_overrides(snap):
        key, text = override.removeprefix("sh03.").split("=", 1)
        theirs, ours = float(text), float(getattr(cfg.sh03, key))
        if not math.isclose(theirs, ours, rel_tol=1e-6):
            unit = units.get(key, "")
            out.append(
                f"{names[key]} (sh03.{key} = {theirs:.6g}{unit} there, {ours:.6g}{unit} here)"
            )
    if p.get("TreecoolFile") and cfg.gas.uvb == "none":
        out.append("TreecoolFile (a UV background there, gas.uvb = none here)")
    return out


@post.command("sfr")
@SNAP
@config_options(example="sh03.beta=0.2")
@GAS
@click.option(
    "--snapshot-parameters",
    is_flag=True,
    help="Take t0*, beta, A0, T_SN and T_cold from a GADGET-4 snapshot's Parameters "
    "(MaxSfrTimescale, FactorSN, FactorEVP, TempSupernova, TempClouds), and in a "
    "cosmological run its second threshold, CritOverDensity x the mean baryon density.",
)
@output_options
@click.option("--json", "as_json", is_flag=True, help="Print the totals as JSON.")
@INTO_COPY
def sfr_cmd(
    snapshot,
    units_text,
    config_path,
    overrides,
    uvb,
    redshift,
    X,
    snapshot_parameters,
    output,
    force,
    as_json,
    into_copy,
):
    """SH03 cold fraction, effective pressure and SFR of every gas particle, and the total.

    The config is the `hydrotools sfr` one (configs/sh03.yaml; its gas section sets the hot
    phase's cooling), set as for `post cooling`; the redshift is the snapshot's unless
    --redshift or --set gas.redshift=Z says otherwise. A snapshot's own StarFormationRate is
    carried along and compared.
    """

    from hydrotools.config import describe
    from hydrotools.constants import M_PROTON
    from hydrotools.io import add_to_copy, check_not_input, check_output
    from hydrotools.post.chunked import ParticleSink
    from hydrotools.post.physics import sfr_per_particle, sfr_ratio_percentiles
    from hydrotools.sfr.config import SFRConfig

    check_output(output, force)
    if into_copy is not None:
        check_output(into_copy, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, into_copy], [*snap.meta.files, config_path])
    extra = _gadget_sh03_overrides(snap) if snapshot_parameters else []
    cfg = load(SFRConfig, config_path, _gas_overrides(snap, (*extra, *overrides), uvb, redshift, X))
    differing = [] if snapshot_parameters else _differing_snapshot_parameters(snap, cfg)
    if differing:
        click.echo(
            f"warning: {snapshot}'s Parameters differ from the star formation parameters used "
            f"here: {'; '.join(differing)}. Pass --snapshot-parameters to take the SH03 ones "
            "from the snapshot (and --uvb for its UV background).",
            err=True,
        )
    model = cfg.model()
    names = ["ParticleIDs", "Density", "Masses"]
    if "StarFormationRate" in snap.fields(0):
        names.append("StarFormationRate")
    gas = _physical_gas(snap, names)
    min_density = _overdensity_threshold(snap) if snapshot_parameters else 0.0
    n = gas.sizes["particle"]
    with _stream() as stream, _staging(output) as staged, _progress(n, "sfr") as bar:
        sink = ParticleSink(staged, n)
        ds = sfr_per_particle(
            gas, model, progress=bar, min_density=min_density, stream=stream, sink=sink
        )
        ds.attrs["units_frame"] = "physical"
        figures = {
            "particles": int(ds.sizes["particle"]),
            "star_forming": ds.attrs["star_forming"],
            "total_sfr_Msun_yr": ds.attrs["total_sfr"],
            "n_H_threshold_cm3": model.nH_th,
            "n_H_overdensity_threshold_cm3": cfg.gas.hydrogen_fraction * min_density / M_PROTON,
            "snapshot_parameters_differing": differing,
        }
        if "sfr_snapshot" in ds:
            total = ds.attrs["total_sfr_snapshot"]
            figures |= {
                "total_sfr_snapshot_Msun_yr": total,
                "total_relative_difference": ds.attrs["total_sfr"] / total - 1
                if total > 0
                else None,
                "per_particle_relative_difference_percentiles": sfr_ratio_percentiles(
                    ds, [0, 5, 50, 95, 100]
                ),
                "star_forming_only_here": ds.attrs["star_forming_only_here"],
                "star_forming_only_in_snapshot": ds.attrs["star_forming_only_in_snapshot"],
            }
        _write(ds, output, snap, {"snapshot": str(snapshot), **describe(cfg)}, force)
        if into_copy is not None:
            copy = ds.drop_vars("sfr_snapshot", errors="ignore").load()
            add_to_copy(snap, copy, into_copy, force)
            click.echo(f"wrote {into_copy}", err=as_json)
        ds.close()
    if as_json:
        click.echo(json.dumps(figures, indent=2))
    else:
        line = f"wrote {output}: total SFR {figures['total_sfr_Msun_yr']:.5g} Msun/yr"
        if "total_sfr_snapshot_Msun_yr" in figures:
            line += (
                f" (snapshot: {figures['total_sfr_snapshot_Msun_yr']:.5g}, "
                f"{figures['total_relative_difference']:+.3%})"
            )
        click.echo(line)


@post.command("fof")
@SNAP
@click.option(
    "--b",
    "b",
    type=click.FloatRange(0, 1, min_open=True),
    default=0.2,
    show_default=True,
    help="Linking length in units of the mean interparticle spacing of the dark matter.",
)
@click.option(
    "--min-members",
    type=click.IntRange(2),
    default=32,
    show_default=True,
    help="Smallest group kept, in linked DM particles (GADGET-4's FOF_GROUP_MIN_LEN).",
)
@click.option(
    "--from-catalogue",
    "catalogue",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Instead of finding the groups, read GADGET-4's fof_subhalo_tab_NNN.hdf5 of "
    "SNAPSHOT into the same layout.",
)
@output_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def fof_cmd(snapshot, units_text, b, min_members, catalogue, output, force, as_json):
    """Friends-of-friends haloes of a cosmological SNAPSHOT, with M_200c / M_200m.

    The dark matter is linked (l = b times its mean spacing, periodic); gas and stars join
    the group of their nearest DM particle within l. Per halo: members and mass per type,
    centre of mass, potential-minimum centre, mean velocity, star formation rate, and
    spherical overdensities about the centre from all particles. Units: comoving kpc/h,
    1e10 Msun/h, peculiar km/s, Msun/yr (GADGET-4's catalogue units).
    """
    import time

    from hydrotools.io import check_not_input, check_output, write_dataset
    from hydrotools.post.haloes import find_haloes, read_gadget4_catalogue

    check_output(output, force)
    snap = _open(snapshot, units_text)
    check_not_input([output], [*snap.meta.files, catalogue])
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if not as_json:
            click.echo(f"[{time.perf_counter() - t0:6.1f} s] {msg}", err=True)

    if catalogue is not None:
        ds = read_gadget4_catalogue(catalogue, snap)
        params = _parameters(snapshot, catalogue=str(catalogue))
    else:
        with _stream() as stream:
            ds = find_haloes(snap, b=b, min_members=min_members, progress=say, stream=stream)
        params = _parameters(snapshot, b=b, min_members=min_members)
    write_dataset(ds, output, parameters=params, command=command_line(), force=force)
    n = int(ds.sizes["halo"])
    figures = {
        "haloes": n,
        "largest_members": int(ds["n_members"].values[0]) if n else 0,
        "largest_mass_1e10_Msun_h": float(ds["mass"].values[0]) if n else 0.0,
        "largest_M_200c_1e10_Msun_h": float(ds["M_200c"].values[0]) if n else 0.0,
        "redshift": float(ds.attrs["redshift"]),
    }
    if as_json:
        click.echo(json.dumps(figures, indent=2))
    else:
        click.echo(
            f"wrote {output}: {n} haloes at z = {figures['redshift']:.4g}; the largest "
            f"{figures['largest_members']} members, {figures['largest_mass_1e10_Msun_h']:.4g}"
            f" x 1e10 Msun/h (M_200c {figures['largest_M_200c_1e10_Msun_h']:.4g})"
        )


@post.command("massfunction")
@click.argument("haloes", type=click.Path(path_type=Path))
@click.option(
    "--bins-per-dex",
    type=click.FloatRange(0.5, 50),
    default=4.0,
    show_default=True,
    help="Mass bins per decade.",
)
@click.option(
    "--min-particles",
    type=click.IntRange(1),
    default=100,
    show_default=True,
    help="Lowest bin edge: the mass of this many DM particles.",
)
@_outputs
@click.option("--json", "as_json", is_flag=True, help="Print the bins as JSON.")
def massfunction_cmd(haloes, bins_per_dex, min_particles, output, png, force, as_json):
    """Halo mass function dn/dlnM [h^3 Mpc^-3] of HALOES (a `post fof` output or GADGET-4's
    fof_subhalo_tab) with Poisson errors, beside Sheth & Tormen (1999) for the FoF masses and
    Tinker et al. (2008) for M_200m, at the catalogue's redshift and cosmology (colossus)."""
    from hydrotools.io import check_not_input, check_output, write_dataset
    from hydrotools.plotting import plot_mass_function
    from hydrotools.post.haloes import mass_function_dataset, open_haloes

    check_output(output, force)
    if png is not None:
        check_output(png, force)
    check_not_input([output, png], [haloes])
    cat = open_haloes(haloes)
    ds = mass_function_dataset(cat, bins_per_dex=bins_per_dex, min_particles=min_particles)
    params = {"haloes": str(haloes), "bins_per_dex": bins_per_dex, "min_particles": min_particles}
    write_dataset(ds, output, parameters=params, command=command_line(), force=force)
    if as_json:
        rows = ds[["count_fof", "dndlnM_fof", "dndlnM_fof_error", "sheth_tormen"]]
        click.echo(json.dumps(rows.to_dataframe().reset_index().to_dict("records"), indent=2))
    else:
        click.echo(
            f"wrote {output}: {int(ds['count_fof'].sum())} haloes in {ds.sizes['M']} bins, "
            f"{ds.attrs['mass_range']}"
        )
    if png is not None:
        plot_mass_function(ds, png)
        click.echo(f"wrote {png}", err=as_json)


@post.command("sfh")
@SNAP
@click.option(
    "--bins",
    type=click.IntRange(1, 100000),
    default=20,
    show_default=True,
    help="Bins of equal cosmic time (of time, for a non-comoving snapshot) from the first "
    "star's formation to the snapshot.",
)
@_outputs
def sfh_cmd(snapshot, units_text, bins, output, png, force):
    """The cosmic star formation history of SNAPSHOT's stars: the comoving SFR density
    [Msun/yr/Mpc^3] against redshift from their formation times and masses, with Poisson
    errors, beside Hernquist & Springel (2003) and Madau & Dickinson (2014), and the stellar
    mass fraction.

    GADGET-4's StellarFormationTime is the scale factor when ComovingIntegrationOn is 1 (the
    time otherwise); SWIFT's BirthScaleFactors or BirthTimes. The gas's own StarFormationRate,
    when stored, is compared with the last bin.
    """
    from hydrotools.io import check_not_input, check_output
    from hydrotools.plotting import plot_star_formation_history
    from hydrotools.post.sfh import read_stars, star_history

    check_output(output, force)
    if png is not None:
        check_output(png, force)
    snap = _open(snapshot, units_text)
    check_not_input([output, png], snap.meta.files)
    with _stream() as stream:
        ds = star_history(read_stars(snap, stream=stream), bins)
    # a comoving SFR density, read from the stored values whatever the frame
    ds.attrs.setdefault("units_frame", "comoving" if snap.meta.comoving else "physical")
    _write(ds, output, snap, _parameters(snapshot, bins=bins), force)
    line = f"wrote {output}: {ds.attrs['n_stars']} stars in {bins} bins"
    if "gas_sfrd" in ds.attrs:
        line += (
            f"; last bin {float(ds['sfrd'][-1]):.4g} +- {float(ds['sfrd_error'][-1]):.2g}, gas "
            f"{ds.attrs['gas_sfrd']:.4g} Msun/yr/Mpc^3 ({ds.attrs['last_bin_minus_gas_sigma']:+.2f}"
            " sigma)"
        )
    click.echo(line)
    if png is not None:
        plot_star_formation_history(ds, png)
        click.echo(f"wrote {png}")
