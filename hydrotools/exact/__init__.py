"""Exact reference solutions: the ideal-gas Riemann problem (Toro), the Sedov-Taylor blast and
the Gresho-Chan vortex."""

from hydrotools.exact.gresho import gresho_state
from hydrotools.exact.riemann import RiemannSolution, VacuumError, solve_riemann
from hydrotools.exact.sedov import SedovSolution

__all__ = ["RiemannSolution", "SedovSolution", "VacuumError", "gresho_state", "solve_riemann"]
