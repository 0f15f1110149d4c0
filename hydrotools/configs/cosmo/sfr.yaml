# Issue 15's star-forming box: 2 x 32^3 particles in 10 Mpc/h (Planck 2015), z = 49 to 0,
# TREECOOL cooling and SH03 star formation with t0* = 1.5 Gyr: the set-up of the GADGET-4 run
# of ../shared/data (PMGRID 64, softening 10.4 kpc/h, CourantFac 0.15 = our 0.3, MaxSizeTimestep
# 0.01). Initial conditions: `hydrotools ic cosmo sfr -o sfr_ics.hdf5` (--set ic_file=...).
# With individual steps and the split PM step, 2 x 16^3 (sfr16) reaches z = 0 in ~16 min here
# under load; this box has 8x the particles (see the README's comoving runs).
problem: cosmo
dim: 3
resolution: 32
box_size: 10000.0        # comoving kpc/h
ic_file: sfr_ics.hdf5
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
    mesh: 64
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
