"""Cooling and SH03 star formation evaluated for every gas particle of a snapshot.

The gas is taken as primordial H + He with the model's hydrogen fraction X: n_H = X rho / m_p.
Temperatures come from the specific internal energy u with the Katz96 equilibrium mean
molecular weight (iterated with the abundances, :meth:`CoolingModel.temperature`), not from a
code's own electron abundance, so every snapshot is treated alike.

Each chunk of particles is read and solved by one task of the pass
(:func:`hydrotools.post.chunked.run`, on any dask scheduler): :func:`cooling_per_particle` and
:func:`sfr_per_particle` hand each chunk's per-particle columns, in particle order, to a
:class:`~hydrotools.post.chunked.ParticleSink` (a netCDF file written as they come: bounded
memory) or gather them in memory, and add up the totals they report over the same chunks;
:func:`phase_of_gas` histograms each chunk's (rho, T) and adds the histograms.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from hydrotools.constants import GAMMA, M_PROTON, M_SUN, YEAR
from hydrotools.cooling import CoolingModel
from hydrotools.cooling.evolve import cooling_time
from hydrotools.cooling.model import SPECIES
from hydrotools.cooling.tables import SPECIES_LONG_NAMES, CoolingTableLookup
from hydrotools.errors import InputError
from hydrotools.post.chunked import (
    ParticleSink,
    Stream,
    concatenate,
    order_statistics,
    require,
    run,
)
from hydrotools.post.profiles import extent_combine, phase_dataset, phase_partial, phase_ranges
from hydrotools.sfr.sh03 import SH03Model


def _where(source: str, ids: np.ndarray, exc: InputError) -> InputError:
    """``exc`` with the file and the chunk of particles it arose in."""
    return InputError(f"{source}: {exc} (among the particles with IDs {ids.min()} to {ids.max()})")


def _check_positive(ctx: dict[str, Any], part: dict[str, np.ndarray], names: list[str]) -> None:
    """Name the file, field and first particle whose value is not finite and > 0."""
    for name in names:
        bad = ~(np.isfinite(part[name]) & (part[name] > 0))
        if np.any(bad):
            k = int(np.argmax(bad))
            value = float(part[name][k])
            raise InputError(
                f"{ctx['source']}: PartType0/{name} = {value!r} {ctx['units'][name]} at "
                f"ParticleID {part['ParticleIDs'][k]} (must be finite and > 0)"
            )


def _context(gas: xr.Dataset, names: list[str], **kw: Any) -> dict[str, Any]:
    """What a per-chunk function needs of the snapshot (picklable: no dask arrays)."""
    return {
        "source": gas.attrs.get("source", "snapshot"),
        "units": {n: gas[n].attrs.get("units", "") for n in names},
        **kw,
    }


#: (units, long_name) of the columns of :func:`cooling_per_particle`
COOLING_ATTRS = {
    "ParticleIDs": ("1", "particle identifier"),
    "n_H": ("cm^-3", "hydrogen number density X rho / m_p"),
    "T": ("K", "temperature (Katz96 equilibrium mu)"),
    "mu": ("1", "mean molecular weight"),
    "net_cooling": ("erg s^-1 cm^-3", "net cooling rate Lambda_net (cooling - heating)"),
    "cooling_time": ("s", "cooling time u rho / |Lambda_net|"),
    "du_dt": ("erg g^-1 s^-1", "radiative du/dt = -Lambda_net / rho"),
} | {s: ("1", f"equilibrium abundance {SPECIES_LONG_NAMES[s]}") for s in SPECIES}
COOLING_OUTPUTS = ["n_H", "T", "mu", "net_cooling", *SPECIES, "cooling_time", "du_dt"]


def _cooling_chunk(ctx: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict:
    """One chunk of :func:`cooling_per_particle`: its columns, and the luminosity it adds."""
    model, table = ctx["model"], ctx["table"]
    _check_positive(ctx, part, ["Density", "InternalEnergy"])
    rho, u = part["Density"], part["InternalEnergy"]
    nH = model.hydrogen_fraction * rho / M_PROTON
    try:
        T = model.temperature(nH, u)
        eq = model.channels(nH, T)
        net = eq["net_cooling"] if table is None else table.net_cooling(nH, T)
    except InputError as exc:
        raise _where(ctx["source"], part["ParticleIDs"], exc) from None
    with np.errstate(divide="ignore"):
        t_cool = cooling_time(u, rho, net)
    row = {"ParticleIDs": part["ParticleIDs"], "n_H": nH, "T": T, "mu": eq["mu"]}
    row |= {"net_cooling": net} | {s: eq[s] for s in SPECIES}
    row |= {"cooling_time": t_cool, "du_dt": -net / rho}
    columns = {k: np.asarray(v, dtype=np.float64) for k, v in row.items() if k != "ParticleIDs"}
    columns = {"ParticleIDs": np.asarray(part["ParticleIDs"])} | columns
    luminosity = float(np.sum(net * part["Masses"] / rho)) if ctx["with_mass"] else 0.0
    return {"columns": columns, "luminosity": luminosity}


def _gather(sink: ParticleSink | None, totals: dict[str, Any], keys: tuple[str, ...]):
    """A ``fold`` for :func:`~hydrotools.post.chunked.run`: each result's columns to ``sink``
    (or kept in memory, ``totals["columns"]``), its ``keys`` added into ``totals``."""

    def fold(result: dict[str, Any]) -> None:
        if sink is not None:
            sink(result["columns"])
        else:
            totals.setdefault("parts", []).append(result["columns"])
        for k in keys:
            totals[k] = totals.get(k, 0) + result[k]

    return fold


def _combine_chunks(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two consecutive chunks' results of a per-particle pass as one."""
    out = {k: a[k] + b[k] for k in a if k != "columns"}
    return out | {"columns": concatenate(a["columns"], b["columns"])}


