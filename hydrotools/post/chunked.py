"""Every ``post`` command's pass over a snapshot's particles: chunk by chunk through dask, on
the scheduler the command line names, in bounded memory.

One way for every command (:func:`run`): the particles are cut into chunks; a task reads its
chunks itself, from the snapshot's files (one HDF5 slab per field and file, with the unit
conversion applied: :meth:`~hydrotools.io.readers.base.Snapshot.particles`), and applies the
command's per-chunk function, which returns a partial result: a map's pixel sums, a
histogram, a profile's bin sums, a P(k) mesh, sums of rates, or the chunk's per-particle
columns. Partial results come back to the command in batches and are added into one
accumulator (:func:`add`) or written out in particle order (``fold``). Loading a snapshot whole
is the same pass with one chunk.

The scheduler (:class:`Stream`, ``--scheduler``): ``threads`` (dask's threaded scheduler),
``processes`` (its multiprocessing scheduler, one pool per command), or the address of a
``dask.distributed`` scheduler (a cluster: tasks run on its workers, which read the files
themselves, so they must see them at the same paths). ``--memory-limit`` sets the chunk size
(:meth:`Stream.chunk`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import threading
from collections.abc import Callable, Iterator
from typing import Any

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
    """What :class:`Bad` counted over a whole pass, as the error that names it.

    Parameters
    ----------
    ds : xarray.Dataset
        The particles (for the file and particle type in the message).
    """

    def __init__(self, ds: xr.Dataset) -> None:
        self.ds = ds

    def refuse(self, bad: Bad | None, what: str) -> None:
        """Raise if the pass met any bad value.

        Raises
        ------
        InputError
            Naming the file, each field with bad values, their count and the first one.
        """
        if not bad:
            return
        t = self.ds.attrs.get("particle_type", 0)
        total = self.ds.sizes["particle"]
        parts = []
        for name, count in bad.counts.items():
            index, value = bad.first[name]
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


# -- the streaming engine: every post command's pass over the particles ----------------------

#: particles per chunk when neither --memory-limit nor a command asks otherwise
DEFAULT_CHUNK = 1 << 20
#: smallest chunk a --memory-limit may bring the chunks down to (below it the per-chunk
#: overheads of reading an HDF5 slab and launching a kernel dominate)
MIN_CHUNK = 4096
#: the working set of a chunk, in multiples of the bytes of the fields it reads: the float64
#: conversions, the kernels' temporaries and the per-particle outputs (measured with
#: benchmarks/bench_post_scale.py: the peak RSS grows by <= this x chunk x field bytes)
WORKING_SET = 8
#: how long ``--scheduler ADDRESS`` waits for the scheduler to answer [s]
CONNECT_TIMEOUT = 10.0
LOCAL_SCHEDULERS = ("sync", "threads", "processes")


def parse_memory(text: str | int | None) -> int | None:
    """``--memory-limit`` in bytes ("2GB", "512MiB", "1e9"); None for none.

    Raises
    ------
    InputError
        Naming ``--memory-limit`` and the value, when it is not a positive size.
    """
    if text is None:
        return None
    from dask.utils import parse_bytes

    try:
        value = int(parse_bytes(text)) if isinstance(text, str) else int(text)
    except (ValueError, TypeError):
        value = -1
    if value <= 0:
        raise InputError(
            f"--memory-limit {text!r} is not a positive size (give bytes or a unit: "
            "'2GB', '512MiB')"
        )
    return value


@dataclasses.dataclass
class Stream:
    """How a pass goes over a snapshot's particles: the scheduler that runs the chunks, how
    many workers, and the memory the pass may take.

    Attributes
    ----------
    scheduler : str
        ``"sync"`` (this thread), ``"threads"`` (dask's threaded scheduler), ``"processes"``
        (dask's multiprocessing scheduler) or the address of a ``dask.distributed``
        scheduler (``"tcp://host:8786"``).
    workers : int
        Threads or processes of the local schedulers (a distributed cluster has its own).
    memory_limit : int or None
        Bytes the pass may hold: the chunk size is chosen so that the chunks in flight and
        the accumulators fit (:meth:`chunk`); None: :data:`DEFAULT_CHUNK` particles.
    chunk_size : int or None
        Particles per chunk, fixed (tests; overrides ``memory_limit``).
    """

    scheduler: str = "threads"
    workers: int = 1
    memory_limit: int | None = None
    chunk_size: int | None = None
    _runner: Runner | None = dataclasses.field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise InputError(f"--workers must be >= 1, got {self.workers}")
        if self.distributed and ":" not in self.scheduler:
            raise InputError(
                f"--scheduler {self.scheduler!r} is neither threads, processes nor the "
                "address of a dask.distributed scheduler (tcp://HOST:PORT)"
            )
        if self.chunk_size is not None and self.chunk_size < 1:
            raise InputError(f"chunk_size must be >= 1, got {self.chunk_size}")

    @property
    def distributed(self) -> bool:
        return self.scheduler not in LOCAL_SCHEDULERS

    def chunk(
        self,
        bytes_per_particle: float,
        fixed: int = 0,
        what: str = "this pass",
        copies: int | None = None,
    ) -> int:
        """Particles per chunk for a pass reading ``bytes_per_particle`` per particle and
        holding ``fixed`` bytes of accumulators per task in flight (a map, a mesh).

        With a memory limit: (limit - copies x fixed) / (workers x :data:`WORKING_SET` x
        bytes_per_particle), at most :data:`DEFAULT_CHUNK` x 4; ``copies`` of the
        accumulator are held at once (default workers + 2: one per task, the sum here and
        the result coming in).

        Raises
        ------
        InputError
            Naming ``--memory-limit`` when it leaves room for fewer than :data:`MIN_CHUNK`
            particles per chunk.
        """
        if self.chunk_size is not None:
            return int(self.chunk_size)
        if self.memory_limit is None:
            return DEFAULT_CHUNK
        copies = self.workers + 2 if copies is None else int(copies)
        room = self.memory_limit - copies * fixed
        n = int(room / (self.workers * WORKING_SET * max(bytes_per_particle, 1.0)))
        if n < MIN_CHUNK:
            need = copies * fixed + self.workers * WORKING_SET * (bytes_per_particle * MIN_CHUNK)
            raise InputError(
                f"--memory-limit {self.memory_limit} bytes is too small for {what}: its "
                f"accumulators and chunks of {MIN_CHUNK} particles on {self.workers} "
                f"worker(s) need {need / 2**20:.0f} MiB"
            )
        return min(n, 4 * DEFAULT_CHUNK)

    @contextlib.contextmanager
    def session(self) -> Iterator[Runner]:
        """A :class:`Runner` on this scheduler, for the duration of a command (a process
        pool started once, or the connection to a distributed scheduler).

        Raises
        ------
        InputError
            Naming ``--scheduler`` and the address, when the scheduler does not answer
            within :data:`CONNECT_TIMEOUT` seconds.
        """
        if self._runner is not None:  # held open by the command (:meth:`open`)
            yield self._runner
            return
        if not self.distributed:
            if self.scheduler != "processes":
                yield Runner(self.scheduler, self.workers)
                return
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            import dask

            context = multiprocessing.get_context(
                dask.config.get("multiprocessing.context", "spawn")
            )
            with ProcessPoolExecutor(self.workers, mp_context=context) as pool:
                yield Runner("processes", self.workers, pool=pool)
            return
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - a dependency
            raise InputError(
                f"--scheduler {self.scheduler}: dask.distributed is not installed"
            ) from None
        try:
            client = Client(self.scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise InputError(
                f"--scheduler {self.scheduler}: no dask.distributed scheduler answers at that "
                f"address within {CONNECT_TIMEOUT:g} s ({type(exc).__name__}: {exc})"
            ) from None
        try:
            n = sum(client.nthreads().values())
            if n == 0:
                raise InputError(
                    f"--scheduler {self.scheduler}: the scheduler answers but has no workers"
                )
            yield Runner("distributed", n, client=client)
        finally:
            client.close()


def open_stream(stream: Stream) -> contextlib.AbstractContextManager[Stream]:
    """``stream`` with its session held open until the block ends, so that every pass of a
    command runs on one process pool or one connection (and a scheduler that does not
    answer is found before any work)."""

    @contextlib.contextmanager
    def held() -> Iterator[Stream]:
        with stream.session() as runner:
            stream._runner = runner
            try:
                yield stream
            finally:
                stream._runner = None

    return held()


class Runner:
    """Runs a pass's tasks on the scheduler of a :class:`Stream` session.

    ``workers`` is the number of tasks that run at once (threads or processes; a cluster's
    worker threads).
    """

    def __init__(self, kind: str, workers: int, pool: Any = None, client: Any = None):
        self.kind, self.workers, self.pool, self.client = kind, int(workers), pool, client

    def compute(self, tasks: list[Any]) -> list[Any]:
        """The results of ``tasks`` (dask delayed objects), in order."""
        import dask

        if self.client is not None:
            return self.client.gather(self.client.compute(tasks))
        if self.kind == "processes":
            return list(dask.compute(*tasks, scheduler="processes", pool=self.pool))
        if self.kind == "threads":
            return list(dask.compute(*tasks, scheduler="threads", num_workers=self.workers))
        return list(dask.compute(*tasks, scheduler="sync"))


def _load(ds: xr.Dataset, names: list[str], lo: int, hi: int) -> dict[str, np.ndarray]:
    """Particles ``lo:hi`` of ``ds``'s fields ``names`` as numpy arrays, read in this thread
    (the task's own: a worker reads its chunks itself)."""
    import dask

    part = ds[names].isel(particle=slice(lo, hi))
    with dask.config.set(scheduler="sync"):
        return {name: np.asarray(part[name].values) for name in names}


class _Source:
    """The particles a task reads, out of dask's sight (a Dataset passed bare to a delayed
    task would be computed whole before the task runs)."""

    def __init__(self, ds: xr.Dataset) -> None:
        self.ds = ds


def _task(
    source: _Source,
    names: list[str],
    ranges: list[tuple[int, int]],
    func: Callable[[dict[str, np.ndarray], int], Any],
    combine: Callable[[Any, Any], Any],
) -> Any:
    """One task: ``func`` on each chunk of ``ranges`` in turn (read here), the results
    combined with ``combine`` as they come (one accumulator per task)."""
    acc = None
    for lo, hi in ranges:
        part = _load(source.ds, names, lo, hi)
        with _KERNELS:
            in_this_thread()
            out = func(part, lo)
        acc = out if acc is None else combine(acc, out)
    return acc


def add(a: Any, b: Any) -> Any:
    """The sum of two partial results: arrays and numbers added, dicts key by key (a key in
    one only is kept), :class:`Bad` counts merged, None the identity. Arrays are added into
    ``a`` (a partial result is never used again once combined)."""
    if a is None:
        return b
    if b is None:
        return a
    if isinstance(a, dict):
        return {k: add(a.get(k), b.get(k)) for k in dict.fromkeys([*a, *b])}
    if isinstance(a, Bad):
        return a.merge(b)
    if isinstance(a, np.ndarray) and a.shape == np.shape(b) and a.flags.writeable:
        return np.add(a, b, out=a)  # partial results are never reused: add in place
    return a + b


def concatenate(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Two consecutive chunks' per-particle columns as one."""
    return {k: np.concatenate([a[k], b[k]]) for k in a}


def _plan(n: int, chunk: int, per_task: int) -> list[list[tuple[int, int]]]:
    """Particle ranges of ``chunk`` per chunk, ``per_task`` consecutive chunks per task."""
    ranges = [(lo, min(lo + chunk, n)) for lo in range(0, n, chunk)]
    return [ranges[i : i + per_task] for i in range(0, len(ranges), per_task)]


def run(
    ds: xr.Dataset,
    names: list[str],
    func: Callable[[dict[str, np.ndarray], int], Any],
    stream: Stream | Runner,
    chunk: int,
    *,
    combine: Callable[[Any, Any], Any] = add,
    fold: Callable[[Any], None] | None = None,
    per_task: int = 1,
    batch: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> Any:
    """``func`` on every chunk of ``chunk`` particles of ``ds``, on the stream's scheduler;
    the results combined in particle order.

    The particles are cut into chunks, ``per_task`` consecutive chunks to a task; a task
    reads its chunks itself (on its worker: thread, process or cluster node) and combines
    its results with ``combine``. Tasks run in batches of twice the workers; each batch's
    results come back to this process, which folds them into one accumulator with
    ``combine`` (a reduction: a map, a histogram, a mesh) or hands each to ``fold`` in
    particle order (per-particle outputs written as they come). Memory: the chunks in
    flight and, here, one batch of results and the accumulator, whatever the snapshot's
    size.

    Parameters
    ----------
    ds : xarray.Dataset
        Particles over ``particle`` (dask-backed from
        :meth:`~hydrotools.io.readers.base.Snapshot.particles`, or in memory).
    names : list of str
        The fields ``func`` reads.
    func : callable
        ``func(part, offset)``: ``part`` maps each name to a numpy array of the chunk,
        ``offset`` is the chunk's first particle. Must pickle (a module-level function or
        a ``functools.partial`` of one) for processes and distributed schedulers.
    stream : Stream or Runner
        A Stream opens its own session for this pass.
    chunk : int
        Particles per chunk (:meth:`Stream.chunk`).
    combine : callable
        Combines two results (default :func:`add`; :func:`concatenate` for columns).
    fold : callable, optional
        Called with each task's result in particle order instead of combining them here;
        ``run`` then returns None.
    per_task : int
        Chunks per task (more: fewer large partial results to send back, such as meshes).
    batch : int, optional
        Tasks per batch (default twice the workers; the workers for large results).
    progress : callable, optional
        Called with the particles done after each batch.

    Returns
    -------
    The combined result (None for an empty ``ds`` or with ``fold``).
    """
    if isinstance(stream, Stream):
        with stream.session() as runner:
            return run(
                ds,
                names,
                func,
                runner,
                chunk,
                combine=combine,
                fold=fold,
                per_task=per_task,
                batch=batch,
                progress=progress,
            )
    import dask

    n = ds.sizes["particle"]
    plan = _plan(n, max(int(chunk), 1), max(int(per_task), 1))
    source = _Source(ds[list(dict.fromkeys(names))])
    task = dask.delayed(_task, pure=False)
    acc, done = None, 0
    step = batch or 2 * stream.workers
    for i in range(0, len(plan), step):
        these = plan[i : i + step]
        results = stream.compute([task(source, names, r, func, combine) for r in these])
        for ranges in these:
            result = results.pop(0)
            if fold is not None:
                fold(result)
            else:
                acc = result if acc is None else combine(acc, result)
            del result
            done = ranges[-1][1]
        if progress is not None:
            progress(done)
    return acc


@dataclasses.dataclass
class Bad:
    """The bad values of some chunks, field by field: how many, and the first (particle
    index, value); what :class:`BadValues` reports. Partial results carry one, merged with
    :meth:`merge` (:func:`add`)."""

    counts: dict[str, int]
    first: dict[str, tuple[int, float]]

    @classmethod
    def of(cls, part: dict[str, np.ndarray], names: list[str], offset: int) -> Bad:
        """The bad values of one chunk (particles ``offset`` on): not finite, or <= 0 in a
        field of :data:`POSITIVE`; for vectors, any component."""
        counts, first = {}, {}
        for name in names:
            a = part[name]
            bad = ~np.isfinite(a)
            if name in POSITIVE:
                bad |= ~(a > 0)
            if bad.ndim > 1:
                bad = bad.any(axis=tuple(range(1, bad.ndim)))
            count = int(bad.sum())
            if count:
                k = int(np.argmax(bad))
                counts[name] = count
                first[name] = (offset + k, float(np.ravel(a[k])[0]))
        return cls(counts, first)

    def __bool__(self) -> bool:
        return bool(self.counts)

    def merge(self, other: Bad) -> Bad:
        counts = dict(self.counts)
        first = dict(self.first)
        for name, count in other.counts.items():
            counts[name] = counts.get(name, 0) + count
            if name not in first or other.first[name][0] < first[name][0]:
                first[name] = other.first[name]
        return Bad(counts, first)


class ParticleSink:
    """Per-particle columns written to a netCDF4 file as a pass hands them over, in particle
    order (the ``fold`` of :func:`run`): a result of any size in bounded memory.

    Parameters
    ----------
    path : Path
        The file (a staging file beside the command's output: the output itself is
        written from it, atomically, by :func:`hydrotools.io.write_dataset`).
    n : int
        Particles (rows) the pass will hand over.
    """

    def __init__(self, path: Any, n: int) -> None:
        self.path, self.n, self.at = path, int(n), 0
        self.attrs: dict[str, tuple[str, str]] = {}
        self._file: Any = None

    def describe(self, attrs: dict[str, tuple[str, str]]) -> None:
        """(units, long_name) of each column the pass will write."""
        self.attrs = dict(attrs)

    def __call__(self, columns: dict[str, np.ndarray]) -> None:
        import h5netcdf

        if self._file is None:
            self._file = h5netcdf.File(self.path, "w")
            self._file.dimensions = {"particle": self.n}
            chunk = max(1, min(self.n, 1 << 16))
            for name, values in columns.items():
                var = self._file.create_variable(name, ("particle",), values.dtype, chunks=(chunk,))
                units, long_name = self.attrs.get(name, ("1", name))
                var.attrs.update(units=units, long_name=long_name)
        k = len(next(iter(columns.values())))
        for name, values in columns.items():
            self._file.variables[name][self.at : self.at + k] = values
        self.at += k

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def dataset(self, chunk: int) -> xr.Dataset:
        """The written columns, read lazily (``chunk`` rows per dask block).

        Raises
        ------
        InputError
            If the pass handed over another number of rows than ``n``.
        """
        self.close()
        if self.at != self.n:
            raise InputError(f"{self.path}: {self.at} rows written of {self.n}")
        if self.n == 0:
            return xr.Dataset()
        return xr.open_dataset(
            self.path,
            engine="h5netcdf",
            chunks={"particle": max(1, int(chunk))},
            decode_times=False,
            decode_timedelta=False,
            mask_and_scale=False,
        )


def _sort_keys(x: np.ndarray) -> np.ndarray:
    """float64 -> uint64 keys in the values' order (NaN left to the caller)."""
    b = np.ascontiguousarray(x, dtype=np.float64).view(np.uint64)
    top = np.uint64(1) << np.uint64(63)
    return np.where(b & top, ~b, b | top)


def _from_key(k: int) -> float:
    top = 1 << 63
    b = (k ^ top) if k & top else (~k & 0xFFFFFFFFFFFFFFFF)
    return float(np.array([b], dtype=np.uint64).view(np.float64)[0])


#: bits of the key resolved per pass of :func:`order_statistics` (4 passes of 16 bits)
_DIGIT = 16


def _digit_counts(
    values_of: Callable[[dict[str, np.ndarray]], np.ndarray],
    prefixes: np.ndarray,
    shift: int,
    part: dict[str, np.ndarray],
    offset: int,
) -> dict[str, np.ndarray]:
    """Per wanted rank, the counts of the next key digit among the chunk's values whose
    higher bits equal the rank's prefix (and how many valid values the chunk has)."""
    x = np.asarray(values_of(part), dtype=np.float64)
    keys = _sort_keys(x[~np.isnan(x)])
    counts = np.zeros((prefixes.size, 1 << _DIGIT))
    high = keys >> np.uint64(shift + _DIGIT) if shift + _DIGIT < 64 else np.zeros_like(keys)
    digit = ((keys >> np.uint64(shift)) & np.uint64((1 << _DIGIT) - 1)).astype(np.int64)
    for i, p in enumerate(prefixes):
        sel = high == np.uint64(p)
        counts[i] = np.bincount(digit[sel], minlength=1 << _DIGIT)
    return {"counts": counts, "valid": float(keys.size)}


def _virtual_index(n: int, q: np.ndarray) -> np.ndarray:
    """numpy's (linear method) fractional rank of quantile q in n values, (n - 1) q written
    as numpy writes it (so that the interpolation weight agrees to the last bit)."""
    return np.clip(n * q + (1 + q * (1 - 1 - 1)) - 1, 0, n - 1)


def order_statistics(
    ds: xr.Dataset,
    names: list[str],
    values_of: Callable[[dict[str, np.ndarray]], np.ndarray],
    quantiles: list[float],
    stream: Stream | Runner,
    chunk: int,
    median: bool = False,
) -> tuple[np.ndarray, int]:
    """Exact quantiles of a per-particle quantity, streamed: what :func:`numpy.percentile`
    (its default, linear interpolation) gives on the whole array, in four passes over the
    chunks and memory independent of the particle count.

    Each value's float64 bits, made monotone, are resolved 16 bits per pass (a radix
    selection of the ranks the quantiles need).

    Parameters
    ----------
    ds : xarray.Dataset
        The particles (a pass's result read back, or a snapshot).
    names : list of str
        Fields ``values_of`` reads.
    values_of : callable
        Chunk (name -> array) -> the quantity, shape (n,); NaN leaves a particle out.
        Picklable (module-level).
    quantiles : list of float
        In [0, 100].
    stream, chunk
        As :func:`run`.
    median : bool
        Between two values, their mean (:func:`numpy.median`'s rule; give quantile 50).

    Returns
    -------
    (numpy.ndarray, int)
        The quantiles (NaN for no valid value) and the number of valid values.
    """
    q = np.asarray(quantiles, dtype=float) / 100.0
    n = None
    ranks: list[int] = []
    prefixes = np.zeros(1, dtype=np.uint64)
    for shift in range(64 - _DIGIT, -1, -_DIGIT):
        if n is not None and not ranks:
            break
        pre = np.array(prefixes if n is not None else [0], dtype=np.uint64)
        out = run(
            ds,
            names,
            functools.partial(_digit_counts, values_of, pre, shift),
            stream,
            chunk,
        )
        if n is None:
            n = int(out["valid"]) if out else 0
            if n == 0:
                return np.full(q.size, np.nan), 0
            virtual = _virtual_index(n, q)
            lower = np.floor(virtual).astype(np.int64)
            ranks = sorted({*lower.tolist(), *np.minimum(lower + 1, n - 1).tolist()})
            state = {r: (0, r) for r in ranks}  # rank -> (prefix so far, rank left in it)
        # each rank's digit: where the cumulative count of its prefix passes its rank left
        new = {}
        for r in ranks:
            prefix, left = state[r]
            row = out["counts"][list(pre).index(np.uint64(prefix))]
            cum = np.cumsum(row)
            d = int(np.searchsorted(cum, left, side="right"))
            new[r] = ((prefix << _DIGIT) | d, left - (int(cum[d - 1]) if d else 0))
        state = new
        prefixes = np.array(sorted({p for p, _ in state.values()}), dtype=np.uint64)
    value = {r: _from_key(state[r][0]) for r in ranks}
    virtual = _virtual_index(n, q)
    lower = np.floor(virtual).astype(np.int64)
    gamma = virtual - lower
    a = np.array([value[int(i)] for i in lower])
    b = np.array([value[int(min(i + 1, n - 1))] for i in lower])
    if median:  # numpy.median: the mean of the two middle values
        return np.where(gamma == 0, a, (a + b) / 2.0), n
    diff = b - a
    # numpy's _lerp: a + (b - a) t, or b - (b - a)(1 - t) for t >= 1/2
    out_q = np.where(gamma >= 0.5, b - diff * (1 - gamma), a + diff * gamma)
    out_q = np.where(diff == 0, a, out_q)
    return out_q, n
