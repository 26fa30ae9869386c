# PySPH's Sod example (pysph.examples.gas_dynamics.sod_shocktube) as a case to
# score its output against: gamma 1.4, 640 + 80 equal-mass particles on
# [-0.5, 0.5], t = 0.15, the suite's window [-0.4, 0.4].
#   psph score sod_shocktube_1500.hdf5 --case configs/peers/pysph_sod.yaml
case: riemann
dimension: 1
gamma: 1.4
domain: [-0.5, 0.5]
x0: 0.0
left: {rho: 1.0, u: 0.0, p: 1.0}
right: {rho: 0.125, u: 0.0, p: 0.1}
t_end: 0.15
particles: {n: 720}
schemes: [mpm, gsph]
