# psph-bench defaults: every parameter the suite knows, one comment each.
# Layering: this file -> the case file -> `--set section.key=value`.
# In configs and JSON `u` is velocity and `e` specific internal energy.
# A key not listed here is an error (it names the nearest valid key).

case: riemann            # case module that builds the particles: riemann | settling | gresho | square | kelvin_helmholtz | sedov | noh | taylor_green
dimension: 1             # spatial dimension the case runs in (riemann: 1; settling and the scenes: 2)
gamma: 1.46              # adiabatic index of the ideal gas (the paper: 1.46 in every test)
t_end: 0.15              # end time of the run (code units)
schemes: [mpm, gsph, psph]                 # schemes to run, in this order
neighbours: {mpm: 6, gsph: 6, psph: 4}     # target N_ngb = n V_d H^d per scheme (metrics.md)
kernel: wendland_c4      # smoothing kernel: wendland_c4 | cubic_spline | gaussian (PySPH's MPM kernel, cut at 3h); the paper: C4 only

particles:
  n: 720                 # total particle count (riemann: split by mass, equal masses; the scenes: the nearest lattice)

# --- riemann case (any left/right states; sod.yaml, blast.yaml are presets)
domain: [-0.5, 0.5]      # tube [lo, hi]; mirror-ghost walls at both ends
x0: 0.0                  # position of the initial discontinuity
left: {rho: 1.0, u: 0.0, p: 1.0}       # left state: density, velocity, pressure
right: {rho: 0.125, u: 0.0, p: 0.1}    # right state: density, velocity, pressure
smooth: 0.0              # tanh width of the initial jump, in dense-side spacings (0 = sharp)

# --- settling case (random 2D particles in a periodic box, damped)
box: [1.0, 0.6]          # periodic box size (5:3 as the paper's [50 x 30])
rho0: 1.0                # rest density (sets the particle mass m = rho0 A / N)
c0: 1.0                  # initial sound speed (sets the uniform e at rest)
damping_time: 0.06       # velocity damping time tau (0.1 L_y/c0); 0 = no damping
shared_start: false      # true: every scheme starts from P-SPH's pre-passed positions
seed: 1                  # seed of the random start

# --- the 2D scenes (gresho, square, kelvin_helmholtz, sedov, noh, taylor_green: issue #15)
energy: 1.0              # sedov: blast energy E deposited (kernel-weighted) in the central particles
masses: equal            # square: equal (two lattices, or one glass, spacings 1 : 2) | unequal (one lattice or glass over the box, heavier particles in the square: PySPH's hydrostatic box)
pressure: 2.5            # square: the uniform pressure P0
viscosity: 0.01          # taylor_green: kinematic viscosity nu of the Navier-Stokes term (Re = U L / nu = 100)
eos: ideal_gas           # taylor_green: equation of state, ideal_gas (with the background pressure of c0 = 10 U) | linear (P = c0^2 (rho - rho0)); every other case: the ideal gas
lattice: square          # initial particles of the scenes: square | hexagonal (rows dx/2 apart, stretched to the box) | glass (below); the square case: square | glass; noh: square | hexagonal, cut to its disc
glass:                   # lattice: glass: n random particles settled by the settling case, cached in <results>/glass/ (cases/glass.py)
  scheme: mpm            # scheme that settles the glass: mpm | gsph (the same glass for every scheme of a scene)
  neighbours: 40.0       # its target N_ngb (the scene presets' mpm and gsph count)
  seed: 1                # seed of the random start
  damping_time: 0.1      # velocity damping tau, c0 = 1 (near critical for the box's longest sound mode, k = 2 pi)
  t_max: 3.0             # longest settling time (box sound-crossing times)
  settle_ke_ratio: 2.0e-5  # stop once the kinetic energy is down to this x its peak (64^2: density scatter ~1e-3 there)

time:
  cfl: 0.3               # C_cfl in dt = C_cfl h_dt / c_max (h_dt = H/2)
  force: 0.25            # C_force in dt <= C_force sqrt(h_dt / |a|)
  stiffness: 0.5         # C_s in P-SPH's dt <= C_s / sqrt(max_i sum_j |da_ij/dr|)
  dt: 0.0                # fixed time step; 0 = adaptive (a fixed dt above the limits is refused)
  max_steps: 1000000     # hard bound on the number of steps
  integrator: kdk        # kdk (kick-drift-kick leapfrog: symplectic, second order) | pec (PySPH 1.0b2's
                         # gas-dynamics predictor-corrector, first order in x: it damps; to compare
                         # with PySPH; mpm and gsph only)

density:
  tol: 1.0e-4            # relative tolerance of the Newton density-H solve
  max_iter: 50           # Newton iterations before falling back to bisection
  h_bound: 8.0           # H_i kept within [1/h_bound, h_bound] x its initial eta_H (m/rho)^(1/d)

