# A Plummer sphere in equilibrium, collisionless only (Aarseth, Henon & Wielen 1974 sampling),
# in Henon's units: G = M = 1, E = -1/4, virial radius 1, crossing time 2 sqrt(2) = 2.83.
# Five crossing times; global steps from the gravitational criterion.
problem: plummer
dim: 3
resolution: 4096        # particles
t_end: 14.142135623730951
n_snapshots: 10
seed: 1
gravity:
  enabled: true
  G: 1.0
  eta: 0.025
  softening:
    dark_matter: 0.02
  solver:
    method: tree        # Barnes-Hut, theta = 0.5 (direct: every pair, the reference)
    theta: 0.5
