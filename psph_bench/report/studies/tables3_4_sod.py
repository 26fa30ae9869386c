"""Tables 3 and 4 (Sod's shock tube: density, velocity) and Figure 3."""

from __future__ import annotations

from psph_bench.report.plan import suite_runs
from psph_bench.report.studies.shock_table import build_tube
from psph_bench.report.study import Build, Study


def build(b: Build) -> None:
    build_tube(
        b,
        "sod",
        ("table3", "table4"),
        "fig3_sod.png",
        "Sod's shock tube",
        "Sod's shock tube at t_end: density (top) and velocity (bottom) per scheme; exact "
        "solution as a line, particles as dots, exact wave positions dashed (RH/RT: "
        "rarefaction head/tail, CD: contact, SW: shock), outside the evaluation window "
        "shaded (Figure 3 of the paper).",
    )


STUDY = Study("tables3_4_sod", build, runs=tuple(suite_runs("sod")))
