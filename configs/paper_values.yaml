# The published values of Tables 1-6 of Perea & Cordero, "A Stable Hybrid
# Potential-SPH Technique to Enforce the Fluid Incompressibility"
# (shared/paper/perea-cordero-psph.txt), as typed in shared/paper/tables.yaml.
# `psph report` prints them as the "paper" column beside every measured cell;
# each table keeps its citation (table number, caption, the figures it
# describes). Schemes: mpm (Price 2012), gsph (Inutsuka 2002), psph (the paper).
# `better` says which direction wins when the report checks the paper's ranking.
source: Perea & Cordero, "A Stable Hybrid Potential-SPH Technique to Enforce the Fluid Incompressibility"
schemes: [mpm, gsph, psph]

table1:
  cite: "Table 1 (section 5.1, settling test)"
  caption: >-
    Range of the number of neighbour particles. N_i refers to range that allows
    stability and 𝒩_i is the value regarded to obtain the simulations shown in Figure 2.
  stable_range: {mpm: [120, 375], gsph: [95, 375], psph: [15, 375]}
  used:         {mpm: 180, gsph: 165, psph: 25}
  better: {stable_range: wider}

table2:
  cite: "Table 2 (section 5.1, settling test, eq. 17)"
  caption: "Obtained values of the order parameter from Figure 2."
  order_parameter: {mpm: 21.7, gsph: 16.4, psph: 4.7}
  better: {order_parameter: smaller}

table3:
  cite: "Table 3 (section 5.2, Sod's shock tube, density, Figs. 3a-c)"
  caption: "The most relevant values associated with the density graphs of Sod's shock-tube test, Figs. 3a, 3b and 3c."
  field: rho
  r2:   {mpm: 0.9651, gsph: 0.9708, psph: 0.9891}
  w_rt: {mpm: 0.105,  gsph: 0.073,  psph: 0.0205}
  w_cd: {mpm: 0.078,  gsph: 0.061,  psph: 0.026}
  w_sw: {mpm: 0.128,  gsph: 0.104,  psph: 0.051}
  better: {r2: larger, w_rt: smaller, w_cd: smaller, w_sw: smaller}

table4:
  cite: "Table 4 (section 5.2, Sod's shock tube, velocity, Figs. 3d-f)"
  caption: "The most relevant values associated with the velocity graphs of Sod's shock-tube test, Figs. 3d, 3e and 3f."
  field: u
  r2:   {mpm: 0.9651, gsph: 0.9688, psph: 0.9891}
  w_rt: {mpm: 0.126,  gsph: 0.099,  psph: 0.039}
  w_cd: {mpm: 0.101,  gsph: 0.075,  psph: 0.043}
  w_sw: {mpm: 0.089,  gsph: 0.065,  psph: 0.037}
  better: {r2: larger, w_rt: smaller, w_cd: smaller, w_sw: smaller}

table5:
  cite: "Table 5 (section 5.3, blast wave, density, Figs. 4a-c)"
  caption: "The most relevant values associated with the density graphs of blast-wave shock test, Figs. 4a, 4b and 4c."
  field: rho
  r2:   {mpm: 0.9618, gsph: 0.9791, psph: 0.9903}
  w_rt: {mpm: 0.094,  gsph: 0.081,  psph: 0.046}
  w_cd: {mpm: 0.035,  gsph: 0.018,  psph: 0.009}
  w_sw: {mpm: 0.094,  gsph: 0.079,  psph: 0.038}
  better: {r2: larger, w_rt: smaller, w_cd: smaller, w_sw: smaller}

table6:
  cite: "Table 6 (section 5.3, blast wave, velocity, Figs. 4d-f)"
  caption: "The most relevant values associated with the velocity graphs of blast-wave test, Figs. 4d, 4e and 4f."
  field: u
  r2:   {mpm: 0.9621, gsph: 0.9788, psph: 0.9901}
  w_rt: {mpm: 0.0945, gsph: 0.0813, psph: 0.0585}
  w_cd: {mpm: 0.0826, gsph: 0.0582, psph: 0.0348}
  w_sw: {mpm: 0.087,  gsph: 0.026,  psph: 0.009}
  better: {r2: larger, w_rt: smaller, w_cd: smaller, w_sw: smaller}

# Settings the paper states (section 5): gamma 1.46 everywhere; psph epsilon
# 0.45, zeta 1.0; Wendland C4; settling 980 particles, m = 0.00213, domain
# [50 x 30], dt = 1.5e-4, h = 0.023; Sod on [-0.5, 0.5], t = 0.15,
# "x_cd = 1.004"; blast (rho, p, u) = (1, 1e3, 0) | (1, 0.01, 0), dt = 8e-5,
# t = 7.5e-4, "x_cd = 0.1081". Figure 1: h = 3, epsilon = 0.6, zeta = 1.25, sigma = 1.
settings:
  gamma: 1.46
  psph: {epsilon: 0.45, zeta: 1.0}
  kernel: wendland_c4
  settling: {n: 980, m: 0.00213, domain: [50, 30], dt: 1.5e-4, h: 0.023}
  sod: {domain: [-0.5, 0.5], t: 0.15, x_cd: 1.004}
  blast: {left: {rho: 1.0, p: 1000.0, u: 0.0}, right: {rho: 1.0, p: 0.01, u: 0.0}, dt: 8.0e-5, t: 7.5e-4, x_cd: 0.1081}
  figure1: {h: 3.0, epsilon: 0.6, zeta: 1.25, sigma: 1.0}

