# The speed-accuracy front: Sod and the blast wave, every scheme, six
# resolutions (100 to 3200 particles), two neighbour counts each: MPM and GSPH
# at 4.8 (h = 1.2 spacings, the common 1D choice) and 6 (the suite's default);
# P-SPH at 4 (its default) and 4.8, inside its feasible 1D window of about
# 3.7-4.9 at eps = 0.45 (schemes.md). Error (L1, r2) against cost (wall_s,
# steps, particle updates per second) per run.
name: tradeoff
description: error against cost, Sod and blast wave, 100-3200 particles
base: [configs/sod.yaml, configs/blast.yaml]
schemes: [mpm, gsph, psph]
grid:
  particles.n: [100, 200, 400, 800, 1600, 3200]
  neighbours:
    mpm: [4.8, 6]
    gsph: [4.8, 6]
    psph: [4, 4.8]
