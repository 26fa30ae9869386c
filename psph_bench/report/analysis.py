"""Numbers derived from sweep rows and repeated measurements: the stable
neighbour range, the Pareto front, a sweep's rows with the metrics the
trade-off tables need, and a distribution-free interval for a median."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from psph_bench import sweeps
from psph_bench.report.gathering import SweepData, summary_relpath


def stable_range(rows: pd.DataFrame) -> tuple[Any, Any, Any]:
    """(lo, hi, best) neighbour counts of one scheme's sweep rows, by the one
    rule the sweeps package defines (:func:`psph_bench.sweeps.stable_range`)."""
    recs = [{k: v for k, v in r.items() if k != "_summary"} for r in rows.to_dict("records")]
    return tuple(sweeps.stable_range(recs))  # type: ignore[return-value]


def median_interval(values, coverage: float = 0.9) -> tuple[float, float, float]:
    """(lo, hi, achieved coverage) of the order-statistic interval for the
    median of ``values``: [x_(k), x_(n+1-k)] with the largest k whose
    coverage 1 - 2 P(B < k), B ~ Binomial(n, 1/2), is at least ``coverage``
    (k = 1, the whole range, when even that falls short: say 75 % for n = 3).

    It assumes nothing of the values' distribution but that they are
    independent draws of one, which is what paired timings on a shared
    machine give: each pair's ratio scatters by the load, not by a known law.
    """
    x = sorted(float(v) for v in values)
    n = len(x)
    if n == 0:
        raise ValueError("median_interval of no values")

    def cover(k: int) -> float:
        return 1.0 - 2.0 * sum(math.comb(n, i) for i in range(k)) / 2.0 ** n

    k = 1
    while k + 1 <= (n + 1) // 2 and cover(k + 1) >= coverage:
        k += 1
    return x[k - 1], x[n - k], cover(k)


def pareto_mask(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Points no other point beats in both cost and error (the Pareto front)."""
    cost = np.asarray(cost, float)
    err = np.asarray(err, float)
    ok = np.isfinite(cost) & np.isfinite(err)
    mask = np.zeros(cost.shape, bool)
    for i in np.flatnonzero(ok):
        dominated = ok & (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        mask[i] = not dominated.any()
    return mask

def sweep_frame(sw: SweepData) -> pd.DataFrame:
    """The sweep rows with the numbers the trade-off and convergence tables need."""
    recs = []
    for _, r in sw.rows.iterrows():
        s = r["_summary"] or {}
        m = s.get("metrics") or {}
        rec = {c: r[c] for c in sw.swept}
        rec.update(
            {
                "config": s.get("config", r.get("config")),
                "scheme": s.get("scheme", r.get("scheme")),
                "status": s.get("status", r.get("status")),
                "N": s.get("n_particles"),
                "wall_s": s.get("wall_s"),
                "steps": s.get("steps"),
                "l1_rho": m.get("l1_rho"),
                "l1_u": m.get("l1_u"),
                "l1_p": m.get("l1_p"),
                "l1_e": m.get("l1_e"),
                "r2_rho": m.get("r2_rho"),
                "r2_u": m.get("r2_u"),
                "compile_s": s.get("compile_s"),
                "summary": summary_relpath(s) if s else "",
            }
        )
        recs.append(rec)
    return pd.DataFrame.from_records(recs)
