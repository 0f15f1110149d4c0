"""Self-gravity of particle sets: direct summation, Barnes-Hut tree, TreePM.

A layer beside :mod:`hydrotools.sph` that knows nothing of SPH: the SPH engine calls it.
"""

from hydrotools.gravity.solver import METHODS, Forces, Solver, accelerations

__all__ = ["METHODS", "Forces", "Solver", "accelerations"]
