# Toro (2009) test 1 (Tables 4.1-4.2, gamma = 1.4, x0 = 0.5 in [0, 1], t = 0.25):
# (1, 0, 1) | (0.125, 0, 0.1): left rarefaction, contact, right shock (Sod).
# One file per test so that each runs as it stands: hydrotools grid run configs/grid/toro1.yaml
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
t_end: 0.25
n_outputs: 1
riemann:
  left: [1, 0, 1]
  right: [0.125, 0, 0.1]
  x0: 0.5
