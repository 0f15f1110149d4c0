# Evrard (1988) collapse: a cold gas sphere, M = R = G = 1, rho ~ 1/r, u = 0.05 G M / R, at
# rest; it falls in, bounces (thermal energy peak near t ~ 1) and settles into a virialised
# core. Snapshots every 0.2 (t = 0.8 is snapshot 3).
problem: evrard
dim: 3
resolution: 28          # lattice points across the diameter before the stretch: 11,536 particles
gamma: 1.6666666666666667
t_end: 3.0
n_snapshots: 15
scheme:
  n_ngb: 48
gravity:
  enabled: true
  G: 1.0                # internal units of the problem (not the units: section's)
  softening:
    gas: 0.02           # Plummer-equivalent, about the smallest smoothing length reached
  solver:
    method: tree        # Barnes-Hut, theta = 0.5 (direct: every pair, the reference)
    theta: 0.5
