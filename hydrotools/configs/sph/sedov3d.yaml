# Sedov blast in 3-D: E = 1 in the central particles of a uniform unit box, rho = 1, P0 = 1e-6.
problem: sedov
dim: 3
resolution: 32           # particles per side (the issue's accuracy figures use 64)
gamma: 1.6666666666666667
t_end: 0.05
n_snapshots: 2
scheme:
  n_ngb: 48
