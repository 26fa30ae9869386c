# Pressure-equilibrium square (Saitoh & Makino 2013; scenes.md, issue #15):
# rho = 4 square of side 1/2 in rho = 1, P = 2.5, gamma = 5/3, at rest,
# periodic unit box. Two equal-mass square lattices (spacings 1 : 2), 32 x 32
# outside: particles.n = 1792 = (7/4) 32^2 (the nearest layout is used).
# t = 3, where scenes.md's PySPH anchors are measured (the issue's table says 4).
case: square
dimension: 2
gamma: 1.6666666666666667
t_end: 3.0
particles: {n: 1792}
lattice: square           # square | glass (one glass scaled into the square and its complement: docs/scenes.md)
schemes: [mpm, gsph, psph]
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 4}
