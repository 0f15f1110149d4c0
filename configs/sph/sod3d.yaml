# Sod tube in 3-D as SWIFT's example sets it up: periodic [0,2] x [0,0.25]^2, lattice spacing
# 1/128 left and 1/64 right (147,456 particles). Slow: run it with `hydrotools sph run`.
problem: sod
dim: 3
resolution: 128
cross_section: 32
gamma: 1.6666666666666667
t_end: 0.2
n_snapshots: 2
scheme:
  n_ngb: 48
