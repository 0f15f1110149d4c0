# Kelvin-Helmholtz instability with smooth interfaces (McNally, Lyra & Passy 2012): streams
# of rho = 1 (outer) and 2 (inner) at u = +0.5 and -0.5 in the periodic unit square, interfaces
# at y = 1/4, 3/4 smoothed over L = 0.025, P = 2.5, gamma = 5/3, seeded with v_y = 0.01 sin(4 pi x).
# diagnostics.nc records the amplitude of the seeded mode every step; linear theory gives a
# growth rate of 2.83 (hydrotools.exact.kelvin_helmholtz.linear_growth_rate).
problem: kh
dim: 2
cells: [128, 128]
box: [1.0, 1.0]
scheme:
  boundaries: [periodic, periodic]
  gamma: 1.6666666666666667
  reconstruction: plm_mc
  flux: hllc
  integrator: muscl_hancock
  splitting: strang          # strang | unsplit
  cfl: 0.8
t_end: 2.0
n_outputs: 20
kh:
  rho1: 1.0
  rho2: 2.0
  u1: 0.5
  u2: -0.5
  smoothing: 0.025
  pressure: 2.5
  perturbation: 0.01
