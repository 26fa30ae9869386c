# Gresho-Chan vortex (scenes.md; issue #15): periodic unit box, rho = 1,
# gamma = 5/3, steady, t = 1. Square lattice of 32 x 32 (particles.n is the
# total: the nearest square lattice is used), energy integrated, no damping.
case: gresho
dimension: 2
gamma: 1.6666666666666667
t_end: 1.0
particles: {n: 1024}
lattice: square           # square | hexagonal | glass (a cached settled glass: docs/scenes.md)
schemes: [mpm, gsph, psph]
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 3}
