# Defaults of the `hydrotools cooling` commands (Katz, Weinberg & Hernquist 1996).
# A quantity may carry its unit ("1e6 K", "0.1 cm^-3", "1 Gyr"); a bare number takes the
# unit in the comment. Override any key on the command line: --set table.grid.T_step_dex=0.005
gas:                           # the gas the rates see (the same section in sh03.yaml, sph physics)
  hydrogen_fraction: 0.76      # X, by mass
  uvb: none                    # none | katz96 | treecool | path/to/TREECOOL
  redshift: 0.0                # of `cooling rate` and `cooling evolve`; tables use table.redshifts
rate_table_step_dex: 0.001     # spacing of the interpolated rate table [dex]

table:
  redshifts: [0.0, 3.0, 6.0]
  grid:
    T_min: 10 K
    T_max: 1e9 K
    T_step_dex: 0.01
    nH_min: 1e-8 cm^-3
    nH_max: 1e4 cm^-3
    nH_step_dex: 0.1

evolve:
  nH: 0.1 cm^-3
  T0: 1e6 K
  t_end: 1 Gyr                 # [yr]
  step_fraction: 0.01          # largest backward-Euler step / cooling time
  n_output: 200