def _columns(
    totals: dict[str, Any], sink: ParticleSink | None, attrs: dict, chunk: int
) -> xr.Dataset:
    """The per-particle dataset: from the sink's file (lazy, ``chunk`` particles per dask
    block) or from the columns gathered in memory."""
    if sink is not None:
        return sink.dataset(chunk)
    parts = totals.get("parts", [])
    columns = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]} if parts else {}
    return xr.Dataset(
        {
            k: ("particle", v, {"units": attrs[k][0], "long_name": attrs[k][1]})
            for k, v in columns.items()
        }
    )


def cooling_per_particle(
    gas: xr.Dataset,
    model: CoolingModel,
    table: CoolingTableLookup | None = None,
    chunk_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    stream: Stream | None = None,
    sink: ParticleSink | None = None,
) -> xr.Dataset:
    """Katz96 equilibrium state, net cooling rate and cooling time of every gas particle.

    Parameters
    ----------
    gas : xarray.Dataset
        PartType0 of a snapshot (cgs): Density, InternalEnergy, ParticleIDs; with Masses, the
        net cooling luminosity too.
    model : CoolingModel
        Hydrogen fraction, UV background and redshift.
    table : CoolingTableLookup, optional
        Take Lambda_net from this table (bilinear in log n_H, log T) instead of solving the
        rates directly; the abundances and T are solved directly either way. It must have
        been built with the model's X and UV background
        (:meth:`~hydrotools.cooling.tables.CoolingTableLookup.check_model`).
    chunk_size : int, optional
        Particles evaluated at a time (default: the stream's).
    progress : callable, optional
        Called with the number of particles done.
    stream : Stream, optional
        Scheduler, workers and memory limit (default: one thread).
    sink : ParticleSink, optional
        Write the columns to its file as they come (bounded memory) instead of gathering
        them; the result then reads that file lazily.

    Returns
    -------
    xarray.Dataset
        Over ``particle`` (N,): ``ParticleIDs``, ``n_H`` [cm^-3], ``T`` [K], ``mu``, the six
        abundances, ``net_cooling`` Lambda_net [erg s^-1 cm^-3] (> 0 cooling),
        ``cooling_time`` u rho / |Lambda_net| [s] and ``du_dt`` -Lambda_net / rho [erg g^-1 s^-1].
        With Masses, ``attrs["net_cooling_luminosity_erg_s"]``: sum of Lambda_net m / rho [erg
        s^-1], summed per chunk then over the chunks.
    """
    need = ["ParticleIDs", "Density", "InternalEnergy"]
    require(gas, need, "post cooling")
    if table is not None:
        table.check_model(model)
    with_mass = "Masses" in gas
    names = [*need, "Masses"] if with_mass else need
    ctx = _context(gas, names, model=model, table=table, with_mass=with_mass)
    stream = stream or Stream()
    chunk = chunk_size or stream.chunk(8 * (4 + len(COOLING_ATTRS)), 0, "post cooling")
    if sink is not None:
        sink.describe(COOLING_ATTRS)
    totals: dict[str, Any] = {}
    run(
        gas,
        names,
        functools.partial(_cooling_chunk, ctx),
        stream,
        chunk,
        combine=_combine_chunks,
        fold=_gather(sink, totals, ("luminosity",)),
        progress=progress,
    )
    ds = _columns(totals, sink, COOLING_ATTRS, chunk)
    _describe(ds, gas, "post_cooling")
    ds.attrs.update(
        redshift=model.redshift,
        hydrogen_fraction=model.hydrogen_fraction,
        uvb=type(model.uvb).__name__,
        net_cooling_from="table" if table is not None else "direct",
    )
    if with_mass:
        ds.attrs["net_cooling_luminosity_erg_s"] = float(totals.get("luminosity", 0.0))
    return ds


