"""TreePM: periodic gravity as a mesh long-range part plus a short-range particle sum.

Springel (2005), section 3.1: the Newtonian potential of each mass is split at the scale
``r_s = ASMTH x L / PMGRID`` into ``erf(r / 2 r_s) / r``, summed on the mesh
(:mod:`hydrotools.gravity.pm`) with all periodic images, and ``erfc(r / 2 r_s) / r``, summed
by the tree's periodic walk (:func:`hydrotools.gravity.tree.short_range`: nearest images, the
truncated kernel's multipoles) within ``r_cut = RCUT x r_s`` (< L / 2, so one image is
enough), where it has fallen to ``erfc(RCUT / 2)`` (1.5e-3 of the potential and 1.8% of the
force at RCUT 4.5: the figure the truncation costs a pair at that distance).

The potential follows the Ewald convention of :mod:`hydrotools.gravity.ewald` (each mass's
potential has zero mean over the box): the mesh drops ``k = 0``, so the mean of the short-range
part as summed, ``(4 pi / L^3) int_0^r_cut r erfc(r / 2 r_s) dr`` per unit mass (``4 pi r_s^2
/ L^3`` uncut, Ewald's ``pi / alpha^2 L^3`` with alpha = 1 / 2 r_s; 0.3% less at RCUT 4.5), is
added back, and each particle's own long-range self-potential on the mesh, ``erf(r / 2 r_s) / r`` at
``r = 0`` = ``1 / (sqrt(pi) r_s)`` per unit mass, is taken out (the mesh force of a particle on
itself vanishes: see :mod:`hydrotools.gravity.pm`).
"""

from __future__ import annotations

import math

import numpy as np

from hydrotools.errors import ConfigError, InputError
from hydrotools.gravity import solver as _solver
from hydrotools.gravity.pm import long_range
from hydrotools.gravity.tree import short_range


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


def _truncated_mean(r_cut: float, r_s: float) -> float:
    """``int_0^r_cut r erfc(r / 2 r_s) dr`` (length^2): the short-range kernel's integral over
    the ball it is summed in, divided by 4 pi; ``r_s^2`` for an uncut sum."""
    a = 0.5 / r_s
    x = a * r_cut
    return (
        0.5 * r_cut * r_cut * math.erfc(x)
        + math.erf(x) / (4.0 * a * a)
        - r_cut * math.exp(-x * x) / (2.0 * a * math.sqrt(math.pi))
    )


def treepm(
    pos: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    targets: np.ndarray,
    box: float,
    solver: _solver.Solver,
    old_acc: np.ndarray | None = None,
    part: str = "both",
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
    old_acc : ndarray, shape (M, 3), optional
        The previous step's total accelerations over G, for the tree's relative opening
        criterion (``solver.opening == "relative"``).
    part : str
        ``both``; or ``short``: the tree's part alone, its potential plus the mean of the
        short range as cut (zero mean per mass); or ``long``: the mesh's part alone, its
        potential less the particle's own mesh self-potential. ``short + long = both``.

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
    self_term = mass[targets] / (math.sqrt(math.pi) * r_s)
    if part == "long":
        acc, pot = long_range(pos, mass, targets, box, solver.mesh, r_s, solver.assignment)
        return acc, pot + self_term
    acc_s, pot_s = short_range(
        pos,
        mass,
        h,
        targets,
        box,
        r_s,
        solver.rcut * r_s,
        theta=solver.theta,
        err_tol_force=solver.err_tol_force,
        old_acc=old_acc if solver.opening == "relative" else None,
    )
    background = 4.0 * math.pi * _truncated_mean(solver.rcut * r_s, r_s) / box**3 * mass.sum()
    if part == "short":
        return acc_s, pot_s + background
    acc_l, pot_l = long_range(pos, mass, targets, box, solver.mesh, r_s, solver.assignment)
    return acc_l + acc_s, pot_l + pot_s + background + self_term


_solver.METHODS["treepm"] = treepm
