"""Stability maps (``--full``): every run's status over the swept values of the
extremes, fine and trade-off sweeps, and results/tables/stability_*.csv."""

from __future__ import annotations

import pandas as pd

from psph_bench import figures as figs
from psph_bench.report.analysis import sweep_frame
from psph_bench.report.gathering import SweepData
from psph_bench.report.plan import EXTREMES_SWEEP, FINE_SWEEP, TRADEOFF_SWEEP
from psph_bench.report.study import Build, Study


def stability_tables(sw: SweepData) -> dict[str, pd.DataFrame]:
    """results/tables/stability_<sweep>[_<part>].csv: every run's status and reason."""
    rows = sw.rows.drop(columns=["_summary"])
    keep = [c for c in ("part", "config", "scheme", "variant", *sw.swept, "status",
                        "status_reason", "status_time", "steps", "wall_s", "run_dir")
            if c in rows.columns]
    keep = list(dict.fromkeys(keep))
    out = {}
    groups = rows.groupby("part") if "part" in rows.columns else [(None, rows)]
    for part, sub in groups:
        name = f"stability_{sw.name}" + (f"_{part}" if part else "")
        cols = [c for c in keep if sub[c].notna().any()]
        out[name] = sub[cols].reset_index(drop=True)
    return out


def build(b: Build) -> None:
    for role in ("extremes", "fine"):
        sw = b.g.sweeps.get(role)
        if sw is not None:
            for name, df in stability_tables(sw).items():
                b.csv(f"tables/{name}.csv", df)
    for role in ("extremes", "fine", "tradeoff"):
        sw = b.g.sweeps.get(role)
        if sw is None:
            continue
        for name, fig in figs.fig_stability_maps(sweep_frame(sw), sw.swept, sw.name):
            b.figure(
                name,
                fig,
                f"Stability map of sweep `{sw.name}`: the status of every run "
                "over the swept values, one panel per scheme.",
            )


STUDY = Study("stability", build, sweeps=(EXTREMES_SWEEP, FINE_SWEEP, TRADEOFF_SWEEP))
