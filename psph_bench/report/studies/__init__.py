"""The report's studies, in REPORT.md's order.

Each module is one paper table or study: it declares the runs and sweeps it
reads (its part of the plan) and builds its tables, extra tables and figures
from them (``psph_bench.report.study``). Adding a study is one module with a
``STUDY = Study(name, build, runs=..., sweeps=...)`` and one line below.

The order is the order in which REPORT.md shows the studies' figures, extra
tables and notes (the paper tables are shown by number, Table 1 to 6), and
:func:`default_plan` lists the runs and sweeps in the order the studies first
declare them (the order of the cost and run-settings rows).
"""

from __future__ import annotations

from psph_bench.report.plan import Plan
from psph_bench.report.studies import (
    blast_paper_time,
    cost,
    dissipation,
    figure1_potential,
    neighbours_fine,
    parity_pysph,
    pysph_h,
    scene_neighbours,
    scene_tradeoff,
    scenes,
    sedov_scaling,
    shock_errors,
    stability,
    sweep_listings,
    table1_neighbours,
    table2_settling,
    tables3_4_sod,
    tables5_6_blast,
    throughput,
    tradeoff,
)
from psph_bench.report.study import Study

STUDIES: list[Study] = [
    figure1_potential.STUDY,  # Figure 1: P-SPH's pair functions
    shock_errors.STUDY,  # extra_l1, extra_features (the paper suite's shock tubes)
    parity_pysph.STUDY,  # extra_parity: PySPH 1.0b2's set-ups
    dissipation.STUDY,  # extra_dissipation: the studies behind the defaults
    table2_settling.STUDY,  # Table 2, Figure 2, g(r), extra_settling
    tables3_4_sod.STUDY,  # Tables 3-4, Figure 3
    tables5_6_blast.STUDY,  # Tables 5-6, Figure 4
    blast_paper_time.STUDY,  # extra_blast_paper_time: the blast at the paper's literal t
    table1_neighbours.STUDY,  # Table 1 and its sweep's figure
    neighbours_fine.STUDY,  # the fine neighbour sweep (--full)
    scenes.study("gresho"),  # extra_scene_gresho, its ladder (--full), the scene figures
    scenes.study("square"),  # extra_scene_square
    scenes.study("hydrostatic_box"),  # extra_scene_hydrostatic_box (the square as PySPH sets it up)
    scenes.study("kelvin_helmholtz"),  # extra_scene_kelvin_helmholtz
    scenes.study("sedov"),  # extra_scene_sedov
    sedov_scaling.STUDY,  # extra_sedov_scaling: Sedov at E = 0.5 and t = 0.05 against its scaling
    scenes.study("noh"),  # extra_scene_noh
    scenes.study("taylor_green"),  # extra_scene_taylor_green
    pysph_h.STUDY,  # extra_h_<scene>: Gresho and KH against h, the suite and PySPH (--full)
    cost.STUDY,  # extra_cost
    tradeoff.STUDY,  # speed-accuracy trade-off (--full)
    throughput.STUDY,  # make bench's throughput and scene cost
    stability.STUDY,  # stability maps (--full)
    scene_neighbours.STUDY,  # stable neighbour ranges on Gresho and the square (--full)
    scene_tradeoff.STUDY,  # speed-accuracy fronts on Gresho and Sedov (--full)
    sweep_listings.STUDY,  # extra_sweep_<name>
]


def default_plan(studies: list[Study] | None = None) -> Plan:
    """The default suite: the runs and sweeps of every study, each once, in registry order."""
    studies = STUDIES if studies is None else studies
    runs = dict.fromkeys(r for st in studies for r in st.runs)
    sweeps = dict.fromkeys(s for st in studies for s in st.sweeps)
    return Plan(tuple(runs), tuple(sweeps))
