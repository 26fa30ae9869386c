# PySPH 1.0b2's hydrostatic box (pysph/examples/gas_dynamics/hydrostatic_box.py):
# the pressure-equilibrium square as PySPH sets it up, where issue #15's
# quoted square anchors come from (docs/scenes.md). A rho = 4 square of side
# 1/2 in rho = 1, P = 1 everywhere, gamma = 1.5, at rest, periodic unit box;
# one 50 x 50 lattice over the box with heavier particles in the square
# (a site on a face counts as outside, as PySPH's does), to t = 3.
case: square
dimension: 2
gamma: 1.5
pressure: 1.0
masses: unequal
t_end: 3.0
particles: {n: 2500}
lattice: square           # square | hexagonal | glass (one lattice or glass over the whole box)
schemes: [mpm, gsph, psph]
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 4}
