# Sod's shock tube as the paper runs it (gamma 1.46), dense gas on the left
# (the paper puts it on the right; the exact solution decides positions).
case: riemann
dimension: 1
gamma: 1.46
domain: [-0.5, 0.5]
x0: 0.0
left: {rho: 1.0, u: 0.0, p: 1.0}
right: {rho: 0.125, u: 0.0, p: 0.1}
t_end: 0.15
particles: {n: 720}      # 640 + 80 equal-mass particles
schemes: [mpm, gsph, psph]
neighbours: {mpm: 6, gsph: 6, psph: 4}
