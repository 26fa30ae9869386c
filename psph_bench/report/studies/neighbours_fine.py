"""The fine neighbour sweep (``--full``): its figure, drawn as Table 1's."""

from __future__ import annotations

from psph_bench.report.plan import FINE_SWEEP
from psph_bench.report.studies.table1_neighbours import fig_neighbour_sweep, sweep_ranges
from psph_bench.report.study import Build, Study


def build(b: Build) -> None:
    if "fine" not in b.g.sweeps:
        return
    sw = b.g.sweeps["fine"]
    b.figure(
        "fig_table1_fine.png",
        fig_neighbour_sweep(
            sw.rows,
            b.paper["table1"]["stable_range"],
            sweep_ranges(b.g, "fine"),
            "Fine neighbour sweep",
        ),
        "As the Table 1 figure, for the fine neighbour sweep.",
    )


STUDY = Study("neighbours_fine", build, sweeps=(FINE_SWEEP,))
