# SWIFT's examples/HydroTests/SodShock_1D as a case to score its snapshots
# against: a periodic box [0, 2) with the dense gas in [0, 1), gamma 5/3,
# 800 + 100 particles. Periodicity makes a second, mirrored Riemann problem
# at x = 0 = 2 whose waves reach 0.35 into the box by t = 0.2: the window
# [0.5, 1.5] (window_fraction 0.25) keeps them out. The precursor searches
# the whole box and so sees them: read it as undefined for this case.
#   psph score sodShock_0010.hdf5 --case configs/peers/swift_sodshock_1d.yaml
case: riemann
dimension: 1
gamma: 1.6666666666666667
domain: [0.0, 2.0]
x0: 1.0
left: {rho: 1.0, u: 0.0, p: 1.0}
right: {rho: 0.125, u: 0.0, p: 0.1}
t_end: 0.2
particles: {n: 900}
schemes: [mpm, gsph]
analysis: {window_fraction: 0.25}
