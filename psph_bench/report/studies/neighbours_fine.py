"""The fine neighbour sweep (``--full``): its figure, drawn as Table 1's."""

from __future__ import annotations

from psph_bench.report.plan import FINE_SWEEP
from psph_bench.report.studies.table1_neighbours import sweep_figure
from psph_bench.report.study import Build, Study


def build(b: Build) -> None:
    sweep_figure(b, "fine", "fig_table1_fine.png", "Fine neighbour sweep",
                 "As the Table 1 figure, for the fine neighbour sweep.")


STUDY = Study("neighbours_fine", build, sweeps=(FINE_SWEEP,))
