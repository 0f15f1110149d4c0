"""Radial and cylindrical profiles and mass-weighted phase diagrams, streamed over chunks
(profiles: numpy chunks accumulated in turn; phase diagrams: dask reductions)."""

from __future__ import annotations

from collections.abc import Callable

import dask
import dask.array as da
import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.post.chunked import chunks, require, time_attrs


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
    chunk_size: int = 1 << 20,
    progress: Callable[[int], None] | None = None,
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

    Returns
    -------
    xarray.Dataset
        Over ``r`` (bin centres [cm], with ``r_lo``, ``r_hi`` edges): ``mass`` [g],
        ``count``, ``density`` (mass / shell volume [g cm^-3]) or ``surface_density``
        (mass / annulus area [g cm^-2]) for cylinders, and each field's mass-weighted mean.
    """
    require(ds, ["Coordinates", "Masses", *fields], "a profile")
    box = np.asarray(ds.attrs["box_cm"], dtype=float)
    periodic = bool(ds.attrs.get("periodic", 1))
    center = box / 2 if center is None else np.asarray(center, dtype=float)
    r_max = float(box.min() / 2 if r_max is None else r_max)
    if not r_max > 0 or bins < 1:
        raise InputError(f"profile r_max {r_max!r} and bins {bins!r} must be > 0")
    edges = np.geomspace(r_max / 1000, r_max, bins + 1) if log else np.linspace(0, r_max, bins + 1)
    mass = np.zeros(bins)
    count = np.zeros(bins)
    sums = np.zeros((len(fields), bins))
    done = 0
    for part in chunks(ds, ["Coordinates", "Masses", *fields], chunk_size):
        d = _offsets(part["Coordinates"], center, box, periodic)
        m = part["Masses"]
        keep = np.ones(len(m), dtype=bool)
        if cylinder_axis is None:
            r = np.sqrt((d * d).sum(axis=1))
        else:
            others = [a for a in range(3) if a != cylinder_axis]
            r = np.sqrt((d[:, others] ** 2).sum(axis=1))
            if height is not None:
                keep = np.abs(d[:, cylinder_axis]) < height / 2
        idx = np.searchsorted(edges, r[keep], side="right") - 1
        ok = (idx >= 0) & (idx < bins)
        idx, mk = idx[ok], m[keep][ok]
        mass += np.bincount(idx, mk, bins)
        count += np.bincount(idx, None, bins)
        for k, name in enumerate(fields):
            sums[k] += np.bincount(idx, mk * part[name][keep][ok], bins)
        done += len(m)
        if progress is not None:
            progress(done)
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


def phase_diagram(
    rho: np.ndarray | da.Array,
    T: np.ndarray | da.Array,
    mass: np.ndarray | da.Array,
    *,
    rho_range: tuple[float, float] | None = None,
    T_range: tuple[float, float] | None = None,
    bins: int = 100,
) -> xr.Dataset:
    """Mass-weighted histogram of gas in (log rho, log T), reduced over dask blocks.

    Parameters
    ----------
    rho, T, mass : numpy.ndarray or dask.array.Array, shape (N,)
        Density [g cm^-3], temperature [K], mass [g]; dask arrays are read block by block
        (T's blocks), so only the histogram is ever held.
    rho_range, T_range : (float, float), optional
        Histogram limits; default the data's extent (a first pass over the blocks; the
        histogram is the second, so a lazy T is computed twice).
    bins : int

    Returns
    -------
    xarray.Dataset
        ``mass`` [g] over ``(log_rho, log_T)`` bin centres [log10 g cm^-3, log10 K] and
        ``mass_fraction`` (mass over total gas mass). Each block's histogram is numpy's
        (the same bins for every particle); bin masses are summed over the blocks, which
        changes them only by round-off from one whole-array histogram.
    """
    T = T if isinstance(T, da.Array) else da.from_array(np.asarray(T), chunks=-1)
    rho, mass = (
        a.rechunk(T.chunks) if isinstance(a, da.Array) else da.from_array(np.asarray(a), T.chunks)
        for a in (rho, mass)
    )
    valid = [da.all(da.isfinite(a) & (a > 0)) for a in (rho, T)]
    # logs of valid values only (an invalid one raises below, without numpy's warnings)
    lr, lt = (da.log10(da.where(ok, a, 1.0)) for ok, a in ((rho > 0, rho), (T > 0, T)))
    extent = [lr.min(), lr.max(), lt.min(), lt.max()] if not (rho_range and T_range) else []
    *valid, total, extent = dask.compute(*valid, mass.sum(), extent)
    for name, ok in zip(("rho", "T"), valid, strict=True):
        if not ok:
            raise InputError(f"phase diagram: {name} must be finite and > 0 for every particle")
    rr = np.log10(rho_range) if rho_range else (extent[0], extent[1] + 1e-9)
    tr = np.log10(T_range) if T_range else (extent[2], extent[3] + 1e-9)
    H, er, et = dask.compute(*da.histogram2d(lr, lt, bins=bins, range=[rr, tr], weights=mass))
    cr, ct = 0.5 * (er[1:] + er[:-1]), 0.5 * (et[1:] + et[:-1])
    return xr.Dataset(
        {
            "mass": (("log_rho", "log_T"), H, {"units": "g", "long_name": "gas mass in bin"}),
            "mass_fraction": (
                ("log_rho", "log_T"),
                H / total,
                {"units": "1", "long_name": "fraction of the gas mass"},
            ),
        },
        coords={
            "log_rho": ("log_rho", cr, {"units": "log10(g cm^-3)", "long_name": "log10 density"}),
            "log_T": ("log_T", ct, {"units": "log10(K)", "long_name": "log10 temperature"}),
        },
        attrs={"kind": "post_phase"},
    )
