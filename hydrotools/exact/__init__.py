"""Exact reference solutions: the ideal-gas Riemann problem (Toro) and the Sedov-Taylor blast."""

from hydrotools.exact.riemann import RiemannSolution, VacuumError, solve_riemann
from hydrotools.exact.sedov import SedovSolution

__all__ = ["RiemannSolution", "SedovSolution", "VacuumError", "solve_riemann"]
