# Sedov-Taylor blast in 2D (issue #15): E = 1 deposited, Wendland-C2
# weighted over two spacings, at the centre of a cold (P = 1e-6) rho = 1 gas
# in the periodic box [-1/2, 1/2]^2, gamma = 5/3, t = 0.1 (exact r_s = 0.365).
# Square lattice of 64 x 64 (scenes.md's PySPH anchor used 10,816 particles).
case: sedov
dimension: 2
gamma: 1.6666666666666667
t_end: 0.1
energy: 1.0
particles: {n: 4096}
lattice: square           # square | hexagonal | glass (a cached settled glass: docs/scenes.md)
schemes: [mpm, gsph, psph]
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 3}
