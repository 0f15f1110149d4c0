# Wind box: the star-forming box with SH03 kinetic winds (eta = 2, chi = 0.25: v_w = 242 km/s),
# decoupled from the hydrodynamics for 20 kpc of free travel.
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
  winds: true
  wind_free_travel: 20 kpc
  sh03:
    wind_eta: 2.0
    wind_chi: 0.25
