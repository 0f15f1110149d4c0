"""How hydrotools' numba kernels use threads.

Three rules, all overridable:

* **A threading layer that does not spin.** numba's default layer on Linux is GNU OpenMP,
  whose idle threads spin-wait between parallel regions; on a machine that other jobs share,
  the spinning threads compete with those jobs and with each other, and a run took 4-9x longer
  on two threads than on one (issue 19). Importing hydrotools therefore sets, unless the
  environment already names a layer (``NUMBA_THREADING_LAYER`` or
  ``NUMBA_THREADING_LAYER_PRIORITY``), the layer priority :data:`LAYER_PRIORITY` and
  ``OMP_WAIT_POLICY=passive`` (idle OpenMP threads sleep). Both must be in place before numba
  starts its threads (the first parallel kernel call), which importing hydrotools first
  ensures.
* **Small problems on one thread.** A parallel region costs tens of microseconds on a quiet
  machine and milliseconds when the cores are shared; :func:`serial_below` runs a block of
  kernel calls on one thread when the problem is smaller than a measured size (the grid
  below 16,384 cells, SPH below :data:`hydrotools.sph.simulation.PARALLEL_MIN_PARTICLES`).
* **As many threads as numba has** (``NUMBA_NUM_THREADS``, by default the CPUs this process
  may use), or the number the command line's ``--threads N`` asks for (:func:`use_threads`).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator

from hydrotools.errors import InputError

#: numba's threading layers in the order tried when the environment names none: OpenMP with
#: the passive wait policy first (as fast as workqueue in benchmarks/bench_threads.py, and,
#: unlike workqueue, safe when two threads launch kernels at once), workqueue where OpenMP is
#: missing; TBB (often absent) last
LAYER_PRIORITY = ("omp", "workqueue", "tbb")

#: the thread count :func:`use_threads` chose (None: numba's own)
_chosen: int | None = None


def quiet_threading() -> None:
    """Choose a threading layer that does not spin, unless the environment names one.

    Sets ``NUMBA_THREADING_LAYER_PRIORITY`` to :data:`LAYER_PRIORITY` and
    ``OMP_WAIT_POLICY=passive`` (unless set) in ``os.environ``, so child processes inherit
    them, and in ``numba.config`` when numba is already imported. Has no effect once numba's
    threads have started.
    """
    if "NUMBA_THREADING_LAYER" in os.environ or "NUMBA_THREADING_LAYER_PRIORITY" in os.environ:
        return
    os.environ["NUMBA_THREADING_LAYER_PRIORITY"] = " ".join(LAYER_PRIORITY)
    os.environ.setdefault("OMP_WAIT_POLICY", "passive")
    numba = sys.modules.get("numba")
    if numba is not None and hasattr(numba, "config"):
        numba.config.THREADING_LAYER_PRIORITY = list(LAYER_PRIORITY)


def use_threads(n: int) -> None:
    """Run the kernels of this process on ``n`` threads (the CLI's ``--threads``).

    Parameters
    ----------
    n : int
        Between 1 and ``numba.config.NUMBA_NUM_THREADS`` (the CPUs this process may use,
        unless the environment variable sets it).

    Raises
    ------
    InputError
        If ``n`` is out of that range.
    """
    import numba

    most = numba.config.NUMBA_NUM_THREADS
    if not 1 <= n <= most:
        raise InputError(
            f"--threads {n}: must be between 1 and {most} "
            "(NUMBA_NUM_THREADS, by default the CPUs this process may use)"
        )
    global _chosen
    numba.set_num_threads(n)
    _chosen = n


def in_this_thread() -> None:
    """Give the calling thread the process's thread count (:func:`use_threads`'s, else
    numba's maximum): numba keeps one per thread, and a thread that dask's scheduler started
    would otherwise run its kernels on all of them."""
    import numba

    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS if _chosen is None else _chosen)


@contextlib.contextmanager
def serial_below(n: int, minimum: int) -> Iterator[None]:
    """Run the block's kernels on one thread when the problem size ``n`` is under ``minimum``
    (cells, particles): too small to share out between threads."""
    if n >= minimum:
        yield
        return
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)
