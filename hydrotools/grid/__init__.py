"""Eulerian finite-volume hydrodynamics on a uniform Cartesian mesh in 1, 2 and 3-D.

Godunov-type schemes beside the SPH engine (seed, "Hints on Eulerian techniques"):
reconstructions (:mod:`hydrotools.grid.reconstruct`), interface fluxes
(:mod:`hydrotools.grid.flux`), the row kernels (:mod:`hydrotools.grid.kernels`), the solver
(:mod:`hydrotools.grid.solver`) and runs with outputs and restarts
(:mod:`hydrotools.grid.simulation`).
"""
