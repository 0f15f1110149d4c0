"""TreePM: periodic gravity as a mesh long-range part plus a short-range particle sum.

Springel (2005), section 3.1: the Newtonian potential of each mass is split at the scale
``r_s = ASMTH x L / PMGRID`` into ``erf(r / 2 r_s) / r``, summed on the mesh
(:mod:`hydrotools.gravity.pm`) with all periodic images, and ``erfc(r / 2 r_s) / r``, summed
over the nearest image of each particle within ``r_cut = RCUT x r_s`` (< L / 2, so one image is
enough), where it has fallen to ``erfc(RCUT / 2)`` (1.5e-3 of the potential and 1.8% of the
force at RCUT 4.5: the figure the truncation costs a pair at that distance).

The potential follows the Ewald convention of :mod:`hydrotools.gravity.ewald` (each mass's
potential has zero mean over the box): the mesh drops ``k = 0``, so the mean of the short-range
part, ``pi / (alpha^2 L^3) = 4 pi r_s^2 / L^3`` per unit mass (alpha = 1 / 2 r_s), is added
back, and each particle's own long-range self-potential on the mesh, ``erf(r / 2 r_s) / r`` at
``r = 0`` = ``1 / (sqrt(pi) r_s)`` per unit mass, is taken out (the mesh force of a particle on
itself vanishes: see :mod:`hydrotools.gravity.pm`).
"""

from __future__ import annotations

import math

import numpy as np

from hydrotools.errors import ConfigError, InputError
from hydrotools.gravity import solver as _solver
from hydrotools.gravity.direct import direct_sum
from hydrotools.gravity.pm import long_range


def check_mesh(box: float, solver: _solver.Solver) -> None:
    """Refuse a mesh too coarse for the nearest-image short-range sum: ``r_cut`` must stay
    below half the box, i.e. PMGRID > 2 ASMTH RCUT (11.25 with the defaults)."""
    r_cut = solver.rcut * solver.split_scale(box)
    if r_cut >= 0.5 * box:
        raise ConfigError(
            "gravity.solver.mesh",
            f"{solver.mesh} cells put the short-range cut-off rcut x asmth x box / mesh = "
            f"{r_cut / box:.3g} box beyond half the box; use a mesh above "
            f"{2.0 * solver.rcut * solver.asmth:.3g}",
        )


def short_range(
    pos: np.ndarray, mass: np.ndarray, h: np.ndarray, targets: np.ndarray, box: float, r_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The short-range accelerations and potentials over G (nearest images, erfc factors).

    The direct minimum-image sum for now, untruncated (so more accurate than a walk cut at
    ``r_cut``); the tree's periodic short-range walk replaces it when merged.
    """
    acc = np.empty((targets.size, 3))
    pot = np.empty(targets.size)
    direct_sum(pos, mass, h, targets, box, r_s, acc, pot)
    return acc, pot


def treepm(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    box: float,
    solver: _solver.Solver,
    old_acc: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Periodic accelerations and potentials over G by TreePM (``METHODS["treepm"]``).

    Parameters
    ----------
    pos : ndarray, shape (M, 3)
        Positions in ``[0, box)`` (length).
    mass, h : ndarray, shape (M,)
        Masses (mass) and spline softening supports (length).
    targets : ndarray of int64, shape (N,)
        The particles whose forces are wanted.
    box : float
        Periodic box side (length), > 0.
    solver : Solver
        ``mesh`` (PMGRID), ``assignment``, ``asmth``, ``rcut``.
    old_acc : ndarray, optional
        Unused (the short-range walk is geometric).

    Returns
    -------
    acc : ndarray, shape (N, 3)
        Acceleration over G (mass length^-2).
    pot : ndarray, shape (N,)
        Potential over G (mass length^-1), the Ewald convention (zero mean per mass).
    """
    if box <= 0.0:
        raise InputError("method treepm needs a periodic box (box=...); use tree for open ones")
    check_mesh(box, solver)
    r_s = solver.split_scale(box)
    acc_l, pot_l = long_range(pos, mass, targets, box, solver.mesh, r_s, solver.assignment)
    acc_s, pot_s = short_range(pos, mass, h, targets, box, r_s)
    background = 4.0 * math.pi * r_s * r_s / box**3 * mass.sum()
    self_term = mass[targets] / (math.sqrt(math.pi) * r_s)
    return acc_l + acc_s, pot_l + pot_s + background + self_term


_solver.METHODS["treepm"] = treepm
