# PySPH's blast-wave example (pysph.examples.gas_dynamics.blastwave) as a case
# to score its output against: gamma 1.4, (rho, u, p) = (1, 0, 1000) | (1, 0,
# 0.01), 200 + 200 particles on [-0.5, 0.5], t = 0.0075.
case: riemann
dimension: 1
gamma: 1.4
domain: [-0.5, 0.5]
x0: 0.0
left: {rho: 1.0, u: 0.0, p: 1000.0}
right: {rho: 1.0, u: 0.0, p: 0.01}
t_end: 0.0075
particles: {n: 400}
schemes: [mpm, gsph]
