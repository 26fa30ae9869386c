# Stability at the extremes (mission.md), every scheme, one index with a
# `part` column:
#   neighbours_1d   1D neighbour counts 2..64 (12 log-spaced) on Sod
#   cfl             the CFL number 0.1..1.5 on Sod
#   pressure_ratio  a shock tube with p_L / p_R from 10 to 1e10 (Sod's
#                   densities, p_L = 1; the shock speed saturates near 1.42,
#                   so Sod's t_end keeps every wave inside the tube)
#   toro123         Toro's 123 problem (two rarefactions receding from a
#                   near-vacuum: rho 1, p 0.4, u -2 | +2) at three resolutions
name: extremes
description: neighbour counts, CFL numbers, pressure ratios and Toro's 123 problem
base: configs/sod.yaml
schemes: [mpm, gsph, psph]
parts:
  - label: neighbours_1d
    grid:
      neighbours: "2..64"
  - label: cfl
    grid:
      time.cfl: [0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5]
  - label: pressure_ratio
    grid:
      pressure_ratio:
        10: {right.p: 0.1}
        100: {right.p: 0.01}
        1000: {right.p: 1.0e-3}
        10000: {right.p: 1.0e-4}
        100000: {right.p: 1.0e-5}
        1.0e+6: {right.p: 1.0e-6}
        1.0e+7: {right.p: 1.0e-7}
        1.0e+8: {right.p: 1.0e-8}
        1.0e+9: {right.p: 1.0e-9}
        1.0e+10: {right.p: 1.0e-10}
  - label: toro123
    set:
      left: {rho: 1.0, u: -2.0, p: 0.4}
      right: {rho: 1.0, u: 2.0, p: 0.4}
    grid:
      particles.n: [200, 400, 800]
