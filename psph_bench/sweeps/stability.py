"""Stable ranges of a swept count, and the counts that refine their edges.

One implementation of the rule Table 1 and the stability maps read
(:func:`stable_range`) and of the bisection that ``refine:`` sweeps run
(:func:`refinement_candidates`). Pure functions of index rows: no run, no file.
"""

from __future__ import annotations

import math
from typing import Any

#: Metrics that pick the best count, in the order tried when none is named; an
#: ``order_parameter*`` metric is better lower, any other higher.
BEST_METRICS = ("order_parameter_final", "r2_rho")
#: Where the best count falls when no stable row has the metric.
NO_METRIC_RULES = ("middle", "lowest")


def finite(v: Any) -> bool:
    """A real, finite number (not None, not a bool, not NaN)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _records(rows) -> list:
    return rows.to_dict("records") if hasattr(rows, "to_dict") else list(rows)


def stable_range(rows, key: str = "neighbours", metric: str | None = None,
                 no_metric: str = "middle"):
    """The contiguous range of ``stable`` values of ``key`` around the best one.

    Parameters
    ----------
    rows : iterable of mappings (or a pandas DataFrame) of one scheme/variant/...
        with ``key``, ``status`` and the metric column
    key : the swept column (the neighbour count)
    metric : ``order_parameter_final`` (lower is better) or ``r2_rho`` (higher
        is better); None picks the first of :data:`BEST_METRICS` that a stable
        row has finite
    no_metric : the best value when no stable row has a finite metric:
        ``"middle"`` (the middle stable value; the rule Table 1 uses) or
        ``"lowest"`` (the lowest stable value; the report's former fallback)

    Returns
    -------
    (lo, hi, best) : the range's ends and the best value, as given in ``key``;
        (None, None, None) when no row is stable. Rows without a finite
        ``key`` are ignored; rows repeating a value of ``key`` count once (the
        first); an undefined metric (None, NaN) never scores.
    """
    if no_metric not in NO_METRIC_RULES:
        raise ValueError(f"no_metric must be one of {NO_METRIC_RULES}, got {no_metric!r}")
    by: dict = {}
    for r in _records(rows):
        v = r.get(key)
        if finite(v) and v not in by:
            by[v] = r
    vals = sorted(by)
    stable = [v for v in vals if by[v].get("status") == "stable"]
    if not stable:
        return None, None, None
    if metric is None:
        metric = next((m for m in BEST_METRICS if any(finite(by[v].get(m)) for v in stable)),
                      None)
    scored = [v for v in stable if metric and finite(by[v].get(metric))]
    if scored:
        sign = 1.0 if metric.startswith("order_parameter") else -1.0
        best = min(scored, key=lambda v: (sign * by[v][metric], v))
    elif no_metric == "lowest":
        best = stable[0]
    else:
        best = stable[(len(stable) - 1) // 2]
    i = j = vals.index(best)
    while i > 0 and by[vals[i - 1]].get("status") == "stable":
        i -= 1
    while j < len(vals) - 1 and by[vals[j + 1]].get("status") == "stable":
        j += 1
    return vals[i], vals[j], best


def _between(a: float, b: float) -> int | None:
    """The middle integer strictly between a < b (None if there is none)."""
    lo = math.floor(a) + 1
    hi = math.ceil(b) - 1
    if lo > hi:
        return None
    return (lo + hi) // 2


def refinement_candidates(rows, key: str = "neighbours") -> list[int]:
    """The next counts to run: the integer midpoints of the stable range's open edges."""
    rows = _records(rows)
    lo, hi, _ = stable_range(rows, key)
    if lo is None:
        return []
    tested = sorted({r[key] for r in rows if finite(r.get(key))})
    out = []
    below = [v for v in tested if v < lo]
    if below:
        m = _between(below[-1], lo)
        if m is not None:
            out.append(m)
    above = [v for v in tested if v > hi]
    if above:
        m = _between(hi, above[0])
        if m is not None:
            out.append(m)
    return out
