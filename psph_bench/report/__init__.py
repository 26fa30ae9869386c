"""``psph report``: Tables 1-6, the extra tables, the figures and REPORT.md.

The report is a list of studies (``report.studies.STUDIES``, one module each:
``table1_neighbours``, ``table2_settling``, ``tables3_4_sod``, ...), each
declaring the runs and sweeps it reads; their union is the plan
(:func:`default_plan`). :func:`build_report`

1. gathers what exists (``report.gathering``): each planned run's directory
   (only directories with DONE count) and each planned sweep's runs;
2. with anything missing, returns the list and writes nothing (the CLI exits
   2), unless ``run_missing``: then it runs what is missing
   (``report.running``) and gathers again;
3. lets every study render its tables and figures in memory
   (``report.build``), assembles REPORT.md (``report.document``), and only then
   writes every file, each atomically, so a failure never leaves a
   half-updated set.

A planned run that has no result (``infeasible``, ``unstable``, ``timeout``)
keeps its status in the table cell; where the plan names a stand-in
(``RunSpec.fallback_for``, e.g. P-SPH with ``eps_unit: spacing`` for the
infeasible 25-neighbour settling run), or the neighbour sweep has a stable
count nearby, that value is shown beside it, labelled as such.

Every committed cell can be traced: the tables' CSV files name the summary
(``results/summaries/<config>/<scheme>/<hash>.json``, a copy of the run's
summary.json) each value came from.

Modules: ``plan`` (RunSpec, SweepSpec, Plan), ``gathering`` (gather, pick),
``running`` (run_missing), ``model`` (Row, Table, Extra), ``formats`` (md,
csv, TeX), ``verdicts`` (cells, rankings), ``analysis`` (stable range, Pareto
front), ``provenance`` (run settings), ``panels`` (figure data from
snapshots), ``document`` and ``prose`` (REPORT.md), ``study`` (Study, Build),
``build`` (render, build_report), ``studies`` (the registry).
"""

from __future__ import annotations

from psph_bench.report.analysis import pareto_mask, stable_range
from psph_bench.report.build import build_report, render, write_outputs
from psph_bench.report.formats import markdown_table
from psph_bench.report.gathering import default_root, gather, pick
from psph_bench.report.plan import Plan, RunSpec, SweepSpec
from psph_bench.report.studies import STUDIES, default_plan
from psph_bench.report.verdicts import ranking

__all__ = [
    "STUDIES",
    "Plan",
    "RunSpec",
    "SweepSpec",
    "build_report",
    "default_plan",
    "default_root",
    "gather",
    "markdown_table",
    "pareto_mask",
    "pick",
    "ranking",
    "render",
    "stable_range",
    "write_outputs",
]
