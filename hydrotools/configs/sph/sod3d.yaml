# Sod tube in 3-D as SWIFT's example sets it up: periodic [0,2] x [0,0.25]^2, mean spacing
# 1/128 left and 1/64 right (147,456 particles), built from glass cubes (on lattices the
# rarefaction stretches the lattice along x only and the star state comes out 30% off).
# Slow: run it with `hydrotools sph run configs/sph/sod3d.yaml`.
problem: sod
dim: 3
resolution: 128
cross_section: 32
glass_steps: 100          # relax the 32^3 and 16^3 glass cubes (0: lattices)
gamma: 1.6666666666666667
t_end: 0.2
n_snapshots: 2
scheme:
  n_ngb: 48
