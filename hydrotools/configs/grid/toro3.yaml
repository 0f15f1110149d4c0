# Toro (2009) test 3 (Tables 4.1-4.2, gamma = 1.4, x0 = 0.5 in [0, 1], t = 0.012):
# (1, 0, 1000) | (1, 0, 0.01): the left half of the blast-wave problem, a strong shock.
# One file per test so that each runs as it stands: hydrotools grid run configs/grid/toro3.yaml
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
t_end: 0.012
n_outputs: 1
riemann:
  left: [1, 0, 1000]
  right: [1, 0, 0.01]
  x0: 0.5
