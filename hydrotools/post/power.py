"""The power spectrum of a particle set in a periodic box: mass assignment to a mesh, FFT,
window deconvolution, shot noise, interlacing, spherical bins.

The estimator (Hockney & Eastwood 1988, ch. 5 and 7-8; Jing 2005, ApJ 620, 559; Sefusatti
et al. 2016, MNRAS 460, 3624):

* the masses are assigned to an ``n^3`` periodic mesh with the CIC or TSC window of
  :func:`hydrotools.gravity.pm.assign` (the PM force's own, deterministic, parallel), and
  ``delta = rho / rho_mean - 1``;
* ``delta_k = dV sum_x delta(x) exp(-i k.x)`` (an rFFT), divided by the window's transform
  ``W(k) = prod_a sinc(k_a H / 2)^p`` (``H = L / n``; p = 2 CIC, 3 TSC);
* interlacing (optional): a second mesh of the particles shifted by ``H / 2`` along every
  axis, its transform multiplied by ``exp(i k.(H/2)(1,1,1))`` and averaged with the first: the
  aliases ``k + 2 k_N m`` with odd ``m_x + m_y + m_z`` change sign between the two and cancel;
* ``P(k) = |delta_k|^2 / V``, minus the shot noise of the particles, whose expectation after
  deconvolution is (Jing 2005, eq. 20)

      P_shot(k) = V sum_j m_j^2 / (sum_j m_j)^2 x sum_m W^2(k + 2 k_N m) / W^2(k),

  the image sum over all ``m`` (one mesh) or the even ``m_x + m_y + m_z`` only (interlaced),
  evaluated per axis: sum over all = prod_a S_a, over even = (prod_a S_a + prod_a A_a) / 2 with
  ``S_a = sum_m w_a(m)``, ``A_a = sum_m (-1)^m w_a(m)``, ``w_a(m) = sinc(k_a H / 2pi + m)^2p``;
* modes averaged in spherical shells of width ``dk`` (default the fundamental ``k_f = 2 pi /
  L``) up to the Nyquist wavenumber ``k_N = pi n / L``, each mode of the rFFT half counted with
  its conjugate.

Units are those of ``pos`` and ``box`` (k in 1/length, P in length^3); the command passes
comoving Mpc/h for cosmological snapshots.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import scipy.fft
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.gravity.pm import ORDERS, assign
from hydrotools.post.chunked import Stream, add, require, run

#: image terms per axis and side in the shot-noise sums (sinc^4 falls as m^-4: the sum left
#: out beyond 16 is below 1e-5 of the total)
IMAGES = 16


def _axis_k(n: int, box: float, half: bool) -> np.ndarray:
    f = np.fft.rfftfreq(n) if half else np.fft.fftfreq(n)
    return 2.0 * np.pi / box * f * n


def _window_sums(k: np.ndarray, cell: float, order: int) -> tuple[np.ndarray, ...]:
    """Per-axis window W(k)^2 and its image sums S (all m) and A (alternating sign)."""
    x = k * cell / (2.0 * np.pi)
    m = np.arange(-IMAGES, IMAGES + 1)
    w = np.sinc(x[:, None] + m[None, :]) ** (2 * order)
    sign = np.where(m % 2 == 0, 1.0, -1.0)
    return np.sinc(x) ** (2 * order), w.sum(axis=1), (w * sign).sum(axis=1)


def _mesh_transform(rho: np.ndarray, box: float, n: int, workers: int) -> np.ndarray:
    delta = rho / rho.mean() - 1.0
    return scipy.fft.rfftn(delta, workers=workers) * (box / n) ** 3


def mesh_partial(
    pos: np.ndarray, mass: np.ndarray, box: float, n: int, assignment: str, shift: bool = False
) -> dict[str, np.ndarray | float]:
    """One chunk's share of :func:`power_spectrum`: its mass on the mesh (``shift``: on the
    mesh shifted by half a cell, the interlaced one), and its sums of m and m^2. Assignment
    is linear in the particles, so the shares of the chunks add up to the whole set's mesh.

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions [length], wrapped into ``[0, box)`` here.
    mass : ndarray, shape (N,)
    box : float
    n : int
    assignment : {"cic", "tsc"}
    shift : bool

    Returns
    -------
    dict
        ``rho``, shape (n, n, n) [mass / length^3]; ``mass``, ``mass2`` (floats).
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    x = np.mod(pos + 0.5 * box / n, box) if shift else np.mod(pos, box)
    rho = assign(x, mass, n, box, ORDERS[assignment])
    return {"rho": rho, "mass": float(np.sum(mass)), "mass2": float(np.sum(mass**2))}


