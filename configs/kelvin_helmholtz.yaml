# Kelvin-Helmholtz, McNally, Lyra & Passy (2012) set-up (scenes.md, issue
# #15): rho 1 / 2, shear +-0.5 smoothed over L = 0.025, P = 2.5,
# gamma = 5/3, v_y = 0.01 sin(4 pi x), periodic unit box, t = 1.5. Square
# lattice of 48 x 48 (MPM ~40 s a run here; 100 x 100, scenes.md's anchor:
# --set particles.n=10000), masses rho(y) V; the mode amplitude is recorded every
# step (output.statistics_every) into statistics.csv and mode_amplitude.csv.
case: kelvin_helmholtz
dimension: 2
gamma: 1.6666666666666667
t_end: 1.5
particles: {n: 2304}
lattice: square           # square | hexagonal | glass (a cached settled glass: docs/scenes.md)
schemes: [mpm, gsph, psph]
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 5}
