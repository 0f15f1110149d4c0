"""Particle datasets a chunk at a time: the fields a computation needs, numpy chunks for the
numba deposits (maps, profiles), and dask blocks for per-particle results (cooling, SFR,
temperatures), so a snapshot larger than memory is read piece by piece.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator

import dask.array as da
import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.threads import in_this_thread

#: One block at a time runs the numba kernels: they are parallel themselves, and numba's
#: threading layers do not all accept parallel kernels launched from several threads at once
#: (dask's threaded scheduler would).
_KERNELS = threading.Lock()


#: The snapshot attributes of a particle Dataset that say when it is (``time_s`` and
#: ``scale_factor`` for titles with units), carried into every output.
TIME_ATTRS = ("time", "time_s", "redshift", "scale_factor", "comoving")


def time_attrs(ds: xr.Dataset) -> dict[str, float]:
    """The :data:`TIME_ATTRS` that ``ds`` has."""
    return {k: ds.attrs[k] for k in TIME_ATTRS if k in ds.attrs}


def require(ds: xr.Dataset, names: list[str], what: str) -> None:
    """Raise InputError naming the file, particle type and fields ``what`` needs but lacks."""
    missing = [n for n in names if n not in ds]
    if missing:
        raise InputError(
            f"{ds.attrs.get('source', 'snapshot')}: {what} needs PartType"
            f"{ds.attrs.get('particle_type', 0)}/{', '.join(missing)}, which it does not have"
        )


#: fields that are positive by definition: a value <= 0 is as wrong as a NaN
POSITIVE = frozenset(
    {"Masses", "SmoothingLength", "Density", "InternalEnergy", "Pressure", "Entropy"}
)


class BadValues:
    """Count, over the chunks of one pass, the values that would make a result wrong.

    A value is bad when it is not finite (NaN, inf; for vectors, any component), or <= 0 in
    a field of :data:`POSITIVE`. Call the object on every chunk (as :func:`chunks` yields
    them, in order), then :meth:`refuse`: the counts cover the whole file, so the message
    says how much of it is damaged, not just where the first bad value sits.

    Parameters
    ----------
    ds : xarray.Dataset
        The particles (for the file and particle type in the message).
    names : list of str
        The fields to check.
    """

    def __init__(self, ds: xr.Dataset, names: list[str]) -> None:
        self.ds = ds
        self.counts = dict.fromkeys(names, 0)
        self.first: dict[str, tuple[int, float]] = {}
        self.done = 0

    def __call__(self, part: dict[str, np.ndarray]) -> bool:
        """Count the bad values of one chunk; True if it has none (and the pass has had none:
        once a bad value is seen, the work of the pass is wasted, only the counting goes on)."""
        n = 0
        for name in self.counts:
            a = part[name]
            n = len(a)
            bad = ~np.isfinite(a)
            if name in POSITIVE:
                bad |= ~(a > 0)
            if bad.ndim > 1:
                bad = bad.any(axis=tuple(range(1, bad.ndim)))
            count = int(bad.sum())
            if count:
                self.counts[name] += count
                k = int(np.argmax(bad))
                self.first.setdefault(name, (self.done + k, float(np.ravel(a[k])[0])))
        self.done += n
        return not self.first

    def refuse(self, what: str) -> None:
        """Raise if any chunk had a bad value.

        Raises
        ------
        InputError
            Naming the file, each field with bad values, their count and the first one.
        """
        bad = {k: c for k, c in self.counts.items() if c}
        if not bad:
            return
        t = self.ds.attrs.get("particle_type", 0)
        total = self.ds.sizes["particle"]
        parts = []
        for name, count in bad.items():
            index, value = self.first[name]
            rule = "finite and > 0" if name in POSITIVE else "finite"
            parts.append(
                f"PartType{t}/{name} has {count} of {total} values that are not {rule} "
                f"(the first, {value!r}, at particle {index})"
            )
        raise InputError(
            f"{self.ds.attrs.get('source', 'snapshot')}: {'; '.join(parts)}; {what} with them "
            "would hold NaN or inf, so nothing was written (the file or the run that wrote "
            "it is damaged)"
        )


def chunks(ds: xr.Dataset, names: list[str], size: int) -> Iterator[dict[str, np.ndarray]]:
    """Load ``names`` of ``ds`` ``size`` particles at a time (numpy arrays)."""
    n = ds.sizes["particle"]
    for lo in range(0, n, size):
        part = ds[names].isel(particle=slice(lo, min(lo + size, n)))
        yield {name: np.asarray(part[name].values) for name in names}


def blocks(var: xr.DataArray | np.ndarray | da.Array, size: int | tuple[int, ...]) -> da.Array:
    """A 1-D field as a dask array of ``size`` particles per block (or the given chunks)."""
    data = var.data if isinstance(var, xr.DataArray) else var
    if isinstance(data, da.Array):
        return data.rechunk({0: size})
    return da.from_array(np.asarray(data), chunks=size)


def per_particle(
    func: Callable[[dict[str, np.ndarray]], dict[str, np.ndarray]],
    gas: xr.Dataset,
    names: list[str],
    outputs: list[str],
    chunk_size: int,
    progress: Callable[[int], None] | None = None,
) -> dict[str, da.Array]:
    """``func`` on every block of ``chunk_size`` particles, as lazy dask arrays.

    Parameters
    ----------
    func : callable
        Takes the block's fields (name -> numpy array, shape (n,)) and returns at least the
        ``outputs`` (name -> float array, shape (n,)).
    gas : xarray.Dataset
        Particles with the 1-D fields ``names`` (dask-backed or in memory).
    names, outputs : list of str
    chunk_size : int
        Particles per block.
    progress : callable, optional
        Called with the number of particles done after each block.

    Returns
    -------
    dict of str to dask.array.Array
        Each output, float64, shape (N,). Computing several together (``dask.compute``) reads
        and solves each block once; blocks run one at a time (:data:`_KERNELS`).
    """
    arrays = [blocks(gas[n], chunk_size) for n in names]
    done = [0]

    def block(*parts: np.ndarray) -> np.ndarray:
        with _KERNELS:
            in_this_thread()
            res = func(dict(zip(names, parts, strict=True)))
            out = np.stack([np.asarray(res[k], dtype=np.float64) for k in outputs])
            done[0] += parts[0].size
            if progress is not None:
                progress(done[0])
        return out

    stacked = da.map_blocks(
        block,
        *arrays,
        new_axis=0,
        chunks=((len(outputs),), arrays[0].chunks[0]),
        dtype=np.float64,
        meta=np.empty((0, 0)),
    )
    return {k: stacked[i] for i, k in enumerate(outputs)}
