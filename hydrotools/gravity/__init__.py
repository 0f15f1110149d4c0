"""Self-gravity of particle sets: direct summation, Barnes-Hut tree, TreePM.

A layer beside :mod:`hydrotools.sph` that knows nothing of SPH: the SPH engine calls it.
"""

from hydrotools.gravity import treepm as _treepm  # noqa: F401  (registers METHODS['treepm'])
from hydrotools.gravity.solver import METHODS, PARTS, Forces, Solver, accelerations

__all__ = ["METHODS", "PARTS", "Forces", "Solver", "accelerations"]
