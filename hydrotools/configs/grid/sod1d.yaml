# Sod shock tube on a fixed mesh: rho, u, P = 1, 0, 1 | 0.125, 0, 0.1 at x0 = 0.5 in [0, 1],
# outflow boundaries and gamma = 5/3 as in configs/sph/sod1d.yaml, so that the two methods
# solve the same Riemann problem (hydrotools compare sod).
problem: riemann
dim: 1
cells: [200]
box: [1.0]
scheme:
  boundaries: [outflow]
  gamma: 1.6666666666666667
  reconstruction: plm_mc     # constant | plm_mc | minmod | vanleer | ppm
  flux: hllc                 # exact | hllc | hlle
  integrator: muscl_hancock  # muscl_hancock | euler
  cfl: 0.8
t_end: 0.2
n_outputs: 4
riemann:
  left: [1.0, 0.0, 1.0]    # rho, u, p
  right: [0.125, 0.0, 0.1]
  x0: 0.5
