# Toro (2009) test 5 (Tables 4.1-4.2, gamma = 1.4, x0 = 0.5 in [0, 1], t = 0.035):
# (5.99924, 19.5975, 460.894) | (5.99242, -6.19633, 46.0950): two colliding shocks.
# One file per test so that each runs as it stands: hydrotools grid run configs/grid/toro5.yaml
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
  left: [5.99924, 19.5975, 460.894]
  right: [5.99242, -6.19633, 46.095]
  x0: 0.5
