# Table 1, coarse: the settling case over every scheme at 10 log-spaced
# neighbour counts from 10 to 400 (10..400/10), P-SPH in both readings of
# eps (in units of the support H, as written, and of the particle spacing).
# `psph sweep --neighbours 10..400` is the same kind of sweep from the
# command line (12 counts, its own index).
name: neighbours
description: settling stability range per scheme (Table 1, coarse grid)
base: configs/settling.yaml
schemes: [mpm, gsph, psph]
grid:
  neighbours: [10, 15, 23, 34, 52, 78, 117, 176, 265, 400]
variants:
  psph:
    support: {psph.eps_unit: support}
    spacing: {psph.eps_unit: spacing}
refine: neighbours