def check_particles(pos: np.ndarray, mass: np.ndarray) -> None:
    """InputError unless positions are (N, 3) and finite and masses (N,) and > 0."""
    if pos.ndim != 2 or pos.shape[1] != 3 or mass.shape != (pos.shape[0],):
        raise InputError(
            f"power spectrum: pos must be (N, 3) and mass (N,), got {pos.shape}, {mass.shape}"
        )
    if not np.all(np.isfinite(pos)) or not np.all(mass > 0):
        raise InputError("power spectrum: needs particles with finite positions, masses > 0")


def power_spectrum(
    pos: np.ndarray,
    mass: np.ndarray,
    box: float,
    n_mesh: int,
    assignment: str = "cic",
    interlace: bool = False,
    deconvolve: bool = True,
    subtract_shot_noise: bool = True,
    dk: float | None = None,
    k_max: float | None = None,
    workers: int = 1,
) -> dict[str, np.ndarray | float]:
    """Power spectrum of the mass density of particles in a periodic cubic box.

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions [length]; wrapped into ``[0, box)``.
    mass : ndarray, shape (N,)
        Masses (any unit: P is of the density contrast).
    box : float
        Box side [length].
    n_mesh : int
        Mesh nodes per side (>= 8).
    assignment : {"cic", "tsc"}
    interlace : bool
        Average with a mesh shifted by half a cell (cancels the odd aliases).
    deconvolve : bool
        Divide by the assignment window's transform.
    subtract_shot_noise : bool
        Subtract the Poisson shot noise of the particles (with its aliases and window).
    dk : float, optional
        Bin width [1/length]; default the fundamental 2 pi / box.
    k_max : float, optional
        Last bin edge [1/length]; default the Nyquist wavenumber pi n / box.
    workers : int
        FFT threads.

    Returns
    -------
    dict
        ``k`` [1/length] (the mean |k| of each bin's modes), ``power`` [length^3] (shot
        noise subtracted if asked), ``power_raw`` (before), ``shot_noise`` (the bin's mean
        expected shot noise [length^3]), ``modes`` (modes per bin, conjugates counted),
        ``k_lo``, ``k_hi`` (bin edges), each shape (B,) for the B non-empty bins; and the
        floats ``k_fundamental``, ``k_nyquist``, ``shot_noise_poisson`` (V sum m^2 /
        (sum m)^2 [length^3]).
    """
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    check_particles(pos, mass)
    check_settings(box, n_mesh, assignment)
    if pos.shape[0] == 0:
        raise InputError("power spectrum: needs particles with finite positions, masses > 0")
    n = int(n_mesh)
    meshes = (
        mesh_partial(pos, mass, box, n, assignment, shift)
        for shift in (False, True)[: 1 + interlace]
    )
    return power_from_mesh(
        meshes,
        box,
        assignment,
        interlace=interlace,
        deconvolve=deconvolve,
        subtract_shot_noise=subtract_shot_noise,
        dk=dk,
        k_max=k_max,
        workers=workers,
    )


