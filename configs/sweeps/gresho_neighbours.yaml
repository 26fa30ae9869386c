# The stable neighbour-count range on the Gresho-Chan vortex (issue #15,
# deliverable 4): the paper's Table 1 question asked in a flow. The preset
# (32 x 32, t = 1), every scheme over neighbour counts 8..120 (ratio about
# 1.5; the 32^2 runs at 20 and 40, P-SPH's at 15 and 20, are also points of
# scenes_tradeoff.yaml and run once). "stable" is the case's own quality gate:
# ran to t_end and the vortex is still there (L1(v_phi) below a gas at
# rest's; cases/gresho.py). P-SPH's lattice calibration admits only about
# 12.3-22.3 neighbours in 2D at eps = 0.45 (schemes.psph.feasible_range(2);
# eps_unit: spacing admits none on a lattice), so its counts are dense there
# and a few outside show the infeasible edges. Full build only.
name: gresho_neighbours
description: Gresho stable neighbour range per scheme (32^2, t = 1)
base: configs/gresho.yaml
schemes: [mpm, gsph, psph]
grid:
  neighbours:
    mpm: [8, 12, 20, 28, 40, 60, 90, 120]
    gsph: [8, 12, 20, 28, 40, 60, 90, 120]
    psph: [8, 12, 13, 15, 17, 20, 22, 27]
