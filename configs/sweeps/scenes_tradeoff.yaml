# The 2D speed-accuracy front (issue #15, deliverable 4): resolution x
# neighbour count x scheme on Gresho (error L1(v_phi), t = 1) and Sedov
# (binned L1(rho) and the shock-radius error, t = 0.1), against the solver
# loop's wall time (compile time apart). MPM and GSPH at 20 and 40 neighbours
# (40: the presets), P-SPH at 15 (its preset) and 20, inside its 2D lattice
# window of about 12.3-22.3. Sedov starts at 24^2: at 16^2 a one-spacing
# density bin is a sixth of the shock radius. Full build only.
name: scenes_tradeoff
description: error against loop wall time, Gresho and Sedov, 16^2-48^2
schemes: [mpm, gsph, psph]
parts:
  - label: gresho
    base: configs/gresho.yaml
    grid:
      particles.n: [256, 576, 1024, 2304]
      neighbours: {mpm: [20, 40], gsph: [20, 40], psph: [15, 20]}
  - label: sedov
    base: configs/sedov.yaml
    grid:
      particles.n: [576, 1024, 2304]
      neighbours: {mpm: [20, 40], gsph: [20, 40], psph: [15, 20]}
