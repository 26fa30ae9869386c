config: /work/main/psph_bench/peers/jaxsph_tgv.yaml
seed: 123
no_jit: false
gpu: -1
dtype: float64
xla_mem_fraction: 0.75
case:
  source: jaxsph_tgv.py
  mode: sim
  dim: 2
  dx: 0.1
  state0_path: null
  state0_keys:
  - r
  r0_type: cartesian
  r0_noise_factor: 0.0
  g_ext_magnitude: 0.0
  viscosity: 0.01
  u_ref: 1.0
  c_ref_factor: 10.0
  rho_ref: 1.0
  T_ref: 1.0
  kappa_ref: 0.0
  Cp_ref: 0.0
  special: {}
  name: jaxsph_tgv
  c_ref: 10.0
  p_ref: 100.0
  p_bg: 0.0
  num_particles_max: 100
  pbc:
  - true
  - true
  - true
  bounds:
  - - 0.0
    - 1.0
  - - 0.0
    - 1.0
solver:
  name: SPH
  tvf: 0.0
  cfl: 0.25
  density_evolution: false
  density_renormalize: false
  dt: 0.0019230769230769232
  t_end: 0.05096153846153846
  artificial_alpha: 0.0
  free_slip: false
  eta_limiter: 3
  kappa: 0
  n_walls: 3
  heat_conduction: false
  is_bc_trick: false
  sequence_length: 26
kernel:
  name: QSK
  h_factor: 1.0
eos:
  name: Tait
  gamma: 1.0
  p_bg_factor: 0.0
nl:
  backend: jaxmd_vmap
  num_partitions: 1
io:
  write_type:
  - h5
  write_every: 5
  data_path: /tmp/jxfix
  print_props:
  - Ekin
  - u_max
