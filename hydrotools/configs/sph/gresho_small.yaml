# The Gresho vortex at the size `make run` uses (32^2 to t = 0.5, a few seconds).
problem: gresho
dim: 2
resolution: 32
gamma: 1.6666666666666667
t_end: 0.5
n_snapshots: 1
scheme:
  n_ngb: 20
