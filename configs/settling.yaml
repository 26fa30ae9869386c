# Settling of a random 2D particle distribution (paper section 5.1):
# 980 particles, periodic 5:3 box, damped until settled.
case: settling
dimension: 2
gamma: 1.46
particles: {n: 980}
box: [1.0, 0.6]
rho0: 1.0
c0: 1.0
damping_time: 0.06
shared_start: false
seed: 1
t_end: 4.0                # the longest a run may take: it stops once settled (stability.settle_ke_ratio)
schemes: [mpm, gsph, psph]
neighbours: {mpm: 180, gsph: 165, psph: 25}   # Table 1's choices; psph 25 is infeasible with eps_unit: support
# A 2D list built with skin s holds (1 + s)^2 the pairs, and every pair loop
# walks them all: at Table 1's counts 0.1 is fastest (an MPM step 27 -> 17 ms,
# GSPH 76 -> 65 ms; 0.5, the 1D tube's best, is slower than no skin here).
run: {neighbour_skin: 0.1}
