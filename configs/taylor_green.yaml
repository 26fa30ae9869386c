# Taylor-Green vortex (scenes.md; issue #15): periodic unit box, U = 1,
# rho0 = 1, nu = 0.01 (Re = 100), weakly compressible P = c0^2 (rho - rho0)
# with c0 = 10 U (eos: linear; eos: ideal_gas instead takes gamma = 5/3 and
# the background pressure rho0 c0^2 / gamma, which every scheme loses the
# vortex to), Morris et al.'s physical viscosity, t = 2. Square lattice of
# 32 x 32 (PySPH's EDAC anchor is at 50 x 50: --set particles.n=2500); the
# vortex amplitude is recorded every step into statistics.csv and decay.csv.
case: taylor_green
dimension: 2
gamma: 1.6666666666666667
t_end: 2.0
particles: {n: 1024}
lattice: square
viscosity: 0.01
eos: linear
schemes: [mpm, gsph, psph]
neighbours: {mpm: 40, gsph: 40, psph: 15}
run: {neighbour_skin: 0.1}
output: {snapshots: 3}
