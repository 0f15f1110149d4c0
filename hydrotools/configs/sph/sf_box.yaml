# Star-forming box: uniform gas at 10 x the SH03 threshold (n_H,th = 0.13 cm^-3), multiphase,
# forming star particles stochastically (2 per gas particle). t = 0.2 is 196 Myr.
problem: box
dim: 3
resolution: 12
box_size: 1.0            # kpc
box_nH: 1.3 cm^-3
box_T: 1.0e5 K
t_end: 0.1
n_snapshots: 2
physics:
  cooling: direct
  star_formation: sh03
  stars_per_gas: 2
  seed: 1