def check_settings(box: float, n_mesh: int, assignment: str) -> None:
    """InputError for an unknown assignment, a box not finite and > 0, a mesh below 8."""
    if assignment not in ORDERS:
        raise InputError(f"power spectrum: assignment must be one of {sorted(ORDERS)}")
    if not (np.isfinite(box) and box > 0):
        raise InputError(f"power spectrum: box must be finite and > 0, got {box!r}")
    if int(n_mesh) < 8:
        raise InputError(f"power spectrum: the mesh needs >= 8 nodes per side, got {n_mesh}")


def power_from_mesh(
    meshes: Iterator[dict[str, np.ndarray | float]],
    box: float,
    assignment: str,
    *,
    interlace: bool = False,
    deconvolve: bool = True,
    subtract_shot_noise: bool = True,
    dk: float | None = None,
    k_max: float | None = None,
    workers: int = 1,
) -> dict[str, np.ndarray | float]:
    """:func:`power_spectrum` of the meshes of :func:`mesh_partial` (each added over the
    chunks): the same arguments and result. ``meshes`` yields the mesh, then (``interlace``)
    the shifted one; each is transformed before the next is asked for, so one mesh is held
    at a time."""
    mesh = next(meshes)
    rho = mesh["rho"]
    n, order = rho.shape[0], ORDERS[assignment]
    cell = box / n
    volume = box**3
    delta_k = _mesh_transform(rho, box, n, workers)
    del rho, mesh["rho"]
    kx, kz = _axis_k(n, box, half=False), _axis_k(n, box, half=True)
    if interlace:
        shifted = _mesh_transform(next(meshes)["rho"], box, n, workers)
        phase = np.exp(0.5j * cell * kx)
        phase_z = np.exp(0.5j * cell * kz)
        shifted *= phase[:, None, None] * phase[None, :, None] * phase_z[None, None, :]
        delta_k = 0.5 * (delta_k + shifted)
    p3 = np.abs(delta_k) ** 2 / volume
    w2x, sx, ax = _window_sums(kx, cell, order)
    w2z, sz, az = _window_sums(kz, cell, order)
    images = sx[:, None, None] * sx[None, :, None] * sz[None, None, :]
    if interlace:
        images = 0.5 * (images + ax[:, None, None] * ax[None, :, None] * az[None, None, :])
    w2 = w2x[:, None, None] * w2x[None, :, None] * w2z[None, None, :]
    poisson = volume * float(mesh["mass2"]) / float(mesh["mass"]) ** 2
    if deconvolve:
        p3 /= w2
        shot3 = poisson * images / w2
    else:
        shot3 = poisson * images

    # spherical bins over the rFFT half, each mode but kz = 0 and kz = Nyquist doubled
    kmag = np.sqrt(kx[:, None, None] ** 2 + kx[None, :, None] ** 2 + kz[None, None, :] ** 2)
    weight = np.full(kz.size, 2.0)
    weight[0] = 1.0
    if n % 2 == 0:
        weight[-1] = 1.0
    weight = np.broadcast_to(weight[None, None, :], kmag.shape)
    k_f = 2.0 * np.pi / box
    k_ny = np.pi * n / box
    width = k_f if dk is None else float(dk)
    top = k_ny if k_max is None else float(k_max)
    edges = np.arange(0.5 * k_f, top + 0.5 * width, width)
    edges = edges[edges <= top + 1e-12 * top]
    idx = np.digitize(kmag.ravel(), edges) - 1
    keep = (idx >= 0) & (idx < edges.size - 1)
    idx, wt = idx[keep], weight.ravel()[keep]
    nb = edges.size - 1

    def binned(values: np.ndarray) -> np.ndarray:
        return np.bincount(idx, weights=wt * values.ravel()[keep], minlength=nb)

    modes = np.bincount(idx, weights=wt, minlength=nb)
    full = modes > 0
    modes_ = np.where(full, modes, 1.0)
    raw = binned(p3) / modes_
    shot = binned(shot3) / modes_
    k_mean = binned(kmag) / modes_
    power = raw - shot if subtract_shot_noise else raw
    return {
        "k": k_mean[full],
        "power": power[full],
        "power_raw": raw[full],
        "shot_noise": shot[full],
        "modes": modes[full],
        "k_lo": edges[:-1][full],
        "k_hi": edges[1:][full],
        "k_fundamental": k_f,
        "k_nyquist": k_ny,
        "shot_noise_poisson": poisson,
    }


