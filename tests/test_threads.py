"""Threads on a shared machine (issue 19): the threading layer hydrotools chooses, the serial
path of small SPH runs, the thread count in dask's threads. About 15 s (subprocesses that
start numba's threads afresh, one tiny SPH run)."""

import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np
import pytest

from hydrotools import threads
from hydrotools.config import load_config
from hydrotools.sph import simulation
from hydrotools.sph.config import SPHRunConfig

LAYER_VARIABLES = ("NUMBA_THREADING_LAYER", "NUMBA_THREADING_LAYER_PRIORITY", "OMP_WAIT_POLICY")
PROBE = """
import os, numba, numpy as np
{imports}
@numba.njit(parallel=True)
def fill(a):
    for i in numba.prange(a.size):
        a[i] = i
fill(np.zeros(100))
print(numba.threading_layer(), os.environ.get("OMP_WAIT_POLICY"))
"""


def layer_in_fresh_process(imports, **env_vars):
    """The threading layer and OMP_WAIT_POLICY of a fresh process after ``imports``."""
    env = {k: v for k, v in os.environ.items() if k not in LAYER_VARIABLES}
    env |= {"NUMBA_NUM_THREADS": "2", **env_vars}
    r = subprocess.run(
        [sys.executable, "-c", PROBE.format(imports=imports)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_importing_hydrotools_chooses_a_layer_that_does_not_spin():
    """numba alone picks GNU OpenMP with its spinning wait here; after importing hydrotools
    (before or after numba) the layer is OpenMP with the passive wait policy (or workqueue
    where OpenMP is missing)."""
    for imports in ("import hydrotools", "import numba; import hydrotools"):
        layer, policy = layer_in_fresh_process(imports)
        assert (layer, policy) in {("omp", "passive"), ("workqueue", "passive")}, imports


def test_a_layer_the_environment_names_is_kept():
    assert layer_in_fresh_process("import hydrotools", NUMBA_THREADING_LAYER="workqueue") == [
        "workqueue",
        "None",
    ]


def test_use_threads_checks_the_range():
    with pytest.raises(ValueError, match="between 1 and"):
        threads.use_threads(numba.config.NUMBA_NUM_THREADS + 1)
    with pytest.raises(ValueError, match="between 1 and"):
        threads.use_threads(0)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
def test_small_sph_runs_step_on_one_thread(monkeypatch):
    """Below PARALLEL_MIN_PARTICLES the steps run on one thread, from it on all of them; the
    caller's thread count is restored afterwards."""
    seen = []
    kdk = simulation.kdk_step

    def spy(*args, **kwargs):
        seen.append(numba.get_num_threads())
        return kdk(*args, **kwargs)

    monkeypatch.setattr(simulation, "kdk_step", spy)
    sod = Path(__file__).parents[1] / "configs/sph/sod1d.yaml"
    cfg = load_config(SPHRunConfig, sod, ("resolution=40", "t_end=0.002", "n_snapshots=1"))
    most = numba.get_num_threads()
    n = simulation.run(cfg).particles.n
    assert set(seen) == {1} and numba.get_num_threads() == most
    seen.clear()
    monkeypatch.setattr(simulation, "PARALLEL_MIN_PARTICLES", n)
    simulation.run(cfg)
    assert set(seen) == {most}


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs two numba threads")
def test_kernels_in_dask_threads_follow_the_chosen_count(monkeypatch):
    """numba's thread count is per thread: post's chunks, which dask runs in its own threads
    (:func:`hydrotools.post.chunked.run`), take the count of --threads (use_threads) there
    too."""
    import xarray as xr

    from hydrotools.post.chunked import Stream, concatenate, run

    seen = []

    def func(part, offset):
        seen.append(numba.get_num_threads())
        return {"y": part["x"] * 2}

    gas = xr.Dataset({"x": ("particle", np.arange(100.0))})
    monkeypatch.setattr(threads, "_chosen", 1)
    out = run(gas, ["x"], func, Stream("threads", workers=2), 10, combine=concatenate)
    assert np.array_equal(out["y"], 2 * np.arange(100.0))
    assert set(seen) == {1}
