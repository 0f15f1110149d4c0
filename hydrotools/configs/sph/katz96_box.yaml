# Katz96 box: cold dense gas (n_H = 1 cm^-3, 1e4 K) forming stars at c* rho / max(t_dyn, t_cool)
# with thermal supernova feedback. The box is static, so div v is zero up to noise: Katz96's
# convergent-flow criterion is switched off here.
problem: box
dim: 3
resolution: 12
box_size: 4.0            # kpc: h / c > t_dyn (the Jeans criterion) needs h > 0.35 kpc
box_nH: 1.0 cm^-3
box_T: 1.0e4 K
t_end: 0.05
n_snapshots: 2
physics:
  cooling: direct
  star_formation: katz96
  katz96:
    c_star: 0.1
    convergent_flow: false
