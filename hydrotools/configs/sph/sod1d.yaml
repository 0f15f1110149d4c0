# Sod shock tube in 1-D: periodic [0, 2], interface at x = 1 (and its image at 0);
# rho, P = 1, 1 | 0.125, 0.1; equal-mass particles, the density ratio set by the spacing.
problem: sod
dim: 1
resolution: 400          # left-state particles per unit length (the right state gets 1/8)
gamma: 1.6666666666666667
t_end: 0.2
n_snapshots: 4
scheme:
  kernel: cubic
  n_ngb: 5               # V_1 H rho = 2 H rho = N_ngb m  (~5 neighbours within H)
  viscosity: signal
  alpha: 1.0
  balsara: true
  formulation: entropy
  courant: 0.3
units:                   # the code's unit system, stored in every snapshot
  length: 1 cm
  mass: 1 g
  velocity: 1 cm/s