mpm:
  alpha: 1.0             # artificial viscosity alpha (fixed; the maximum alpha_max when the switch is on)
  beta: 2.0              # signal-velocity beta (Price's code: 2)
  alpha_u: 0.1           # artificial conductivity alpha_u (PySPH's; Price 2008 has 1, which the
                         # report's dissipation study measures worse on 7 of 9 shock-tube metrics)
  switch: none           # per-particle alpha switch (MPM only; P-SPH keeps mpm.alpha): none | morris_monaghan | cullen_dehnen
  alpha_min: 0.1         # floor alpha_min of the switch
  switch_start: max      # alpha_i of the switch starts at: max (mpm.alpha; a jump at t = 0 needs it) | min (alpha_min; smooth starts) | zero (PySPH's start, below the floor)
  switch_decay: 0.1      # C in the switch's decay time tau_i = h_i / (C c_i): h_i = H_i/2
                         # (Morris-Monaghan), h_i = H_i (Cullen-Dehnen's support radius)
  dissipation_kernel: mean  # kernel gradient of the AV/AC terms: mean (of the grad-h corrected
                         # gradients at H_i and H_j, schemes.md) | hbar (at (H_i+H_j)/2, no Omega: PySPH)

gsph:
  riemann: exact         # per-pair Riemann solver: exact (Newton, <= 20 iterations) | hllc
  riemann_tol: 1.0e-6    # relative tolerance of the per-pair exact solver
  v2: linear             # specific-volume interpolation V^2_ij: linear | delta | cubic
  v2_length: gaussian    # h_G of V^2: gaussian (sqrt(2) sigma_K) | pysph (H/2)
  sqrt2_kernel: true     # eq. 11's sqrt(2) H force kernel (PySPH omits it)
  order: 2               # reconstruction order: 1 | 2 (i02 monotonicity rule)
  adke: false            # optional ADKE-style conduction (Puri & Ramachandran 2014)
  g1: 0.2                # ADKE conduction coefficient g1
  g2: 0.4                # ADKE conduction coefficient g2

psph:
  epsilon: 0.45          # asymptotic factor eps (hard core at q = 0.9 eps)
  zeta: 1.0              # depth factor zeta
  sigma: 1.0             # tail coefficient sigma (shifts phi only)
  eta: 0.01              # compressibility coefficient; control on when < 0.02 and the case has rho0
  coupling: pressure     # pressure (SPH pressures through the potential's force) | literal (eq. 13)
  eps_unit: support      # eps measured in units of: support (H) | spacing (mean particle spacing)
  dissipation: true      # keep MPM's artificial viscosity and conductivity
  alpha_u: 1.0           # P-SPH's conductivity alpha_u (MPM's term, Price 2008's value; the
                         # dissipation study: 0.1 leaves the blast wave inaccurate, r2 < 0.9)
  xi_mode: spacing       # closest approach xi: spacing | radius (eq. 15 generalised)
  control_relax: averaged  # control's Jacobi step: averaged (per-pair / max close-pair count) | plain (sum)
  prepass: true          # hard-core pre-pass of the start (pairs closer than 0.9 eps + margin pushed apart)
  prepass_margin: 0.02   # pre-pass target margin above the hard core, in q
  prepass_max_iter: 500  # pre-pass iterations before the start is declared infeasible
  literal_k: 0.0         # literal coupling stiffness K; 0 = reference pressure x m/rho0

analysis:
  window_fraction: 0.1   # evaluation window: domain minus this fraction on each side
  grid_points: 4000      # grid of the Gaussian convolution in the width fits
  gr_bins: 150           # bins of g(r) for the settling case (out to half the shorter box side)

stability:
  energy_tol: 1.0e-2     # relative total-energy error beyond which a shock tube is unstable
  ke_max: 10.0           # settling: kinetic energy above ke_max M c0^2 is unstable (a runaway; a P-SPH start near its hard core peaks at ~4)
  min_dt_fraction: 1.0e-6  # dt below this fraction of its initial value is unstable
  h_bound_fraction: 0.01 # more than this fraction of particles at the H bound is unstable
  r2_min: 0.9            # shock-tube quality gate on r2(rho)
  settle_ke_ratio: 1.0e-3  # settling quality gate: final KE <= this x peak KE

run:
  max_wall_s: 900.0      # wall-clock guard per run, numba compile time not counted (status timeout beyond it)
  threads: 0             # numba threads; 0 = auto (1 below run.parallel_min particles, else all)
  parallel_min: 20000    # auto threading: below this many particles a step is too short to split
  neighbour_skin: 0.5    # Verlet skin: lists built at (1+skin) x search radius, kept while valid (open or periodic boxes; 0 = rebuild each step)

output:
  snapshots: 2           # number of snapshots written, evenly in time (>= 2: start and end)
  statistics_every: 1    # write a statistics.csv row every this many steps (and the last)
