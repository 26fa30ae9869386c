# The stable neighbour-count range on the pressure-equilibrium square (issue
# #15, deliverable 4): Table 1's question in a scene with a contact. The
# preset's t = 3 at 24 x 24 outside (particles.n = 1008 = (7/4) 24^2; the
# preset's 32 x 32 costs 2.4x as much), every scheme over 8..120 neighbours.
# "stable" is the case's own quality gate: ran to t_end, at most 5 % of the
# dense particles escaped and v_rms < 0.1 (cases/square.py). P-SPH's counts
# sit in its 2D lattice window of about 12.3-22.3 (gresho_neighbours.yaml).
# Full build only.
name: square_neighbours
description: pressure-square stable neighbour range per scheme (24^2 outside, t = 3)
base: configs/square.yaml
schemes: [mpm, gsph, psph]
set:
  particles.n: 1008
grid:
  neighbours:
    mpm: [8, 12, 20, 28, 40, 60, 90, 120]
    gsph: [8, 12, 20, 28, 40, 60, 90, 120]
    psph: [8, 12, 13, 15, 17, 20, 22, 27]
