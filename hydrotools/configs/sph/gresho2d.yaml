# Gresho-Chan vortex in 2-D (rho = 1, unit periodic box): a test of the Balsara switch.
problem: gresho
dim: 2
resolution: 64
gamma: 1.6666666666666667
t_end: 1.0
n_snapshots: 4
scheme:
  n_ngb: 20              # V_2 H^2 rho = pi H^2 rho = N_ngb m
  balsara: true
