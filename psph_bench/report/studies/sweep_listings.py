"""Every gathered sweep listed run by run (extra_sweep_<name>)."""

from __future__ import annotations

import pandas as pd

from psph_bench.report.gathering import SweepData, summary_relpath
from psph_bench.report.model import Extra
from psph_bench.report.study import Build, Study


def extra_sweep(sw: SweepData) -> Extra:
    cols = [c for c in sw.swept if c in sw.rows.columns]
    recs = []
    for _, r in sw.rows.iterrows():
        s = r["_summary"] or {}
        op = s.get("order_parameter") or {}
        m = s.get("metrics") or {}
        rec = {c: r[c] for c in cols}
        rec.update(
            {
                "config": r.get("config"),
                "scheme": r.get("scheme"),
                "status": r.get("status"),
                "reason": s.get("status_reason"),
                "wall_s": s.get("wall_s"),
            }
        )
        if op:
            rec["ς final (%)"] = op.get("final")
        if m:
            rec["L1 ρ"] = m.get("l1_rho")
            rec["r² ρ"] = m.get("r2_rho")
        rec["summary"] = summary_relpath(s) if s else ""
        recs.append(rec)
    return Extra(
        f"sweep_{sw.name}",
        f"Extra: sweep `{sw.name}` ({len(recs)} runs)",
        pd.DataFrame.from_records(recs),
        [f"From `{sw.index.name}` of `{sw.spec.command()}`."],
    )


def build(b: Build) -> None:
    for sw in b.g.sweeps.values():
        b.extra(extra_sweep(sw))


STUDY = Study("sweep_listings", build)
