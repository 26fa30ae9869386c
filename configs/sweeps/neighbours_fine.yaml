# Table 1, fine: 19 log-spaced counts from 10 to 400 (they include every count
# of neighbours.yaml, whose runs are reused), then each scheme's stable range
# is refined: both edges bisected on integer counts until the last stable and
# the first non-stable count are adjacent (rows with refined = True).
name: neighbours_fine
description: settling stability range per scheme (Table 1, fine grid + refined edges)
base: configs/settling.yaml
schemes: [mpm, gsph, psph]
grid:
  neighbours: "10..400/19"
variants:
  psph:
    support: {psph.eps_unit: support}
    spacing: {psph.eps_unit: spacing}
refine: neighbours
