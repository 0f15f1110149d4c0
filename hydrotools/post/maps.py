"""Maps, profiles and phase diagrams of snapshot particles.

* Projections (column density and mass-weighted means along a line of sight) deposit each
  particle's kernel integrated through the whole box along the axis,
  Sigma(R) = sum_b m_b F(R_b / H_b) / H_b^2 with F(s) = int W(sqrt(s^2 + t^2), 1) dt (the
  kernel of :mod:`hydrotools.sph.kernels`, support 1), tabulated once in s^2 (the column of
  the seed's "Discretization" interpolant f = rho); a mass-weighted mean of q is
  sum_b m_b q_b F_b / H_b^2 over the column density.
* Slices evaluate the same sums with W itself at the plane's distance (the seed's density
  sum and interpolant at the pixel centres, each particle with its own H_b: a scatter).
* A particle whose support covers no pixel centre (H_b below the pixel size) puts its whole
  column into the pixel that holds it, so a projection conserves mass at any resolution.

Everything here streams over particle chunks (:func:`hydrotools.post.chunked.run`): each
chunk's pixel sums are a partial map, the partial maps are added, so snapshots larger than
memory are processed piece by piece on any dask scheduler.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.post.chunked import Bad, BadValues, Stream, require, run, time_attrs
from hydrotools.sph.kernels import KERNELS, evaluate, kernel_values

_JIT = {"cache": True, "nogil": True}

#: Number of s^2 samples of the projected-kernel table.
N_TABLE = 4096


@functools.lru_cache(maxsize=4)
def projected_kernel_table(kernel: str, n: int = N_TABLE) -> np.ndarray:
    """F(s) = int W(sqrt(s^2 + t^2), H = 1) dt on a uniform grid of s^2 in [0, 1], shape (n,).

    The line-of-sight integral of the 3-D kernel of support 1 (so a particle's column at
    projected distance R is m F(R / H) / H^2); F(1) = 0 and int F 2 pi s ds = 1. Computed with
    256-point Gauss-Legendre quadrature in t on each side of the cubic spline's break at r = 1/2.
    """
    k = KERNELS[kernel]
    s2 = np.linspace(0.0, 1.0, n)
    x, wq = np.polynomial.legendre.leggauss(256)
    tmax = np.sqrt(np.maximum(1.0 - s2, 0.0))
    # the cubic spline's second derivative jumps at r = 1/2: split the t range there
    tb = np.sqrt(np.maximum(0.25 - s2, 0.0))
    out = np.zeros(n)
    for lo, hi in ((np.zeros(n), tb), (tb, tmax)):
        t = 0.5 * (hi - lo)[:, None] * x + 0.5 * (hi + lo)[:, None]
        r = np.sqrt(s2[:, None] + t * t)
        W = evaluate(k, 3, r.ravel(), 1.0)[0].reshape(r.shape)
        out += 2.0 * 0.5 * (hi - lo) * (W @ wq)
    out[-1] = 0.0
    out.flags.writeable = False  # shared by every caller (cached)
    return out


@numba.njit(inline="always", **_JIT)
def _table_value(table, q2):
    n = table.size - 1
    x = q2 * n
    i = int(x)
    if i >= n:  # q >= 1: outside the support
        return 0.0
    f = x - i
    return table[i] + f * (table[i + 1] - table[i])


@numba.njit(parallel=True, fastmath={"contract", "arcp", "nsz"}, **_JIT)
def deposit(
    u,
    v,
    w,
    H,
    weight,
    values,
    u0,
    v0,
    pix,
    nu,
    nv,
    period_u,
    period_v,
    slice_at,
    table,
    kernel,
    n_chunks,
    maps,
):
    """Add every particle's kernel to pixel maps (in parallel over particle chunks).

    The seed's density sum rho(r) = sum_b m_b W(r - r_b, H_b) ("Discretization"), at pixel
    centres on a plane (slice) or integrated along the line of sight (projection: the column
    sum_b m_b F(R_b / H_b) / H_b^2, module docstring); mass-weighted means add m_b q_b.

    Projection (``slice_at`` NaN): pixel (i, j) at (u0 + (i + 1/2) pix, v0 + (j + 1/2) pix)
    receives weight_b F(R^2 / H_b^2) / H_b^2 (``table``: :func:`projected_kernel_table`), R
    the pixel-particle distance in the (u, v) plane. Slice (``slice_at`` = w0): weight_b
    W(sqrt(R^2 + (w_b - w0)^2), H_b). ``maps[0]`` gets the weighted kernel, ``maps[1 + k]``
    the same times ``values[:, k]``. Periods > 0 wrap the plane (a periodic box seen whole).
    Unresolved particles (no pixel centre within H_b) go whole into their own pixel.

    Each of ``n_chunks`` contiguous particle ranges (one per thread) fills a private copy of
    the maps; the copies are added in order, so the result does not depend on scheduling.

    Shapes: u, v, w, H, weight (N,); values (N, K); maps (K + 1, nu, nv), accumulated.
    """
    n = u.size
    n_val = values.shape[1]
    size = (n + n_chunks - 1) // n_chunks
    private = np.zeros((n_chunks, n_val + 1, nu, nv))
    project = np.isnan(slice_at)
    for c in numba.prange(n_chunks):
        out = private[c]
        for b in range(c * size, min((c + 1) * size, n)):
            Hb = H[b]
            if project:
                amp = weight[b] / (Hb * Hb)
                dw2 = 0.0
            else:
                dw = w[b] - slice_at
                dw2 = dw * dw
                if dw2 >= Hb * Hb:
                    continue
                amp = weight[b]
            ci = (u[b] - u0) / pix - 0.5
            cj = (v[b] - v0) / pix - 0.5
            reach2 = (Hb * Hb - dw2) / (pix * pix)  # squared reach in pixels on the plane
            scale = pix * pix / (Hb * Hb)  # pixel^2 -> q^2
            dw2_H2 = dw2 / (Hb * Hb)
            reach = np.sqrt(reach2)
            i_lo = int(np.ceil(ci - reach))
            i_hi = int(np.floor(ci + reach))
            if period_u <= 0.0:
                i_lo, i_hi = max(i_lo, 0), min(i_hi, nu - 1)
            hit = False
            for i in range(i_lo, i_hi + 1):
                di2 = (i - ci) * (i - ci)
                if di2 >= reach2:
                    continue
                half = np.sqrt(reach2 - di2)  # the row's chord of the kernel circle
                j_lo = int(np.ceil(cj - half))
                j_hi = int(np.floor(cj + half))
                if period_v <= 0.0:
                    j_lo, j_hi = max(j_lo, 0), min(j_hi, nv - 1)
                ii = i % nu if period_u > 0.0 else i
                if j_hi < j_lo:
                    continue
                hit = True
                row = out[0, ii]
                for j in range(j_lo, j_hi + 1):
                    dj = j - cj
                    q2 = (di2 + dj * dj) * scale  # (R / H)^2 on the plane
                    if project:
                        kval = amp * _table_value(table, q2)
                    else:
                        kval = amp * kernel_values(kernel, 3, Hb * np.sqrt(q2 + dw2_H2), Hb)[0]
                    jj = j
                    if jj < 0 or jj >= nv:
                        jj %= nv
                    row[jj] += kval
                    for k in range(n_val):
                        out[1 + k, ii, jj] += kval * values[b, k]
            if not hit and project:
                i = int(np.floor(ci + 0.5))
                j = int(np.floor(cj + 0.5))
                if period_u > 0.0:
                    i %= nu
                if period_v > 0.0:
                    j %= nv
                if 0 <= i < nu and 0 <= j < nv:
                    total = weight[b] / (pix * pix)
                    out[0, i, j] += total
                    for k in range(n_val):
                        out[1 + k, i, j] += total * values[b, k]
    for c in range(n_chunks):
        maps += private[c]


def sph_map(
    gas: xr.Dataset,
    *,
    axis: int = 2,
    center: np.ndarray | None = None,
    width: float | None = None,
    npix: int = 256,
    fields: tuple[str, ...] = (),
    slice_at: float | None = None,
    chunk_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    stream: Stream | None = None,
) -> xr.Dataset:
    """Projection (or slice) of gas particles onto an ``npix`` x ``npix`` grid.

    Parameters
    ----------
    gas : xarray.Dataset
        From :meth:`~hydrotools.io.readers.Snapshot.particles` (cgs): needs Coordinates,
        Masses, SmoothingLength (support radius) and ``fields``.
    axis : int
        Line of sight (0, 1, 2 = x, y, z); the map's axes are the other two in order.
    center : numpy.ndarray, shape (3,), optional
        Map centre [cm]; default the box centre.
    width : float, optional
        Side of the square map [cm]; default the box side across the map.
    npix : int
    fields : tuple of str
        Fields to map as mass-weighted means (e.g. ``"InternalEnergy"``): along the line of
        sight for projections, sum m_b q_b W_b / sum m_b W_b at the pixel for slices.
    slice_at : float, optional
        A slice through ``center`` on the plane at this coordinate along ``axis`` [cm]
        instead of a projection through the whole box.
    chunk_size : int, optional
        Particles per chunk (default: the stream's, :meth:`Stream.chunk`).
    progress : callable, optional
        Called with the number of particles done as chunks complete.
    stream : Stream, optional
        Scheduler, workers and memory limit of the pass (default: one thread).

    Returns
    -------
    xarray.Dataset
        ``column_density`` [g cm^-2] (projection) or ``density`` [g cm^-3] (slice), and
        ``<field>`` mass-weighted means in their units, over ``(x, y)`` pixel centres [cm].

    Raises
    ------
    InputError
        For a missing field, a bad width, or values that would put NaN or inf into the map
        (:class:`~hydrotools.post.chunked.BadValues`: counted over the whole file).
    """
    need = ["Coordinates", "Masses", "SmoothingLength", *fields]
    require(gas, need, "a map")
    box = np.asarray(gas.attrs["box_cm"], dtype=float)
    periodic = bool(gas.attrs.get("periodic", 1))
    center = box / 2 if center is None else np.asarray(center, dtype=float)
    au, av = [a for a in range(3) if a != axis]
    width = float(box[au]) if width is None else float(width)
    if not width > 0 or npix < 1:
        raise InputError(f"map width {width!r} and npix {npix!r} must be > 0")
    pix = width / npix
    u0, v0 = center[au] - width / 2, center[av] - width / 2
    whole = periodic and np.isclose(width, box[au]) and np.isclose(width, box[av])
    period_u, period_v = (box[au], box[av]) if whole else (0.0, 0.0)
    kernel = gas.attrs.get("kernel", "cubic")
    if kernel not in KERNELS:
        raise InputError(
            f"{gas.attrs.get('source', 'snapshot')}: the code used the {kernel} kernel; "
            f"maps know {', '.join(KERNELS)}"
        )
    projected_kernel_table(kernel)  # tabulated here once (cached; each worker its own)
    names = list(dict.fromkeys(need))
    geometry = {
        "axes": (au, av, axis),
        "center": center,
        "box": box,
        "whole": whole,
        "periodic": periodic,
        "origin": (u0, v0),
        "pix": pix,
        "npix": npix,
        "periods": (period_u, period_v),
        "slice_at": slice_at,
        "kernel": kernel,
        "fields": tuple(fields),
        "names": names,
    }
    stream = stream or Stream()
    maps_bytes = (len(fields) + 1) * npix * npix * 8
    chunk = (
        stream.chunk(8 * (7 + len(fields)), maps_bytes, "a map")
        if chunk_size is None
        else chunk_size
    )
    result = run(
        gas, names, functools.partial(_map_chunk, geometry), stream, chunk, progress=progress
    )
    result = result or {}
    BadValues(gas).refuse(result.get("bad"), "a map")
    maps = result.get("maps")
    if maps is None:
        maps = np.zeros((len(fields) + 1, npix, npix))
    names = "xyz"
    coords = {
        "x": (
            "x",
            u0 + (np.arange(npix) + 0.5) * pix,
            {"units": "cm", "long_name": f"{names[au]}"},
        ),
        "y": (
            "y",
            v0 + (np.arange(npix) + 0.5) * pix,
            {"units": "cm", "long_name": f"{names[av]}"},
        ),
    }
    if slice_at is None:
        data = {
            "column_density": (
                ("x", "y"),
                maps[0],
                {"units": "g cm^-2", "long_name": f"column density along {names[axis]}"},
            )
        }
    else:
        data = {
            "density": (
                ("x", "y"),
                maps[0],
                {
                    "units": "g cm^-3",
                    "long_name": f"SPH density on {names[axis]} = {slice_at:g} cm",
                },
            )
        }
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, name in enumerate(fields):
            data[name] = (
                ("x", "y"),
                maps[1 + k] / maps[0],
                {
                    "units": gas[name].attrs["units"],
                    "long_name": f"mass-weighted {gas[name].attrs['long_name']}",
                },
            )
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(
        kind="post_map",
        mode="projection" if slice_at is None else "slice",
        axis=names[axis],
        source=gas.attrs.get("source", ""),
        code=gas.attrs.get("code", ""),
        **time_attrs(gas),
        kernel=kernel,
    )
    if slice_at is not None:
        ds.attrs["slice_at_cm"] = float(slice_at)
    if "smoothing_length" in gas.attrs:
        ds.attrs["smoothing_length"] = gas.attrs["smoothing_length"]
    return ds


def _map_chunk(g: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict[str, Any]:
    """One chunk's pixel sums (``maps``, shape (K + 1, npix, npix)) and its :class:`Bad`
    values (a chunk with any deposits nothing): :func:`sph_map`'s per-chunk work."""
    bad = Bad.of(part, g["names"], offset)
    if bad:
        return {"bad": bad}
    au, av, axis = g["axes"]
    box, center, fields = g["box"], g["center"], g["fields"]
    u0, v0 = g["origin"]
    slice_at = g["slice_at"]
    x = part["Coordinates"]
    m = part["Masses"]
    vals = np.stack([part[f] for f in fields], 1) if fields else np.zeros((len(m), 0))
    u, v, w = x[:, au], x[:, av], x[:, axis]
    if g["whole"]:  # wrap into the map's periodic frame
        u = u0 + (u - u0) % box[au]
        v = v0 + (v - v0) % box[av]
    elif g["periodic"]:  # the image nearest the map centre (a map across the box edge)
        u = center[au] + (u - center[au] + box[au] / 2) % box[au] - box[au] / 2
        v = center[av] + (v - center[av] + box[av] / 2) % box[av] - box[av] / 2
    if g["periodic"] and slice_at is not None:  # nearest image across the slice plane
        w = slice_at + (w - slice_at + box[axis] / 2) % box[axis] - box[axis] / 2
    npix = g["npix"]
    maps = np.zeros((len(fields) + 1, npix, npix))
    deposit(
        np.ascontiguousarray(u),
        np.ascontiguousarray(v),
        np.ascontiguousarray(w),
        np.ascontiguousarray(part["SmoothingLength"]),
        np.ascontiguousarray(m),
        np.ascontiguousarray(vals),
        u0,
        v0,
        g["pix"],
        npix,
        npix,
        g["periods"][0],
        g["periods"][1],
        np.nan if slice_at is None else float(slice_at),
        projected_kernel_table(g["kernel"]),
        KERNELS[g["kernel"]],
        numba.get_num_threads(),
        maps,
    )
    return {"maps": maps}


#: Neighbours whose distance sets a generated smoothing length (yt's and swiftsimio's
#: generate-smoothing-lengths defaults are 32 too).
N_NEIGHBOURS = 32


def neighbour_smoothing_lengths(
    pos: np.ndarray, box: np.ndarray, periodic: bool, n_neighbours: int = N_NEIGHBOURS
) -> np.ndarray:
    """Kernel support radii for particles that store none (stars, dark matter): H = the
    distance to the ``n_neighbours``-th nearest other particle of the same set, so that the
    kernel of each particle reaches that many neighbours, as SPH's own H holds N_ngb.

    Parameters
    ----------
    pos : numpy.ndarray, shape (N, 3)
        Positions [cm].
    box : numpy.ndarray, shape (3,)
        Box lengths [cm] (the minimum image is used when ``periodic``).
    periodic : bool
    n_neighbours : int
        N; fewer when the set holds fewer particles (N - 1 for N <= ``n_neighbours``).

    Returns
    -------
    numpy.ndarray, shape (N,)
        H [cm] (scipy's cKDTree: O(N log N)).
    """
    from scipy.spatial import cKDTree

    pos = np.asarray(pos, dtype=float)
    n = len(pos)
    if n < 2:
        raise InputError(f"{n} particle(s): a smoothing length needs at least one neighbour")
    k = min(int(n_neighbours), n - 1) + 1  # the query's nearest is the particle itself
    if periodic:
        box = np.asarray(box, dtype=float)
        x = np.mod(pos, box)
        x = np.where(x >= box, x - box, x)  # mod of a tiny negative rounds up to the box
        dist, _ = cKDTree(x, boxsize=box).query(x, k=[k])
    else:
        dist, _ = cKDTree(pos).query(pos, k=[k])
    return dist[:, 0]


def with_smoothing_lengths(ds: xr.Dataset, n_neighbours: int = N_NEIGHBOURS) -> xr.Dataset:
    """``ds`` with a ``SmoothingLength`` (support radius H): its own, or one generated by
    :func:`neighbour_smoothing_lengths` (all positions at once), described in its
    ``long_name`` and in ``ds.attrs["smoothing_length"]``."""
    if "SmoothingLength" in ds:
        return ds
    require(ds, ["Coordinates"], "a generated smoothing length")
    box = np.asarray(ds.attrs["box_cm"], dtype=float)
    periodic = bool(ds.attrs.get("periodic", 1))
    H = neighbour_smoothing_lengths(ds["Coordinates"].values, box, periodic, n_neighbours)
    how = (
        f"generated: the radius holding the {min(n_neighbours, len(H) - 1)} nearest particles "
        f"of type {ds.attrs.get('particle_type', '?')}{' (periodic)' if periodic else ''}; "
        "the snapshot stores none"
    )
    out = ds.assign(
        SmoothingLength=(
            "particle",
            H,
            {"units": "cm", "long_name": f"kernel support radius, {how}"},
        )
    )
    out.attrs["smoothing_length"] = how
    return out
