# Defaults of the `hydrotools sfr` commands: Springel & Hernquist (2003) parameters.
# Quantities may carry units ("2.1 Gyr", "1e8 K"); a bare number takes the unit in the comment.
gas:                           # the gas (the same section in cooling.yaml, sph physics)
  hydrogen_fraction: 0.76      # X, by mass
  uvb: none                    # UV background of the hot phase's cooling (none|katz96|treecool|path)
  redshift: 0.0

sh03:                          # the model (the same section in an SPH run's physics)
  t0_star: 2.1 Gyr             # [yr] star formation timescale at the threshold
  beta: 0.1                    # mass fraction of massive stars (instant SNe)
  A0: 1000                     # cloud evaporation efficiency at the threshold
  T_SN: 1e8 K                  # supernova temperature (u_SN with fully ionised mu)
  T_cold: 1000 K               # cold clouds (u_c with neutral mu)
  wind_eta: 2.0                # wind mass loading
  wind_chi: 0.25               # fraction of SN energy carried by the wind, in (0, 1]

eos:                           # hydrotools sfr eos
  nH_min: 1e-3 cm^-3
  nH_max: 1e4 cm^-3
  n_points: 351

evolve:                        # hydrotools sfr evolve
  nH: 1.0 cm^-3
  T_hot0: 1e6 K
  x0: 0.0
  t_end: 1 Gyr                 # [yr]
  n_output: 400

kennicutt:                     # hydrotools sfr kennicutt
  nH_max: 1e4 cm^-3            # densest midplane; the sweep starts just above the threshold
  n_points: 60

katz96:                        # the Katz96 simple scheme
  c_star: 0.1
  n_H_min: 0.1 cm^-3
  E_SN: 1e51 erg
  imf_slope: 2.35              # Salpeter
  m_lo: 0.1 Msun
  m_hi: 100 Msun
  m_sn: 8 Msun
