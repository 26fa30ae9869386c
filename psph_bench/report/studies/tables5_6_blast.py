"""Tables 5 and 6 (the blast wave: density, velocity) and Figure 4."""

from __future__ import annotations

from psph_bench.report.plan import suite_runs
from psph_bench.report.studies.shock_table import build_tube
from psph_bench.report.study import Build, Study


def build(b: Build) -> None:
    build_tube(
        b,
        "blast",
        ("table5", "table6"),
        "fig4_blast.png",
        "Blast wave",
        "Blast wave at t_end, drawn as Figure 3, with a zoom on the thin shell between "
        "contact and shock (Figure 4 of the paper).",
    )


STUDY = Study("tables5_6_blast", build, runs=tuple(suite_runs("blast")))
