# Cooling box: uniform periodic gas at n_H = 0.1 cm^-3 cooling from 1e6 K without a UV
# background (units: GADGET's kpc, 1e10 Msun, km/s, so t = 0.035 is 34 Myr). Compare with
# `hydrotools cooling evolve` via `hydrotools sph plot-box results/sph/cooling_box/diagnostics.nc`.
# Table path: --set physics.cooling=table --set physics.cooling_table=TABLE.nc
problem: box
dim: 3
resolution: 16
box_size: 1.0            # kpc
box_nH: 0.1 cm^-3
box_T: 1.0e6 K
t_end: 0.035
n_snapshots: 2
physics:
  cooling: direct
  cooling_time_step: 0.01   # steps of at most 1% of the cooling time, as cooling evolve takes
  gas:                      # X, UV background and redshift (the `gas:` of cooling.yaml)
    uvb: none