def _phase_chunk(ctx: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict:
    """One chunk of :func:`phase_of_gas`: its extent in (log rho, log T) (``ranges`` None)
    or its mass histogram."""
    model = ctx["model"]
    _check_positive(ctx, part, ["Density", "InternalEnergy"])
    try:
        T = model.temperature(
            model.hydrogen_fraction * part["Density"] / M_PROTON, part["InternalEnergy"]
        )
    except InputError as exc:
        raise _where(ctx["source"], part["ParticleIDs"], exc) from None
    return phase_partial(
        part["Density"] * ctx["rho_scale"], T, part["Masses"], ctx["ranges"], ctx["bins"]
    )


def phase_of_gas(
    gas: xr.Dataset,
    model: CoolingModel,
    *,
    bins: int = 100,
    rho_scale: float = 1.0,
    chunk_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    stream: Stream | None = None,
) -> xr.Dataset:
    """Mass-weighted (log rho, log T) phase diagram of gas, T from u (Katz96 equilibrium mu),
    in two passes over the chunks: the extent, then the histogram (T is solved in both).

    Parameters
    ----------
    gas : xarray.Dataset
        PartType0 in physical cgs: ParticleIDs, Density, InternalEnergy, Masses.
    model : CoolingModel
    bins : int
    rho_scale : float
        The density axis is Density x this (a^3: comoving densities); T from the physical
        density whatever it is.
    chunk_size, progress, stream
        As :func:`cooling_per_particle`; progress counts both passes.

    Returns
    -------
    xarray.Dataset
        :func:`~hydrotools.post.profiles.phase_dataset`'s layout; each chunk's histogram is
        numpy's over the same bins, the bin masses summed over the chunks.
    """
    names = ["ParticleIDs", "Density", "InternalEnergy", "Masses"]
    require(gas, names, "a phase diagram")
    stream = stream or Stream()
    chunk = chunk_size or stream.chunk(8 * 12, 8 * bins * bins, "post phase")
    n = gas.sizes["particle"]
    done = (lambda k: progress(k)) if progress else None
    with stream.session() as runner:
        ctx = _context(gas, names, model=model, rho_scale=rho_scale, ranges=None, bins=bins)
        ext = run(
            gas,
            names,
            functools.partial(_phase_chunk, ctx),
            runner,
            chunk,
            combine=extent_combine,
            progress=done,
        )
        ranges = phase_ranges(ext)
        ctx = ctx | {"ranges": ranges}
        hist = run(
            gas,
            names,
            functools.partial(_phase_chunk, ctx),
            runner,
            chunk,
            progress=(lambda k: progress(n + k)) if progress else None,
        )
    return phase_dataset(hist, ranges, bins)


#: (units, long_name) of the columns of :func:`sfr_per_particle`
SFR_ATTRS = {
    "ParticleIDs": ("1", "particle identifier"),
    "x_cold": ("1", "SH03 cold cloud mass fraction x"),
    "P_eff": ("erg cm^-3", "SH03 effective pressure"),
    "u_eff": ("erg g^-1", "SH03 effective specific energy"),
    "t_star": ("yr", "SH03 star formation timescale t* (inf below threshold)"),
    "sfr": ("Msun yr^-1", "SH03 star formation rate (1 - beta) x m / t*"),
    "sfr_snapshot": ("Msun yr^-1", "star formation rate stored in the snapshot"),
}


def _sfr_chunk(ctx: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict:
    """One chunk of :func:`sfr_per_particle`: its columns and the sums it adds."""
    model, min_density = ctx["model"], ctx["min_density"]
    _check_positive(ctx, part, ["Density", "Masses"])
    try:
        res = model.evaluate(part["Density"])
    except InputError as exc:
        raise _where(ctx["source"], part["ParticleIDs"], exc) from None
    row = {k: np.array(res[k], dtype=np.float64) for k in ("x_cold", "P_eff", "u_eff", "t_star")}
    row["sfr"] = np.asarray(res["sfr_per_mass"] * part["Masses"] / M_SUN, dtype=np.float64)
    thin = part["Density"] < min_density  # ordinary gas, however dense physically
    if np.any(thin):
        row["x_cold"][thin], row["sfr"][thin], row["t_star"][thin] = 0.0, 0.0, np.inf
        row["u_eff"][thin] = model.u_4
        row["P_eff"][thin] = (GAMMA - 1.0) * part["Density"][thin] * model.u_4
    out = {"total_sfr": float(np.sum(row["sfr"])), "star_forming": int(np.sum(row["sfr"] > 0))}
    if ctx["own"]:
        theirs = np.asarray(part["StarFormationRate"] * YEAR / M_SUN, dtype=np.float64)
        row["sfr_snapshot"] = theirs
        ours = row["sfr"]
        out |= {
            "total_sfr_snapshot": float(np.sum(theirs)),
            "both": int(np.sum((ours > 0) & (theirs > 0))),
            "only_here": int(np.sum((ours > 0) & (theirs == 0))),
            "only_in_snapshot": int(np.sum((ours == 0) & (theirs > 0))),
        }
    return out | {"columns": {"ParticleIDs": np.asarray(part["ParticleIDs"])} | row}


def sfr_per_particle(
    gas: xr.Dataset,
    model: SH03Model,
    chunk_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    min_density: float = 0.0,
    stream: Stream | None = None,
    sink: ParticleSink | None = None,
) -> xr.Dataset:
    """SH03 quasi-static state and star formation rate of every gas particle.

    Parameters
    ----------
    gas : xarray.Dataset
        PartType0 (cgs): Density, Masses, ParticleIDs; a code's own ``StarFormationRate`` is
        carried along for comparison when present.
    model : SH03Model
    chunk_size : int, optional
    progress : callable, optional
    min_density : float
        A second threshold [g cm^-3, physical]: gas below it is ordinary whatever the SH03
        threshold says (GADGET-4's ``CritOverDensity`` criterion of cosmological runs,
        ``sfr_eos.cc``: an overdensity of the mean baryon density, so that no stars form in
        the dense but uncollapsed gas of high redshift). 0: none.
    stream, sink
        As :func:`cooling_per_particle`.

    Returns
    -------
    xarray.Dataset
        Over ``particle``: ``ParticleIDs``, ``x_cold``, ``P_eff`` [erg cm^-3], ``u_eff``
        [erg g^-1], ``t_star`` [yr] (inf below the threshold), ``sfr`` [Msun yr^-1] =
        (1 - beta) x m / t* and, if the snapshot has one, ``sfr_snapshot`` [Msun yr^-1].
        ``attrs``: ``total_sfr`` (and ``total_sfr_snapshot``) [Msun yr^-1], the threshold
        ``n_H_threshold`` [cm^-3] and ``min_density`` [g cm^-3]; ``star_forming`` (and
        ``star_forming_both``, ``star_forming_only_here``,
        ``star_forming_only_in_snapshot``) particle counts; sums over the chunks.
    """
    need = ["ParticleIDs", "Density", "Masses"]
    require(gas, need, "post sfr")
    own = "StarFormationRate" in gas
    names = [*need, "StarFormationRate"] if own else need
    ctx = _context(gas, names, model=model, min_density=float(min_density), own=own)
    stream = stream or Stream()
    chunk = chunk_size or stream.chunk(8 * 16, 0, "post sfr")
    attrs = SFR_ATTRS if own else {k: v for k, v in SFR_ATTRS.items() if k != "sfr_snapshot"}
    if sink is not None:
        sink.describe(attrs)
    keys = ("total_sfr", "star_forming")
    if own:
        keys += ("total_sfr_snapshot", "both", "only_here", "only_in_snapshot")
    totals: dict[str, Any] = {}
    run(
        gas,
        names,
        functools.partial(_sfr_chunk, ctx),
        stream,
        chunk,
        combine=_combine_chunks,
        fold=_gather(sink, totals, keys),
        progress=progress,
    )
    ds = _columns(totals, sink, attrs, chunk)
    _describe(ds, gas, "post_sfr")
    ds.attrs.update(
        total_sfr=float(totals.get("total_sfr", 0.0)),
        star_forming=int(totals.get("star_forming", 0)),
        n_H_threshold=model.nH_th,
        min_density=float(min_density),
    )
    if own:
        ds.attrs.update(
            total_sfr_snapshot=float(totals.get("total_sfr_snapshot", 0.0)),
            star_forming_both=int(totals.get("both", 0)),
            star_forming_only_here=int(totals.get("only_here", 0)),
            star_forming_only_in_snapshot=int(totals.get("only_in_snapshot", 0)),
        )
    return ds


def _describe(ds: xr.Dataset, gas: xr.Dataset, kind: str) -> None:
    """The snapshot's source, code and time in a per-particle dataset's attributes."""
    ds.attrs.update(
        kind=kind,
        source=gas.attrs.get("source", ""),
        code=gas.attrs.get("code", ""),
        time=gas.attrs.get("time", 0.0),
    )


def _column(name: str, part: dict[str, np.ndarray]) -> np.ndarray:
    return part[name]


def _sfr_ratio(part: dict[str, np.ndarray]) -> np.ndarray:
    """ours / theirs - 1 where both rates are > 0, NaN (left out) elsewhere."""
    ours, theirs = part["sfr"], part["sfr_snapshot"]
    both = (ours > 0) & (theirs > 0)
    out = np.full(ours.shape, np.nan)
    out[both] = ours[both] / theirs[both] - 1
    return out


#: particles per chunk of the passes over a command's own per-particle output
READ_BACK_CHUNK = 1 << 20


def median_of(ds: xr.Dataset, name: str) -> float:
    """:func:`numpy.median` of a per-particle column (NaN left out), streamed over the
    dataset (a pass's output read back from its file: bounded memory)."""
    (value,), _ = order_statistics(
        ds,
        [name],
        functools.partial(_column, name),
        [50.0],
        Stream("sync"),
        READ_BACK_CHUNK,
        median=True,
    )
    return float(value)


def sfr_ratio_percentiles(ds: xr.Dataset, quantiles: list[float]) -> dict[str, float]:
    """Percentiles of sfr / sfr_snapshot - 1 over the particles where both are > 0
    (:func:`numpy.percentile`'s, streamed); empty when there are none."""
    values, n = order_statistics(
        ds, ["sfr", "sfr_snapshot"], _sfr_ratio, quantiles, Stream("sync"), READ_BACK_CHUNK
    )
    return {str(q): float(v) for q, v in zip(quantiles, values, strict=True)} if n else {}
