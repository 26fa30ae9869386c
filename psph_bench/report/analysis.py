"""Numbers derived from sweep rows: the stable neighbour range, the Pareto
front, and a sweep's rows with the metrics the trade-off tables need."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from psph_bench.report.gathering import SweepData, summary_relpath


def stable_range(rows: pd.DataFrame) -> tuple[Any, Any, Any]:
    """(lo, hi, best) neighbour counts of one scheme's sweep rows.

    Uses ``psph_bench.sweep.stable_range`` when the sweep module provides it
    (the sweep owns the definition); otherwise a fallback rule here: the
    contiguous range of ``stable`` counts around the best one (lowest final
    order parameter, read from each row's summary). The two rules differ
    (the sweep's reads the order parameter from the index row, drops
    non-finite counts and breaks ties differently): the sweeps package is to
    own the one rule.
    """
    recs = [{k: v for k, v in r.items() if k != "_summary"} for r in rows.to_dict("records")]
    try:
        from psph_bench.sweep import stable_range as _sr  # optional module
    except ImportError:
        _sr = None
    if _sr is not None:
        return tuple(_sr(recs))  # type: ignore[return-value]
    df = rows.copy()
    df["_n"] = df["neighbours"].astype(float)
    df = df.sort_values("_n")
    ok = (df["status"] == "stable").to_numpy()
    if not ok.any():
        return (None, None, None)
    sig = np.array([_sigma_final(s) for s in df["_summary"]], dtype=float)
    sig = np.where(ok & np.isfinite(sig), sig, np.inf)
    ib = int(np.argmin(sig)) if np.isfinite(sig).any() else int(np.flatnonzero(ok)[0])
    lo = hi = ib
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    n = df["_n"].to_numpy()
    return (n[lo], n[hi], n[ib])


def _sigma_final(s: Any) -> float:
    try:
        v = s["order_parameter"]["final"]
        return float(v) if v is not None else float("nan")
    except (KeyError, TypeError):
        return float("nan")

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
