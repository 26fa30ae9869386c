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
