"""Radial and cylindrical profiles and mass-weighted phase diagrams, streamed over chunks
(:func:`hydrotools.post.chunked.run`: each chunk's bin sums or histogram is a partial result,
the partials are added)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.post.chunked import Bad, BadValues, Stream, require, run, time_attrs


def _offsets(x: np.ndarray, center: np.ndarray, box: np.ndarray, periodic: bool) -> np.ndarray:
    d = x - center
    if periodic:
        d -= box * np.round(d / box)
    return d


def profile(
    ds: xr.Dataset,
    *,
    fields: tuple[str, ...] = (),
    center: np.ndarray | None = None,
    bins: int = 32,
    r_max: float | None = None,
    log: bool = False,
    cylinder_axis: int | None = None,
    height: float | None = None,
    chunk_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    stream: Stream | None = None,
) -> xr.Dataset:
    """Mass-weighted radial (spherical) or cylindrical profile of particles.

    Parameters
    ----------
    ds : xarray.Dataset
        Particles (cgs) with Coordinates, Masses and ``fields``.
    fields : tuple of str
        Profiled as mass-weighted means per bin.
    center : numpy.ndarray, shape (3,), optional
        Centre [cm]; default the box centre. Periodic boxes use minimum-image offsets.
    bins : int
    r_max : float, optional
        Outer radius [cm]; default half the smallest box side.
    log : bool
        Logarithmic bins from r_max / 1000 (else linear from 0).
    cylinder_axis : int, optional
        Cylindrical radius about this axis through ``center`` (0, 1, 2) instead of spherical.
    height : float, optional
        Only particles within |z| < height / 2 of the centre along the cylinder axis [cm];
        default the whole box.
    chunk_size : int, optional
        Particles per chunk (default: the stream's).
    progress : callable, optional
        Called with the particles done as chunks complete.
    stream : Stream, optional
        Scheduler, workers and memory limit of the pass (default: one thread).

    Returns
    -------
    xarray.Dataset
        Over ``r`` (bin centres [cm], with ``r_lo``, ``r_hi`` edges): ``mass`` [g],
        ``count``, ``density`` (mass / shell volume [g cm^-3]) or ``surface_density``
        (mass / annulus area [g cm^-2]) for cylinders, and each field's mass-weighted mean
        (NaN in empty bins).

    Raises
    ------
    InputError
        For a missing field, bad bins, or values that would put NaN or inf into the bins
        (:class:`~hydrotools.post.chunked.BadValues`: counted over the whole file).
    """
    require(ds, ["Coordinates", "Masses", *fields], "a profile")
    box = np.asarray(ds.attrs["box_cm"], dtype=float)
    periodic = bool(ds.attrs.get("periodic", 1))
    center = box / 2 if center is None else np.asarray(center, dtype=float)
    r_max = float(box.min() / 2 if r_max is None else r_max)
    if not r_max > 0 or bins < 1:
        raise InputError(f"profile r_max {r_max!r} and bins {bins!r} must be > 0")
    edges = np.geomspace(r_max / 1000, r_max, bins + 1) if log else np.linspace(0, r_max, bins + 1)
    names = list(dict.fromkeys(["Coordinates", "Masses", *fields]))
    geometry = {
        "center": center,
        "box": box,
        "periodic": periodic,
        "edges": edges,
        "cylinder_axis": cylinder_axis,
        "height": height,
        "fields": tuple(fields),
        "names": names,
    }
    stream = stream or Stream()
    if chunk_size is None:
        chunk_size = stream.chunk(8 * (5 + len(fields)), 8 * bins * (2 + len(fields)), "a profile")
    result = (
        run(
            ds,
            names,
            functools.partial(_profile_chunk, geometry),
            stream,
            chunk_size,
            progress=progress,
        )
        or {}
    )
    BadValues(ds).refuse(result.get("bad"), "a profile")
    mass = result.get("mass", np.zeros(bins))
    count = result.get("count", np.zeros(bins))
    sums = result.get("sums", np.zeros((len(fields), bins)))
    lo, hi = edges[:-1], edges[1:]
    coords = {
        "r": ("r", 0.5 * (lo + hi), {"units": "cm", "long_name": "bin centre radius"}),
        "r_lo": ("r", lo, {"units": "cm", "long_name": "inner bin edge"}),
        "r_hi": ("r", hi, {"units": "cm", "long_name": "outer bin edge"}),
    }
    data = {
        "mass": ("r", mass, {"units": "g", "long_name": "mass in bin"}),
        "count": ("r", count, {"units": "1", "long_name": "particles in bin"}),
    }
    if cylinder_axis is None:
        vol = 4.0 / 3.0 * np.pi * (hi**3 - lo**3)
        data["density"] = ("r", mass / vol, {"units": "g cm^-3", "long_name": "shell density"})
    else:
        area = np.pi * (hi**2 - lo**2)
        data["surface_density"] = (
            "r",
            mass / area,
            {"units": "g cm^-2", "long_name": "annulus surface density"},
        )
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, name in enumerate(fields):
            data[name] = (
                "r",
                sums[k] / mass,
                {
                    "units": ds[name].attrs["units"],
                    "long_name": f"mass-weighted {ds[name].attrs['long_name']}",
                },
            )
    out = xr.Dataset(data, coords=coords)
    out.attrs.update(
        kind="post_profile",
        geometry="spherical"
        if cylinder_axis is None
        else f"cylindrical about {'xyz'[cylinder_axis]}",
        center_cm=center.tolist(),
        source=ds.attrs.get("source", ""),
        **time_attrs(ds),
    )
    return out


def _profile_chunk(g: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict[str, Any]:
    """One chunk's bin sums: mass, count and mass x field per bin (:func:`profile`)."""
    bad = Bad.of(part, g["names"], offset)
    if bad:
        return {"bad": bad}
    edges, fields, axis = g["edges"], g["fields"], g["cylinder_axis"]
    bins = edges.size - 1
    d = _offsets(part["Coordinates"], g["center"], g["box"], g["periodic"])
    m = part["Masses"]
    keep = np.ones(len(m), dtype=bool)
    if axis is None:
        r = np.sqrt((d * d).sum(axis=1))
    else:
        others = [a for a in range(3) if a != axis]
        r = np.sqrt((d[:, others] ** 2).sum(axis=1))
        if g["height"] is not None:
            keep = np.abs(d[:, axis]) < g["height"] / 2
    idx = np.searchsorted(edges, r[keep], side="right") - 1
    ok = (idx >= 0) & (idx < bins)
    idx, mk = idx[ok], m[keep][ok]
    sums = np.zeros((len(fields), bins))
    for k, name in enumerate(fields):
        sums[k] = np.bincount(idx, mk * part[name][keep][ok], bins)
    return {
        "mass": np.bincount(idx, mk, bins).astype(float),
        "count": np.bincount(idx, None, bins).astype(float),
        "sums": sums,
    }


def phase_diagram(
    rho: np.ndarray,
    T: np.ndarray,
    mass: np.ndarray,
    *,
    rho_range: tuple[float, float] | None = None,
    T_range: tuple[float, float] | None = None,
    bins: int = 100,
) -> xr.Dataset:
    """Mass-weighted histogram of gas in (log rho, log T) of arrays in memory: one chunk of
    what :func:`hydrotools.post.physics.phase_of_gas` streams.

    Parameters
    ----------
    rho, T, mass : numpy.ndarray, shape (N,)
        Density [g cm^-3], temperature [K], mass [g].
    rho_range, T_range : (float, float), optional
        Histogram limits; default the data's extent.
    bins : int

    Returns
    -------
    xarray.Dataset
        :func:`phase_dataset`.
    """
    rho, T, mass = (np.asarray(a, dtype=float) for a in (rho, T, mass))
    ranges = None
    if rho_range and T_range:
        ranges = [tuple(np.log10(rho_range)), tuple(np.log10(T_range))]
    else:
        ranges = phase_ranges(phase_partial(rho, T, mass, None, bins))
        if rho_range:
            ranges[0] = tuple(np.log10(rho_range))
        if T_range:
            ranges[1] = tuple(np.log10(T_range))
    return phase_dataset(phase_partial(rho, T, mass, ranges, bins), ranges, bins)


def phase_ranges(ext: dict[str, Any] | None) -> list[tuple[float, float]]:
    """The histogram limits (log10) of an extent of :func:`phase_partial`."""
    if ext is None or not np.all(np.isfinite(ext["extent"])):
        raise InputError("phase diagram: no particles")
    e = ext["extent"]
    return [(-e[0], e[1] + 1e-9), (-e[2], e[3] + 1e-9)]


def phase_partial(
    rho: np.ndarray, T: np.ndarray, mass: np.ndarray, ranges: Any, bins: int
) -> dict[str, Any]:
    """One chunk's part of a phase diagram: with ``ranges`` None its extent ``(-min log rho,
    max log rho, -min log T, max log T)`` (combined with :func:`numpy.maximum`), else the
    mass histogram over ``ranges`` (log10 limits) and the mass (added).

    Raises
    ------
    InputError
        If a density or temperature is not finite and > 0.
    """
    for name, a in (("rho", rho), ("T", T)):
        if not np.all(np.isfinite(a) & (a > 0)):
            raise InputError(f"phase diagram: {name} must be finite and > 0 for every particle")
    lr, lt = np.log10(rho), np.log10(T)
    if ranges is None:
        if lr.size == 0:
            return {"extent": np.full(4, -np.inf)}
        return {"extent": np.array([-lr.min(), lr.max(), -lt.min(), lt.max()])}
    H, _, _ = np.histogram2d(lr, lt, bins=bins, range=ranges, weights=mass)
    return {"mass": H, "total": float(np.sum(mass))}


def extent_combine(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two chunks' extents as one (:func:`phase_partial`)."""
    return {"extent": np.maximum(a["extent"], b["extent"])}


def phase_dataset(hist: dict[str, Any], ranges: Any, bins: int) -> xr.Dataset:
    """The phase-diagram dataset of the added histograms of :func:`phase_partial`."""
    H = hist["mass"]
    _, er, et = np.histogram2d([], [], bins=bins, range=ranges)
    cr, ct = 0.5 * (er[1:] + er[:-1]), 0.5 * (et[1:] + et[:-1])
    return xr.Dataset(
        {
            "mass": (("log_rho", "log_T"), H, {"units": "g", "long_name": "gas mass in bin"}),
            "mass_fraction": (
                ("log_rho", "log_T"),
                H / hist["total"],
                {"units": "1", "long_name": "fraction of the gas mass"},
            ),
        },
        coords={
            "log_rho": ("log_rho", cr, {"units": "log10(g cm^-3)", "long_name": "log10 density"}),
            "log_T": ("log_T", ct, {"units": "log10(K)", "long_name": "log10 temperature"}),
        },
        attrs={"kind": "post_phase"},
    )
