# sfr.yaml at 2 x 64^3 (8x the particles, half the softening, PMGRID 128), for users with
# more time. Initial conditions: `hydrotools ic cosmo sfr64 -o sfr64_ics.hdf5`.
problem: cosmo
dim: 3
resolution: 64
box_size: 10000.0        # comoving kpc/h
ic_file: sfr64_ics.hdf5
n_snapshots: 8           # evenly spaced in ln a
max_step_log_a: 0.01
cosmology:
  enabled: true
  Omega_m: 0.3089
  Omega_b: 0.0486
  Omega_Lambda: 0.6911
  h: 0.6774
  sigma_8: 0.8159
  n_s: 0.9667
  z_start: 49
  z_end: 0
scheme:
  n_ngb: 64
  courant: 0.3
  time_steps: individual # GADGET's: power-of-two steps in ln a, the PM step split off
gravity:
  enabled: true
  softening:
    gas: 5.2            # comoving kpc/h
    dark_matter: 5.2
    stars: 5.2
  solver:                # GADGET-4's run: TypeOfOpeningCriterion 1, ErrTolForceAcc 0.005
    method: treepm
    mesh: 128
    opening: relative
    err_tol_force: 0.005
    theta: 0.7           # the first step's geometric criterion (ErrTolTheta)
physics:
  cooling: direct
  gas:
    uvb: treecool
  star_formation: sh03
  stars_per_gas: 2
  min_temperature: 50 K
  sh03:
    t0_star: 1.5 Gyr
