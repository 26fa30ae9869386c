"""Throughput and scene cost from ``make bench`` (results/bench/<date>T<time>.json,
results/tables/scene_cost.csv), shown when they exist."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from psph_bench.report.model import Extra
from psph_bench.report.study import Build, Study


def extra_throughput(root: Path) -> Extra | None:
    """The newest ``make bench`` JSON (results/bench/<date>T<time>.json), as a table."""
    files = sorted((root / "bench").glob("*.json"))
    if not files:
        return None
    doc = json.loads(files[-1].read_text())
    recs = []
    for r in doc.get("rows", []):
        if "error" in r:
            continue
        recs.append({
            "case": r["case"], "scheme": r["scheme"], "N": r["n_particles"],
            "threads": r["threads"], "cache": r["cache"], "steps": r["steps"],
            "updates/s": r["particle_updates_per_s"],
            "pairs/s": r["pair_interactions_per_s"], "compile_s": r["compile_s"],
            **{f"{k} (s)": v for k, v in r.get("phase_s", {}).items()},
            "I/O per snapshot (s)": r.get("io_s_per_snapshot"),
        })
    notes = ["Particle updates/s = N x steps / solver-loop seconds, compile excluded; pairs/s "
             "the same for listed pairs; each row a fresh process. 'cold' = an empty numba "
             "cache; the phases are neighbour search, density-H solve, force, integration."]
    env = doc.get("environment")
    if env:
        notes.append("Measured on " + ", ".join(f"{k} {v}" for k, v in env.items() if v)
                     + f", {doc.get('cpu_count')} cores: compare these rates only with "
                     "timings from the same machine.")
    return Extra(
        "throughput",
        f"Extra: throughput (`make bench`, {files[-1].name}, code {doc.get('code_version')})",
        pd.DataFrame.from_records(recs), notes,
    )

def extra_scene_cost(root: Path) -> Extra | None:
    path = root / "tables" / "scene_cost.csv"
    if not path.exists():
        return None
    return Extra(
        "scene_cost_report",
        "Extra: model only what a scene requires (`make bench`)",
        pd.read_csv(path),
        ["Cost of one call of the scene's specialised path against a path that evaluates "
         "terms the scene does not need, on the scene's own state; `identical`: the "
         "results agree bit for bit where the extra terms are zero."],
    )


def build(b: Build) -> None:
    b.extra(extra_throughput(b.g.root))
    b.extra(extra_scene_cost(b.g.root))


STUDY = Study("throughput", build)
