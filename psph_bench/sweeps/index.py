"""The sweep index: ``results/sweeps/<name>/index.csv`` and ``sweep.json`` (docs/outputs.md).

One row per *completed* run of the sweep (any scheme, not only those a
``--scheme`` selected): the swept values, status, metrics, cost, run
directory. Both files are rewritten atomically after every completed run and
at the end, so the index never lists a run that is not done. ``sweep.json``
says whether the sweep is complete: ``{"complete", "expected", "done",
"pending", "failed", "interrupted", ...}``. An undefined metric (None in the
run's summary, e.g. ``r2_u`` of a stationary contact) is an empty cell:
undefined, never a number.
"""

# lazy imports: the sweep package imports no numba at import time (psph sweep's argument checks
# and the report's planning stay fast); the runner and the scheme registry come in when a run
# needs them.
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from psph_bench import io
from psph_bench.sweeps.expand import Point
from psph_bench.sweeps.schema import NO_VARIANT, Sweep

#: Summary numbers copied to the index after the metrics (cost and counts).
COST_COLUMNS = ("steps", "t_reached", "wall_s", "compile_s", "total_s", "n_particles",
                "neighbours_target", "neighbours_mean", "neighbours_spread",
                "particle_updates_per_s", "energy_error")
#: Shock-tube metrics, first in the index in this order.
KEY_METRICS = ("l1_rho", "l1_u", "l1_p", "l1_e", "r2_rho", "r2_u", "w_rt_rho", "w_cd_rho",
               "w_sw_rho", "w_rt_u", "w_cd_u", "w_sw_u", "precursor")
LEAD = ["part", "config", "scheme", "variant"]
STATUS = ["refined", "status", "status_reason", "status_time"]
TRAIL = ["run_dir", "hash", "code_version"]


def index_path(root: Path, name: str) -> Path:
    """``<root>/sweeps/<name>/index.csv``."""
    return Path(root) / "sweeps" / name / "index.csv"


def rel(d: Path, root: Path) -> str:
    """``d`` relative to the results root where it lies below it (POSIX), else as is."""
    try:
        return d.relative_to(root).as_posix()
    except ValueError:
        return str(d)


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float))


def row(point: Point, summary: dict, root: Path) -> dict:
    """The index row of one completed run (undefined metrics stay None)."""
    out: dict = {}
    if point.part is not None:
        out["part"] = point.part
    out["config"] = summary.get("config", point.cfg["_name"])
    out["scheme"] = point.scheme
    out["variant"] = point.swept.get("variant", NO_VARIANT)
    for k, v in point.swept.items():
        if k not in ("part", "variant"):
            out[k] = v if _scalar(v) or isinstance(v, str) else json.dumps(v)
    out["refined"] = point.refined
    for k in ("status", "status_reason", "status_time"):
        out[k] = summary.get(k)
    metrics = summary.get("metrics") or {}
    for k in KEY_METRICS:
        if k in metrics:
            out[k] = metrics[k]
    for k, v in metrics.items():
        if k not in out and _scalar(v):
            out[k] = v
    for k, v in (summary.get("order_parameter") or {}).items():
        if _scalar(v):
            out[f"order_parameter_{k}"] = v
    for k, v in (summary.get("settling") or {}).items():
        if _scalar(v) and k not in out:
            out[k] = v
    for k in COST_COLUMNS:
        out[k] = summary.get(k)
    run_dir = point.run_dir or Path(summary.get("run_dir", ""))
    out["run_dir"] = rel(run_dir, root)
    out["hash"] = summary.get("hash", run_dir.name)
    out["code_version"] = summary.get("code_version")
    return out


def frame(rows: list[dict], sweep: Sweep):
    """The index as a DataFrame, columns in the index's order (lead, swept, status, ..., trail)."""
    import pandas as pd  # a second of import time, only where a frame is built

    df = pd.DataFrame(rows)
    if df.empty:
        lead = LEAD if any(p.label for p in sweep.parts) else LEAD[1:]
        swept = [c for c in sweep.columns if c not in LEAD]
        return pd.DataFrame(columns=lead + swept + STATUS + TRAIL)
    swept = [c for c in sweep.columns if c in df.columns and c not in LEAD]
    first = [c for c in LEAD if c in df.columns] + swept + [c for c in STATUS if c in df.columns]
    last = [c for c in TRAIL if c in df.columns]
    middle = [c for c in df.columns if c not in first and c not in last]
    return df[first + middle + last]


class SweepState:
    """The sweep's points, the summaries of its completed runs, failures, the index files."""

    def __init__(self, sweep: Sweep, root: Path, points: list[Point]):
        self.sweep = sweep
        self.root = root
        self.dir = root / "sweeps" / sweep.name
        self.points: list[Point] = []
        self.keys: set[tuple] = set()
        self.done: dict[Path, dict] = {}
        self.failed: dict[Path, str] = {}
        self.pending_refine = 0
        self.interrupted = False
        for p in points:
            self.add_point(p)

    @staticmethod
    def _key(p: Point) -> tuple:
        return (p.group, json.dumps(p.swept, sort_keys=True, default=str))

    def add_point(self, p: Point) -> bool:
        """Add ``p`` unless the same point is there already (returns whether it was added)."""
        k = self._key(p)
        if k in self.keys:
            return False
        self.keys.add(k)
        self.points.append(p)
        return True

    def has_point(self, p: Point) -> bool:
        return self._key(p) in self.keys

    def finish(self, run_dir: Path, summary: dict) -> None:
        self.done[run_dir] = summary
        self.failed.pop(run_dir, None)

    def load_done(self, run_dir: Path | None = None) -> bool:
        """Read the summary of ``run_dir`` (default: of every run) where DONE says it is whole."""
        # runner imports the solver (numba): imported here, see schema.schemes_registry.
        from psph_bench.runner import load_summary

        found = False
        for d in [run_dir] if run_dir is not None else self.runs():
            s = load_summary(d)
            if s is not None:
                self.finish(d, s)
                found = True
        return found

    def rows(self) -> list[dict]:
        pts = sorted((p for p in self.points if p.run_dir in self.done),
                     key=lambda p: (p.order, p.refined))
        return [row(p, self.done[p.run_dir], self.root) for p in pts]

    def group_rows(self, group: tuple) -> list[dict]:
        return [row(p, self.done[p.run_dir], self.root) for p in self.points
                if p.group == group and p.run_dir in self.done]

    def runs(self) -> set[Path]:
        return {p.run_dir for p in self.points}

    def write(self, final: bool = False) -> dict:
        """index.csv (completed runs only) and sweep.json, each written atomically."""
        self.dir.mkdir(parents=True, exist_ok=True)
        rows = self.rows()
        io.atomic_write_text(self.dir / "index.csv", frame(rows, self.sweep).to_csv(index=False))
        runs = self.runs()
        done = len(runs & set(self.done))
        info = {
            "name": self.sweep.name, "source": self.sweep.source,
            "description": self.sweep.description,
            "complete": bool(final and not self.interrupted and done == len(runs)
                             and not self.failed and not self.pending_refine),
            "expected": len(runs), "done": done, "pending": len(runs) - done,
            "rows": len(rows), "pending_refinement": self.pending_refine,
            "failed": sorted(rel(d, self.root) for d in self.failed),
            "interrupted": self.interrupted,
            "updated": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "index": "index.csv",
        }
        io.atomic_write_text(self.dir / "sweep.json", json.dumps(info, indent=1) + "\n")
        return info
