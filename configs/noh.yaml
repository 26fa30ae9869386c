# Noh implosion in 2D (scenes.md; issue #15): rho = 1, P = 1e-6, v = -r_hat,
# gamma = 5/3, t = 0.6 (exact: shock at r_s = 0.2, rho = 16 behind it,
# 1 + t/r ahead). The gas fills the free disc r < 1.5 (cases/noh.py says why
# no wave from its edge reaches the scored region r < 0.6). particles.n is
# the total in the disc: 4418 is a 75 x 75 lattice of [-1.5, 1.5]^2 cut to
# the disc, dx = 0.04 (50^2 on [-1, 1]^2); PySPH's anchor (100^2 on
# [-1, 1]^2, dx = 0.02) is particles.n = 17671.
case: noh
dimension: 2
gamma: 1.6666666666666667
t_end: 0.6
particles: {n: 4418}
lattice: square
schemes: [mpm, gsph, psph]
# P-SPH: 15, where it runs longest; no neighbour count tried completes the
# scene (its cold gas turns to negative pressure; docs/scenes.md, Noh).
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 3}
