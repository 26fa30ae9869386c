"""The cost of every run and sweep (extra_cost): loop and compile time, updates/s."""

from __future__ import annotations

import pandas as pd

from psph_bench.report.gathering import Gathered, summary_relpath
from psph_bench.report.model import Extra, scheme_label
from psph_bench.report.provenance import suite_sources
from psph_bench.report.study import Build, Study


def extra_cost(g: Gathered) -> Extra:
    recs = []
    for spec, e in suite_sources(g):
        s = e.summary
        recs.append(
            {
                "config": s["config"],
                "scheme": scheme_label(spec.scheme),
                "setting": spec.label or "",
                "status": s["status"],
                "N": s.get("n_particles"),
                "N_ngb": s.get("neighbours_target"),
                "N_ngb measured": s.get("neighbours_mean"),
                "steps": s.get("steps"),
                "wall_s": s.get("wall_s"),
                "compile_s": s.get("compile_s"),
                "particle updates/s": s.get("particle_updates_per_s"),
                "summary": summary_relpath(s),
            }
        )
    for role, sw in g.sweeps.items():
        ss = [x for x in sw.rows["_summary"] if x]
        recs.append(
            {
                "config": f"sweep {sw.name}",
                "scheme": "all",
                "setting": role,
                "status": ", ".join(
                    f"{k} {v}"
                    for k, v in pd.Series([x["status"] for x in ss]).value_counts().items()
                ),
                "N": None,
                "N_ngb": None,
                "N_ngb measured": None,
                "steps": sum(int(x.get("steps") or 0) for x in ss),
                "wall_s": sum(float(x.get("wall_s") or 0.0) for x in ss),
                "compile_s": sum(float(x.get("compile_s") or 0.0) for x in ss),
                "particle updates/s": None,
                "summary": str(sw.index.relative_to(g.root)),
            }
        )
    return Extra(
        "cost",
        "Extra: cost per run",
        pd.DataFrame.from_records(recs),
        [
            "wall_s is the solver loop (compile excluded); compile_s the numba compile "
            "time; particle updates/s = N × steps / wall_s. Sweep rows give totals."
        ],
    )


def build(b: Build) -> None:
    b.extra(extra_cost(b.g))


STUDY = Study("cost", build)
