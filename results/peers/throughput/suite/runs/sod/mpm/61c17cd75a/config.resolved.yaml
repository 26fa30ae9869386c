case: riemann
dimension: 1
gamma: 1.4
t_end: 0.15
schemes:
- mpm
neighbours:
  mpm: 7.2
kernel: gaussian
particles:
  n: 720
domain:
- -0.5
- 0.5
x0: 0.0
left:
  rho: 1.0
  u: 0.0
  p: 1.0
right:
  rho: 0.125
  u: 0.0
  p: 0.1
smooth: 0.0
time:
  cfl: 0.3
  force: 0.25
  stiffness: 0.5
  dt: 0.0001
  max_steps: 1000000
density:
  tol: 0.0001
  max_iter: 50
  h_bound: 8.0
analysis:
  window_fraction: 0.1
  grid_points: 4000
  gr_bins: 150
stability:
  energy_tol: 0.01
  ke_max: 10.0
  min_dt_fraction: 1.0e-06
  h_bound_fraction: 0.01
  r2_min: 0.9
  settle_ke_ratio: 0.001
run:
  max_wall_s: 900.0
  threads: 0
  parallel_min: 20000
  neighbour_skin: 0.5
output:
  snapshots: 2
  statistics_every: 1
mpm:
  alpha: 1.0
  beta: 2.0
  alpha_u: 0.1
  switch: none
  alpha_min: 0.1
  switch_decay: 0.1
  dissipation_kernel: mean
