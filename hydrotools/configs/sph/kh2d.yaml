# Kelvin-Helmholtz instability, McNally, Lyra & Passy (2012) smooth interfaces, the same set-up
# as configs/grid/kh2d.yaml: a 64^2 lattice whose particle masses follow rho(y) (1 to 2), P = 2.5.
problem: kh
dim: 2
resolution: 64           # particles per side
gamma: 1.6666666666666667
t_end: 2.0
n_snapshots: 20
scheme:
  n_ngb: 20              # V_2 H^2 rho = pi H^2 rho = N_ngb m
  viscosity: signal
  alpha: 1.0
  balsara: true
  formulation: entropy
