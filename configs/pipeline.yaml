# The default pipeline of `make run` (sized for a laptop: about a minute on 2 cores).
results: results
cooling:
  config: configs/cooling.yaml
  redshifts: [0.0, 3.0, 6.0]
  uvb: [none, treecool]
  plot_nH: [1.0e-4, 1.0]
sfr:
  config: configs/sh03.yaml
sph:
  runs:                      # run name -> SPH config (its `problem` picks the exact solution)
    sod1d: configs/sph/sod1d.yaml
    gresho2d: configs/sph/gresho_small.yaml
