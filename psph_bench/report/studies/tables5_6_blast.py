"""Tables 5 and 6 (the blast wave: density, velocity) and Figure 4."""

from __future__ import annotations

from psph_bench import figures as figs
from psph_bench.report.panels import shock_panels
from psph_bench.report.plan import suite_runs
from psph_bench.report.studies.shock_table import shock_table
from psph_bench.report.study import Build, Study


def build(b: Build) -> None:
    if "blast" not in b.roles:
        return
    b.table(shock_table(b.g, b.paper, "table5", "blast"))
    b.table(shock_table(b.g, b.paper, "table6", "blast"))
    panels, info = shock_panels(b.g, "blast")
    b.figure(
        "fig4_blast.png",
        figs.fig_shock(panels, info, "Blast wave"),
        "Blast wave at t_end, drawn as Figure 3, with a zoom on the thin shell between "
        "contact and shock (Figure 4 of the paper).",
    )


STUDY = Study("tables5_6_blast", build, runs=tuple(suite_runs("blast")))
