# Toro (2009) test 4 (Tables 4.1-4.2, gamma = 1.4, x0 = 0.5 in [0, 1], t = 0.035):
# (1, 0, 0.01) | (1, 0, 100): the right half of the blast-wave problem.
# One file per test so that each runs as it stands: hydrotools grid run configs/grid/toro4.yaml
problem: riemann
dim: 1
cells: [100]               # Toro's figures use 100 cells
box: [1.0]
scheme:
  boundaries: [outflow]
  gamma: 1.4
  reconstruction: plm_mc
  flux: hllc
  integrator: muscl_hancock
  cfl: 0.9
t_end: 0.035
n_outputs: 1
riemann:
  left: [1, 0, 0.01]
  right: [1, 0, 100]
  x0: 0.5
