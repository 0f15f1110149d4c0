# The default pipeline's star-forming cosmological box: 2 x 16^3 particles in 5 Mpc/h
# (Planck 2015), z = 49 to 0, TREECOOL cooling and SH03 star formation with t0* = 1.5 Gyr;
# the particle masses of sfr.yaml in an eighth of its volume. Its initial conditions come from
# `hydrotools ic cosmo sfr16 -o sfr16_ics.hdf5` (give the file with --set ic_file=...).
# Numerical settings follow the GADGET-4 run of ../shared/data (CourantFac 0.15 = our 0.3,
# MaxSizeTimestep 0.01, softening 10.4 kpc/h comoving, PMGRID 64 for 32^3: 32 here).
problem: cosmo
dim: 3
resolution: 16
box_size: 5000.0         # comoving kpc/h
ic_file: sfr16_ics.hdf5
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
    gas: 10.4            # comoving kpc/h
    dark_matter: 10.4
    stars: 10.4
  solver:                # GADGET-4's run: TypeOfOpeningCriterion 1, ErrTolForceAcc 0.005
    method: treepm
    mesh: 32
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
