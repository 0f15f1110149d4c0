"""Force accuracy of the tree and of TreePM against their exact references.

``force_errors`` computes a method's accelerations of a random subset of targets and the
reference's: the direct sum for open boundaries (``tree``, ``direct``), the Ewald sum
(:mod:`hydrotools.gravity.ewald`) for a periodic box (``treepm``), the same softened particles
in both. The error of a target is the relative error of its acceleration vector,
``|a - a_ref| / |a_ref|`` (GADGET-2 paper's measure; it bounds the error of ``|a|``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import xarray as xr

from hydrotools.errors import InputError
from hydrotools.gravity.direct import direct_sum
from hydrotools.gravity.ewald import ewald_sum
from hydrotools.gravity.kernel import SPLINE_PER_PLUMMER
from hydrotools.gravity.solver import Solver, accelerations

#: the percentiles the check reports (100 is the maximum)
PERCENTILES = (50.0, 90.0, 99.0, 100.0)


def force_errors(
    pos: np.ndarray,
    mass: np.ndarray,
    softening: float | np.ndarray,
    *,
    box: float | None,
    method: str,
    n_targets: int,
    rng: np.random.Generator,
    **settings: Any,
) -> xr.Dataset:
    """Relative acceleration errors of ``method`` on ``n_targets`` random particles.

    Parameters
    ----------
    pos : ndarray, shape (N, 3)
        Positions (length), inside ``[0, box)`` when periodic.
    mass : ndarray, shape (N,)
        Masses (mass), > 0.
    softening : float or ndarray, shape (N,)
        Plummer-equivalent softening (length), > 0.
    box : float or None
        Periodic box side (length), or None for open boundaries.
    method : str
        ``tree`` or ``direct`` (open; against the direct sum), ``treepm`` (periodic; against
        the Ewald sum).
    n_targets : int
        How many targets (all particles if N is smaller).
    rng : numpy.random.Generator
        Draws the targets.
    **settings
        The other :class:`~hydrotools.gravity.solver.Solver` fields (theta, mesh, ...).

    Returns
    -------
    xarray.Dataset
        ``relative_error`` over ``target`` (with the particle ``index``), ``error_percentile``
        over ``percentile`` (50, 90, 99, 100), and attributes: the method, its settings, the
        reference, the particle count and the wall times (s) of the method and the reference.
    """
    solver = Solver(method=method, **settings)
    periodic = box is not None
    if periodic != (solver.method == "treepm"):
        raise InputError(
            "gravity.solver.method: treepm needs a periodic box"
            if solver.method == "treepm"
            else f"gravity.solver.method: {solver.method} sums open boundaries; a periodic box "
            "needs treepm"
        )
    n = len(mass)
    idx = np.sort(rng.choice(n, size=min(n_targets, n), replace=False))
    t0 = time.perf_counter()
    got = accelerations(pos, mass, softening, box=box, method=method, targets=idx, **settings)
    t_method = time.perf_counter() - t0
    h = np.ascontiguousarray(
        SPLINE_PER_PLUMMER * np.broadcast_to(np.asarray(softening, dtype=float), (n,))
    )
    pos = np.ascontiguousarray(pos, dtype=float)
    mass = np.ascontiguousarray(mass, dtype=float)
    t0 = time.perf_counter()
    if periodic:
        ref, _ = ewald_sum(pos, mass, h, idx, float(box))
        reference = "ewald"
    else:
        ref = np.empty((idx.size, 3))
        direct_sum(pos, mass, h, idx, 0.0, 0.0, ref, np.empty(idx.size))
        reference = "direct"
    t_ref = time.perf_counter() - t0
    err = np.linalg.norm(got.acc - ref, axis=1) / np.linalg.norm(ref, axis=1)
    one = {"units": "1"}
    return xr.Dataset(
        {
            "relative_error": (
                "target",
                err,
                {**one, "long_name": f"|a - a_ref| / |a_ref| of {method} against {reference}"},
            ),
            "index": ("target", idx, {**one, "long_name": "particle index of the target"}),
            "error_percentile": (
                "percentile",
                np.percentile(err, PERCENTILES),
                {**one, "long_name": "percentile of the relative acceleration error"},
            ),
        },
        coords={
            "percentile": (
                "percentile",
                np.array(PERCENTILES),
                {"units": "percent", "long_name": "percentile (100: the maximum)"},
            )
        },
        attrs={
            "kind": "gravity_check",
            "method": method,
            "reference": reference,
            "particles": n,
            "periodic": int(periodic),
            "method_wall_s": t_method,
            "reference_wall_s": t_ref,
        },
    )