def _power_chunk(ctx: dict[str, Any], part: dict[str, np.ndarray], offset: int) -> dict:
    """One chunk's :func:`mesh_partial`, positions converted by ``ctx["to_unit"]``."""
    pos = np.asarray(part["Coordinates"], dtype=np.float64) * ctx["to_unit"]
    mass = np.asarray(part["Masses"], dtype=np.float64)
    check_particles(pos, mass)
    return mesh_partial(pos, mass, ctx["box"], ctx["n"], ctx["assignment"], ctx["shift"])


def power_of_particles(
    particles: list[xr.Dataset],
    to_unit: float,
    box: float,
    n_mesh: int,
    assignment: str = "cic",
    interlace: bool = False,
    *,
    stream: Stream | None = None,
    chunk_size: int | None = None,
    progress: Callable[[int], None] | None = None,
    **options: Any,
) -> dict[str, np.ndarray | float]:
    """:func:`power_spectrum` of snapshot particles, streamed: each chunk's mass is
    assigned to the mesh by its task (:func:`mesh_partial`), the meshes are added, and the
    FFT and bins run once here; interlaced, the shifted mesh is a second pass over the
    particles (one mesh held at a time).

    Parameters
    ----------
    particles : list of xarray.Dataset
        One per particle type, with Coordinates [cm] and Masses.
    to_unit : float
        Length unit of ``box`` and of the result per cm of the Coordinates.
    box, n_mesh, assignment, interlace
        As :func:`power_spectrum`; ``options`` too (deconvolve, subtract_shot_noise, dk,
        k_max, workers).
    stream : Stream, optional
    chunk_size : int, optional
    progress : callable, optional
        Particles done, over all the types.

    Returns
    -------
    dict
        :func:`power_spectrum`'s.
    """
    check_settings(box, n_mesh, assignment)
    stream = stream or Stream()
    n = int(n_mesh)
    fixed = n**3 * 8  # one mesh: the two of an interlaced P(k) are made in two passes
    # held at once: per worker its task's sum and a chunk's share; here the sum and one
    # result coming in
    copies = 2 * stream.workers + 2
    chunk = chunk_size or stream.chunk(8 * 8, fixed, f"a P(k) on a {n}^3 mesh", copies)
    total_n = sum(ds.sizes["particle"] for ds in particles)
    per_task = max(1, -(-total_n // (chunk * 2 * stream.workers)))  # a few meshes per worker
    passes = 2 if interlace else 1
    for ds in particles:
        require(ds, ["Coordinates", "Masses"], "a power spectrum")

    def meshes(runner: Any) -> Iterator[dict[str, Any]]:
        """The mesh of each pass (unshifted, then shifted), added over the chunks of
        every type."""
        for k in range(passes):
            ctx = {"to_unit": to_unit, "box": box, "n": n, "assignment": assignment}
            ctx["shift"] = bool(k)
            mesh, before = None, k * total_n
            for ds in particles:

                def done(m: int, before: int = before) -> None:
                    if progress is not None:
                        progress(before + m)

                part = run(
                    ds,
                    ["Coordinates", "Masses"],
                    functools.partial(_power_chunk, ctx),
                    runner,
                    chunk,
                    per_task=per_task,
                    batch=runner.workers,
                    progress=done,
                )
                mesh = add(mesh, part)
                before += ds.sizes["particle"]
            if mesh is None:
                raise InputError(
                    "power spectrum: needs particles with finite positions, masses > 0"
                )
            yield mesh

    with stream.session() as runner:
        return power_from_mesh(
            meshes(runner), box, assignment, interlace=bool(interlace), **options
        )