# Not the paper: PySPH 1.0b2 measured on its own set-ups (gamma 1.4, equal
# masses; Sod 640 + 80 particles at t = 0.15, blast 400 at t = 0.0075; L1 over
# [-0.4, 0.4]), the accuracy the suite's solvers were asked to match (issue 3).
# GSPH's figure is without PySPH's hybrid blend and with its ADKE conduction.
pysph_parity:
  cite: "PySPH 1.0b2 on its own shock-tube set-ups, gamma 1.4"
  l1_rho: {sod: {mpm: 2.38e-3, gsph: 2.80e-3}, blast: {mpm: 0.072, gsph: 0.097}}
  target: {sod: {mpm: 2.4e-3, gsph: 2.8e-3}, blast: {mpm: 0.072, gsph: 0.097}}
  # PySPH 1.0b2 (pip, this machine class, serial) run on its Sod example
  # (pysph.examples.gas_dynamics.sod_shocktube --scheme mpm) with the setting
  # of each suite row, scored as the suite scores (mean |rho - exact| over the
  # particles in [-0.4, 0.4], the suite's exact solver). dt_default: PySPH's
  # fixed dt = 1e-4; dt_quarter: --timestep 2.5e-5; dt_tenth: 1e-5; dt_fortieth: 2.5e-6.
  # Fixed-alpha settings set alpha1 = 1 and alpha2 = alpha_u on the particles
  # with --no-update-alpha1 --no-update-alpha2 (PySPH starts both at 0, so
  # without that they stay 0); the C4 rows use --kernel WendlandQuinticC4_1D
  # --hdx 1.5 (H = 2h = 3 dx, N_ngb = 6). own: PySPH's MPM as it ships, dt_twentieth = 5e-6, dt_fortieth = 2.5e-6
  # (no flags). No blast figures: PySPH's blastwave example has no MPM scheme.
  measured:
    sod:
      mpm:
        default: {dt_default: 2.410e-3, dt_quarter: 2.492e-3, dt_tenth: 2.517e-3}     # C4, N 6, alpha 1, alpha_u 0.1
        price2008: {dt_default: 2.682e-3, dt_quarter: 2.742e-3, dt_tenth: 2.759e-3}   # C4, N 6, alpha 1, alpha_u 1
        gaussian: {dt_default: 2.294e-3, dt_quarter: 2.390e-3, dt_tenth: 2.420e-3, dt_fortieth: 2.434e-3}    # Gaussian h 1.2 dx, alpha 1, alpha_u 0.1
        # the same PySPH runs: PySPH has only the hbar dissipation average, so its
        # Gaussian runs are already its whole discretisation
        pysph_form: {dt_default: 2.294e-3, dt_quarter: 2.390e-3, dt_tenth: 2.420e-3, dt_fortieth: 2.434e-3}
        # PySPH's MPM as it ships (the l1_rho figure above is its dt_default)
        own: {dt_default: 2.382e-3, dt_quarter: 2.538e-3, dt_tenth: 2.580e-3, dt_twentieth: 2.594e-3, dt_fortieth: 2.603e-3}
    notes:
      - "PySPH, same setting: PySPH 1.0b2 itself run with the row's setting (kernel, N_ngb, fixed α = 1 and α_u) at its fixed dt = 1e-4, at dt = 2.5e-5 and at dt = 1e-5 (and, for the Gaussian rows, 2.5e-6), scored the suite's way (configs/paper_values.yaml says how)."
      - "PySPH's own MPM as it ships (Gaussian kernel at h = 1.2 dx, α switch relaxing to 1, α_u switch relaxing to 0.1) measures 2.382e-3 at its dt = 1e-4 (the 2.4e-3 target), 2.538e-3 at dt = 2.5e-5, 2.580e-3 at 1e-5, 2.594e-3 at 5e-6 and 2.603e-3 at 2.5e-6: the target is PySPH's time-step error, and PySPH's own MPM converges to about 2.6e-3 (the steps still shrink by about 0.6 per halving, which puts the limit near 2.62e-3). The suite's runs are converged in dt (CFL 0.3, 0.1 and dt = 1e-4 agree to 0.3 %)."
      - "At the same setting and PySPH's dt = 1e-5 the two codes agree to 1.8-2.4 % (the suite higher). Most of that gap is the kernel average in the dissipation terms: the suite's F̄_ij averages the grad-h corrected gradients at H_i and H_j (schemes.md, as Phantom), PySPH's takes one gradient at (h_i + h_j)/2 without Ω. The row with PySPH's dissipation average (mpm.dissipation_kernel = hbar) is the suite running PySPH's discretisation whole; its PySPH columns are the Gaussian row's runs, PySPH having only that average. There the two codes agree to 0.4 % once PySPH's step is small enough: PySPH 2.434e-3 at dt = 2.5e-6 (still rising as dt shrinks), the suite 2.443e-3."
