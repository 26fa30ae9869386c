# Blast wave at t = 0.012 (Toro's test 3 time), a variant of blast.yaml.
case: riemann
dimension: 1
gamma: 1.46
domain: [-0.5, 0.5]
x0: 0.0
left: {rho: 1.0, u: 0.0, p: 1000.0}
right: {rho: 1.0, u: 0.0, p: 0.01}
t_end: 0.012
particles: {n: 400}
schemes: [mpm, gsph, psph]
neighbours: {mpm: 6, gsph: 6, psph: 4}
